"""The library API under the ``stylekit`` command: scenes from meshes, styles, one render.

``stylekit.render(...)`` is what ``stylekit render`` does, minus argument parsing and
printing: the same scene building (mesh loading, unique names, the default camera), the
same style resolution and the same pipeline, so the SVG is byte-identical to the
command's for the same inputs.  Nothing here prints or exits; warnings are returned as
one-line strings and errors are :class:`~stylekit.errors.StylekitError` subclasses.
"""
from __future__ import annotations

import os
from dataclasses import dataclass, field, replace

import numpy as np

from stylekit.model.camera import DEFAULT_FOV, Camera
from stylekit.errors import MeshError, UsageError
from stylekit.model.scene import Light, Mesh, Scene

#: Image size of the default camera, (width, height) px (the CLI's ``--size`` default).
DEFAULT_SIZE = (1024, 768)
#: World up of the default camera (the CLI's ``--up`` default; the demo alone uses +z).
DEFAULT_UP = (0.0, 1.0, 0.0)


@dataclass
class RenderResult:
    """One rendered image.

    :param svg: the SVG document text.
    :param warnings: one-line messages (plugin, mesh and stage warnings, in that order);
        the CLI prints each as ``stylekit: WARNING``.
    :param frame: the pipeline's :class:`~stylekit.pipeline.FrameResult` (final curves,
        regions, drawing).
    :param camera: the :class:`~stylekit.model.camera.Camera` it was rendered with (the default
        framing when none was given).
    :param faces: how many triangles the scene had (after loading, welding and repair).
    """

    svg: str
    warnings: list = field(default_factory=list)
    frame: object = None
    camera: Camera | None = None
    faces: int = 0

    def save(self, path) -> None:
        """Write :attr:`svg` to ``path`` atomically (a temporary file in the target folder,
        then a rename), exactly as the CLI writes; ``-`` is an ordinary file name here.

        :raises OutputError: the folder does not exist or the file cannot be written.
        """
        from stylekit.io.output import write_atomic
        write_atomic(path, self.svg)

    def plotter(self, **options) -> tuple:
        """The drawing for a pen plotter, as ``stylekit render --plotter`` writes it:
        ``(svg_text, PlotterStats)`` by :func:`stylekit.plotter.plotter_svg` (its keyword
        options: ``pen_width``, ``hatch_spacing`` px, ``hatch_angle`` degrees, ...).

        :raises BackendUnavailable: vpype is not installed (``stylekit[plotter]``).
        """
        from stylekit.plotter import plotter_svg
        return plotter_svg(self.frame.drawing, **options)

    def _repr_svg_(self) -> str:
        """Jupyter shows the result as the drawing itself."""
        return self.svg


# -- inputs ---------------------------------------------------------------------------------

def load(path, weld: bool = True, repair: bool = True, warnings: list | None = None) -> list:
    """Read a mesh file (OBJ, PLY, STL, OFF, GLB, glTF) into a list of
    :class:`~stylekit.model.scene.Mesh`, one per object, as ``stylekit render`` reads it.

    :param weld: merge bit-identical vertices.
    :param repair: fix inconsistent winding
        instead of failing.
    :param warnings: if given, a list the loader's one-line warnings are appended to.
    :raises MeshError: missing file, unknown format, unreadable or invalid mesh.
    """
    from stylekit.io.meshes import load_mesh
    loaded = load_mesh(path, weld=weld, repair=repair)
    if warnings is not None:
        warnings.extend(loaded.warnings)
    return list(loaded.meshes)


def _is_path(item) -> bool:
    return isinstance(item, (str, os.PathLike))


def _in_memory(item, index: int) -> Mesh:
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
              warnings: list | None = None) -> list:
    """The list of :class:`~stylekit.model.scene.Mesh` that ``meshes_or_paths`` stands for.

    :param meshes_or_paths: a path (str or path-like), a Mesh, an object with
        ``.vertices`` (V, 3) and ``.faces`` (F, 3) (a trimesh.Trimesh), or a list of those.
        Files are loaded (``weld``/``repair`` apply to them, see :func:`load`); in-memory
        meshes are used as given, after a shape and index check.
    :param warnings: if given, a list loading warnings are appended to.
    :raises MeshError: a file cannot be used, or an in-memory mesh is malformed.
    """
    items = [meshes_or_paths] if _is_path(meshes_or_paths) or isinstance(
        meshes_or_paths, Mesh) or hasattr(meshes_or_paths, "faces") else list(meshes_or_paths)
    out = []
    for i, item in enumerate(items):
        if _is_path(item):
            out += load(item, weld=weld, repair=repair, warnings=warnings)
        else:
            out.append(_in_memory(item, i))
    return out


def _unique_names(meshes: list) -> list:
    """Names are unique within a scene: later duplicates become NAME.1, NAME.2, ..."""
    names, out = {}, []
    for m in meshes:
        if m.name in names:
            names[m.name] += 1
            m = replace(m, name=f"{m.name}.{names[m.name]}")
        names.setdefault(m.name, 0)
        out.append(m)
    return out


def _light(item) -> Light:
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
                eye=None, target=None, demo: bool = False) -> tuple:
    """The :class:`~stylekit.model.scene.Scene` one render draws, exactly as the CLI builds it.

    :param meshes_or_paths: see :func:`as_meshes` (may be empty with ``demo``).
    :param camera: a :class:`Camera`, or None for :func:`default_camera` with ``up``,
        ``fov``, ``size``, ``eye``, ``target`` (which must then not be given).
    :param lights: directions (3,) pointing towards the light, or
        :class:`~stylekit.model.scene.Light` objects.
    :param demo: put the embedded demo scene first; then ``up`` defaults to +z when there
        are no other inputs, and ``lights`` (when None) to the demo's light.
    :returns: ``(scene, warnings)``; warnings are one-line strings from loading.
    :raises UsageError: nothing to render, or a camera given together with framing options.
    :raises MeshError: see :func:`as_meshes`.
    """
    warnings: list = []
    meshes = []
    has_inputs = not _is_empty(meshes_or_paths)
    if demo:
        from stylekit.demo import demo_meshes
        meshes = demo_meshes()
    if has_inputs:
        meshes += as_meshes(meshes_or_paths, weld=weld, repair=repair, warnings=warnings)
    if not meshes:
        raise UsageError("nothing to render: no meshes given")
    scene = Scene(_unique_names(meshes), camera=None)
    check_drawable(scene)  # before the default camera squares the bounds
    if camera is None:
        if up is None and demo and not has_inputs:
            up = (0.0, 0.0, 1.0)  # the demo is modelled z up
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
    scene.lights = [_light(item) for item in (lights or ())]
    return scene, warnings


def _is_empty(meshes_or_paths) -> bool:
    if meshes_or_paths is None:
        return True
    if _is_path(meshes_or_paths) or isinstance(meshes_or_paths, Mesh) \
            or hasattr(meshes_or_paths, "faces"):
        return False
    return len(meshes_or_paths) == 0


# -- styles and rendering ---------------------------------------------------------------

def resolve_style(style, registry, overrides: dict | None = None):
    """A checked :class:`~stylekit.model.style.Style` from what :func:`render` takes.

    :param style: None (the default style), a built-in style name or ``.style`` path
        (str or path-like), or a :class:`~stylekit.model.style.Style`.
    :param overrides: style parameter name -> value text (``{"width": "2px"}``), as
        ``--set``; only with a style name or path.
    :raises StyleError: unknown style, bad file, unknown parameter or bad value.
    :raises UsageError: overrides without a style name or path.
    """
    from stylekit.model.style import Style, default_style
    from stylekit.dsl.check import check_style
    overrides = dict(overrides or {})
    for name, value in overrides.items():
        if not isinstance(value, str):
            raise UsageError(f"override {name}: give the value as style text, e.g. '2px' or "
                             f"'#ff0000', not {type(value).__name__}")
    if isinstance(style, Style):
        if overrides:
            raise UsageError("overrides apply to a style name or path, not to a Style object")
        st = style
    elif style is None:
        if overrides:
            raise UsageError("overrides need a style name or path (the built-in default "
                             "has no parameters)")
        st = default_style()
    elif _is_path(style):
        from stylekit.dsl.load import builtin_styles, load_style
        from stylekit.errors import StyleError
        spec = os.fspath(style)
        if not spec.strip():
            raise UsageError("style must be a built-in style name or a .style path, got ''")
        if spec not in builtin_styles() and os.path.isdir(spec):
            raise StyleError(f"{spec}: is a directory, not a style file")
        st = load_style(spec, registry, overrides)
    else:
        raise TypeError(f"style must be None, a style name or path, or a Style, got "
                        f"{type(style).__name__}")
    return check_style(st, registry)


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
            check_coordinates(_mesh_label(m), np.where(used[:, None], m.vertices, 0.0))
    extent = float(np.max(hi - lo))
    if extent < MIN_EXTENT:
        raise MeshError(_mesh_label(scene.meshes[0]) if len(scene.meshes) == 1 else "scene",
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


def _mesh_label(mesh: Mesh) -> str:
    return mesh.source or f"<mesh '{mesh.name}'>"


def plugin_warnings(manager) -> list:
    """One warning line per plugin that failed to load (the CLI prints these first)."""
    return [f"warning: plugin {b.line()}" for b in manager.broken]


def render_scene(scene: Scene, style=None, overrides: dict | None = None, *, manager=None,
                 plugins=(), warnings=()) -> RenderResult:
    """Render a built scene (see :func:`build_scene`).

    :param manager: a :class:`~stylekit.manager.Manager` to render with; None loads one
        with ``plugins`` (and its load warnings go first into the result's).
    :param warnings: earlier warnings (loading) to put before the pipeline's.
    """
    from stylekit.pipeline import render_frame
    warnings = list(warnings)
    if manager is None:
        from stylekit.manager import load_manager
        manager = load_manager(plugins=tuple(plugins))
        warnings = plugin_warnings(manager) + warnings
    check_drawable(scene)
    st = resolve_style(style, manager.registry, overrides)
    frame = render_frame(scene, st, manager)
    return RenderResult(frame.text, warnings + list(frame.warnings), frame, scene.camera,
                        int(len(scene.faces)))


def render(meshes_or_paths, style=None, camera: Camera | None = None, lights=None,
           overrides: dict | None = None, *, plugins=(), weld: bool = True,
           repair: bool = True, size=None, up=None, fov=None) -> RenderResult:
    """Render meshes to SVG line art: ``stylekit render`` as a function.

    :param meshes_or_paths: a mesh file path, a :class:`~stylekit.model.scene.Mesh`, a
        trimesh.Trimesh (anything with ``.vertices`` (V, 3) and ``.faces`` (F, 3)), or a
        list of those; all together make one scene (names made unique).
    :param style: None (the default style), a built-in style name, a ``.style`` path, or a
        :class:`~stylekit.model.style.Style`.
    :param camera: a :class:`~stylekit.model.camera.Camera`, or None for the CLI's default
        framing (see :meth:`Camera.framing`) with ``size`` (width, height) px (default
        1024x768), ``up`` (3,) world (default (0, 1, 0)) and ``fov`` degrees (default 35).
    :param lights: directional lights: (3,) directions towards the light, or
        :class:`~stylekit.model.scene.Light` objects.
    :param overrides: style parameter name -> value text, like ``--set``.
    :param plugins: local plugin modules or ``.py`` paths to load, like ``--plugin``.
    :param weld: merge bit-identical vertices of mesh files.
    :param repair: fix
        inconsistent winding of mesh files instead of failing.
    :returns: :class:`RenderResult` (``.svg``, ``.warnings``, ``.frame``, ``.save()``).
    :raises StylekitError: a subclass: MeshError, StyleError, PluginError, UsageError.
    """
    scene, warnings = build_scene(meshes_or_paths, camera, lights, weld=weld, repair=repair,
                                  size=size, up=up, fov=fov)
    return render_scene(scene, style, overrides, plugins=plugins, warnings=warnings)
