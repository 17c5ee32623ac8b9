"""Trimming (stage 6): ``medial_axis``, width edges cut where they meet the medial axis of
their connected group of curves (ribbons paper §3.3, Fig. 7, Table 1).

Per connected group (curves sharing an end, ending on one another or crossing; and, with
``depth``, curves coming close at about the same camera depth: the paper leaves those to
its depth threshold, which trims both at the other curve and so covers the gap between
them twice), the curves are sampled every ``spacing`` px (0.1 px, Table 1) and the
Voronoi diagram of the samples is built (the dual of Qhull's Delaunay triangulation
through scipy: the diagram ``scipy.spatial.Voronoi`` gives, in less time).  The fine
grid is needed only where the medial axis comes close to the curves: a sample whose
nearest other curve (or far part of its own) is ``d`` px away keeps every ``k``-th grid
point, ``k`` the largest power of two with ``k spacing <= grade d`` (at most
``coarse`` px apart), and corners (:data:`CORNER`) have the fine grid round them.
Away from those the Voronoi edges near the medial axis, at ``r`` px from the curves,
move by about ``spacing^2 / r`` only: on elephant 2.6x fewer points for Qhull (the
trimming's main cost), the same widths to within 0.05 px at all but 0.5 % of the points
(curve ends where the junction cut is a near tie).  As Amenta et
al., Voronoi edges crossing a curve are dropped.  Scale-axis filtering (Table 1's 1 px
curve sampling): an edge between two samples less than ``prune`` px apart along one
curve lies within the Voronoi cell of one 1 px sample -- a branch of a wiggle smaller
than that -- and is dropped too.  What remains is the medial axis.  Each point's width
edge, on each side, ends at its first crossing with the medial axis, except where the
two are nearly parallel (``parallel`` deg: the crossing is ill-posed there).

Where the sampled diagram cannot see: at a junction the axis starts at the shared point,
inside the pruned cells, so an end whose width edge points past the bisector with another
curve there is cut to 0 (two ends that merely continue each other are drawn with one
mitred normal instead, :func:`~stylekit.geometry.segments.mitred_pairs`, and take their
arms' limit); a stretch doubling an earlier curve has no axis between the copies, so the
later copy gets no width there; at a concave corner the axis's own branch runs along the
corner point's width edge, so that edge is not cut by it (:func:`_own_branch`) and ends on
the next branch; a lone point left sticking out past both neighbours (a bisector normal
that slipped along the axis) is clipped to its neighbours.
"""
from __future__ import annotations

import numpy as np

from stylekit import hookimpl
from stylekit.model.curves import Curves
from stylekit.registry import Algorithm, Param

from stylekit.plugins.trimming import OBSTACLES_PARAM, SIDES, on_obstacles, with_limits
from stylekit.geometry.polyline import arc_lengths
from stylekit.geometry.segments import (JOIN, groups, mitred_pairs, nearest_hit, ray_hits,
                                        remove_peaks, segment_tree, segments)


#: px: the samples' jitter (see _ridges)
JITTER = 1e-4
#: px: an inner point this close to an earlier curve doubles it (see _duplicates)
DUPLICATE = 0.25
#: deg: a curve turning this much at a point has the fine sample grid round it
CORNER = 10.0


def medial_axis(ctx, curves: Curves, spacing: float, prune: float, parallel: float,
                touch: float, depth: float, coarse: float = 0.8, grade: float = 0.25,
                obstacles: str = "drawn") -> Curves:
    """``ribbon_outside`` / ``ribbon_inside`` (N,) px, narrowed to the medial axis of
    the ``obstacles`` curves (:data:`~stylekit.plugins.trimming.OBSTACLES`: ``drawn``,
    the curves some layer draws, or ``all``); the parameters as :func:`_medial_axis`."""
    return on_obstacles(ctx, curves, obstacles, lambda c: _medial_axis(
        ctx, c, spacing, prune, parallel, touch, depth, coarse, grade))


def _medial_axis(ctx, curves: Curves, spacing: float, prune: float, parallel: float,
                 touch: float, depth: float, coarse: float = 0.8,
                 grade: float = 0.25) -> Curves:
    """``ribbon_outside`` / ``ribbon_inside`` (N,) px, narrowed to the medial axis of
    all of ``curves``.

    :param depth: fraction of the bounding-sphere radius: unconnected curves closer than
        twice the reach on screen and at camera depths this close share one medial axis.
    :param coarse: px, the widest sample spacing (away from other curves); at most
        ``spacing`` for a uniform grid.
    :param grade: samples are at most this fraction of their distance to the nearest
        other curve apart (and at least ``spacing``).
    """
    out, reach = with_limits(ctx, curves)
    if curves.n_points == 0:
        return out
    screen = curves.attrs["screen"]
    alike = depth * float(ctx.scene.bounding_sphere()[1]) if depth > 0 else None
    group = groups(curves, touch, 2 * reach, alike)
    widest = _widest(spacing, coarse, prune)
    sample_xy, sample_curve, sample_s, length = _samples(curves, spacing, widest, grade,
                                                         prune)
    closed = curves.curve_attrs.get("closed", np.zeros(curves.n_curves, bool))
    a, b, rg, gap, gen = _ridges(sample_xy, sample_curve, sample_s, length, closed, group,
                                 prune, reach)
    # a ridge crossing a curve passes within half a spacing of a sample there, so its
    # two samples are at most the widest spacing apart: only those need the crossing test
    near = gap <= widest * (1 + 1e-6) + 4 * JITTER
    kept = np.flatnonzero(near)[_uncrossed(curves, group, a[near], b[near], rg[near])]
    sel = np.r_[np.flatnonzero(~near), kept]
    a, b, rg, gen = a[sel], b[sel], rg[sel], gen[sel]
    own = _own_branch(curves, closed, length, sample_curve[gen], sample_s[gen], reach)
    pg = group[curves.curve_of_point()]
    normal = curves.attrs["normal"]
    parallel_cos = float(np.cos(np.radians(parallel)))
    tree = segment_tree(a, b) if len(a) else None
    dup = _duplicates(curves, DUPLICATE)
    ma, mb = mitred_pairs(curves, touch)
    cut = _junction_ends(curves, touch, parallel, (ma, mb))
    for name, sign in SIDES:
        ray, seg, t, _ = ray_hits(screen, sign * normal, reach, a, b, parallel_cos, tree)
        # a group's medial axis trims that group only, and a point's width edge is not
        # cut by the bisector of its own two segments (see _own_branch)
        same = (pg[ray] == rg[seg]) & ~own(ray, seg)
        hit = nearest_hit(curves.n_points, ray[same], t[same], reach)
        hit[cut[sign]] = 0.0
        hit[dup] = 0.0
        # a mitred end is drawn along the bisector, which is the medial axis there: it
        # takes the narrower of its two arms' next points instead
        arm = np.minimum(hit[_inward(curves, ma)], hit[_inward(curves, mb)])
        hit[ma] = hit[mb] = arm
        limit = np.minimum(out.attrs[name], hit)
        out.attrs[name] = remove_peaks(limit, curves.offsets)
    return out


def _own_branch(curves: Curves, closed: np.ndarray, length: np.ndarray,
                gen_curve: np.ndarray, gen_s: np.ndarray, reach: float):
    """A test ``own(point, ridge)`` (arrays of indices -> bool): the ridge lies on the
    bisector of the two straight runs that meet at the point, its two samples
    (``gen_curve``, ``gen_s``: (R, 2) curve and arc length px) one on each run.

    At a concave corner the medial axis starts at the corner point and runs along its
    width edge (the bisector normal), so the sampled axis, zig-zagging about the exact
    bisector, crossed that edge a pixel or two out: a short chamfer's two points got
    1.6 px of the 4.5 px free before the next branch (a white wedge at the cow's
    front-leg crotch), and a scan border's teeth pinched the strip to nothing at every
    concave tooth.  The true branch meets the width edge at the point only; the edge
    ends on the next branch instead.  A run goes on along the curve while its segments
    stay within :data:`CORNER` of the one at the point, up to ``reach`` px."""
    screen = curves.attrs["screen"]
    off = curves.offsets
    cid = curves.curve_of_point()
    first = off[:-1][cid]
    size = np.diff(off)[cid]
    pos = np.arange(curves.n_points) - first
    wrap = closed[cid]

    def at(k):  # the point k steps along the curve from each point (-1: past an end)
        q = pos + k
        q = np.where(wrap, q % np.maximum(size, 1), q)
        return np.where((q >= 0) & (q < size), first + q, -1)
    nxt = at(1)
    seg = np.where((nxt >= 0)[:, None], screen[np.maximum(nxt, 0)] - screen, np.nan)
    seg_len = np.linalg.norm(seg, axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        seg_dir = seg / seg_len[:, None]
    s_pt = arc_lengths(screen, off)  # px along each point's curve
    cos_max = float(np.cos(np.radians(CORNER)))
    runs = []
    for sign in (-1, 1):  # the run before each point, then after
        k0 = -1 if sign < 0 else 0  # the segment next to the point: from point at(k0)
        ref = at(k0)
        ok = ref >= 0
        d_ref = seg_dir[np.maximum(ref, 0)]
        total = np.where(ok, np.nan_to_num(seg_len[np.maximum(ref, 0)]), 0.0)
        k = k0 + sign
        while ok.any() and abs(k) <= curves.n_points:
            q = at(k)
            live = ok & (q >= 0) & (total < reach) & (q != np.arange(curves.n_points))
            qq = np.maximum(q, 0)
            with np.errstate(invalid="ignore"):
                live &= np.einsum("ij,ij->i", seg_dir[qq], d_ref) >= cos_max
            total = np.where(live, total + np.nan_to_num(seg_len[qq]), total)
            ok = live
            k += sign
        runs.append(total)
    back, fwd = runs

    def own(ray, seg_idx):
        c = cid[ray]
        d = gen_s[seg_idx] - s_pt[ray][:, None]
        L = length[c][:, None]
        d = np.where(closed[c][:, None], (d + L / 2) % np.maximum(L, 1e-300) - L / 2, d)
        eps = 1e-9
        lo, hi = d.min(axis=1), d.max(axis=1)
        return (np.all(gen_curve[seg_idx] == c[:, None], axis=1) & (lo <= eps)
                & (hi >= -eps) & (lo >= -back[ray] - eps) & (hi <= fwd[ray] + eps))
    return own


def _junction_ends(curves: Curves, touch: float, parallel: float, mitred) -> dict:
    """Curve ends whose width edge on each side starts on the medial axis: at a
    junction the axis starts at the shared point itself (the bisector of the two curves),
    where the sampled diagram is pruned away.  An end is cut to 0 when another curve
    leaves the junction on that side at less than 180 deg (less ``2 parallel``) from
    its own: its width edge points past the bisector.  A curve passing through the end
    (a T-junction) leaves it both ways.  Two ends continuing each other (``mitred``,
    :func:`~stylekit.geometry.segments.mitred_pairs`) are not cut.

    :returns: {sign: (K,) point indices} for the signs of :data:`SIDES`."""
    from scipy.spatial import cKDTree

    screen = curves.attrs["screen"]
    off = curves.offsets
    closed = curves.curve_attrs.get("closed", np.zeros(curves.n_curves, bool))
    c = np.flatnonzero(~closed & (curves.sizes() >= 2))
    ends = np.r_[off[:-1][c], off[1:][c] - 1]
    inner = np.r_[off[:-1][c] + 1, off[1:][c] - 2]
    owner = np.r_[c, c]
    ok = np.all(np.isfinite(screen[ends]), axis=1) & np.all(np.isfinite(screen[inner]), 1)
    ends, inner, owner = ends[ok], inner[ok], owner[ok]
    none = {sign: np.zeros(0, np.int64) for _, sign in SIDES}
    if len(ends) == 0:
        return none
    u_own = _unit(screen[inner] - screen[ends])
    # other directions leaving each end: other curves' ends there, and segments through it
    i, j = cKDTree(screen[ends]).query_pairs(touch, output_type="ndarray").T \
        if len(ends) > 1 else (np.zeros(0, np.int64), np.zeros(0, np.int64))
    e_idx = np.r_[i, j]
    u_other = np.r_[u_own[j], u_own[i]]
    from stylekit.geometry.segments import closest_segments, segments
    sa, sb, sc = segments(curves)
    _, seg, dist = closest_segments(screen[ends], screen[sa], screen[sb], touch, owner, sc)
    t_end = np.flatnonzero(seg >= 0)
    # at another curve's end it is a junction of ends (above), not a T
    oc = sc[seg[t_end]]
    first, last = screen[off[:-1][oc]], screen[off[1:][oc] - 1]
    pe = screen[ends[t_end]]
    t_end = t_end[np.minimum(np.linalg.norm(pe - first, axis=1),
                             np.linalg.norm(pe - last, axis=1)) > touch]
    if len(t_end):
        d = _unit(screen[sb[seg[t_end]]] - screen[sa[seg[t_end]]])
        e_idx = np.r_[e_idx, t_end, t_end]
        u_other = np.r_[u_other, d, -d]
    if len(e_idx) == 0:
        return none
    out = {}
    for _, sign in SIDES:
        n = sign * curves.attrs["normal"][ends[e_idx]]
        ua = u_own[e_idx]
        # the angle from the own direction to the other one, turning towards the edge
        alpha = np.degrees(np.arctan2(np.einsum("ij,ij->i", u_other, n),
                                      np.einsum("ij,ij->i", u_other, ua)))
        cut = (alpha > 0) & (alpha < 180.0 - 2 * parallel) & np.all(np.isfinite(n), axis=1)
        # two ends continuing each other share a mitred normal when drawn: not cut
        out[sign] = np.setdiff1d(np.unique(ends[e_idx[cut]]), np.r_[mitred[0], mitred[1]])
    return out


def _duplicates(curves: Curves, eps: float) -> np.ndarray:
    """(K,) points doubling an earlier curve (within ``eps`` px of it): stretches that
    clean-up left doubled.  Coincident curves have no medial axis between them, so the
    later copy gets no width there and the earlier one draws the ribbon.  Curve ends
    count only when the whole curve is a copy (an end on another curve is a junction)."""
    screen = curves.attrs["screen"]
    cid = curves.curve_of_point()
    n = curves.n_points
    inner = np.ones(n, bool)
    inner[curves.offsets[:-1]] = False
    inner[curves.offsets[1:] - 1] = False
    idx = np.flatnonzero(np.all(np.isfinite(screen), axis=1))
    sa, sb, sc = segments(curves)
    fin = np.all(np.isfinite(screen[sa]), axis=1) & np.all(np.isfinite(screen[sb]), axis=1)
    sa, sb, sc = sa[fin], sb[fin], sc[fin]
    on = np.zeros(n, bool)
    if len(sa) and len(idx):
        import shapely
        tree = shapely.STRtree(shapely.linestrings(np.stack([screen[sa], screen[sb]], 1)))
        i, j = tree.query(shapely.points(screen[idx]), predicate="dwithin", distance=eps)
        earlier = sc[j] < cid[idx[i]]  # the first copy keeps its ribbon
        on[idx[i[earlier]]] = True
    whole = np.bincount(cid, weights=~on, minlength=curves.n_curves) == 0
    return np.flatnonzero(on & (inner | whole[cid]))


def _inward(curves: Curves, ends: np.ndarray) -> np.ndarray:
    """The point next to each curve end, along its curve."""
    first = np.isin(ends, curves.offsets[:-1])
    return np.where(first, ends + 1, ends - 1)


def _unit(v):
    return v / np.maximum(np.linalg.norm(v, axis=1, keepdims=True), 1e-300)


def _cross(a, b):
    return a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]


def _widest(spacing: float, coarse: float, prune: float) -> float:
    """px: the widest sample spacing, ``spacing`` times the largest power of two within
    ``coarse``, and below ``prune`` (neighbouring samples must stay closer than the
    scale-axis filter, or their Voronoi edge would count as medial axis)."""
    k = 1
    while 2 * k * spacing <= coarse * (1 + 1e-9) and (prune <= 0 or 2 * k * spacing < prune):
        k *= 2
    return k * spacing


def _samples(curves: Curves, spacing: float, widest: float = 0.0, grade: float = 1.0,
             prune: float = 0.0):
    """Samples along every curve with finite screen points (a closed curve's closing
    segment too), on a grid of ``spacing`` px along each curve (``m`` equal steps of at
    most ``spacing``).  With ``widest`` > ``spacing``, a grid point is kept only if its
    index is a multiple of ``k``, the largest power of two with ``k spacing`` within
    ``grade`` times its :func:`_feature_size` and ``widest`` (curve ends always kept).

    :returns: (M, 2) px, (M,) curve, (M,) arc length px, and (C,) curve lengths px (the
        closing segment included).
    """
    screen = curves.attrs["screen"]
    off = curves.offsets
    C = curves.n_curves
    closed = curves.curve_attrs.get("closed", np.zeros(C, bool))
    cid = curves.curve_of_point()
    finite = np.all(np.isfinite(screen), axis=1)
    good = (np.bincount(cid, weights=~finite, minlength=C) == 0) & (curves.sizes() >= 2)
    cs = np.flatnonzero(good)
    length = np.zeros(C)
    if len(cs) == 0:
        return np.zeros((0, 2)), np.zeros(0, np.int64), np.zeros(0), length
    # each good curve's points, a closed one's first point again at its end
    first, last = off[:-1][cs], off[1:][cs] - 1
    again = closed[cs] & np.any(screen[first] != screen[last], axis=1)
    n_pts = last - first + 1 + again
    pc = np.repeat(np.arange(len(cs)), n_pts)
    p_start = np.r_[0, np.cumsum(n_pts)[:-1]]
    pi = first[pc] + np.arange(len(pc)) - p_start[pc]
    p = screen[np.where(pi > last[pc], first[pc], pi)]
    d = np.linalg.norm(np.diff(p, axis=0), axis=1)
    d[p_start[1:] - 1] = 0.0  # no segment from one curve to the next
    cum = np.r_[0.0, np.cumsum(d)]
    s = cum - cum[p_start][pc]
    L = s[p_start + n_pts - 1]
    length[cs] = L
    # the grid: linspace(0, L, m + 1), a closed curve's closing point left out
    m = np.maximum(np.ceil(L / spacing).astype(np.int64), 1)
    n_s = m + 1 - closed[cs]
    sc = np.repeat(np.arange(len(cs)), n_s)
    j = np.arange(len(sc)) - np.r_[0, np.cumsum(n_s)[:-1]][sc]
    step = L / m
    at = np.where(j == m[sc], L[sc], j * step[sc])
    # one increasing abscissa over all curves (each one past the previous) to
    # interpolate them all at once
    shift = np.r_[0.0, np.cumsum(L + 1.0)[:-1]]
    xs, q = s + shift[pc], at + shift[sc]
    xy = np.stack([np.interp(q, xs, p[:, 0]), np.interp(q, xs, p[:, 1])], axis=1)
    k_max = int(round(widest / spacing)) if widest > spacing else 1
    if k_max > 1:
        # corners: a concave one's width edge runs along the medial axis (the bisector),
        # which only the fine grid places exactly enough for ``parallel`` to see it
        din, dout = p[1:-1] - p[:-2], p[2:] - p[1:-1]
        turn = np.degrees(np.abs(np.arctan2(_cross(din, dout),
                                            np.einsum("ij,ij->i", din, dout))))
        v = np.flatnonzero(turn >= CORNER) + 1  # a point of p, inside its curve
        v = v[(pc[v] == pc[v - 1]) & (pc[v] == pc[v + 1])]
        on_grid = np.r_[0, np.cumsum(n_s)[:-1]][pc[v]] + \
            np.minimum(np.round(s[v] / step[pc[v]]).astype(np.int64), n_s[pc[v]] - 1)
        lfs = _feature_size(xy, sc, j, at, n_s, L, closed[cs], k_max,
                            k_max * spacing / grade, prune, on_grid)
        k = np.clip(grade * lfs / spacing * (1 + 1e-9), 1.0, k_max)  # 1e-9: rounding
        k = (2 ** np.floor(np.log2(k))).astype(np.int64)
        keep = (j % k == 0) | (j == n_s[sc] - 1)
        xy, sc, at = xy[keep], sc[keep], at[keep]
    return xy, cs[sc], at, length


def _feature_size(xy, sc, j, at, n_s, L, closed, k: int, far: float, prune: float,
                  corners=()):
    """(M,) px: about each grid sample's distance to the nearest sample of another curve
    or of a far part of its own (a corner, a fold: farther along the curve than across,
    and at least ``prune``), ``far`` where that is farther.  Measured between every
    ``k``-th grid sample (``sc``: curve, ``j``: index along it, ``at``: arc length px;
    ``n_s``, ``L``, ``closed`` per curve), 0 at the grid samples ``corners``, and spread
    along each curve as the lower envelope of ``d + |arc length|`` (1-Lipschitz): the
    medial axis is no farther than half of it from the curve."""
    from scipy.spatial import cKDTree

    ci = np.flatnonzero((j % k == 0) | (j == n_s[sc] - 1))
    d = np.full(len(sc), far)
    if len(ci) >= 2:
        i, o = cKDTree(xy[ci]).query_pairs(far, output_type="ndarray").T
        i, o = ci[i], ci[o]
        ds = np.abs(at[i] - at[o])
        ds = np.where(closed[sc[i]], np.minimum(ds, L[sc[i]] - ds), ds)
        chord = np.linalg.norm(xy[i] - xy[o], axis=1)
        other = (sc[i] != sc[o]) | ((ds >= prune) & (chord < 0.9 * ds))
        np.minimum.at(d, i[other], chord[other])
        np.minimum.at(d, o[other], chord[other])
    d[np.asarray(corners, np.int64)] = 0.0
    # running minima of d - u forwards and d + u backwards, on an abscissa u leaving
    # more than ``far`` between curves so that no curve reaches into the next
    u = at + np.r_[0.0, np.cumsum(L + far + 1.0)[:-1]][sc]
    fwd = np.minimum.accumulate(d - u) + u
    bwd = (np.minimum.accumulate((d + u)[::-1]) - u[::-1])[::-1]
    out = np.minimum(np.minimum(fwd, bwd), far)
    if closed.any():  # and round a closed curve's end, both ways
        start = np.r_[0, np.cumsum(n_s)[:-1]]
        a = np.minimum.reduceat(d - at, start)[sc]
        b = np.minimum.reduceat(d + at, start)[sc]
        wrap = np.minimum(a + L[sc] + at, b + L[sc] - at)
        out = np.where(closed[sc], np.minimum(out, wrap), out)
    return out


def _ridges(xy, sc, ss, length, closed, group, prune: float, reach: float):
    """Medial-axis candidates: Voronoi edges of each group's samples between samples not
    in neighbouring ``prune`` cells of one curve, within ``reach`` of their samples.
    :returns: (R, 2) start and (R, 2) end px (infinite edges cut past the reach), (R,)
        group, (R,) distance between the edge's two samples px, and (R, 2) the two
        samples' indices."""
    from scipy.spatial import Delaunay, QhullError

    none = np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0, np.int64), np.zeros(0), \
        np.zeros((0, 2), np.int64)
    sg = group[sc]
    # evenly spaced samples on straight lines are Qhull's worst case (cocircular points:
    # minutes on a CAD part); a fixed, seeded jitter of 1e-4 px breaks the ties
    P = xy + np.random.default_rng(0).uniform(-JITTER, JITTER, xy.shape)
    order = np.argsort(sg, kind="stable")
    bounds = np.r_[0, np.flatnonzero(np.diff(sg[order])) + 1, len(order)]
    # one triangulation per group, then all their triangles at once: sample indices,
    # and neighbouring triangles (-1: none) renumbered after the earlier groups'
    simplices, neighbours, n_tri = [], [], 0
    for lo, hi in zip(bounds[:-1].tolist(), bounds[1:].tolist()):
        idx = order[lo:hi]
        if len(idx) < 4:
            continue
        try:
            tri = Delaunay(P[idx], qhull_options="Qbb Qt")  # jittered: no Qz/Qc ties
        except QhullError:  # all samples on one line: no medial axis
            continue
        simplices.append(idx[tri.simplices])
        neighbours.append(np.where(tri.neighbors >= 0, tri.neighbors + n_tri, -1))
        n_tri += len(tri.simplices)
    if not simplices:
        return none
    S, Nb = np.concatenate(simplices), np.concatenate(neighbours)
    cc = _circumcentres(P[S[:, 0]], P[S[:, 1]], P[S[:, 2]])
    # each triangle edge k (opposite corner k): its samples, its triangle, its neighbour;
    # each inner edge once, every hull edge
    t = np.tile(np.arange(len(S)), 3)
    kk = np.repeat(np.arange(3), len(S))
    nb = Nb.T.ravel()
    take = (nb > t) | (nb < 0)
    t, kk, nb = t[take], kk[take], nb[take]
    c1, c2, c3 = S[t, (kk + 1) % 3], S[t, (kk + 2) % 3], S[t, kk]
    ds = np.abs(ss[c1] - ss[c2])
    L = length[sc[c1]]
    ds = np.where(closed[sc[c1]], np.minimum(ds, L - ds), ds)
    far = (sc[c1] != sc[c2]) | (ds >= prune)
    t, nb, c1, c2, c3 = t[far], nb[far], c1[far], c2[far], c3[far]
    mid = (P[c1] + P[c2]) / 2
    # the edge's nearest point to its samples is the midpoint of the pair when it lies
    # on the edge; an edge wholly farther than the reach trims nothing
    start = cc[t]
    e = P[c2] - P[c1]
    out_dir = _unit(np.stack([e[:, 1], -e[:, 0]], axis=1))
    out_dir[np.einsum("ij,ij->i", out_dir, P[c3] - mid) > 0] *= -1
    ext = reach + np.linalg.norm(start - P[c1], axis=1)
    end = np.where((nb < 0)[:, None], start + out_dir * ext[:, None], cc[np.maximum(nb, 0)])
    keep = (_segment_distance(P[c1], start, end) <= reach) & \
        np.all(np.isfinite(start), axis=1) & np.all(np.isfinite(end), axis=1)
    start, end = _clip(start[keep], end[keep], mid[keep], P[c1[keep]], reach)
    return start, end, sg[c1[keep]], np.linalg.norm(e[keep], axis=1), \
        np.stack([c1[keep], c2[keep]], axis=1)


def _clip(start, end, mid, g, reach):
    """The part of each ridge (on the bisector of its two samples, through their
    midpoint ``mid``) within ``reach`` of its samples ``g``: nothing farther can be met
    by a width edge, since a ridge point's nearest sample is ``g``."""
    d = end - start
    ln = np.linalg.norm(d, axis=1)
    u = d / np.maximum(ln, 1e-300)[:, None]
    h2 = reach ** 2 - np.einsum("ij,ij->i", g - mid, g - mid)
    h = np.sqrt(np.maximum(h2, 0.0))
    c = np.einsum("ij,ij->i", mid - start, u)  # the midpoint's position along the ridge
    lo, hi = np.clip(c - h, 0.0, ln), np.clip(c + h, 0.0, ln)
    return start + lo[:, None] * u, start + hi[:, None] * u


def _uncrossed(curves, group, a, b, rg) -> np.ndarray:
    """(R,) bool: the ridges (a -> b, group rg) that are longer than 1e-12 px and cross
    no curve of their group (the others are dropped)."""
    screen = curves.attrs["screen"]
    sa, sb, scid = segments(curves)
    d = b - a
    ln = np.linalg.norm(d, axis=1)
    ok = np.flatnonzero(ln > 1e-12)
    a, d, ln, rg = a[ok], d[ok], ln[ok], rg[ok]
    ridge, seg, t, _ = ray_hits(a, d / np.maximum(ln, 1e-300)[:, None], ln, screen[sa],
                                screen[sb])
    inner = (t > 1e-9) & (t < ln[ridge] - 1e-9) & (group[scid[seg]] == rg[ridge])
    keep = np.zeros(len(b), bool)
    keep[ok] = True
    keep[ok[ridge[inner]]] = False
    return keep


def _circumcentres(p, q, r):
    """(T, 2) circumcentres of triangles p, q, r (T, 2 each) px."""
    b, c = q - p, r - p
    d = 2.0 * (b[:, 0] * c[:, 1] - b[:, 1] * c[:, 0])
    bb, cc = np.einsum("ij,ij->i", b, b), np.einsum("ij,ij->i", c, c)
    d = np.where(np.abs(d) > 1e-300, d, np.nan)
    ux = (c[:, 1] * bb - b[:, 1] * cc) / d
    uy = (b[:, 0] * cc - c[:, 0] * bb) / d
    return p + np.stack([ux, uy], axis=1)


def _segment_distance(p, a, b):
    from stylekit.geometry.segments import point_segment_distance
    return point_segment_distance(p, a, b)


@hookimpl
def stylekit_register_algorithms():
    return [Algorithm("trimming", "medial_axis", medial_axis, (
        Param("spacing", "float", 0.1, "px", 0.01, 5.0,
              "curves are sampled this densely for the Voronoi diagram where the medial "
              "axis comes close to them (Table 1: 0.1 px; 0.25 px everywhere raises the "
              "noisy face000 scan's overlap from 0.41 % to 0.62 %)"),
        Param("coarse", "float", 0.8, "px", 0.0, 5.0,
              "the widest sample spacing, away from junctions and other curves (a power "
              "of two times spacing, below prune; at most spacing: the fine grid "
              "everywhere, as the paper, about 3x slower on elephant)"),
        Param("grade", "float", 0.25, "fraction", 0.01, 1.0,
              "samples are at most this fraction of their distance to the nearest other "
              "curve (or far part of their own) apart"),
        Param("prune", "float", 1.0, "px", 0.0, 20.0,
              "scale-axis filtering: Voronoi edges between samples closer than this along "
              "one curve are branches of wiggles, not medial axis (Table 1: 1 px)"),
        Param("parallel", "float", 1.0, "deg", 0.0, 45.0,
              "a width edge within this angle of a medial-axis edge is not cut by it"),
        Param("touch", "float", JOIN, "px", 0.0, 10.0,
              "curves whose ends are this close to each other, or to another curve, are "
              "one connected group"),
        Param("depth", "float", 0.02, "fraction", 0.0, 1.0,
              "unconnected curves within twice the ribbon reach on screen and this close "
              "in camera depth (a fraction of the bounding-sphere radius, as depth's "
              "threshold; 0: off, the paper's connected groups only) share a medial axis"),
        OBSTACLES_PARAM,
    ), "Ribbons paper medial-axis trimming: each width edge ends where it meets the "
       "filtered Voronoi medial axis of its connected group of curves.",
        ("ribbon_outside", "ribbon_inside"), reads=("screen", "normal"))]
