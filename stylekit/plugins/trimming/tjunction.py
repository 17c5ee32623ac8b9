"""Trimming (stage 6): ``tjunction``, the ends of curves that stop on another curve
(ribbons paper §3.3, Fig. 6).

A curve ending at a T-junction (its end lies on another curve, away from that curve's
ends, or its last points cross one: it overshoots the T) can poke its ribbon past the
junction untrimmed, and flicker from frame to frame as
it goes in and out of trimming.  When the last ``points`` points before such an end are
all untrimmed on a side (their limit at least the width the style asks for), they take
the limit of the nearest trimmed point around the junction on that side.
"""
from __future__ import annotations

import numpy as np

from stylekit import hookimpl
from stylekit.model.curves import Curves
from stylekit.registry import Algorithm, Param

from stylekit.plugins.trimming import OBSTACLES_PARAM, SIDES, on_obstacles, with_limits
from stylekit.geometry.segments import JOIN, ray_hits, segments


def tjunction(ctx, curves: Curves, points: int, touch: float,
              obstacles: str = "drawn") -> Curves:
    """``ribbon_outside`` / ``ribbon_inside`` (N,) px, the ends at T-junctions with the
    ``obstacles`` curves trimmed (:data:`~stylekit.plugins.trimming.OBSTACLES`:
    ``drawn``, the curves some layer draws, or ``all``); as :func:`_tjunction`."""
    return on_obstacles(ctx, curves, obstacles,
                        lambda c: _tjunction(ctx, c, points, touch))


def _tjunction(ctx, curves: Curves, points: int, touch: float) -> Curves:
    """``ribbon_outside`` / ``ribbon_inside`` (N,) px, the ends of ``curves`` at
    T-junctions (``touch`` px) trimmed over their last ``points`` points."""
    from scipy.spatial import cKDTree

    from stylekit.dsl.env import requested_widths

    out, reach = with_limits(ctx, curves)
    if curves.n_points == 0:
        return out
    screen = curves.attrs["screen"]
    off = curves.offsets
    closed = curves.curve_attrs.get("closed", np.zeros(curves.n_curves, bool))
    sizes = curves.sizes()
    open_ = np.flatnonzero(~closed & (sizes >= 2))
    ends = np.r_[off[:-1][open_], off[1:][open_] - 1]
    inward = np.r_[np.ones(len(open_), np.int64), -np.ones(len(open_), np.int64)]
    ends_curve = np.r_[open_, open_]
    sa, sb, sc = segments(curves)
    fin = np.all(np.isfinite(screen[sa]), axis=1) & np.all(np.isfinite(screen[sb]), axis=1)
    sa, sb, sc = sa[fin], sb[fin], sc[fin]
    # an end is at a T when a segment of another curve passes within `touch`, not at
    # that segment's curve's own end (two ends meeting are a junction of ends, not a T)
    pe = screen[ends]
    good = np.all(np.isfinite(pe), axis=1)
    is_t = np.zeros(len(ends), bool)
    if len(sa) and good.any():
        import shapely
        tree = shapely.STRtree(shapely.linestrings(np.stack([screen[sa], screen[sb]], 1)))
        i, j = tree.query(shapely.points(np.where(good[:, None], pe, 0)),
                          predicate="dwithin", distance=touch)
        keep = good[i] & (sc[j] != ends_curve[i])
        i, j = i[keep], j[keep]
        # the crossing point on the other curve must be away from its ends
        oe = np.r_[off[:-1][sc[j]], off[1:][sc[j]] - 1]
        far = np.linalg.norm(pe[i][:, None, :] - screen[oe.reshape(2, -1).T],
                             axis=2).min(axis=1) > touch
        is_t[i[far]] = True
    # or it overshoots: its last points cross another curve (the end pokes past the T)
    k = np.minimum(points, sizes[ends_curve]) - 1
    back = ends + inward * k
    d = screen[back] - pe
    ln = np.linalg.norm(d, axis=1)
    ok = good & (ln > 0) & np.all(np.isfinite(d), axis=1)
    e_idx = np.flatnonzero(ok)
    if len(e_idx) and len(sa):
        ray, seg, t, _ = ray_hits(pe[e_idx], d[e_idx] / ln[e_idx, None], ln[e_idx],
                                  screen[sa], screen[sb])
        cross = (sc[seg] != ends_curve[e_idx[ray]]) & (t > 1e-9)
        is_t[e_idx[ray[cross]]] = True
    if not is_t.any():
        return out
    want_out, want_in = requested_widths(ctx, curves)
    if not (want_out.any() or want_in.any()):  # no ribbons drawn: judge by the reach
        want_out = want_in = np.full(curves.n_points, reach)
    finite = np.all(np.isfinite(screen), axis=1)
    pts_idx = np.flatnonzero(finite)
    tree = cKDTree(screen[pts_idx])
    for (name, _), want in zip(SIDES, (want_out, want_in)):
        limit = out.attrs[name]
        new = limit.copy()
        trimmed = finite & (limit < reach - 1e-9)
        for e in np.flatnonzero(is_t).tolist():
            k = min(points, int(sizes[ends_curve[e]]))
            run = ends[e] + inward[e] * np.arange(k)
            if not np.all(limit[run] >= np.minimum(want[run], reach) - 1e-9) or \
                    not np.any(want[run] > 0):
                continue  # already trimmed there, or no ribbon on this side
            # nearest trimmed point around the junction, not in the end's own run
            cand = pts_idx[tree.query_ball_point(screen[ends[e]], reach)]
            cand = cand[trimmed[cand] & ~np.isin(cand, run)]
            if len(cand) == 0:
                continue
            d = np.linalg.norm(screen[cand] - screen[ends[e]], axis=1)
            best = cand[np.lexsort((cand, d))[0]]
            new[run] = np.minimum(new[run], limit[best])
        out.attrs[name] = new
    return out


@hookimpl
def stylekit_register_algorithms():
    return [Algorithm("trimming", "tjunction", tjunction, (
        Param("points", "int", 3, "count", 1, 100,
              "the last points before a T-junction that are trimmed together (Table 1: 3)"),
        Param("touch", "float", JOIN, "px", 0.0, 10.0,
              "a curve end this close to another curve ends on it (a T-junction)"),
        OBSTACLES_PARAM,
    ), "Ribbons paper T-junction trimming: a curve end lying on another curve, whose last "
       "points are untrimmed, takes the limit of the nearest trimmed point.",
        ("ribbon_outside", "ribbon_inside"), reads=("screen", "normal"))]
