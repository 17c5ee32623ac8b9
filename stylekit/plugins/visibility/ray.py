"""Visibility (stage 2): keep the parts of the candidate curves that the camera sees.

``ray`` samples every curve segment densely in screen space (``spacing`` px), casts one
Embree ray from the eye to each sample, and keeps the visible runs.  Where visibility
changes between two samples, the change point is found by bisection along the segment
(``refine`` halvings), so a line ends within ``spacing / 2**refine`` px of where the
occluder's silhouette crosses it.  Every output piece is a two-point curve; chaining joins
them again.

A sample is visible by the ray rule of :mod:`.rayrule`.
"""
from __future__ import annotations

import numpy as np

from stylekit import hookimpl
from stylekit.model.curves import Curves, needs_depth_step
from stylekit.geometry.polyline import perpendicular
from stylekit.plugins.visibility.rayrule import (MAX_SAMPLES_PER_SEGMENT, RAY_RULE_PARAMS,
                                                 depth_step, occluder_count, pieces_along,
                                                 visible_points)
from stylekit.registry import Algorithm, Param


def ray(ctx, curves: Curves, spacing: float, refine: int, tolerance: float,
        margin: float, gap: float, probe: float, min_piece: float, hidden: bool,
        max_qi: int) -> Curves:
    """One ray per sample, bisection at visibility changes (see the module docstring)."""
    if curves.n_points == 0:
        return curves
    P = curves.points
    S = curves.attrs["screen"]
    cid = curves.curve_of_point()
    a = np.flatnonzero(cid[1:] == cid[:-1])  # segment a -> a + 1
    b = a + 1
    length = np.linalg.norm(S[b] - S[a], axis=1)
    length = np.where(np.isfinite(length), length, MAX_SAMPLES_PER_SEGMENT * spacing)
    n = np.clip(np.ceil(length / spacing), 1, MAX_SAMPLES_PER_SEGMENT).astype(np.int64)
    seg = np.repeat(np.arange(len(a)), n)
    first = np.r_[0, np.cumsum(n)[:-1]]
    k = np.arange(len(seg)) - np.repeat(first, n)
    t = (k + 0.5) / n[seg]
    face = curves.attrs.get("face", np.full(curves.n_points, -1))
    face2 = curves.attrs.get("face2", np.full(curves.n_points, -1))
    own0, own1 = face[a], face2[a]

    # Pure silhouette segments (not also a crease or border) must also be a depth step.
    is_sil = needs_depth_step(curves)[cid[a]] if gap > 0 else np.zeros(len(a), bool)
    normal = perpendicular(S[b] - S[a])

    def test(segs, ts):
        """Label per sample: its quantitative invisibility (0 = visible), or -1 where
        nothing is drawn (outside the image, or a silhouette that is no depth step)."""
        pts = P[a[segs]] + ts[:, None] * (P[b[segs]] - P[a[segs]])
        if hidden:
            lab = occluder_count(ctx, pts, own0[segs], own1[segs], tolerance, margin, max_qi)
        else:
            lab = np.where(visible_points(ctx, pts, own0[segs], own1[segs], tolerance,
                                          margin), 0, -1)
        sil = np.flatnonzero((lab >= 0) & is_sil[segs])
        if len(sil):
            # a silhouette is a line only where it is a depth step; hidden ones are judged
            # as if the occluders were not there, which the step test cannot see: keep them
            step = depth_step(ctx, pts[sil], normal[segs[sil]], probe, gap)
            lab[sil[~step & (lab[sil] == 0)]] = -1
        return lab

    lab = test(seg, t)
    # Transitions between sample i and i + 1 of the same segment: bisect along t.
    same = seg[1:] == seg[:-1]
    tr = np.flatnonzero(same & (lab[1:] != lab[:-1]))
    lo, hi = t[tr].copy(), t[tr + 1].copy()
    lo_lab = lab[tr]
    for _ in range(refine):
        mid = 0.5 * (lo + hi)
        ml = test(seg[tr], mid)
        move_lo = ml == lo_lab
        lo = np.where(move_lo, mid, lo)
        hi = np.where(move_lo, hi, mid)
    t_change = np.zeros(len(seg))
    t_change[tr] = 0.5 * (lo + hi)

    # Runs of samples with one drawable label -> pieces [start_t, end_t] of their segment.
    seg_first = np.r_[True, ~same]
    seg_last = np.r_[~same, True]
    draw = lab >= 0
    new_run = seg_first | np.r_[True, lab[1:] != lab[:-1]]
    end_run = seg_last | np.r_[lab[1:] != lab[:-1], True]
    run_start = np.flatnonzero(draw & new_run)
    run_end = np.flatnonzero(draw & end_run)
    t0 = np.where(seg_first[run_start], 0.0, t_change[np.maximum(run_start - 1, 0)])
    t1 = np.where(seg_last[run_end], 1.0, t_change[run_end])
    s = seg[run_start]
    # A sliver that ends at a visibility change is the depth tolerance showing, not a
    # line: a hidden edge stays "visible" for a fraction of a pixel next to a visible corner.
    partial = (t0 > 0.0) | (t1 < 1.0)
    keep = ~partial | ((t1 - t0) * length[s] >= min_piece)
    s, t0, t1, qi = s[keep], t0[keep], t1[keep], lab[run_start][keep]
    out = pieces_along(ctx, curves, a[s], b[s], cid[a[s]], t0, t1)
    out.attrs["qi"] = np.repeat(qi, 2).astype(np.int32)
    out.attrs["visibility"] = (out.attrs["qi"] == 0).astype(np.float64)
    return out


@hookimpl
def stylekit_register_algorithms():
    return [
        Algorithm("visibility", "ray", ray, (
            Param("spacing", "float", 0.5, "px", 0.05, 64.0,
                  "screen distance between ray samples along a curve"),
            Param("refine", "int", 6, "count", 0, 20,
                  "bisection steps that locate a visibility change between two samples"),
            *RAY_RULE_PARAMS,
            Param("min_piece", "float", 0.5, "px", 0.0, 100.0,
                  "visible pieces that end at a visibility change and are shorter than "
                  "this are dropped"),
            Param("hidden", "bool", False, "", doc="also keep hidden pieces, each with its "
                  "quantitative invisibility qi (select them with `qi > 0`)"),
            Param("max_qi", "int", 8, "count", 1, 64,
                  "occluding surfaces counted at most, with hidden on"),
        ), "One Embree ray per sample (the baseline); visibility changes located by "
           "bisection to a few hundredths of a pixel; optionally hidden lines with their "
           "quantitative invisibility.", ("visibility", "qi"),
           reads=("screen", "depth")),
    ]
