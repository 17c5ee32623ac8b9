"""Chain identity across the frames of an animation: the ``chain`` curve attribute.

A chain keeps its identity from frame to frame where its curve does (ribbons paper
section 3.2 carries curves between frames the same way): the previous frame's chains
(its chaining stage's output) are carried into this frame by the mesh motion
(:func:`stylekit.geometry.advection.advect`: each point's ``face`` + ``bary`` on this
frame's vertices, projected, points now hidden dropped).  Every point of a current chain
takes the nearest carried point within ``radius`` px as its predecessor, and the length
of the chain (px, half of each point's two segments) whose predecessors lie on a
previous chain is what the two share.  Pairs are matched one to one, largest shared
length first, and a pair counts when it shares at least :data:`SHARE` of the shorter of
the two chains: a chain that splits keeps its identity in its larger continuation, two
that merge in the larger.  A chain without a match is new: it takes the next id above
every id of the previous frame.  The first frame numbers its chains 0, 1, ... in order.

Identities are written to the SVG as ``data-chain`` on every stroke and ribbon piece
drawn from the chain.  Single renders (no animation) carry none.
"""
from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from stylekit.geometry.advection import advect
from stylekit.model.curves import Curves

#: px: a current point's predecessor is the nearest carried point at most this far away
#: (silhouettes slide over the surface as the view turns: a carried silhouette point
#: lands a few px inside the new one)
RADIUS = 4.0
#: a matched pair shares at least this share of the shorter chain's length
SHARE = 0.25


def with_chain_ids(ctx, curves: Curves, radius: float = RADIUS) -> Curves:
    """``curves`` with the ``chain`` curve attribute (see the module docstring): matched
    to ``ctx.previous``'s chains in an animation, 0, 1, ... otherwise."""
    prev = previous_chains(ctx)
    ids = np.full(curves.n_curves, -1, np.int64)
    start = 0
    if prev is not None:
        start = int(prev.curve_attrs["chain"].max()) + 1 if prev.n_curves else 0
        ids = matched_ids(prev, curves, ctx.scene, radius)
    fresh = ids < 0
    ids[fresh] = start + np.arange(int(fresh.sum()))
    curve_attrs = dict(curves.curve_attrs)
    curve_attrs["chain"] = ids
    return Curves(curves.points, curves.offsets, dict(curves.attrs), curve_attrs)


def previous_chains(ctx) -> Curves | None:
    """The previous frame's chaining-stage curves, when they carry ``chain``."""
    stages = getattr(getattr(ctx, "previous", None), "stages", None) or {}
    prev = stages.get("chaining")
    if isinstance(prev, Curves) and "chain" in prev.curve_attrs:
        return prev
    return None


def point_lengths(curves: Curves) -> np.ndarray:
    """(N,) px of curve each point stands for: half of each of its two screen segments
    (a closed curve's closing segment included)."""
    s = curves.attrs["screen"]
    n = curves.n_points
    out = np.zeros(n)
    if n < 2:
        return out
    cid = curves.curve_of_point()
    seg = np.linalg.norm(np.diff(s, axis=0), axis=1)
    seg = np.where((cid[1:] == cid[:-1]) & np.isfinite(seg), seg, 0.0)
    out[:-1] += seg / 2
    out[1:] += seg / 2
    closed = curves.curve_attrs.get("closed", np.zeros(curves.n_curves, bool))
    loops = np.flatnonzero(closed & (curves.sizes() >= 3))
    a, b = curves.offsets[loops], curves.offsets[loops + 1] - 1
    gap = np.linalg.norm(s[a] - s[b], axis=1)
    gap = np.where(np.isfinite(gap), gap, 0.0)
    out[a] += gap / 2
    out[b] += gap / 2
    return out


def shared_lengths(prev: Curves, curves: Curves, scene, radius: float = RADIUS) -> tuple:
    """``(prev curve (K,), current curve (K,), shared px (K,))`` of every pair of a
    previous and a current chain some current point's predecessor links (see the
    module docstring)."""
    none = (np.zeros(0, np.int64),) * 2 + (np.zeros(0),)
    if prev.n_points == 0 or curves.n_points == 0:
        return none
    carried, ok = advect(prev, scene)
    if not ok.any():
        return none
    idx = np.flatnonzero(ok)
    d, j = cKDTree(carried[idx]).query(curves.attrs["screen"], distance_upper_bound=radius)
    hit = np.isfinite(d)
    p = prev.curve_of_point()[idx[j[hit]]]
    c = curves.curve_of_point()[hit]
    key = p * np.int64(curves.n_curves) + c
    keys, inv = np.unique(key, return_inverse=True)
    shared = np.bincount(inv, weights=point_lengths(curves)[hit])
    return keys // curves.n_curves, keys % curves.n_curves, shared


def matched_ids(prev: Curves, curves: Curves, scene, radius: float = RADIUS) -> np.ndarray:
    """(C,) the previous chain id each current chain continues, -1 where none: pairs
    one to one, largest shared length first (ties: lower indices first), each sharing
    at least :data:`SHARE` of the shorter chain."""
    ids = np.full(curves.n_curves, -1, np.int64)
    p, c, shared = shared_lengths(prev, curves, scene, radius)
    if len(p) == 0:
        return ids
    lp = np.bincount(prev.curve_of_point(), weights=point_lengths(prev),
                     minlength=prev.n_curves)
    lc = np.bincount(curves.curve_of_point(), weights=point_lengths(curves),
                     minlength=curves.n_curves)
    good = shared >= SHARE * np.minimum(lp[p], lc[c])
    p, c, shared = p[good], c[good], shared[good]
    used = np.zeros(prev.n_curves, bool)
    prev_ids = prev.curve_attrs["chain"]
    for k in np.lexsort((c, p, -shared)).tolist():
        if not used[p[k]] and ids[c[k]] < 0:
            used[p[k]] = True
            ids[c[k]] = prev_ids[p[k]]
    return ids
