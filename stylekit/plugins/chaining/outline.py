"""Outline chains: the boundary of the region the object covers in the image, drawn as the
closed curve it is.

The outline is made of pieces of silhouettes, borders and intersection curves, joined at
T-junctions (where the occluding curve passes in front of the occluded one, which ends).
Chaining by mesh connectivity stops at every such junction and at every change of kind,
so the outline came out as one stroke every 15–45 px.  Here, on the visible curves:

1. **T-junctions.** A free curve end within ``gap`` px of another outline-kind curve is
   a T-junction: that curve gets a point where the end meets it, so the outline can
   turn there exactly.
2. **Outline segments.** A segment lies on the outline when the camera ray ``probe`` px
   to one side of its midpoint (along its 2D normal) misses the scene and the ray to the
   other side hits it.  Runs of consecutive outline segments of one curve with the
   background on one side are oriented so that the background lies along
   ``(-dy, dx)`` of their direction (screen px, y down), the same side for every run.
3. **Copies.** A short run lying on a longer one all along is dropped, and a run's
   stretch running beside a longer run the same way (within ``duplicate`` px for twice
   that) is cut out of it: the outline found twice on one image line.
4. **Linking.** A run's end continues into the run whose start is nearest, within
   ``gap`` px (nearest pairs first, each end and start used once): across T-junctions,
   across kinds, across the small gaps visibility noise leaves.  Linked runs are one
   chain; a chain whose last run continues into its first is closed.

Every point keeps its own kind (``point_kind``) and its curve's kinds (``point_nature``);
a chain's ``kind`` is the one most of its points have, its ``nature`` every kind it
crosses, and ``outline`` marks it.  What is left of a curve off the outline stays a curve
of its own.
"""
from __future__ import annotations

import itertools

import numpy as np

from stylekit.geometry.polyline import interior_cosines, segment_samples
from stylekit.geometry.coverage import covered
from stylekit.model.attributes import interpolate
from stylekit.model.curves import KIND_CODE, Curves

#: the kinds whose curves can bound the object's image
OUTLINE_KINDS = ("silhouette", "border", "intersection")


def outline_chains(ctx, curves: Curves, probe: float, gap: float,
                   double: float = 0.0) -> Curves:
    """``curves`` with the outline's pieces chained into outline chains (see the module
    docstring); the other curves unchanged.

    :param probe: px beside a segment's midpoint where the background is looked for.
    :param gap: px: the farthest a run's end and the next run's start may be apart.
    :param double: px: a run's stretch beside a longer run, this close for twice this
        length, is cut out of it before linking (:func:`_without_doubled`; 0: never).
    """
    curves = _with_point_kinds(curves)
    cand = _candidates(curves)
    if not cand.any():
        return _marked(curves, np.zeros(curves.n_curves, bool))
    curves = _split_at_tees(ctx, curves, cand, gap)
    side = _segment_sides(ctx, curves, _candidates(curves), probe)
    runs = _without_copies(curves.attrs["screen"], _runs(curves, side), gap)
    runs = _without_doubled(curves.attrs["screen"], runs, double, 2.0 * double, gap)
    if not runs:
        return _marked(curves, np.zeros(curves.n_curves, bool))
    chains = _linked(curves, runs, gap)
    return _assembled(curves, runs, chains, side, gap)


def no_outline(curves: Curves) -> Curves:
    """``curves`` with what outline chaining adds, but no outline chain: ``point_kind``
    and ``point_nature`` (each point's curve's kind and nature) and ``outline`` False."""
    return _marked(_with_point_kinds(curves), np.zeros(curves.n_curves, bool))


def _with_point_kinds(curves: Curves) -> Curves:
    """``point_kind`` and ``point_nature`` on every point: its curve's kind and nature,
    unless it has them already."""
    if "point_kind" in curves.attrs and "point_nature" in curves.attrs:
        return curves
    cid = curves.curve_of_point()
    kind = curves.curve_attrs.get("kind", np.zeros(curves.n_curves, np.int8))
    attrs = dict(curves.attrs)
    attrs.setdefault("point_kind", kind[cid].astype(np.int8))
    nature = curves.curve_attrs.get("nature", np.left_shift(1, kind.astype(np.int32)))
    attrs.setdefault("point_nature", nature[cid].astype(np.int32))
    return Curves(curves.points, curves.offsets, attrs, dict(curves.curve_attrs))


def _marked(curves: Curves, outline: np.ndarray) -> Curves:
    curve_attrs = dict(curves.curve_attrs)
    curve_attrs["outline"] = np.asarray(outline, bool)
    return Curves(curves.points, curves.offsets, dict(curves.attrs), curve_attrs)


def _candidates(curves: Curves) -> np.ndarray:
    """(C,) curves that may bound the image: outline kinds, visible, two points or more."""
    kind = curves.curve_attrs.get("kind", np.zeros(curves.n_curves, np.int8))
    codes = [KIND_CODE[k] for k in OUTLINE_KINDS]
    ok = np.isin(kind, codes) & (curves.sizes() >= 2)
    qi = curves.attrs.get("qi")
    if qi is not None and curves.n_points:
        hidden = np.bincount(curves.curve_of_point(), weights=(qi > 0).astype(float),
                             minlength=curves.n_curves)
        ok &= hidden == 0
    return ok


def _segments(curves: Curves, cand: np.ndarray):
    """Start point index (S,) of every segment of a candidate curve, and its end's index
    (the first point, for a closed curve's closing segment)."""
    cid = curves.curve_of_point()
    n = curves.n_points
    start = np.arange(n - 1)
    inner = (cid[:-1] == cid[1:]) & cand[cid[:-1]]
    a, b = start[inner], start[inner] + 1
    closed = curves.curve_attrs.get("closed", np.zeros(curves.n_curves, bool))
    loops = np.flatnonzero(closed & cand & (curves.sizes() >= 3))
    a = np.r_[a, curves.offsets[loops + 1] - 1]
    b = np.r_[b, curves.offsets[loops]]
    return a.astype(np.int64), b.astype(np.int64)


def _split_at_tees(ctx, curves: Curves, cand: np.ndarray, gap: float) -> Curves:
    """Curves with a point inserted where a candidate curve's free end meets another
    candidate curve's segment within ``gap`` px (the T-junctions of the outline)."""
    from scipy.spatial import cKDTree  # imported when used: scipy.spatial costs 0.2 s
    import shapely
    screen = curves.attrs["screen"]
    a, b = _segments(curves, cand)
    if len(a) == 0:
        return curves
    ends = np.r_[curves.offsets[:-1], curves.offsets[1:] - 1][np.r_[cand, cand]]
    closed = curves.curve_attrs.get("closed", np.zeros(curves.n_curves, bool))
    ends = ends[~closed[curves.curve_of_point()[ends]]]
    near = cKDTree(screen[ends]).query_pairs(1e-6, output_type="ndarray")
    free = np.setdiff1d(np.arange(len(ends)), near.ravel())
    ends = ends[free]
    if len(ends) == 0:
        return curves
    cid = curves.curve_of_point()
    tree = shapely.STRtree(shapely.linestrings(np.stack([screen[a], screen[b]], axis=1)))
    qe, qs = tree.query(shapely.points(screen[ends]), predicate="dwithin", distance=gap)
    keep = cid[a[qs]] != cid[ends[qe]]
    qe, qs = qe[keep], qs[keep]
    p, sa, sb = screen[ends[qe]], screen[a[qs]], screen[b[qs]]
    ab = sb - sa
    w = np.einsum("ij,ij->i", p - sa, ab) / np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-300)
    dist = np.linalg.norm(sa + np.clip(w, 0, 1)[:, None] * ab - p, axis=1)
    inner = (w > 1e-6) & (w < 1 - 1e-6)
    qe, qs, w, dist = qe[inner], qs[inner], w[inner], dist[inner]
    if len(qe) == 0:
        return curves
    # each free end meets its nearest segment only
    order = np.lexsort((qs, dist, qe))
    first = np.r_[True, qe[order][1:] != qe[order][:-1]]
    pick = order[first]
    return _inserted(ctx, curves, a[qs[pick]], b[qs[pick]], w[pick])


def _inserted(ctx, curves: Curves, a: np.ndarray, b: np.ndarray, w: np.ndarray) -> Curves:
    """Curves with one new point at fraction ``w`` of each segment ``a -> b``, right after
    point ``a`` (attributes by the schema; ``node`` -1: it is no curve end)."""
    pts, attrs = interpolate(curves, a, b, w, ctx.scene)
    order = np.lexsort((w, a))
    after, pts = a[order], pts[order]
    n, m = curves.n_points, len(after)
    pos = np.arange(n) + np.searchsorted(after, np.arange(n), side="left")
    new_pos = after + 1 + np.arange(m)
    points = np.empty((n + m, 3))
    points[pos], points[new_pos] = curves.points, pts
    out = {}
    for k, v in curves.attrs.items():
        arr = np.empty((n + m,) + v.shape[1:], v.dtype)
        arr[pos] = v
        arr[new_pos] = attrs[k][order] if k in attrs else v[after]
        out[k] = arr
    if "node" in out:
        out["node"][new_pos] = -1
    sizes = curves.sizes() + np.bincount(curves.curve_of_point()[after],
                                         minlength=curves.n_curves)
    return Curves(points, np.r_[0, np.cumsum(sizes)].astype(np.int64), out,
                  dict(curves.curve_attrs))


#: where both probes miss (a part narrower than twice the probe), it looks again this much
#: closer
THIN = 1.0 / 3.0


def _segment_sides(ctx, curves: Curves, cand: np.ndarray, probe: float) -> dict:
    """Per segment of a candidate curve, ``a``, ``b`` (point indices) and ``side``: +1
    when the background lies along ``n = (-dy, dx)`` of a -> b (screen px, y down), -1
    when it lies along ``-n``, 0 off the outline.  Where both probes miss, the part is
    thinner than ``2 probe`` px there and the test is repeated :data:`THIN` x closer."""
    a, b = _segments(curves, cand)
    s = curves.attrs["screen"]
    d = s[b] - s[a]
    length = np.linalg.norm(d, axis=1)
    nrm = np.stack([-d[:, 1], d[:, 0]], axis=1) / np.maximum(length, 1e-300)[:, None]
    mid = (s[a] + s[b]) / 2
    hit = covered(ctx, np.r_[mid + probe * nrm, mid - probe * nrm])
    plus, minus = hit[:len(a)], hit[len(a):]
    # both probes miss: a part narrower than the probe (a finger, an ear tip); both hit
    # on a segment shorter than the probes are far apart: a notch narrower than them
    # (the teeth of a scan's saw-tooth border): look closer
    thin = np.flatnonzero(((~plus & ~minus) | (plus & minus & (length < 2 * probe)))
                          & (length > 0))
    if len(thin):
        q = THIN * probe * nrm[thin]
        hit = covered(ctx, np.r_[mid[thin] + q, mid[thin] - q])
        plus[thin], minus[thin] = hit[:len(thin)], hit[len(thin):]
    side = np.where(~plus & minus, 1, np.where(plus & ~minus, -1, 0))
    side[~(length > 0)] = 0
    return {"a": a, "b": b, "side": side.astype(np.int8)}


def _runs(curves: Curves, seg: dict) -> list:
    """Oriented outline runs: ``(curve, points, closed)`` with ``points`` the run's point
    indices in order (background along ``(-dy, dx)``); a closed curve all of whose
    segments are outline with one side is one closed run."""
    cid = curves.curve_of_point()
    closed = curves.curve_attrs.get("closed", np.zeros(curves.n_curves, bool))
    order = np.lexsort((seg["a"] >= seg["b"], seg["a"]))  # a closing segment comes last
    a, b, side = seg["a"][order], seg["b"][order], seg["side"][order]
    owner = cid[a]
    bounds = np.flatnonzero(np.r_[True, owner[1:] != owner[:-1], True])
    runs = []
    for lo, hi in zip(bounds[:-1].tolist(), bounds[1:].tolist()):
        c = int(owner[lo])
        runs += _curve_runs(c, a[lo:hi], b[lo:hi], side[lo:hi], bool(closed[c]))
    return runs


def _curve_runs(c: int, a, b, side, closed: bool) -> list:
    """The runs of one curve's segments (in order) of one nonzero side."""
    if closed and np.all(side == side[0]) and side[0] != 0:
        pts = a if side[0] > 0 else a[::-1]
        return [(c, np.asarray(pts, np.int64), True)]
    k = len(side)
    start = 0
    if closed:  # begin after a change of side, so no run wraps around the loop's start
        change = np.flatnonzero(side != np.roll(side, 1))
        start = int(change[0]) if len(change) else 0
    idx = (np.arange(k) + start) % k
    s = side[idx]
    cut = np.flatnonzero(np.r_[True, s[1:] != s[:-1], True])
    out = []
    for lo, hi in zip(cut[:-1].tolist(), cut[1:].tolist()):
        if s[lo] == 0:
            continue
        pts = np.r_[a[idx[lo:hi]], b[idx[hi - 1]]]
        out.append((c, pts[::-1] if s[lo] < 0 else pts, False))
    return out


#: px: a short run all of whose points lie this close to one longer run is a copy of it
COPY = 0.5


def _without_copies(screen: np.ndarray, runs: list, gap: float) -> list:
    """``runs`` without the open runs of at most ``2 gap`` px lying within :data:`COPY` px
    of one longer run all along: the same outline found twice on a scan's fold, or a
    0.7 px fold-back of its zig-zag silhouette.  Left in, such a copy ends where the run
    ends or starts on its tail, takes the link the run's true continuation needs and cuts
    the outline there (bunny00's was 12 strokes); left out, its curve's stretch is a
    leftover like any other (and a near duplicate of the outline)."""
    from scipy.spatial import cKDTree  # imported when used: scipy.spatial costs 0.2 s
    if len(runs) < 2:
        return runs
    length = np.array([_length(screen, pts) for _, pts, _ in runs])
    samples = [_sampled(screen[pts], COPY / 2) for _, pts, _ in runs]
    owner = np.concatenate([np.full(len(p), k) for k, p in enumerate(samples)])
    tree = cKDTree(np.concatenate(samples))
    gone = set()
    for k in np.argsort(length, kind="stable").tolist():
        if runs[k][2] or length[k] > 2 * gap:
            continue
        cover = None
        for near in tree.query_ball_point(samples[k], COPY):
            o = {int(owner[j]) for j in near}
            o = {j for j in o if j not in gone and (length[j], j) > (length[k], k)}
            cover = o if cover is None else cover & o
            if not cover:
                break
        if cover:
            gone.add(k)
    return [r for k, r in enumerate(runs) if k not in gone]


#: a run's sample is beside another run when their directions are within this (deg): two
#: copies of one outline line run the same way (the background on one side); the two
#: sides of a gap narrower than the tolerance run opposite ways and are both kept
DOUBLED_ANGLE = 45.0
#: nearest samples looked at per sample by :func:`_beside` (its own curve's among them:
#: 2 tol / (tol / 4) + 1 at most, so room for two others)
DOUBLED_NEAREST = 24


def _without_doubled(screen: np.ndarray, runs: list, tol: float, min_run: float,
                     overlap: float) -> list:
    """``runs`` without the stretches of a run that lie beside a longer run, within
    ``tol`` px and running the same way, for at least ``min_run`` px: the outline found
    twice on one image line for a stretch (a scan's border and the silhouette on its rim
    beside it), each copy with background beside it.  Left in, the copies were two
    chains, and the medial axis between them cut both ribbons to nothing there (bare
    outline); cut out of the shorter run, its other pieces link to the longer run's ends
    like any run (what is cut is a leftover, a duplicate of the outline).  A segment
    counts as beside when every point of it (every ``tol / 4`` px) is."""
    if len(runs) < 2 or tol <= 0:
        return runs
    length = np.array([_length(screen, pts) for _, pts, _ in runs])
    rank = np.empty(len(runs), np.int64)
    rank[np.lexsort((np.arange(len(runs)), -length))] = np.arange(len(runs))
    segs = [_run_segments(pts, closed) for _, pts, closed in runs]
    a = np.concatenate([g[0] for g in segs])
    b = np.concatenate([g[1] for g in segs])
    owner = np.repeat(np.arange(len(runs)), [len(g[0]) for g in segs])
    d = screen[b] - screen[a]
    d = d / np.maximum(np.linalg.norm(d, axis=1, keepdims=True), 1e-300)
    same_way = np.cos(np.radians(DOUBLED_ANGLE))
    beside = _beside(screen, a, b, tol, lambda mine, theirs: (
        rank[owner[theirs]] < rank[owner[mine]][:, None]) &
        (np.einsum("kmj,kj->km", d[theirs], d[mine]) > same_way))
    if not beside.any():
        return runs
    stretch = _stretches(owner, beside)
    seg_len = np.linalg.norm(screen[b] - screen[a], axis=1)
    cut = beside & (np.bincount(stretch, weights=seg_len)[stretch] >= min_run)
    # a stretch at an end of an open run is an overlap at a junction: up to 2 ``overlap``
    # px, linking joins the two runs where they come nearest (:func:`_overlapping`,
    # :func:`_junction`) and it stays; a longer one keeps its ``overlap`` px next to the
    # rest of the run, for that link (cut, the two runs met end to end with a step across)
    closed_run = np.array([r[2] for r in runs])[owner]
    edge = np.r_[True, owner[1:] != owner[:-1]], np.r_[owner[1:] != owner[:-1], True]
    for st in np.unique(stretch[cut & ~closed_run & (edge[0] ^ edge[1])]).tolist():
        k = np.flatnonzero(stretch == st)
        at_head, at_tail = edge[0][k].any(), edge[1][k].any()
        if at_head == at_tail:  # the whole run, or neither end
            continue
        # px from each segment's nearer end to the stretch's inner end (the rest of the run)
        inner = np.cumsum(seg_len[k][::-1])[::-1] - seg_len[k] if at_head else \
            np.r_[0.0, np.cumsum(seg_len[k])[:-1]]
        cut[k[(inner < overlap) | (seg_len[k].sum() <= 2 * overlap)]] = False
    out = []
    first = np.r_[0, np.cumsum([len(g[0]) for g in segs])]
    for k, (c, pts, closed) in enumerate(runs):
        lo, hi = first[k], first[k + 1]
        if not cut[lo:hi].any():
            out.append((c, pts, closed))
            continue
        # what a cut leaves shorter than min_run is a leftover too: kept, a scrap of a
        # run links to whatever end lies near and can close a loop of scraps
        out += [(c, piece, False) for piece in
                _kept_pieces(a[lo:hi], b[lo:hi], ~cut[lo:hi], closed)
                if _length(screen, piece) >= min_run]
    return out


def _run_segments(pts: np.ndarray, closed: bool) -> tuple:
    """A run's segments in order, start and end point indices (a closed run's closing
    segment last)."""
    return (pts, np.roll(pts, -1)) if closed else (pts[:-1], pts[1:])


def _beside(screen: np.ndarray, a: np.ndarray, b: np.ndarray, tol: float, host) -> np.ndarray:
    """(S,) bool: every point of segment ``a -> b`` (every ``tol / 4`` px, ends included)
    lies within ``tol`` px of a point of another segment that ``host(mine, theirs)``
    accepts: ``mine`` (K,) the segment of each point, ``theirs`` (K, M) the segments of
    its nearest points; returns (K, M) bool.  Points that are not finite are beside
    nothing."""
    from scipy.spatial import cKDTree  # imported when used: scipy.spatial costs 0.2 s
    sid, p = _segment_points(screen, a, b, tol / 4)
    pid = np.flatnonzero(np.all(np.isfinite(p), axis=1))
    if len(pid) == 0:
        return np.zeros(len(a), bool)
    _, nb = cKDTree(p[pid]).query(p[pid], k=min(DOUBLED_NEAREST, len(pid)),
                                  distance_upper_bound=tol)
    nb = np.atleast_2d(nb.T).T
    theirs = sid[pid[np.minimum(nb, len(pid) - 1)]]
    near = np.zeros(len(p), bool)
    near[pid] = ((nb < len(pid)) & host(sid[pid], theirs)).any(axis=1)
    return np.bincount(sid, weights=~near, minlength=len(a)) == 0


def _stretches(owner: np.ndarray, flag: np.ndarray) -> np.ndarray:
    """(S,) stretch id of each segment: runs of consecutive segments of one owner with
    one ``flag``."""
    return np.cumsum(np.r_[True, (owner[1:] != owner[:-1]) | (flag[1:] != flag[:-1])]) - 1


def _sampled(p: np.ndarray, step: float) -> np.ndarray:
    """Points every ``step`` px (at most) along the polyline ``p`` (M, 2), its vertices
    included."""
    return np.r_[segment_samples(p[:-1], p[1:], step)[0], p[-1:]]


def _linked(curves: Curves, runs: list, gap: float) -> list:
    """Chains of runs: ``(run indices, closed)``.  Each open run's end continues into the
    nearest open run start within ``gap`` px (nearest pairs first; a run may close on
    itself when it is longer than three gaps)."""
    from scipy.spatial import cKDTree  # imported when used: scipy.spatial costs 0.2 s
    screen = curves.attrs["screen"]
    open_ = [i for i, r in enumerate(runs) if not r[2]]
    chains = [([i], True) for i, r in enumerate(runs) if r[2]]
    if not open_:
        return chains
    ends = np.array([screen[runs[i][1][-1]] for i in open_])
    starts = np.array([screen[runs[i][1][0]] for i in open_])
    length = np.array([_length(screen, runs[i][1]) for i in open_])
    pairs = cKDTree(starts).query_ball_point(ends, gap)
    cand = [(float(np.linalg.norm(ends[i] - starts[j])), i, j)
            for i, js in enumerate(pairs) for j in js if i != j or length[i] > 3 * gap]
    cand += _overlapping(screen, [runs[i][1] for i in open_], length, gap)
    nxt, prv = {}, {}
    # nearest first; at one distance (to 1/100 px: a shared vertex) the longer pair first,
    # so a run and its continuation are not kept apart by a short copy ending there too
    for _, _, i, j in sorted((round(d / SAME), -(length[i] + length[j]), i, j)
                             for d, i, j in cand):
        if i not in nxt and j not in prv:
            nxt[i], prv[j] = j, i
    seen = set()
    for k in range(len(open_)):  # paths, from their heads
        if k in prv:
            continue
        path = []
        while k is not None and k not in seen:
            seen.add(k)
            path.append(open_[k])
            k = nxt.get(k)
        chains.append((path, False))
    for k in range(len(open_)):  # what is left are cycles
        if k in seen:
            continue
        path = []
        while k not in seen:
            seen.add(k)
            path.append(open_[k])
            k = nxt[k]
        chains.append((path, True))
    return chains


#: px: a run's end this close to the first (or last) 2 gap px of another run overlaps it
#: (two silhouettes of a fold both bound the image for a few px, 1-3 px apart)
OVERLAP = 3.0


def _overlapping(screen, parts: list, length: np.ndarray, gap: float) -> list:
    """``(distance, i, j)`` link candidates where run i's end lies within :data:`OVERLAP`
    px of run j's first ``2 gap`` px, or j's start within it of i's last ``2 gap`` px: runs
    that overlap along the outline (one overshoots the junction), however far their end
    points are apart; the distance is the overlap's, so these link first."""
    from scipy.spatial import cKDTree  # imported when used: scipy.spatial costs 0.2 s
    heads, tails = [], []
    for pts in parts:
        p = screen[pts]
        arc = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(p, axis=0), axis=1))]
        heads.append(p[arc <= 2 * gap])
        tails.append(p[arc >= arc[-1] - 2 * gap])
    if not parts:
        return []
    owner_h = np.concatenate([np.full(len(h), k) for k, h in enumerate(heads)])
    owner_t = np.concatenate([np.full(len(t), k) for k, t in enumerate(tails)])
    th, tt = cKDTree(np.concatenate(heads)), cKDTree(np.concatenate(tails))
    out = []
    for i, pts in enumerate(parts):
        for tree, owner, q, forward in ((th, owner_h, screen[pts[-1]], True),
                                        (tt, owner_t, screen[pts[0]], False)):
            d, j = tree.query(q, k=16, distance_upper_bound=OVERLAP)
            for dd, jj in zip(np.atleast_1d(d), np.atleast_1d(j)):
                if not np.isfinite(dd):
                    break
                o = int(owner[jj])
                if o != i or length[i] > 3 * gap:
                    out.append((float(dd), i, o) if forward else (float(dd), o, i))
    return out


def _length(screen: np.ndarray, pts: np.ndarray) -> float:
    return float(np.linalg.norm(np.diff(screen[pts], axis=0), axis=1).sum())


def _assembled(curves: Curves, runs: list, chains: list, seg: dict, gap: float) -> Curves:
    """The outline chains, then every other curve (what is left of a candidate curve off
    its runs as open curves of its own), as one Curves with ``outline`` and ``kind``,
    ``nature``, ``closed`` of each chain."""
    screen = curves.attrs["screen"]
    idx, sizes, owner, closed, outline = [], [], [], [], []
    drawn = []  # each chain's points: the segments it draws (a run's end cut at a
    # junction is not drawn by it)
    for path, is_closed in chains:
        pts = _chain_points(screen, [runs[r][1] for r in path], is_closed, gap)
        drawn.append(np.r_[pts, pts[:1]] if is_closed else pts)
        pts = _without_spikes(screen, pts, is_closed)  # the spike is still its own
        idx.append(pts)
        sizes.append(len(pts))
        owner.append(runs[path[0]][0])
        closed.append(is_closed)
        outline.append(True)
    rest = _leftovers(curves, seg, _drawn_segments(curves.n_points, drawn, seg))
    for c, pts, is_closed in rest:
        idx.append(pts)
        sizes.append(len(pts))
        owner.append(c)
        closed.append(is_closed)
        outline.append(False)
    out = curves.gather(np.concatenate(idx).astype(np.int64), np.asarray(sizes),
                        np.asarray(owner, np.int64))
    out.curve_attrs["closed"] = np.asarray(closed, bool)
    out.curve_attrs["outline"] = np.asarray(outline, bool)
    _chain_kinds(curves, out, chains, runs)
    return out


def _drawn_segments(n: int, chains: list, seg: dict) -> np.ndarray:
    """(S,) bool: the segments ``seg`` (``a`` -> ``b``) some chain goes along, either way
    (``chains``: each chain's point indices in order, a closed one's first repeated at
    its end; each segment a key ``min * n + max`` of its two point indices, ``n``
    points)."""
    def keys(p, q):
        return np.minimum(p, q).astype(np.int64) * n + np.maximum(p, q)
    run_keys = [keys(pts[:-1], pts[1:]) for pts in chains]
    taken = np.concatenate(run_keys) if run_keys else np.zeros(0, np.int64)
    return np.isin(keys(seg["a"], seg["b"]), taken)


def _chain_points(screen, parts: list, closed: bool, gap: float) -> np.ndarray:
    """One chain's point indices: its runs in order, each junction cut where the two runs
    come nearest (:func:`_junction`), points closer than :data:`SAME` px to the one
    before left out, and a closed chain not repeating its first point."""
    parts = [np.asarray(p) for p in parts]
    k = len(parts)
    for i in range(k - 1 + int(closed and k > 1)):
        j = (i + 1) % k
        parts[i], parts[j] = _junction(screen, parts[i], parts[j], gap)
    pts = np.concatenate(parts)
    # points a hair apart are one (a T-junction found on both curves at a join, or put
    # in beside a vertex): kept, the segment between them has a direction of its own
    # and turns the ribbon's normal across the strip (a slit)
    step = np.linalg.norm(np.diff(screen[pts], axis=0), axis=1)
    pts = pts[np.r_[True, ~(step < SAME)]]
    if closed and len(pts) > 2 and _same(screen[pts[-1]], screen[pts[0]]):
        pts = pts[:-1]
    return pts


#: an outline chain's point where it turns back sharper than this (degrees), with a
#: segment on either side shorter than :data:`SPIKE_PX`, is a spike and goes
SPIKE_ANGLE = 30.0
SPIKE_PX = 1.0


def _without_spikes(screen, pts: np.ndarray, closed: bool) -> np.ndarray:
    """``pts`` (an outline chain's point indices) without its spikes: where the chain
    turns back sharper than :data:`SPIKE_ANGLE` at a segment shorter than
    :data:`SPIKE_PX` (two runs joined where one folds back 0.5 px over the other), or
    goes there and back along one segment, whatever its length.  A sub-pixel spike is
    invisible in a line but turns a ribbon's normal across the strip (a slit); there and
    back draws the segment twice.  The chain's ends stay."""
    cos_max = np.cos(np.radians(SPIKE_ANGLE))
    for _ in range(8):
        n = len(pts)
        if n < 4:
            return pts
        at = np.arange(n)
        prv, nxt = (at - 1) % n, (at + 1) % n
        p = screen[pts]
        short = np.minimum(np.linalg.norm(p[prv] - p, axis=1),
                           np.linalg.norm(p[nxt] - p, axis=1)) < SPIKE_PX
        cos = interior_cosines(p, at, prv, nxt)
        back = np.linalg.norm(p[prv] - p[nxt], axis=1) < SAME  # there and back, any length
        spike = (short & (np.nan_to_num(cos, nan=-1.0) > cos_max)) | back
        if not closed:
            spike[[0, n - 1]] = False
        spike &= ~np.r_[spike[-1] if closed else False, spike[:-1]]  # not two in a row
        if not spike.any():
            return pts
        pts = pts[~spike]
    return pts


#: px: consecutive points of an outline chain closer than this are one (a T-junction
#: found on both curves lands a few 1/10000 px apart)
SAME = 0.01


def _same(a, b) -> bool:
    return bool(np.linalg.norm(np.asarray(a) - np.asarray(b)) < SAME)


def _junction(screen, first: np.ndarray, second: np.ndarray, gap: float) -> tuple:
    """``first`` ending and ``second`` starting where the two come nearest within
    ``2 gap`` px of their junction: a run that overshoots a T-junction, or starts back
    from it, would otherwise fold the chain back on itself there."""
    end, start = screen[first[-1]], screen[second[0]]
    tail = np.flatnonzero(np.linalg.norm(screen[first] - end, axis=1) <= 2 * gap)
    head = np.flatnonzero(np.linalg.norm(screen[second] - start, axis=1) <= 2 * gap)
    tail = tail[tail >= 1] if len(first) > 2 else tail[tail == len(first) - 1]
    head = head[head <= len(second) - 2] if len(second) > 2 else head[head == 0]
    if len(tail) == 0 or len(head) == 0:
        return first, second
    d = np.linalg.norm(screen[first[tail]][:, None] - screen[second[head]][None], axis=2)
    i, j = np.unravel_index(np.argmin(d), d.shape)
    return first[:tail[i] + 1], second[head[j]:]


def _leftovers(curves: Curves, seg: dict, used: np.ndarray) -> list:
    """``(curve, points, closed)`` of every curve off the outline: non-candidate curves
    whole, and each stretch of a candidate curve's segments that no run took."""
    cid = curves.curve_of_point()
    closed = curves.curve_attrs.get("closed", np.zeros(curves.n_curves, bool))
    touched = np.zeros(curves.n_curves, bool)
    touched[cid[seg["a"]]] = True
    any_used = np.zeros(curves.n_curves, bool)
    any_used[cid[seg["a"][used]]] = True
    out = []
    off = curves.offsets.tolist()
    # each curve's segments in order along it (a closed curve's closing one last)
    sa = seg["a"]
    order_all = np.lexsort((sa >= seg["b"], sa, cid[sa]))
    seg_bounds = np.searchsorted(cid[sa[order_all]], np.arange(curves.n_curves + 1))
    for c in range(curves.n_curves):
        if not touched[c] or not any_used[c]:
            out.append((c, np.arange(off[c], off[c + 1]), bool(closed[c])))
            continue
        order = order_all[seg_bounds[c]:seg_bounds[c + 1]]
        free = ~used[order]
        if closed[c] and free.all():
            out.append((c, np.arange(off[c], off[c + 1]), True))
            continue
        k = len(order)
        start = int(np.flatnonzero(~free)[0]) + 1 if closed[c] else 0
        ring = (np.arange(k) + start) % k if closed[c] else np.arange(k)
        f = free[ring]
        cut = np.flatnonzero(np.r_[True, f[1:] != f[:-1], True])
        for lo, hi in zip(cut[:-1].tolist(), cut[1:].tolist()):
            if f[lo]:
                s = order[ring[lo:hi]]
                out.append((c, np.r_[seg["a"][s], seg["b"][s[-1]]], False))
    return out


def _chain_kinds(curves: Curves, out: Curves, chains: list, runs: list) -> None:
    """A chain's ``nature``: every kind of its runs' curves; its ``kind``: the kind most
    of its points have; its inner points are no curve ends (``node`` -1)."""
    nature = curves.curve_attrs.get("nature")
    pk = out.attrs["point_kind"]
    for k, (path, _) in enumerate(chains):
        if nature is not None:
            out.curve_attrs["nature"][k] = np.bitwise_or.reduce(
                nature[[runs[r][0] for r in path]])
        kinds = pk[out.offsets[k]:out.offsets[k + 1]]  # chain k's points
        out.curve_attrs["kind"][k] = np.bincount(kinds.astype(np.int64)).argmax()
    if "node" in out.attrs and chains:
        node = out.attrs["node"]
        for k, (_, is_closed) in enumerate(chains):
            a, b = out.offsets[k], out.offsets[k + 1]
            inner = slice(a, b) if is_closed else slice(a + 1, b - 1)
            node[inner] = -1


#: px: a segment of another curve this close to the outline all along lies on it
ON_OUTLINE = 0.05


def without_duplicates(curves: Curves, tol: float, min_run: float) -> Curves:
    """``curves`` without the stretches of other curves that run along an outline chain
    within ``tol`` px for at least ``min_run`` px (a crease on the outline's edge, a
    second silhouette beside it: the outline draws them already), and the curves that lie
    within ``tol`` px of it from end to end, and any segment lying on it (within
    :data:`ON_OUTLINE` px: what is left of a curve cut at a T-junction where the outline
    runs on along it), whatever its run's length.  A segment counts as along the outline when
    every point of it (sampled every 0.5 px) is that near, so a curve that only crosses
    the outline, ends on it, or joins two of its points across the inside keeps every
    segment."""
    from scipy.spatial import cKDTree  # imported when used: scipy.spatial costs 0.2 s
    outline = curves.curve_attrs.get("outline")
    if outline is None or not outline.any() or outline.all():
        return curves
    s = curves.attrs["screen"]
    a, b, owner = _other_segments(curves, ~outline)
    tree = cKDTree(_dense(curves, outline))
    dup = _near_segments(s, a, b, tree, tol)
    if not dup.any():
        return curves
    seg = np.linalg.norm(s[b] - s[a], axis=1)
    run = _stretches(owner, dup)
    run_len = np.bincount(run, weights=seg)
    run_n = np.bincount(run)
    per_curve = np.bincount(owner, minlength=curves.n_curves)
    # a stretch lying on the outline itself (a T-junction's leftover) goes at any length
    on = np.zeros(len(a), bool)
    on[dup] = _near_segments(s, a[dup], b[dup], tree, ON_OUTLINE)
    drop = dup & ((run_len[run] >= min_run) | (run_n[run] == per_curve[owner]) | on)
    return _without_segments(curves, a, b, owner, drop)


def without_inner_doubles(curves: Curves, tol: float, min_run: float) -> Curves:
    """``curves`` without the stretches of curves off the outline that run beside a longer
    curve of their kind within ``tol`` px for at least ``min_run`` px (either way: off the
    outline a curve has no side yet): two silhouettes of one fold a pixel apart, drawn as
    one line anyway, whose ribbons the medial axis between them cut to a bare line and a
    wedge (bunny00's paw).  The longer curve keeps the stretch.  Curves of two kinds are
    both kept (a crease beside a silhouette: letting the longer take the stretch split
    knot2's inner ribbons where a crease ran beside them, and letting the silhouette take
    it changed the demo turntable's shapes from frame to frame).  A segment counts as
    beside when every point of it (every ``tol / 4`` px) is."""
    outline = curves.curve_attrs.get("outline", np.zeros(curves.n_curves, bool))
    inner = ~outline
    if inner.sum() < 2 or tol <= 0:
        return curves
    s = curves.attrs["screen"]
    length = curves.screen_lengths()
    rank = np.full(curves.n_curves, curves.n_curves, np.int64)
    which = np.flatnonzero(inner)
    rank[which[np.lexsort((which, -length[which]))]] = np.arange(len(which))
    a, b, owner = _other_segments(curves, inner)
    if len(a) == 0:
        return curves
    kind = curves.curve_attrs.get("kind", np.zeros(curves.n_curves, np.int8))
    beside = _beside(s, a, b, tol, lambda mine, theirs: (
        rank[owner[theirs]] < rank[owner[mine]][:, None]) &
        (kind[owner[theirs]] == kind[owner[mine]][:, None]))
    if not beside.any():
        return curves
    run = _stretches(owner, beside)
    seg = np.linalg.norm(s[b] - s[a], axis=1)
    drop = beside & (np.bincount(run, weights=seg)[run] >= min_run)
    return _without_segments(curves, a, b, owner, drop)


def _without_segments(curves: Curves, a, b, owner, drop) -> Curves:
    """``curves`` without the segments ``a -> b`` of curve ``owner`` (S,) where ``drop``
    (S,): each curve that loses some is cut into the runs of its other segments (open);
    the others are kept whole.  ``a, b, owner`` list every segment of each curve they
    name, in order (:func:`_other_segments`)."""
    if not drop.any():
        return curves
    closed = curves.curve_attrs["closed"]
    per_curve = np.bincount(owner, minlength=curves.n_curves)
    idx, sizes, own, shut = [], [], [], []
    first = np.r_[0, np.cumsum(per_curve)[:-1]]
    dropped = np.bincount(owner[drop], minlength=curves.n_curves)
    for c in range(curves.n_curves):
        if not dropped[c]:  # untouched, outline chains included
            idx.append(np.arange(curves.offsets[c], curves.offsets[c + 1]))
            sizes.append(len(idx[-1]))
            own.append(c)
            shut.append(bool(closed[c]))
            continue
        k = slice(first[c], first[c] + per_curve[c])
        for pts in _kept_pieces(a[k], b[k], ~drop[k], bool(closed[c])):
            idx.append(pts)
            sizes.append(len(pts))
            own.append(c)
            shut.append(False)
    sizes = np.asarray(sizes, np.int64)
    out = curves.gather(np.concatenate(idx).astype(np.int64) if idx else
                        np.zeros(0, np.int64), sizes, np.asarray(own, np.int64))
    out.curve_attrs["closed"] = np.asarray(shut, bool)
    return out


def _other_segments(curves: Curves, which: np.ndarray):
    """Every segment of the ``which`` (C,) curves, in order along each curve (a closed
    curve's closing segment last): start and end point indices and the curve (S,)."""
    cid = curves.curve_of_point()
    n = curves.n_points
    inner = np.flatnonzero((cid[:-1] == cid[1:]) & which[cid[:-1]]) if n else \
        np.zeros(0, np.int64)
    closed = curves.curve_attrs["closed"]
    loops = np.flatnonzero(closed & which & (curves.sizes() >= 3))
    a = np.r_[inner, curves.offsets[loops + 1] - 1].astype(np.int64)
    b = np.r_[inner + 1, curves.offsets[loops]].astype(np.int64)
    owner = cid[a]
    order = np.lexsort((a >= b, a))  # by curve and position; a closing segment last
    return a[order], b[order], owner[order]


def _near_segments(s: np.ndarray, a: np.ndarray, b: np.ndarray, tree, tol: float,
                   step: float = 0.5) -> np.ndarray:
    """(S,) bool: every point of segment ``a -> b`` (sampled every ``step`` px, ends
    included) lies within ``tol`` px of ``tree``'s points."""
    if len(a) == 0:
        return np.zeros(0, bool)
    sid, p = _segment_points(s, a, b, step)
    far = ~(tree.query(p, distance_upper_bound=tol)[0] <= tol)
    return np.bincount(sid, weights=far, minlength=len(a)) == 0


def _segment_points(s: np.ndarray, a: np.ndarray, b: np.ndarray, step: float = 0.5):
    """Points every ``step`` px (at most) along each segment ``a -> b`` of screen points
    ``s``, both ends included: ``(sid, p)``, the segment (K,) and the point (K, 2)."""
    d = s[b] - s[a]
    n = np.maximum(np.ceil(np.nan_to_num(np.linalg.norm(d, axis=1), nan=0.0) / step),
                   1).astype(np.int64)
    sid = np.repeat(np.arange(len(a)), n + 1)
    t = np.arange(len(sid)) - np.repeat(np.r_[0, np.cumsum(n + 1)[:-1]], n + 1)
    return sid, s[a][sid] + (t / n[sid])[:, None] * d[sid]


def _kept_pieces(a: np.ndarray, b: np.ndarray, keep: np.ndarray, closed: bool) -> list:
    """Point index arrays of the runs of kept segments ``a -> b`` of one curve (in order;
    a closed curve's runs are read from just after a left-out segment, so none is cut
    at the curve's start)."""
    k = len(a)
    start = int(np.flatnonzero(~keep)[0]) + 1 if closed else 0
    ring = (np.arange(k) + start) % k
    f = keep[ring]
    cut = np.flatnonzero(np.r_[True, f[1:] != f[:-1], True])
    out = []
    for lo, hi in zip(cut[:-1].tolist(), cut[1:].tolist()):
        if f[lo]:
            seg = ring[lo:hi]
            out.append(np.r_[a[seg], b[seg[-1]]])
    return out


def _dense(curves: Curves, which: np.ndarray, step: float = 0.5) -> np.ndarray:
    """Points every ``step`` px along the ``which`` (C,) curves' screen polylines."""
    s = curves.attrs["screen"]
    out = []
    for c in np.flatnonzero(which).tolist():
        p = s[curves.offsets[c]:curves.offsets[c + 1]]
        if curves.curve_attrs["closed"][c]:
            p = np.r_[p, p[:1]]
        out.append(_sampled(p, step))
    return np.concatenate(out)


def without_doubles(curves: Curves, tol: float) -> Curves:
    """``curves`` without the outline chains that double a longer outline chain: every
    point within ``tol`` px of it (two silhouettes on one image line, each an outline run,
    or a fold's loop of a few px hugging the outline: the shorter one's ribbon would lie
    on the longer one's and the medial axis between them would cut both to nothing)."""
    from scipy.spatial import cKDTree  # imported when used: scipy.spatial costs 0.2 s
    outline = curves.curve_attrs.get("outline")
    if outline is None or outline.sum() < 2:
        return curves
    s = curves.attrs["screen"]
    length = curves.screen_lengths()
    chains = np.flatnonzero(outline)
    dense = [_dense(curves, np.arange(curves.n_curves) == c) for c in chains.tolist()]
    owner = np.concatenate([np.full(len(d), c) for d, c in zip(dense, chains.tolist())])
    tree = cKDTree(np.concatenate(dense))
    drop = np.zeros(curves.n_curves, bool)
    closed = curves.curve_attrs["closed"]
    m = curves.n_curves
    for c in chains.tolist():
        near = tree.query_ball_point(s[curves.offsets[c]:curves.offsets[c + 1]], tol)
        counts = np.fromiter(map(len, near), np.int64, len(near))
        if len(near) == 0 or not counts.all():
            continue
        o = owner[np.fromiter(itertools.chain.from_iterable(near), np.int64, counts.sum())]
        point = np.repeat(np.arange(len(near)), counts)
        # the longer chains (not dropped) within tol of a point; one near every point hosts c
        ok = (o != c) & (length[o] > length[c]) & ~drop[o]
        pairs = np.unique(point[ok] * m + o[ok])
        drop[c] = bool((np.bincount(pairs % m, minlength=m) == len(near)).any())
    if not drop.any():
        return curves
    keep = np.flatnonzero(~drop)
    idx = np.flatnonzero(~drop[curves.curve_of_point()])
    out = curves.gather(idx, curves.sizes()[keep], keep)
    out.curve_attrs["closed"] = closed[keep]
    return out
