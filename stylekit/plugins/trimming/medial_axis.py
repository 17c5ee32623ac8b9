"""Trimming (stage 6): ``medial_axis``, width edges cut where they meet the medial axis of
their connected group of curves (ribbons paper §3.3, Fig. 7, Table 1).

Per connected group (curves sharing an end, ending on one another or crossing; and, with
``depth``, curves coming close at about the same camera depth: the paper leaves those to
its depth threshold, which trims both at the other curve and so covers the gap between
them twice), the curves are sampled every ``spacing`` px (0.1 px, Table 1) and the
Voronoi diagram of the samples is built (the dual of Qhull's Delaunay triangulation
through scipy: the diagram ``scipy.spatial.Voronoi`` gives, in less time).  As Amenta et
al., Voronoi edges crossing a curve are dropped.  Scale-axis filtering (Table 1's 1 px
curve sampling): an edge between two samples less than ``prune`` px apart along one
curve lies within the Voronoi cell of one 1 px sample -- a branch of a wiggle smaller
than that -- and is dropped too.  What remains is the medial axis.  Each point's width
edge, on each side, ends at its first crossing with the medial axis, except where the
two are nearly parallel (``parallel`` deg: the crossing is ill-posed there).

Where the sampled diagram cannot see: at a junction the axis starts at the shared point,
inside the pruned cells, so an end whose width edge points past the bisector with another
curve there is cut to 0 (two ends that merely continue each other are drawn with one
mitred normal instead, :func:`~stylekit.plugins.trimming.mitred_pairs`, and take their
arms' limit); a stretch doubling an earlier curve has no axis between the copies, so the
later copy gets no width there; a lone point left sticking out past both neighbours (a
concave corner's bisector normal running along the axis) is clipped to its neighbours.
"""
from __future__ import annotations

import numpy as np

from stylekit import hookimpl
from stylekit.curves import Curves
from stylekit.registry import Algorithm, Param

from . import (JOIN, SIDES, groups, mitred_pairs, nearest_hit, ray_hits, remove_peaks,
               segment_tree, segments, with_limits)


#: px: the samples' jitter (see _ridges)
JITTER = 1e-4
#: px: an inner point this close to an earlier curve doubles it (see _duplicates)
DUPLICATE = 0.25


def medial_axis(ctx, curves: Curves, spacing: float, prune: float, parallel: float,
                touch: float, depth: float) -> Curves:
    """``ribbon_outside`` / ``ribbon_inside`` (N,) px, narrowed to the medial axis.

    :param depth: fraction of the bounding-sphere radius: unconnected curves closer than
        twice the reach on screen and at camera depths this close share one medial axis.
    """
    out, reach = with_limits(ctx, curves)
    if curves.n_points == 0:
        return out
    screen = curves.attrs["screen"]
    alike = depth * float(ctx.scene.bounding_sphere()[1]) if depth > 0 else None
    group = groups(curves, touch, 2 * reach, alike)
    sample_xy, sample_curve, sample_s, length = _samples(curves, spacing)
    a, b, rg, gap = _ridges(sample_xy, sample_curve, sample_s, length,
                            curves.curve_attrs.get("closed", np.zeros(curves.n_curves, bool)),
                            group, prune, reach)
    # a ridge crossing a curve passes within half a spacing of a sample there, so its
    # two samples are at most a spacing apart: only those few need the crossing test
    near = gap <= spacing * (1 + 1e-6) + 4 * JITTER
    ca, cb, cg = _uncrossed(curves, group, a[near], b[near], rg[near])
    a, b, rg = np.r_[a[~near], ca], np.r_[b[~near], cb], np.r_[rg[~near], cg]
    pg = group[curves.curve_of_point()]
    normal = curves.attrs["normal"]
    parallel_cos = float(np.cos(np.radians(parallel)))
    tree = segment_tree(a, b) if len(a) else None
    dup = _duplicates(curves, DUPLICATE)
    ma, mb = mitred_pairs(curves, touch)
    for name, sign in SIDES:
        ray, seg, t, _ = ray_hits(screen, sign * normal, reach, a, b, parallel_cos, tree)
        same = pg[ray] == rg[seg]  # a group's medial axis trims that group only
        hit = nearest_hit(curves.n_points, ray[same], t[same], reach)
        hit[_junction_ends(curves, sign, touch, parallel)] = 0.0
        hit[dup] = 0.0
        # a mitred end is drawn along the bisector, which is the medial axis there: it
        # takes the narrower of its two arms' next points instead
        arm = np.minimum(hit[_inward(curves, ma)], hit[_inward(curves, mb)])
        hit[ma] = hit[mb] = arm
        limit = np.minimum(out.attrs[name], hit)
        out.attrs[name] = remove_peaks(limit, curves.offsets)
    return out


def _junction_ends(curves: Curves, sign: float, touch: float, parallel: float):
    """Curve ends whose width edge on side ``sign`` starts on the medial axis: at a
    junction the axis starts at the shared point itself (the bisector of the two curves),
    where the sampled diagram is pruned away.  An end is cut to 0 when another curve
    leaves the junction on that side at less than 180 deg (less ``2 parallel``) from
    its own: its width edge points past the bisector.  A curve passing through the end
    (a T-junction) leaves it both ways.  :returns: (K,) point indices."""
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
    if len(ends) == 0:
        return np.zeros(0, np.int64)
    u_own = _unit(screen[inner] - screen[ends])
    # other directions leaving each end: other curves' ends there, and segments through it
    i, j = cKDTree(screen[ends]).query_pairs(touch, output_type="ndarray").T \
        if len(ends) > 1 else (np.zeros(0, np.int64), np.zeros(0, np.int64))
    e_idx = np.r_[i, j]
    u_other = np.r_[u_own[j], u_own[i]]
    from . import closest_segments, segments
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
        return np.zeros(0, np.int64)
    n = sign * curves.attrs["normal"][ends[e_idx]]
    ua = u_own[e_idx]
    # the angle from the own direction to the other one, turning towards the width edge
    alpha = np.degrees(np.arctan2(np.einsum("ij,ij->i", u_other, n),
                                  np.einsum("ij,ij->i", u_other, ua)))
    cut = (alpha > 0) & (alpha < 180.0 - 2 * parallel) & np.all(np.isfinite(n), axis=1)
    # two ends continuing each other share a mitred normal when drawn: not cut
    ma, mb = mitred_pairs(curves, touch)
    return np.setdiff1d(np.unique(ends[e_idx[cut]]), np.r_[ma, mb])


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


def _samples(curves: Curves, spacing: float):
    """Dense samples along every curve with finite screen points (a closed curve's
    closing segment too): (M, 2) px, (M,) curve, (M,) arc length px, and (C,) curve
    lengths px (the closing segment included)."""
    screen = curves.attrs["screen"]
    off = curves.offsets
    closed = curves.curve_attrs.get("closed", np.zeros(curves.n_curves, bool))
    xy, cs, ss = [], [], []
    length = np.zeros(curves.n_curves)
    cid = curves.curve_of_point()
    finite = np.all(np.isfinite(screen), axis=1)
    good = np.bincount(cid, weights=~finite, minlength=curves.n_curves) == 0
    seg = np.linalg.norm(np.diff(screen, axis=0), axis=1)
    for c in np.flatnonzero(good & (curves.sizes() >= 2)).tolist():
        p = screen[off[c]:off[c + 1]]
        d = seg[off[c]:off[c + 1] - 1]
        if closed[c] and np.any(p[0] != p[-1]):
            p = np.vstack([p, p[:1]])
            d = np.r_[d, np.linalg.norm(p[-1] - p[-2])]
        s = np.r_[0.0, np.cumsum(d)]
        L = float(s[-1])
        length[c] = L
        m = max(int(np.ceil(L / spacing)), 1)
        at = np.linspace(0.0, L, m + 1)
        if closed[c]:
            at = at[:-1]  # the closing point is the first one
        xy.append(np.stack([np.interp(at, s, p[:, 0]), np.interp(at, s, p[:, 1])], axis=1))
        cs.append(np.full(len(at), c))
        ss.append(at)
    if not xy:
        return np.zeros((0, 2)), np.zeros(0, np.int64), np.zeros(0), length
    return np.concatenate(xy), np.concatenate(cs), np.concatenate(ss), length


def _ridges(xy, sc, ss, length, closed, group, prune: float, reach: float):
    """Medial-axis candidates: Voronoi edges of each group's samples between samples not
    in neighbouring ``prune`` cells of one curve, within ``reach`` of their samples.
    :returns: (R, 2) start and (R, 2) end px (infinite edges cut past the reach), (R,)
        group, (R,) distance between the edge's two samples px."""
    from scipy.spatial import Delaunay, QhullError

    A, B, G, D = [], [], [], []
    sg = group[sc]
    # evenly spaced samples on straight lines are Qhull's worst case (cocircular points:
    # minutes on a CAD part); a fixed, seeded jitter of 1e-4 px breaks the ties
    jitter = np.random.default_rng(0).uniform(-JITTER, JITTER, xy.shape)
    order = np.argsort(sg, kind="stable")
    bounds = np.r_[0, np.flatnonzero(np.diff(sg[order])) + 1, len(order)]
    for lo, hi in zip(bounds[:-1].tolist(), bounds[1:].tolist()):
        idx = order[lo:hi]
        if len(idx) < 4:
            continue
        P = xy[idx] + jitter[idx]
        try:
            tri = Delaunay(P, qhull_options="Qbb Qt")  # jittered: no Qz/Qc ties
        except QhullError:  # all samples on one line: no medial axis
            continue
        S, Nb = tri.simplices, tri.neighbors
        cc = _circumcentres(P[S[:, 0]], P[S[:, 1]], P[S[:, 2]])
        for k in range(3):
            g1, g2 = S[:, (k + 1) % 3], S[:, (k + 2) % 3]
            nb = Nb[:, k]
            t = np.arange(len(S))
            take = (nb > t) | (nb < 0)  # each inner edge once, every hull edge
            t, g1, g2, nb = t[take], g1[take], g2[take], nb[take]
            c1, c2 = idx[g1], idx[g2]
            ds = np.abs(ss[c1] - ss[c2])
            L = length[sc[c1]]
            ds = np.where(closed[sc[c1]], np.minimum(ds, L - ds), ds)
            far = (sc[c1] != sc[c2]) | (ds >= prune)
            mid = (P[g1] + P[g2]) / 2
            # the edge's nearest point to its samples is the midpoint of the pair when it
            # lies on the edge; an edge wholly farther than the reach trims nothing
            start = cc[t]
            hull = nb < 0
            e = P[g2] - P[g1]
            out_dir = np.stack([e[:, 1], -e[:, 0]], axis=1)
            out_dir /= np.maximum(np.linalg.norm(out_dir, axis=1, keepdims=True), 1e-300)
            third = P[S[t, k]]
            flip = np.einsum("ij,ij->i", out_dir, third - mid) > 0
            out_dir[flip] *= -1
            end = np.where(hull[:, None],
                           start + out_dir * (reach + np.linalg.norm(start - P[g1], axis=1)
                                              )[:, None],
                           cc[np.maximum(nb, 0)])
            near = _segment_distance(P[g1], start, end) <= reach
            keep = far & near & np.all(np.isfinite(start), axis=1) & \
                np.all(np.isfinite(end), axis=1)
            start, end = _clip(start, end, mid, P[g1], reach)
            A.append(start[keep])
            B.append(end[keep])
            G.append(sg[c1[keep]])
            D.append(np.linalg.norm(e[keep], axis=1))
    if not A:
        return np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0, np.int64), np.zeros(0)
    return np.concatenate(A), np.concatenate(B), np.concatenate(G), np.concatenate(D)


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


def _uncrossed(curves, group, a, b, rg):
    """Drop the ridges (a -> b, group rg) that cross a curve of their group."""
    screen = curves.attrs["screen"]
    sa, sb, scid = segments(curves)
    d = b - a
    ln = np.linalg.norm(d, axis=1)
    ok = ln > 1e-12
    a, b, d, ln, rg = a[ok], b[ok], d[ok], ln[ok], rg[ok]
    ridge, seg, t, _ = ray_hits(a, d / np.maximum(ln, 1e-300)[:, None], ln, screen[sa],
                                screen[sb])
    inner = (t > 1e-9) & (t < ln[ridge] - 1e-9) & (group[scid[seg]] == rg[ridge])
    crossed = np.zeros(len(a), bool)
    crossed[ridge[inner]] = True
    return a[~crossed], b[~crossed], rg[~crossed]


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
    from . import point_segment_distance
    return point_segment_distance(p, a, b)


@hookimpl
def stylekit_register_algorithms():
    return [Algorithm("trimming", "medial_axis", medial_axis, (
        Param("spacing", "float", 0.1, "px", 0.01, 5.0,
              "curves are sampled this densely for the Voronoi diagram (Table 1: 0.1 px; "
              "0.25 px is 2.5x faster with the same overlap on most models, but not on "
              "the noisy face000 scan: 0.62 % against 0.41 %)"),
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
    ), "Ribbons paper medial-axis trimming: each width edge ends where it meets the "
       "filtered Voronoi medial axis of its connected group of curves.",
        ("ribbon_outside", "ribbon_inside"), reads=("screen", "normal"))]
