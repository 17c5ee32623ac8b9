"""Drawing primitives produced by the stylize stage and serialised by the emit stage.

Coordinates are screen pixels (x right, y down, origin top-left).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass
class Path:
    """A polyline stroke.

    :param points: (n, 2) float px.
    :param closed: join the last point to the first.
    :param kind: the ``data-kind`` tag.
    :param paint: SVG presentation attributes.
    :param data: extra ``data-*`` attributes (name without the prefix -> str).
    """

    points: np.ndarray
    closed: bool
    kind: str
    paint: dict
    data: dict = field(default_factory=dict)


@dataclass
class Polygon:
    """A filled outline (variable-width strokes are drawn as these).

    :param points: (n, 2) float px, closed implicitly.
    :param kind: the ``data-kind`` tag.
    :param paint: SVG presentation attributes (fill, opacity).
    :param holes: (k, 2) float px rings inside ``points``, left unfilled (one path,
        filled even-odd: a ribbon round a closed outline loop is one strip).
    """

    points: np.ndarray
    kind: str
    paint: dict
    data: dict = field(default_factory=dict)
    closed: bool = True
    holes: tuple = ()

    def rings(self) -> list:
        """The outline then the holes, each (n, 2) px."""
        return [self.points, *self.holes]


@dataclass
class Shape:
    """A filled outline given as SVG path data: several rings (holes), Bezier segments.

    :param d: path data in px (``M``/``L``/``C``/``Z``; rings filled even-odd).
    :param kind: the ``data-kind`` tag.
    :param paint: SVG presentation attributes.
    :param data: extra ``data-*`` attributes.
    """

    d: str
    kind: str
    paint: dict
    data: dict = field(default_factory=dict)


@dataclass
class Element:
    """A definition for ``<defs>`` (gradient, pattern, filter, clip path): a tag, its
    attributes and child elements, referenced by ``id`` from paint (``url(#id)``)."""

    tag: str
    attrs: dict
    children: list = field(default_factory=list)


@dataclass
class DrawingLayer:
    """One ``<g id="layer-NAME">``: a name, shared paint, primitives in drawing order."""

    name: str
    paint: dict
    items: list = field(default_factory=list)


@dataclass
class Drawing:
    """What stylize hands to emit: the canvas size in px and the layers, bottom first."""

    width: int
    height: int
    layers: list = field(default_factory=list)
    title: str = ""
    defs: list = field(default_factory=list)  # Elements, written once in <defs>
