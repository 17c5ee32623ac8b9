"""The library API under the ``stylekit`` command: scenes from meshes, styles, one render.

``stylekit.render(...)`` is what ``stylekit render`` does, minus argument parsing and
printing: the same scene building (mesh loading, unique names, the default camera), the
same style resolution and the same pipeline, so the SVG is byte-identical to the
command's for the same inputs.  Nothing here prints or exits; warnings are returned as
one-line strings and errors are :class:`~stylekit.errors.StylekitError` subclasses.
"""
from __future__ import annotations

import os
from dataclasses import dataclass, field

from stylekit.build import build_scene, check_drawable, is_path
from stylekit.errors import UsageError
from stylekit.model.camera import Camera
from stylekit.model.scene import Scene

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
    elif is_path(style):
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
           repair: bool = True, size=None, up=None, fov=None, subdivide: int = 0,
           file_camera: str | None = None) -> RenderResult:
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
    :param subdivide: subdivision levels, like ``--subdivide`` (Catmull-Clark on
        polygon files, Loop on triangles, USD prims by their own scheme).
    :param file_camera: a camera of a USD or glTF input, like ``--camera``; without it
        (and without ``camera``) a file's only camera is used, and its directional
        lights when ``lights`` is None.
    :returns: :class:`RenderResult` (``.svg``, ``.warnings``, ``.frame``, ``.save()``).
    :raises StylekitError: a subclass: MeshError, StyleError, PluginError, UsageError.
    """
    scene, warnings = build_scene(meshes_or_paths, camera, lights, weld=weld, repair=repair,
                                  size=size, up=up, fov=fov, subdivide=subdivide,
                                  file_camera=file_camera)
    return render_scene(scene, style, overrides, plugins=plugins, warnings=warnings)
