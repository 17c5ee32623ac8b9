"""Stroke geometry modifiers: a layer's ordered list of shape statements (Freestyle's
geometry modifiers), applied to each stroke's screen polyline in the style's order, after
``offset`` and before paint:

- ``smooth TOL``: cubic Beziers fitted within TOL px (:mod:`stylekit.geometry.bezier`,
  corners over 60 degrees kept), sampled every px — a smooth backbone;
- ``polygonize TOL``: the polyline simplified to the fewest straight segments within TOL
  px (Douglas-Peucker, shapely) — a drafted, angular look;
- ``stretch LEN``: both ends extended along their end directions by LEN px (negative:
  shortened, never past the middle) — backbone stretch;
- ``chord``: the stroke replaced by the straight line from its first to its last point —
  a guiding line (closed strokes keep their shape, as ``stretch`` leaves them).

Per-point paint (width, colour, opacity) follows each point's relative arc length, so a
taper still tapers on the new shape.  An ``offset`` written after one of these statements
moves the new shape along its own normal (on the side the curve's normal points to), by
the amount evaluated on the curve; written first, it moves the curve before any.
"""
from __future__ import annotations

import numpy as np
import shapely

from stylekit.geometry.bezier import fit_polyline, sample_cubic

#: the statements and whether they take a length, px
MODIFIERS = {"smooth": True, "polygonize": True, "stretch": True, "chord": False}


def _arc(pts: np.ndarray) -> np.ndarray:
    s = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))]
    return s / s[-1] if s[-1] > 0 else np.linspace(0.0, 1.0, len(pts))


def _resampled(pts: np.ndarray, step: float = 1.0) -> np.ndarray:
    s = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))]
    n = max(int(np.ceil(s[-1] / step)), 1) + 1
    at = np.linspace(0.0, s[-1], n)
    return np.stack([np.interp(at, s, pts[:, 0]), np.interp(at, s, pts[:, 1])], axis=1)


def apply(ops, pts: np.ndarray, closed: bool) -> np.ndarray:
    """The polyline (n, 2) px after the modifiers ``ops`` ((name, value px) in order)."""
    for name, value in ops:
        if len(pts) < 2 or not np.all(np.isfinite(pts)):
            return pts
        if name == "smooth" and value > 0:
            ring = closed and len(pts) > 3 and np.allclose(pts[0], pts[-1])
            seg = fit_polyline(pts[:-1] if ring else pts, closed=ring, tolerance=value)
            per = max(int(np.ceil(np.max(np.linalg.norm(seg[:, 3] - seg[:, 0], axis=1)))), 2)
            pts = sample_cubic(seg, per)
        elif name == "polygonize" and value > 0:
            pts = np.asarray(shapely.simplify(shapely.LineString(pts), value,
                                              preserve_topology=False).coords)
        elif name == "stretch" and value != 0 and not closed:
            pts = _stretch(pts, value)
        elif name == "chord" and not closed:  # a closed loop has no chord
            pts = _resampled(np.stack([pts[0], pts[-1]]))
    return pts


def _stretch(pts: np.ndarray, by: float) -> np.ndarray:
    if by > 0:
        d0, d1 = pts[0] - pts[1], pts[-1] - pts[-2]
        d0 /= max(np.linalg.norm(d0), 1e-300)
        d1 /= max(np.linalg.norm(d1), 1e-300)
        return np.vstack([pts[0] + by * d0, pts, pts[-1] + by * d1])
    s = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))]
    cut = min(-by, s[-1] / 2.0 - 1e-6)
    if cut <= 0:
        return pts
    at = np.r_[cut, s[(s > cut) & (s < s[-1] - cut)], s[-1] - cut]
    return np.stack([np.interp(at, s, pts[:, 0]), np.interp(at, s, pts[:, 1])], axis=1)


def side_normals(pts: np.ndarray, carried: np.ndarray) -> np.ndarray:
    """(n, 2) unit normals of the polyline ``pts`` (n, 2) px, turned to the side the
    ``carried`` normals (the original curve's, followed onto it) mostly point to: an
    ``offset`` after a shape statement moves the new shape, not the old one."""
    t = np.gradient(pts, axis=0) if len(pts) > 1 else np.zeros_like(pts)
    t /= np.maximum(np.linalg.norm(t, axis=1, keepdims=True), 1e-300)
    n = np.stack([-t[:, 1], t[:, 0]], axis=1)
    if np.einsum("ij,ij->", n, np.asarray(carried, float)) < 0:
        n = -n
    return n


def follow(old: np.ndarray, new: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Per-point ``values`` of the ``old`` polyline carried to the ``new`` one by relative
    arc length (columns interpolated one by one)."""
    a, b = _arc(old), _arc(new)
    v = np.asarray(values, float)
    if v.ndim == 1:
        return np.interp(b, a, v)
    return np.stack([np.interp(b, a, v[:, j]) for j in range(v.shape[1])], axis=1)
