"""Chain identity across the frames of an animation: the ``chain`` curve attribute.

A chain keeps its identity from frame to frame where its curve does (ribbons paper
section 3.2 carries curves between frames the same way): the previous frame's chains
(its chaining stage's output) are carried into this frame by the mesh motion
(:func:`stylekit.geometry.advection.advect`: each point's ``face`` + ``bary`` on this
frame's vertices, projected, points now hidden dropped).  Both are sampled along their
segments every :data:`STEP` px (a long straight edge has its two ends only, and they move
farther than ``radius`` while the edge between them stays put); every sample of a current
chain takes the nearest carried sample within ``radius`` px as its predecessor, and the
length of the chain (px, each sample standing for its share of its segment) whose
predecessors lie on a previous chain is what the two share.  Pairs are matched one to
one, largest shared length first, and a pair counts when it shares at least
:data:`SHARE` of the shorter of the two chains: a chain that splits keeps its identity
in its larger continuation, two that merge in the larger.  A chain without a match is
new: it takes the next id above every id of the previous frame.  The first frame
numbers its chains 0, 1, ... in order.

Carried points now hidden are left out (they would match whatever hides them), but a
silhouette slides over its surface as the view turns and most of a carried silhouette can
land just behind the surface beside it: chains left new are matched again, to the previous
chains left unused, by all their carried points (:func:`_rematched`).

A new chain that is mostly (:data:`SPLIT`) a piece split off a previous chain (whose
identity went to its larger piece) names that chain's identity in ``chain_parent``
(-1 elsewhere): the animated outputs draw it as more of that chain's shape.

Identities are written to the SVG as ``data-chain`` on every stroke and ribbon piece
drawn from the chain.  Single renders (no animation) carry none.

A chain's length also holds (``held_length``): a matched chain keeps its previous
frame's held length while its screen length stays within :data:`HOLD_PX` px or
:data:`HOLD_SHARE` of it, and takes its new length when it moves farther (a dead band).
The style language's ``length`` of a whole chain is its held length, so a threshold such
as ``length > min_ribbon`` does not toggle a ribbon on and off on a chain whose length
jitters around it from frame to frame; a chain that really grows or shrinks crosses it.
"""
from __future__ import annotations

import numpy as np

from stylekit.geometry.advection import HIDDEN, advect
from stylekit.model.curves import Curves

#: px: a current point's predecessor is the nearest carried point at most this far away
#: (silhouettes slide over the surface as the view turns: a carried silhouette point
#: lands a few px inside the new one)
RADIUS = 4.0
#: px: chains are compared at samples along their segments at most this far apart
STEP = 1.0
#: a new chain at least this share of which lies on a previous chain (whose identity
#: went to another piece) was split off it: its ``chain_parent``
SPLIT = 0.5
#: a matched pair shares at least this share of the shorter chain's length
SHARE = 0.25
#: a matched chain's held length stays while its length moves by at most this, px ...
HOLD_PX = 1.5
#: ... or this share of its held length, whichever is more
HOLD_SHARE = 0.15


def with_chain_ids(ctx, curves: Curves, radius: float = RADIUS) -> Curves:
    """``curves`` with the ``chain`` curve attribute (see the module docstring): matched
    to ``ctx.previous``'s chains in an animation, 0, 1, ... otherwise."""
    prev = previous_chains(ctx)
    ids = np.full(curves.n_curves, -1, np.int64)
    length = curves.screen_lengths() if curves.n_points else np.zeros(curves.n_curves)
    held = length.copy()
    start = 0
    parent = np.full(curves.n_curves, -1, np.int64)
    if prev is not None:
        start = int(prev.curve_attrs["chain"].max()) + 1 if prev.n_curves else 0
        pairs = shared_lengths(prev, curves, ctx.scene, radius)
        of = matched(prev, curves, ctx.scene, radius, pairs)
        if (of < 0).any():
            pairs = _rematched(prev, curves, ctx.scene, radius, of, pairs)
        ids[of >= 0] = prev.curve_attrs["chain"][of[of >= 0]]
        held = held_lengths(length, of, prev.curve_attrs.get("held_length"))
        split = split_from(curves, of, pairs)
        parent[split >= 0] = prev.curve_attrs["chain"][split[split >= 0]]
    fresh = ids < 0
    ids[fresh] = start + np.arange(int(fresh.sum()))
    curve_attrs = dict(curves.curve_attrs)
    curve_attrs["chain"] = ids
    curve_attrs["held_length"] = held
    curve_attrs["chain_parent"] = parent
    return Curves(curves.points, curves.offsets, dict(curves.attrs), curve_attrs)


def held_lengths(length: np.ndarray, of: np.ndarray, prev_held) -> np.ndarray:
    """(C,) px: each chain's held length (see the module docstring), from its length
    (C,), the previous chain it continues (``of``, -1: none) and the previous frame's
    held lengths."""
    if prev_held is None:
        return length.copy()
    was = np.where(of >= 0, prev_held[np.maximum(of, 0)], np.nan)
    band = np.maximum(HOLD_PX, HOLD_SHARE * was)
    keep = (of >= 0) & (np.abs(length - was) <= band)
    return np.where(keep, was, length)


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


def segment_samples(curves: Curves, screen: np.ndarray, ok: np.ndarray,
                    step: float = STEP) -> tuple:
    """Samples along the screen segments of ``curves`` (a closed curve's closing segment
    included) whose two points are ``ok``: ``(points (M, 2) px, curve (M,), px of segment
    each stands for (M,))``, at most ``step`` px apart, at the middles of equal parts."""
    cid = curves.curve_of_point()
    a = np.arange(curves.n_points - 1)
    a = a[cid[a] == cid[a + 1]]
    b = a + 1
    closed = curves.curve_attrs.get("closed", np.zeros(curves.n_curves, bool))
    loops = np.flatnonzero(closed & (curves.sizes() >= 3))
    a = np.r_[a, curves.offsets[loops + 1] - 1]
    b = np.r_[b, curves.offsets[loops]]
    keep = ok[a] & ok[b]
    a, b = a[keep], b[keep]
    seg = np.linalg.norm(screen[b] - screen[a], axis=1)
    m = np.maximum(np.ceil(seg / step), 1).astype(np.int64)
    which = np.repeat(np.arange(len(a)), m)
    first = np.cumsum(m) - m
    t = (np.arange(len(which)) - first[which] + 0.5) / m[which]
    pts = screen[a[which]] + t[:, None] * (screen[b[which]] - screen[a[which]])
    return pts, cid[a[which]], (seg / m)[which]


def _rematched(prev: Curves, curves: Curves, scene, radius: float, of: np.ndarray,
               pairs: tuple) -> tuple:
    """Second pass of :func:`with_chain_ids` for the chains left new: matched (``of``,
    updated in place) to the previous chains left unused, by all their carried points,
    hidden ones too; the pairs :func:`split_from` then looks at (the first pass's and
    these).  A silhouette slides over its surface as the view turns and its carried
    points land just behind the surface next to them, hidden: on a turntable most of
    a cylinder's silhouette is hidden by the frame after.  Only chains no visible point
    matched take part, so a curve that now hides another does not take its identity."""
    p2, c2, s2 = shared_lengths(prev, curves, scene, radius, hidden=None)
    used = np.zeros(prev.n_curves, bool)
    used[of[of >= 0]] = True
    keep = (of[c2] < 0) & ~used[p2]
    if keep.any():
        of2 = matched(prev, curves, scene, radius, (p2[keep], c2[keep], s2[keep]))
        of[of2 >= 0] = of2[of2 >= 0]
    new = of[c2] < 0  # a piece split off a chain: how much of it lay on that chain
    p, c, s = pairs
    return np.r_[p, p2[new]], np.r_[c, c2[new]], np.r_[s, s2[new]]


def shared_lengths(prev: Curves, curves: Curves, scene, radius: float = RADIUS,
                   hidden: float | None = HIDDEN) -> tuple:
    """``(prev curve (K,), current curve (K,), shared px (K,))`` of every pair of a
    previous and a current chain some current sample's predecessor links (see the
    module docstring); ``hidden``: :func:`~stylekit.geometry.advection.advect`'s (None:
    hidden carried points count too)."""
    from scipy.spatial import cKDTree  # imported when used: scipy.spatial costs 0.2 s
    none = (np.zeros(0, np.int64),) * 2 + (np.zeros(0),)
    if prev.n_points == 0 or curves.n_points == 0:
        return none
    carried, ok = advect(prev, scene, hidden=hidden)
    if not ok.any():
        return none
    screen = curves.attrs["screen"]
    was, was_curve, _ = segment_samples(prev, carried, ok)
    # a chain's lone points too (a segment's end whose neighbour is gone)
    was = np.vstack([was, carried[ok]])
    was_curve = np.r_[was_curve, prev.curve_of_point()[ok]]
    now, now_curve, weight = segment_samples(curves, screen,
                                             np.all(np.isfinite(screen), axis=1))
    if len(now) == 0:
        return none
    d, j = cKDTree(was).query(now, distance_upper_bound=radius)
    hit = np.isfinite(d)
    p = was_curve[j[hit]]
    c = now_curve[hit]
    key = p * np.int64(curves.n_curves) + c
    keys, inv = np.unique(key, return_inverse=True)
    shared = np.bincount(inv, weights=weight[hit])
    return keys // curves.n_curves, keys % curves.n_curves, shared


def split_from(curves: Curves, of: np.ndarray, pairs: tuple) -> np.ndarray:
    """(C,) for each new chain (``of`` -1) the previous chain (index into the previous
    frame's) it shares the most length with, when that is at least :data:`SPLIT` of its
    own: a piece a chain split off (its identity stays with the larger piece); -1
    elsewhere."""
    out = np.full(curves.n_curves, -1, np.int64)
    p, c, shared = pairs
    if len(p) == 0:
        return out
    lc = np.bincount(curves.curve_of_point(), weights=point_lengths(curves),
                     minlength=curves.n_curves)
    for k in np.lexsort((p, c, -shared)).tolist():  # most shared first
        if of[c[k]] < 0 and out[c[k]] < 0 and shared[k] >= SPLIT * lc[c[k]]:
            out[c[k]] = p[k]
    return out


def matched(prev: Curves, curves: Curves, scene, radius: float = RADIUS,
            pairs: tuple | None = None) -> np.ndarray:
    """(C,) the previous chain (index into ``prev``) each current chain continues, -1
    where none: pairs one to one, largest shared length first (ties: lower indices
    first), each sharing at least :data:`SHARE` of the shorter chain.  ``pairs``:
    :func:`shared_lengths`'s result, when already computed."""
    ids = np.full(curves.n_curves, -1, np.int64)
    p, c, shared = pairs if pairs is not None else shared_lengths(prev, curves, scene,
                                                                  radius)
    if len(p) == 0:
        return ids
    lp = np.bincount(prev.curve_of_point(), weights=point_lengths(prev),
                     minlength=prev.n_curves)
    lc = np.bincount(curves.curve_of_point(), weights=point_lengths(curves),
                     minlength=curves.n_curves)
    good = shared >= SHARE * np.minimum(lp[p], lc[c])
    p, c, shared = p[good], c[good], shared[good]
    used = np.zeros(prev.n_curves, bool)
    for k in np.lexsort((c, p, -shared)).tolist():
        if not used[p[k]] and ids[c[k]] < 0:
            used[p[k]] = True
            ids[c[k]] = p[k]
    return ids
