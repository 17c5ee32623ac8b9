"""Scenes from what the library and the CLI take: meshes (files, in-memory arrays, the
demo), unique names, checked lights, the default camera, and the limits of a drawable
scene.  :func:`stylekit.render`, :func:`stylekit.animate`, batch jobs and the command line
all build their scenes here, so the same inputs give the same scene everywhere.
"""
from __future__ import annotations

import os
from dataclasses import replace

import numpy as np

from stylekit.errors import MeshError, UsageError
from stylekit.model.camera import DEFAULT_FOV, Camera
from stylekit.model.scene import Light, Mesh, Scene

#: Image size of the default camera, (width, height) px (the CLI's ``--size`` default).
DEFAULT_SIZE = (1024, 768)
#: World up of the default camera (the CLI's ``--up`` default; the demo alone uses +z).
DEFAULT_UP = (0.0, 1.0, 0.0)



def load(path, weld: bool = True, repair: bool = True, warnings: list | None = None,
         subdivide: int = 0, time=None) -> list:
    """Read a mesh file (OBJ, PLY, STL, OFF, GLB, glTF, USD) into a list of
    :class:`~stylekit.model.scene.Mesh`, one per object, as ``stylekit render`` reads it.

    :param weld: merge bit-identical vertices.
    :param repair: fix inconsistent winding
        instead of failing.
    :param warnings: if given, a list the loader's one-line warnings are appended to.
    :param subdivide: subdivision levels (``--subdivide``; ``stylekit.io.refine``).
    :param time: USD time code (None: the stage's start).
    :raises MeshError: missing file, unknown format, unreadable or invalid mesh.
    """
    from stylekit.io.meshes import load_mesh
    loaded = load_mesh(path, weld=weld, repair=repair, subdivide=subdivide, time=time)
    if warnings is not None:
        warnings.extend(loaded.warnings)
    return list(loaded.meshes)


def is_path(item) -> bool:
    return isinstance(item, (str, os.PathLike))


def in_memory(item, index: int) -> Mesh:
    """A Mesh from a Mesh or any object with ``.vertices`` (V, 3) and ``.faces`` (F, 3)
    (a trimesh.Trimesh), checked so that a bad array fails here, not inside a stage."""
    if isinstance(item, Mesh):
        mesh, label = item, f"<mesh '{item.name}'>"
    elif hasattr(item, "vertices") and hasattr(item, "faces"):
        label = f"<{type(item).__name__} #{index}>"
        try:
            mesh = Mesh("mesh", np.asarray(item.vertices, dtype=np.float64),
                        np.asarray(item.faces, dtype=np.int64))
        except (TypeError, ValueError) as exc:
            raise MeshError(label, f"vertices and faces must be numeric arrays ({exc})") \
                from None
    else:
        raise TypeError(f"cannot render {type(item).__name__}: expected a mesh file path, a "
                        "stylekit.model.scene.Mesh or an object with .vertices and .faces")
    v, f = mesh.vertices, mesh.faces
    if v.ndim != 2 or v.shape[1] != 3:
        raise MeshError(label, f"vertices must be a (V, 3) array, got shape {v.shape}")
    if f.ndim != 2 or f.shape[1] != 3:
        raise MeshError(label, f"faces must be an (F, 3) array of triangles, got shape "
                               f"{f.shape}")
    if len(f) == 0:
        raise MeshError(label, "has no faces")
    if not np.all(np.isfinite(v)):
        raise MeshError(label, "has non-finite vertex coordinates")
    if f.min() < 0 or f.max() >= len(v):
        raise MeshError(label, f"face indices must be in 0..{len(v) - 1}")
    from stylekit.io.meshes import check_coordinates
    check_coordinates(label, v)
    return mesh


def as_meshes(meshes_or_paths, weld: bool = True, repair: bool = True,
              warnings: list | None = None, subdivide: int = 0, time=None) -> list:
    """The list of :class:`~stylekit.model.scene.Mesh` that ``meshes_or_paths`` stands for.

    :param meshes_or_paths: a path (str or path-like), a Mesh, an object with
        ``.vertices`` (V, 3) and ``.faces`` (F, 3) (a trimesh.Trimesh), or a list of those.
        Files are loaded (``weld``/``repair`` apply to them, see :func:`load`); in-memory
        meshes are used as given, after a shape and index check.
    :param warnings: if given, a list loading warnings are appended to.
    :param subdivide: subdivision levels for files and in-memory meshes (Loop on
        triangles; files with polygons: Catmull-Clark).
    :param time: USD time code.
    :raises MeshError: a file cannot be used, or an in-memory mesh is malformed.
    """
    items = [meshes_or_paths] if is_path(meshes_or_paths) or isinstance(
        meshes_or_paths, Mesh) or hasattr(meshes_or_paths, "faces") else list(meshes_or_paths)
    out = []
    for i, item in enumerate(items):
        if is_path(item):
            out += load(item, weld=weld, repair=repair, warnings=warnings,
                        subdivide=subdivide, time=time)
        elif subdivide:
            from stylekit.io.refine import refine_mesh
            out.append(refine_mesh(in_memory(item, i), None, subdivide))
        else:
            out.append(in_memory(item, i))
    return out


def unique_names(meshes: list) -> list:
    """Names are unique within a scene: later duplicates become NAME.1, NAME.2, ..."""
    names, out = {}, []
    for m in meshes:
        if m.name in names:
            names[m.name] += 1
            m = replace(m, name=f"{m.name}.{names[m.name]}")
        names.setdefault(m.name, 0)
        out.append(m)
    return out


def checked_light(item) -> Light:
    """A checked :class:`Light`: three finite numbers, not all zero (a zero direction has
    no N.L).  A direction so small or large that its length under- or overflows is scaled
    by a power of two (the same direction, to the last bit)."""
    light = item if isinstance(item, Light) else None
    try:
        d = tuple(float(x) for x in (item.direction if light is not None else item))
    except (TypeError, ValueError):
        raise UsageError(f"a light direction must be three numbers, got {item!r}") from None
    if len(d) != 3 or not all(np.isfinite(d)):
        raise UsageError(f"a light direction must be three finite numbers, got {item!r}")
    if not any(d):
        raise UsageError("a light direction must not be 0,0,0 (it points towards the light)")
    big = max(abs(x) for x in d)
    if not 1e-100 <= big <= 1e100:
        e = np.frexp(big)[1]
        d = tuple(float(np.ldexp(x, -e)) for x in d)
    elif light is not None:
        return light
    return Light(d, light.intensity) if light is not None else Light(d)


def checked_lights(lights) -> list:
    """Every light of ``lights`` (directions towards the light, or Light objects; None:
    none) through :func:`checked_light`."""
    return [checked_light(item) for item in (lights or ())]


def default_camera(scene: Scene, up=None, fov=None, size=None, eye=None,
                   target=None) -> Camera:
    """The camera ``stylekit render`` uses without a full ``--eye``/``--target`` pair.

    Without ``eye``: :meth:`Camera.framing` of the scene (three-quarter view, bounding
    sphere fitting the vertical field of view), then aimed at ``target`` if given.  With
    ``eye``: looking from there at ``target``, or at the bounding sphere's centre.

    :param up: (3,) world up, default (0, 1, 0).
    :param fov: degrees, default 35.
    :param size: (width, height) px, default (1024, 768).
    :param eye: (3,) world or None.
    :param target: (3,) world or None.
    """
    up = DEFAULT_UP if up is None else up
    fov = DEFAULT_FOV if fov is None else float(fov)
    size = DEFAULT_SIZE if size is None else tuple(size)
    if eye is None:
        cam = Camera.framing(scene, up=up, fov=fov, size=size)
        if target is not None:
            # the raw up, not the framing's normalised one: the CLI's exact numbers
            cam = Camera(cam.eye, target, up, fov, *size)
        return cam
    if target is None:
        target = tuple(scene.bounding_sphere()[0])
    return Camera(eye, target, up, fov, *size)


def build_scene(meshes_or_paths, camera: Camera | None = None, lights=None, *,
                weld: bool = True, repair: bool = True, size=None, up=None, fov=None,
                eye=None, target=None, demo: bool = False, subdivide: int = 0,
                file_camera: str | None = None, time=None) -> tuple:
    """The :class:`~stylekit.model.scene.Scene` one render draws, exactly as the CLI builds it.

    :param meshes_or_paths: see :func:`as_meshes` (may be empty with ``demo``).
    :param camera: a :class:`Camera`, or None for :func:`default_camera` with ``up``,
        ``fov``, ``size``, ``eye``, ``target`` (which must then not be given).
    :param lights: directions (3,) pointing towards the light, or
        :class:`~stylekit.model.scene.Light` objects.
    :param demo: put the embedded demo scene first; then ``up`` defaults to +z when there
        are no other inputs, and ``lights`` (when None) to the demo's light.
    :param subdivide: subdivision levels (``--subdivide``), see :func:`as_meshes`.
    :param file_camera: the name of a camera of a USD or glTF input (``--camera``); without
        it and without ``camera``/``eye``/``target``, a file's only camera is used.  Files'
        directional lights are the lights when ``lights`` is None; a USD stage's up axis
        is the default ``up``.  See ``stylekit.io.scenefile``.
    :param time: USD time code the stage is read at (None: its start).
    :returns: ``(scene, warnings)``; warnings are one-line strings from loading.
    :raises UsageError: nothing to render, or a camera given together with framing options.
    :raises MeshError: see :func:`as_meshes`.
    """
    warnings: list = []
    meshes = []
    has_inputs = not is_empty(meshes_or_paths)
    check_subdivide(subdivide)
    if demo:
        from stylekit.demo import demo_meshes
        meshes = demo_meshes()
    if has_inputs:
        meshes += as_meshes(meshes_or_paths, weld=weld, repair=repair, warnings=warnings,
                            subdivide=subdivide, time=time)
    if not meshes:
        raise UsageError("nothing to render: no meshes given")
    scene = Scene(unique_names(meshes), camera=None)
    check_drawable(scene)  # before the default camera squares the bounds
    file_cam = None
    if camera is not None and file_camera is not None:
        raise UsageError(f"give a Camera or a file camera ({file_camera!r}), not both")
    if camera is None and has_inputs:
        file_cam = _file_camera(meshes_or_paths, file_camera, time, eye, target, up, fov,
                                warnings)
    if file_cam is not None:
        camera = file_cam.camera(size)
    elif camera is None:
        if up is None and demo and not has_inputs:
            up = (0.0, 0.0, 1.0)  # the demo is modelled z up
        if up is None and has_inputs:
            from stylekit.io.scenefile import inputs_up
            up = inputs_up(meshes_or_paths)
        camera = default_camera(scene, up=up, fov=fov, size=size, eye=eye, target=target)
    elif not isinstance(camera, Camera):
        raise TypeError(f"camera must be a stylekit.Camera or None, got "
                        f"{type(camera).__name__}")
    elif any(v is not None for v in (size, up, fov, eye, target)):
        raise UsageError("size, up and fov set up the default camera; with a Camera given, "
                         "set them on the Camera")
    scene.camera = camera
    if lights is None and demo:
        from stylekit.demo import demo_lights
        lights = demo_lights()
    if lights is None and has_inputs:
        from stylekit.io.scenefile import inputs_lights
        lights = inputs_lights(meshes_or_paths, time) or None
    scene.lights = checked_lights(lights)
    return scene, warnings


#: Most subdivision levels: each multiplies the faces by 4 (8 levels: 65536 per face).
MAX_SUBDIVIDE = 8


def check_subdivide(levels) -> None:
    """Refuse a subdivision level that is not an integer in 0..:data:`MAX_SUBDIVIDE`."""
    if isinstance(levels, bool) or not isinstance(levels, (int, np.integer)) or \
            not 0 <= levels <= MAX_SUBDIVIDE:
        raise UsageError(f"subdivide must be a whole number of levels in 0..{MAX_SUBDIVIDE}, "
                         f"got {levels!r}")


def _file_camera(inputs, name, time, eye, target, up, fov, warnings):
    """The USD/glTF camera to render with (None: the default framing), refusing one
    together with the options that set up the default camera."""
    from stylekit.io.scenefile import inputs_camera
    if name is None and any(v is not None for v in (eye, target)):
        return None  # --eye/--target: the user's camera
    cam = inputs_camera(inputs, name, time, warnings)
    if cam is not None and any(v is not None for v in (eye, target, up, fov)):
        flags = [f for f, v in (("--eye", eye), ("--target", target), ("--up", up),
                                ("--fov", fov)) if v is not None]
        if name is None:
            return None  # the user's options frame the default camera instead
        raise UsageError(f"--camera {name} gives the camera; do not combine it with "
                         f"{', '.join(flags)}")
    return cam


def is_empty(meshes_or_paths) -> bool:
    if meshes_or_paths is None:
        return True
    if is_path(meshes_or_paths) or isinstance(meshes_or_paths, Mesh) \
            or hasattr(meshes_or_paths, "faces"):
        return False
    return len(meshes_or_paths) == 0


def check_drawable(scene: Scene) -> None:
    """Refuse a scene that cannot be drawn faithfully in float64 (and Embree's float32):
    coordinates beyond :data:`~stylekit.constants.MAX_COORDINATE`, a scene smaller than
    :data:`~stylekit.constants.MIN_EXTENT`, or a camera further than
    :data:`~stylekit.constants.MAX_VIEW_DISTANCE` scene radii.  Inside these limits the
    picture does not depend on the model's scale or position (the ray caster works in a
    normalised frame; the tolerances are relative).

    :raises MeshError: naming the mesh's file.  :raises UsageError: the camera.
    """
    from stylekit.constants import MAX_COORDINATE, MAX_VIEW_DISTANCE, MIN_EXTENT
    from stylekit.io.meshes import check_coordinates
    if len(scene.faces) == 0:
        return
    lo, hi = scene.bounds()  # of the vertices faces use (cached for the stages)
    if max(np.max(np.abs(lo)), np.max(np.abs(hi))) > MAX_COORDINATE:
        for m in scene.meshes:  # which mesh: the message names its file
            used = np.zeros(len(m.vertices), bool)
            used[m.faces.ravel()] = True
            check_coordinates(mesh_label(m), np.where(used[:, None], m.vertices, 0.0))
    extent = float(np.max(hi - lo))
    if extent < MIN_EXTENT:
        raise MeshError(mesh_label(scene.meshes[0]) if len(scene.meshes) == 1 else "scene",
                        f"is {extent:.3g} units across: too small to draw (at least "
                        f"{MIN_EXTENT:g}, where squared areas still fit in float64); scale "
                        f"the model up")
    cam = scene.camera
    if cam is None:
        return
    center, radius = scene.bounding_sphere()
    with np.errstate(over="ignore"):  # an eye at 1e308: inf is "too far" as well
        dist = float(np.max(np.abs(cam.eye_array - center))) / radius
    if not dist <= MAX_VIEW_DISTANCE:
        from stylekit.model.camera import self_repr
        raise UsageError(f"camera eye {self_repr(cam.eye)} is {dist:.3g} scene radii from the "
                         f"scene (at most {MAX_VIEW_DISTANCE:g}; from there the scene is far "
                         f"below a pixel)")


def mesh_label(mesh: Mesh) -> str:
    return mesh.source or f"<mesh '{mesh.name}'>"
