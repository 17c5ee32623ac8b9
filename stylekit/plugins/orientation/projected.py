"""Orientation (stage 5): ``projected``, the naive 2D normal of each curve point.

The unoriented normal is the perpendicular of the curve's screen tangent (central
difference, one-sided at the ends); it is turned to the side the surface's own normal
leans towards on screen, so a silhouette's normal points away from the object.  This is
the baseline the ribbons paper improves on (its section 3.2): the side can flip where
the projected face normal is nearly along the curve, which ``normal_probability`` marks
(0.5 there, 1 where the lean is clear, 0.5 for points on no face).
"""
from __future__ import annotations

import numpy as np

from stylekit import hookimpl
from stylekit.model.curves import Curves
from stylekit.geometry.polyline import point_normals
from stylekit.geometry.topology import face_normals
from stylekit.plugins.orientation.coherence import outline_sides
from stylekit.registry import Algorithm, Param


def oriented_copy(curves: Curves) -> Curves:
    """A shallow copy of ``curves`` for an orientation algorithm to add its two
    attributes to; already given them (empty) when there are no points."""
    out = Curves(curves.points, curves.offsets, dict(curves.attrs), dict(curves.curve_attrs))
    if curves.n_points == 0:
        out.attrs["normal"] = np.zeros((0, 2))
        out.attrs["normal_probability"] = np.zeros(0)
    return out


def projected(ctx, curves: Curves, ambiguous: float) -> Curves:
    """``normal`` (N, 2) unit, screen space (y down) and ``normal_probability`` (N,)."""
    out = oriented_copy(curves)
    n = curves.n_points
    if n == 0:
        return out
    screen = curves.attrs["screen"]
    perp = point_normals(screen, curves.offsets)
    prob = np.full(n, 0.5)
    face = curves.attrs.get("face", np.full(n, -1))
    ok = (face >= 0) & np.all(np.isfinite(curves.points), axis=1)
    if ok.any():
        p = curves.points[ok]
        # a step along the face normal, small against the distance to the eye
        step = 1e-3 * np.linalg.norm(p - ctx.scene.camera.eye_array, axis=1)[:, None]
        tip, _ = ctx.scene.camera.project(p + step * face_normals(ctx.scene)[face[ok]])
        lean = tip - screen[ok]
        along = np.einsum("ij,ij->i", perp[ok], lean)
        idx = np.flatnonzero(ok)
        perp[idx[along < 0]] *= -1
        ln = np.linalg.norm(lean, axis=1)
        clear = np.abs(along) > ambiguous * np.maximum(ln, 1e-300)
        prob[idx] = np.where(clear, 1.0, 0.5)
    known = outline_sides(curves, perp)  # an outline's outside is the background
    perp[known < 0] *= -1
    prob[known != 0] = 1.0
    out.attrs["normal"] = perp
    out.attrs["normal_probability"] = prob
    return out


@hookimpl
def stylekit_register_algorithms():
    return [Algorithm("orientation", "projected", projected, (
        Param("ambiguous", "float", 0.1, "", 0.0, 1.0,
              "the side is uncertain (probability 0.5) where the projected surface normal "
              "leans across the curve by less than this fraction of its length"),
    ), "The naive 2D normal: perpendicular to the screen tangent, turned to the side the "
       "projected surface normal leans to (a silhouette's normal points away from the "
       "object).", ("normal", "normal_probability"), reads=("screen",))]
