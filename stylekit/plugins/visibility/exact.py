"""Exact visibility (stage 2): constant visibility per piece after mutual splitting.

Visibility along a contour can only change where it passes behind another contour on
screen (or at a cusp or an intersection curve, which are contours too).  ``exact`` splits
every candidate segment at all its image-space crossings with the others (shapely
STRtree, exact segment-segment parameters), then tests each piece once, at its middle,
with the same ray rule as ``ray``; where the piece's quarter points disagree with its
middle (near cusps, grazing occluders) that piece is handed to ``ray``'s dense sampling
and bisection instead.  Pieces share their split points exactly, so region boundaries
built from them close.
"""
from __future__ import annotations

import numpy as np

from stylekit import hookimpl
from stylekit.model.attributes import interpolate
from stylekit.model.curves import Curves, needs_depth_step
from stylekit.geometry.chains import position_nodes
from stylekit.geometry.polyline import crossing_params, perpendicular
from stylekit.plugins.visibility.ray import ray
from stylekit.plugins.visibility.rayrule import RAY_RULE_PARAMS, depth_step, visible_points
from stylekit.registry import Algorithm, Param


def exact(ctx, curves: Curves, tolerance: float, margin: float, gap: float, probe: float,
          spacing: float, refine: int, min_piece: float) -> Curves:
    """Split at crossings, one ray per piece, dense fallback where ambiguous."""
    if curves.n_points == 0:
        return curves
    P, S = curves.points, curves.attrs["screen"]
    cid = curves.curve_of_point()
    a = np.flatnonzero(cid[1:] == cid[:-1])
    seg, s_par = crossing_params(S, a)
    # a screen-space fraction s is not the world-space one under perspective:
    # t = s z0 / (s z0 + (1 - s) z1) for a segment with end depths z0, z1
    Z = curves.attrs["depth"]
    z0, z1 = Z[a[seg]], Z[a[seg] + 1]
    # a segment reaching behind the eye has no meaningful screen crossing: not cut there
    front = (z0 > 0) & (z1 > 0)
    seg, s_par, z0, z1 = seg[front], s_par[front], z0[front], z1[front]
    t = s_par * z0 / (s_par * z0 + (1 - s_par) * z1)
    # every segment's cut parameters, sorted: 0, crossings..., 1
    cuts_seg = np.r_[np.arange(len(a)), np.arange(len(a)), seg]
    cuts_t = np.r_[np.zeros(len(a)), np.ones(len(a)), t]
    order = np.lexsort((cuts_t, cuts_seg))
    cuts_seg, cuts_t = cuts_seg[order], cuts_t[order]
    same = cuts_seg[1:] == cuts_seg[:-1]
    piece_seg = cuts_seg[:-1][same]
    t0, t1 = cuts_t[:-1][same], cuts_t[1:][same]
    good = t1 - t0 > 1e-12
    piece_seg, t0, t1 = piece_seg[good], t0[good], t1[good]
    face = curves.attrs.get("face", np.full(curves.n_points, -1))
    face2 = curves.attrs.get("face2", np.full(curves.n_points, -1))
    pure = needs_depth_step(curves)[cid[a]]
    normal = perpendicular(S[a + 1] - S[a])

    # the middle and quarter points of every piece, in one ray batch
    frac = np.repeat(np.array([0.5, 0.25, 0.75]), len(t0))
    k = np.tile(np.arange(len(t0)), 3)
    tt = t0[k] + frac * (t1[k] - t0[k])
    sa = a[piece_seg[k]]
    pts = P[sa] + tt[:, None] * (P[sa + 1] - P[sa])
    vis = visible_points(ctx, pts, face[sa], face2[sa], tolerance, margin)
    sil = np.flatnonzero(vis & pure[piece_seg[k]])
    if gap > 0 and len(sil):
        vis[sil] = depth_step(ctx, pts[sil], normal[piece_seg[k[sil]]], probe, gap)
    mid, q1, q3 = vis.reshape(3, -1)
    sure = (mid == q1) & (mid == q3)
    vis_pieces = np.flatnonzero(sure & mid)
    sv = a[piece_seg[vis_pieces]]
    out = [_pieces(ctx, curves, sv, cid[sv], t0[vis_pieces], t1[vis_pieces])]
    unsure = np.flatnonzero(~sure)
    if len(unsure):  # dense sampling and bisection on the ambiguous pieces only
        sa = a[piece_seg[unsure]]
        sub = _pieces(ctx, curves, sa, cid[sa], t0[unsure], t1[unsure])
        sub.curve_attrs = {k: v for k, v in sub.curve_attrs.items()}
        out.append(ray(ctx, sub, spacing=spacing, refine=refine, tolerance=tolerance,
                       margin=margin, gap=gap, probe=probe, min_piece=min_piece,
                       hidden=False, max_qi=1))
    res = Curves.concat(out)
    res.attrs.pop("qi", None)
    res.attrs["qi"] = np.zeros(res.n_points, np.int32)
    res.attrs["visibility"] = np.ones(res.n_points)
    return res


def _pieces(ctx, curves: Curves, a: np.ndarray, curve_idx: np.ndarray, t0: np.ndarray,
            t1: np.ndarray) -> Curves:
    """:func:`~stylekit.plugins.visibility.rayrule.pieces_along` on segments a -> a + 1,
    with both ends of every piece interpolated in one call (the surface look-up is per
    segment, so each segment is located once, not once per end)."""
    m = len(a)
    pts, attrs = interpolate(curves, np.r_[a, a], np.r_[a, a] + 1, np.r_[t0, t1], ctx.scene)
    attrs["visibility"] = np.ones(2 * m)
    if "node" in curves.attrs:  # a cut inside a segment is a node of its own
        tt = np.r_[t0, t1]
        inner = (tt > 0) & (tt < 1)
        attrs["node"][inner] = position_nodes(pts[inner])
    first = {k: v[:m] for k, v in attrs.items()}
    second = {k: v[m:] for k, v in attrs.items()}
    return Curves.from_segments(pts[:m], pts[m:], first, second,
                                {k: v[curve_idx] for k, v in curves.curve_attrs.items()})


@hookimpl
def stylekit_register_algorithms():
    return [Algorithm("visibility", "exact", exact, (
        *RAY_RULE_PARAMS,
        Param("spacing", "float", 0.5, "px", 0.05, 64.0,
              "sample spacing of the dense fallback on ambiguous pieces"),
        Param("refine", "int", 6, "count", 0, 20, "bisection steps of the fallback"),
        Param("min_piece", "float", 0.5, "px", 0.0, 100.0,
              "fallback slivers shorter than this at a visibility change are dropped"),
    ), "Split every candidate at its image-space crossings so visibility is constant per "
       "piece, one ray per piece (dense fallback where ambiguous): closed region "
       "boundaries.", ("visibility", "qi"),
       reads=("screen", "depth"))]
