"""Skeletal strokes: a user's stroke shape bent along a line (Hsu et al. 1993).

The shape is the first ``<path>`` of an SVG file (:mod:`stylekit.io.strokeshapes`).  Its
bounding box is mapped to one copy: x along the line (arc length), y across it (the
line's normal, scaled to the stroke width).  Copies repeat along the line, stretched so a
whole number of them fits.  Region fills bend it along region outlines
(``pattern skeletal``), line layers along their strokes (``stroke shape "file.svg"``).
"""
from __future__ import annotations

import numpy as np
import shapely

from stylekit.io.strokeshapes import stroke_shape
from stylekit.model.drawing import Polygon


def bend_shape(pts: np.ndarray, widths: np.ndarray, shape: tuple, period: float) -> list:
    """Copies of ``shape`` (:func:`stroke_shape`) bent along the polyline ``pts`` (n, 2)
    px: x along its arc length, y across it (to the left of the direction of travel,
    scaled by ``widths`` (n,) px, read at each shape point's arc length).  ``period`` px
    is one copy's length, stretched so a whole number fits (0: one copy along the whole
    polyline, Hsu et al.'s skeletal stroke).  A closed polyline repeats its first point
    last.  Returns ``[(outline (m, 2) px, arc length of the copy's middle px)]``."""
    seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    s = np.r_[0.0, np.cumsum(seg)]
    length = float(s[-1])
    if length < 1e-6:
        return []
    copies = 1 if period <= 0 else max(1, int(round(length / period)))
    step = length / copies

    def at(t):
        return np.column_stack([np.interp(t, s, pts[:, 0]), np.interp(t, s, pts[:, 1])])
    out = []
    for k in range(copies):
        for sub in shape:
            t = (k + sub[:, 0]) * step
            tan = at(np.minimum(t + 0.5, length)) - at(np.maximum(t - 0.5, 0.0))
            tan /= np.maximum(np.linalg.norm(tan, axis=1, keepdims=True), 1e-12)
            nrm = np.column_stack([-tan[:, 1], tan[:, 0]])
            across = sub[:, 1] * np.interp(t, s, widths)
            out.append((at(t) + nrm * across[:, None], (k + 0.5) * step))
    return out


def skeletal_strokes(poly, params: dict, color: str) -> list:
    """Filled copies of the shape along every ring of ``poly`` (px), as Polygons."""
    shape = stroke_shape(params["path"])
    # one winding for every region (exteriors one way, holes the other), so a lopsided
    # stroke shape leans the same way on every outline
    poly = shapely.geometry.polygon.orient(poly, 1.0)
    out = []
    for ring in (poly.exterior, *poly.interiors):
        pts = shapely.get_coordinates(ring)
        width = np.full(len(pts), float(params["width"]))
        for q, _ in bend_shape(pts, width, shape, float(params["length"])):
            out.append(Polygon(q, "skeletal", {"fill": color, "stroke": "none"}))
    return out
