"""Styles as checked in-memory specs.

A :class:`Style` names the algorithm (and parameters) for each stage and lists the layers
to draw.  These are the data only: :func:`stylekit.dsl.check.check_style` resolves a
Style's choices against a registry (the one checker, shared with the ``.style``
language, which parses into exactly these objects).
"""
from __future__ import annotations

from dataclasses import dataclass, field, fields, is_dataclass

import numpy as np


@dataclass(frozen=True)
class Choice:
    """One algorithm selected for a stage, with its parameters (resolved by the checker)."""

    name: str
    params: dict = field(default_factory=dict)
    #: where a .style file selects it (a stylekit.dsl.ast.Loc), for messages; None in code
    loc: object = field(default=None, compare=False, repr=False)


@dataclass(frozen=True)
class Stroke:
    """Constant stroke paint.

    :param color: ``#rgb``, ``#rrggbb`` or ``#rrggbbaa``.
    :param width: px (> 0).
    :param opacity: 0..1.
    :param linecap: butt|round|square.
    :param linejoin: miter|round|bevel.
    """

    color: str = "#000000"
    width: float = 1.0
    opacity: float = 1.0
    linecap: str = "round"
    linejoin: str = "round"


@dataclass(frozen=True)
class Layer:
    """A named layer: the curves it selects and how it strokes them.

    :param kinds: curve kinds drawn (a curve is selected when any of its natures is one):
        built-in kinds, or kinds of plugins loaded in the registry the style is checked
        against.
    :param min_length: curves shorter than this on screen are skipped, px.
    """

    name: str
    kinds: tuple = ("silhouette", "crease", "border")
    stroke: Stroke = Stroke()
    min_length: float = 0.0
    #: a checked :class:`stylekit.dsl.check.LayerProgram` (expressions from a .style file);
    #: when set it replaces ``kinds``, ``stroke`` and ``min_length``
    program: object = None


@dataclass(frozen=True)
class RegionFill:
    """How one region class is painted (a ``fill`` statement of a regions block).

    :param region_class: ``lit``, ``lit-N``, ``shaded``, ``shadow``, ``specular`` or
        ``background``; ``lit`` also matches every ``lit-N`` band without a fill of its own.
    :param color: fill colour ``#rrggbbaa``, or "" for no fill.
    :param opacity: 0..1.
    :param stroke: outline colour, or "".
    :param width: outline px.
        ``width`` and ``opacity`` may instead be expressions of the region's ``area``
        (px^2) and ``radius`` (px), evaluated per region by
        :func:`stylekit.dsl.env.fill_values`.
    :param pattern: ``(name, params)`` of a fill pattern (hatching, blur, gradient, ...),
        or None.
    """

    region_class: str
    color: str = ""
    opacity: object = 1.0
    stroke: str = ""
    width: object = 1.0
    pattern: tuple | None = None


@dataclass(frozen=True)
class RegionStyle:
    """A checked regions block: lit band thresholds of n . l (ascending), the n . h
    threshold of the specular class (or None), and the fills in drawing order (first
    at the bottom); ``settings`` holds the block's other statements (``fit`` tolerance
    px, ``elide`` area px^2, ``grow`` px, ``sloppy`` px) by name."""

    bands: tuple = ()
    specular: float | None = None
    fills: tuple = ()
    settings: dict = field(default_factory=dict)


@dataclass(frozen=True)
class Style:
    """A whole style: name, description, per-stage choices, layers, random seed."""

    name: str
    description: str = ""
    pipeline: dict = field(default_factory=dict)
    layers: tuple = ()
    seed: int = 0
    params: dict = field(default_factory=dict)  # resolved .style params, name -> value
    regions: RegionStyle | None = None  # the style's regions block, if any
    #: the style's lights, used when the scene has none (``--light`` wins): each
    #: ``("camera", (x, y, z))`` in the camera's right/up/forward frame or ``("world",
    #: (x, y, z))``, a direction towards the light
    lights: tuple = ()
    source: str = ""  # the .style file, "" for in-memory styles

    def choices(self, stage: str) -> tuple:
        return tuple(self.pipeline.get(stage, ()))

    def __eq__(self, other) -> bool:
        # resolved params hold numpy arrays (colours), which the generated __eq__ cannot
        # compare: compare every field by value instead
        if not isinstance(other, Style):
            return NotImplemented
        return all(_by_value(getattr(self, f.name)) == _by_value(getattr(other, f.name))
                   for f in fields(self))

    __hash__ = None  # mutable dicts inside: not hashable


def _by_value(v):
    """``v`` with arrays as (dtype, shape, bytes) and containers as tuples, for ==."""
    if isinstance(v, np.ndarray):
        return ("ndarray", v.dtype.str, v.shape, v.tobytes())
    if isinstance(v, dict):
        return ("dict", tuple(sorted(((repr(k), _by_value(x)) for k, x in v.items()))))
    if isinstance(v, (list, tuple)):
        return (type(v).__name__, tuple(_by_value(x) for x in v))
    if is_dataclass(v) and not isinstance(v, type):
        return (type(v).__name__, tuple(_by_value(getattr(v, f.name)) for f in fields(v)))
    return v


#: camera-relative light words -> (right, up, forward) components of the direction
#: towards the light; a light that names neither front nor behind also comes from the
#: viewer's side (forward -1), so the visible side is lit
LIGHT_WORDS = {"upper": (0, 1, 0), "above": (0, 1, 0), "top": (0, 1, 0),
               "lower": (0, -1, 0), "below": (0, -1, 0), "bottom": (0, -1, 0),
               "left": (-1, 0, 0), "right": (1, 0, 0),
               "front": (0, 0, -1), "behind": (0, 0, 1), "back": (0, 0, 1)}


def light_words(words: str) -> tuple:
    """(right, up, forward) unit direction towards a light named like ``upper-left``.

    :raises ValueError: an unknown word (the message lists the known ones).
    """
    v = [0.0, 0.0, 0.0]
    parts = words.split("-")
    for w in parts:
        if w not in LIGHT_WORDS:
            raise ValueError(f"unknown light direction '{w}' (use {', '.join(LIGHT_WORDS)}, "
                             f"joined by '-', e.g. upper-left)")
        v = [a + b for a, b in zip(v, LIGHT_WORDS[w])]
    if not {"front", "behind", "back"} & set(parts):
        v[2] -= 1.0
    n = sum(c * c for c in v) ** 0.5
    if n == 0:
        raise ValueError(f"light direction '{words}' cancels out")
    return tuple(c / n for c in v)


def style_lights(style: "Style", camera) -> list:
    """The style's lights as world directions towards the light (unit (3,) tuples)."""
    out = []
    for frame, v in style.lights:
        if frame == "camera":
            d = v[0] * camera.right + v[1] * camera.true_up + v[2] * camera.forward
        else:
            d = v
        n = sum(float(c) ** 2 for c in d) ** 0.5
        out.append(tuple(float(c) / n for c in d))
    return out


def default_style() -> Style:
    """Visible silhouettes, creases (Blender's 134 degree crease angle), borders and
    surface intersections, drawn in black at 1 px; pieces snapped and continued through
    junctions, the outline not chained (see the comment below)."""
    return Style(
        name="default",
        description="visible silhouettes, creases, borders and intersections in black, "
                    "1 px",
        pipeline={
            "contours": (Choice("silhouette"), Choice("crease"), Choice("border"),
                         Choice("intersection")),
            "visibility": (Choice("ray"),),
            # the outline is not chained here: chained (chain's default, the ribbon styles
            # use it) the views of benchmarks/continuity.py draw it in 2.5x fewer strokes,
            # but the oracle scores the joined lines lower (F1 @0.5 px face000 0.968 ->
            # 0.953, below Freestyle's 0.966: its anti-aliased, thresholded and thinned
            # raster of one joined polyline differs from that of overlapping pieces of the
            # same geometry at tooth tips and joins); accuracy first.
            # Ends snap within 0.5 px only: a 2 px snap moves them off the true line
            # (F1 @0.5 px cow 0.9887 -> 0.9853, bones 0.9912 -> 0.9852).  Strokes are not
            # split at sharp corners (split_angle 0): a constant-width line looks the same
            # either way, and a scan's saw-tooth border was drawn one tooth a stroke
            # (face000: 872 -> 181 strokes, Freestyle 402; F1 @0.5 px 0.9680 -> 0.9659)
            "chaining": (Choice("chain", {"outline": False, "snap": 0.5,
                                          "split_angle": 0.0}),),
            "orientation": (Choice("projected"),),
            "stylize": (Choice("layers"),),
            "emit": (Choice("svg"),),
        },
        layers=(Layer("ink", ("silhouette", "crease", "border", "intersection"),
                      Stroke("#000000", 1.0)),),
    )
