"""Runs the stages of one frame in order: the only place that knows the order.

Each stage goes through its hook (:mod:`stylekit.hookspecs`), so wrappers (profiling,
dumps) see every stage; the core dispatcher (:mod:`stylekit.dispatch`) calls the
algorithms the checked style selected.
"""
from __future__ import annotations

import contextlib
import gc
import hashlib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from stylekit.constants import TOL, Tolerances
from stylekit.errors import MissingLight
from stylekit.model.scene import Light
from stylekit.model.style import style_lights


@dataclass
class FrameContext:
    """What every stage may read: the scene, the checked style, the registry.

    ``previous`` is the previous frame's :class:`FrameResult` in a sequence (else None);
    ``stages`` holds every stage's output so far by stage name (``ctx.stages["visibility"]``
    is the visible pieces before clean-up moved any point), filled in by
    :func:`render_frame` as the stages run; ``warnings`` collects one-line messages for
    the user.  ``hook`` is the plugin manager's hook relay, through which
    ``stylekit.dispatch.run_stage`` runs a stage again on another input (the regions
    run contour generators and ``exact`` visibility on their boundary curves: wrappers
    and replacements apply); None in a context made by hand (the dispatcher is then
    called directly).  ``generated`` holds each contour generator's curves of this
    frame by name and parameters, so a generator the regions ask for again is not run
    twice (the dispatcher fills and reads it).  ``fps`` is the run's frame rate (frames
    per second; an animation's), None for a single render.
    """

    scene: object
    style: object
    registry: object
    tol: Tolerances = TOL
    previous: object = None
    warnings: list = field(default_factory=list)
    stages: dict = field(default_factory=dict)
    hook: object = field(default=None, repr=False, compare=False)
    generated: dict = field(default_factory=dict, repr=False, compare=False)
    fps: float | None = None

    def rng(self, *identity) -> np.random.Generator:
        """A generator seeded from the style's seed and a stable identity (a curve or region
        id, a layer name), so random looks are reproducible and stable across frames."""
        h = hashlib.blake2b(repr((self.style.seed,) + identity).encode(), digest_size=8)
        return np.random.default_rng(int.from_bytes(h.digest(), "little"))

    def warn(self, message: str) -> None:
        self.warnings.append(message)


@dataclass
class FrameResult:
    """One rendered frame: the document text, the last stage outputs, and every stage's
    output by stage name (``stages["contours"]``, ..., ``stages["emit"]``)."""

    text: str
    curves: object
    regions: object
    drawing: object
    warnings: list
    stages: dict = field(default_factory=dict)


def _needs_no_light(style, registry) -> None:
    """Refuse, before any work, a style whose contours need a light when there is none
    (a generator declared ``Algorithm(needs_light=True)``)."""
    for c in style.choices("contours"):
        if registry.get("contours", c.name).needs_light:
            err = MissingLight(f"contours '{c.name}' needs a light: give --light X,Y,Z, or "
                               f"write `light from upper-left` in the style", c.loc)
            if c.loc is not None:
                try:
                    err.source = Path(c.loc.file).read_text(encoding="utf-8")
                except (OSError, UnicodeDecodeError):
                    pass  # no caret line, the position is still given
            raise err


def render_frame(scene, style, manager, previous=None, fps: float | None = None) -> FrameResult:
    """Render one frame of ``scene`` with a checked ``style``.

    :param manager: a :class:`stylekit.manager.Manager` (plugin manager + registry).
    :param fps: the run's frames per second (an animation's), for the ``time`` attribute.
    :returns: :class:`FrameResult`; ``text`` is the SVG document.
    """
    if not scene.lights and getattr(style, "lights", ()):
        scene = scene.with_lights([Light(d) for d in style_lights(style, scene.camera)])
    if not scene.lights:
        _needs_no_light(style, manager.registry)
    ctx = FrameContext(scene, style, manager.registry, previous=previous,
                       hook=manager.pm.hook, fps=fps)
    with _cycle_collector_paused():
        return _run_stages(ctx, style, manager.pm.hook)


@contextlib.contextmanager
def _cycle_collector_paused():
    """Pause Python's cyclic garbage collector for one frame.  A frame makes many
    short-lived objects (shapely geometries, small arrays) that reference counting frees
    and that form no cycles (a frame leaves nothing for ``gc.collect()``: tested), yet
    their number triggers collections that scan every live object: 12 % of a ribbon
    frame on the elephant.  Anything a plugin leaves in a cycle is collected afterwards."""
    was = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was:
            gc.enable()


def _run_stages(ctx, style, hook) -> FrameResult:
    out = ctx.stages
    curves = out["contours"] = hook.stylekit_run_contours(ctx=ctx,
                                                          choices=style.choices("contours"))
    for stage in ("visibility", "cleanup", "chaining", "orientation", "trimming"):
        run = getattr(hook, f"stylekit_run_{stage}")
        curves = out[stage] = run(ctx=ctx, curves=curves, choices=style.choices(stage))
    regions = out["regions"] = hook.stylekit_run_regions(ctx=ctx, curves=curves,
                                                         choices=style.choices("regions"))
    drawing = out["stylize"] = hook.stylekit_run_stylize(ctx=ctx, curves=curves,
                                                         regions=regions,
                                                         choices=style.choices("stylize"))
    text = out["emit"] = hook.stylekit_run_emit(ctx=ctx, drawing=drawing,
                                                choices=style.choices("emit"))
    return FrameResult(text, curves, regions, drawing, ctx.warnings, dict(out))
