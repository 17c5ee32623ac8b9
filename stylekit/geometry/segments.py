"""2D segments of polylines and what ribbons ask of them: ray hits, a segment tree, the
closest segments to points, groups of curves that touch, and mitred pairs at joins.

Shared by the trimming algorithms and the ribbon stylizer (all in px, screen space).
"""
from __future__ import annotations

import numpy as np

from stylekit.model.curves import Curves


def segments(curves: Curves) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every screen segment of the curves, a closed curve's closing one included:
    (S,) start point index, (S,) end point index and (S,) curve."""
    cid = curves.curve_of_point()
    a = np.flatnonzero(cid[1:] == cid[:-1])
    b = a + 1
    closed = curves.curve_attrs.get("closed", np.zeros(curves.n_curves, bool))
    sizes = curves.sizes()
    loop = np.flatnonzero(closed & (sizes >= 3))
    a = np.r_[a, curves.offsets[1:][loop] - 1]
    b = np.r_[b, curves.offsets[:-1][loop]]
    order = np.argsort(a, kind="stable")
    a, b = a[order], b[order]
    return a, b, cid[a]


def ray_hits(origin: np.ndarray, direction: np.ndarray, length,
             seg_a: np.ndarray, seg_b: np.ndarray, parallel_cos: float = 1.0, tree=None):
    """Where rays ``origin + t direction`` (t in [0, length] px; direction unit; length a
    number or one per ray) cross the segments ``seg_a -> seg_b`` (M, 2) px.

    :param parallel_cos: crossings where the ray and the segment are nearer parallel than
        this cosine are left out.
    :param tree: :func:`segment_tree` of the segments, to reuse one over several calls.
    :returns: (K,) ray index, (K,) segment index, (K,) t px, (K,) fraction along the
        segment (candidates from shapely's STRtree by bounding box, exact parameters).
    """
    import shapely

    empty = (np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros(0), np.zeros(0))
    if len(origin) == 0 or len(seg_a) == 0:
        return empty
    ok = np.all(np.isfinite(origin), axis=1) & np.all(np.isfinite(direction), axis=1)
    length = np.broadcast_to(np.asarray(length, np.float64), (len(origin),))
    tip = origin + length[:, None] * direction
    rays = shapely.linestrings(np.stack([np.where(ok[:, None], origin, 0),
                                         np.where(ok[:, None], tip, 0)], axis=1))
    tree = segment_tree(seg_a, seg_b) if tree is None else tree
    # bounding boxes only: the exact test below is numpy's, and GEOS's own intersects
    # test on every candidate would double it (2x slower)
    i, j = tree.query(rays)
    keep = ok[i]
    i, j = i[keep], j[keep]
    d, e = direction[i], seg_b[j] - seg_a[j]
    w = seg_a[j] - origin[i]
    den = d[:, 0] * e[:, 1] - d[:, 1] * e[:, 0]
    en = np.linalg.norm(e, axis=1)
    good = np.abs(den) > 1e-12 * np.maximum(en, 1e-300)
    # |sin| of the angle between ray and segment: nearly parallel crossings are ill-posed
    sin = np.abs(den) / np.maximum(en, 1e-300)
    if parallel_cos < 1.0:
        good &= sin > np.sqrt(max(0.0, 1.0 - parallel_cos ** 2))
    den = np.where(good, den, 1.0)
    t = (w[:, 0] * e[:, 1] - w[:, 1] * e[:, 0]) / den
    u = (w[:, 0] * d[:, 1] - w[:, 1] * d[:, 0]) / den
    good &= (t >= 0) & (t <= length[i]) & (u >= 0) & (u <= 1)
    return i[good], j[good], t[good], u[good]


def segment_tree(seg_a: np.ndarray, seg_b: np.ndarray):
    """A shapely STRtree of the segments ``seg_a -> seg_b`` (M, 2 px each)."""
    import shapely
    return shapely.STRtree(shapely.linestrings(np.stack([seg_a, seg_b], axis=1)))


def nearest_hit(n_rays: int, ray: np.ndarray, t: np.ndarray, default: float) -> np.ndarray:
    """(n_rays,) smallest ``t`` per ray (``default`` for rays without a hit)."""
    out = np.full(n_rays, default)
    np.minimum.at(out, ray, t)
    return out


def remove_peaks(limit: np.ndarray, offsets: np.ndarray) -> np.ndarray:
    """Clip each inner point's limit to the larger of its two neighbours' (px): a lone
    point sticking out past both neighbours is a spike (a width edge that slipped along
    the medial axis, e.g. at a concave corner whose normal is the bisector)."""
    n = len(limit)
    if n < 3:
        return limit
    inner = np.ones(n, bool)
    inner[offsets[:-1]] = False
    inner[np.maximum(offsets[1:] - 1, 0)] = False
    idx = np.flatnonzero(inner)
    out = limit.copy()
    out[idx] = np.minimum(limit[idx], np.maximum(limit[idx - 1], limit[idx + 1]))
    return out


def groups(curves: Curves, touch: float, near: float = 0.0,
           depth: float | None = None) -> np.ndarray:
    """(C,) connected group of each curve: curves sharing an end (the same ``node``, or
    ends within ``touch`` px on screen), one ending on another (a T-junction), or
    crossing each other (the paper's clean-up splits curves at both, so those share an
    end too).  With ``depth`` (world units), curves passing within ``near`` px of each
    other at camera depths within ``depth`` are one group as well: their ribbons share
    the space between them (what the paper's depth threshold treats alike)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    C = curves.n_curves
    if C == 0:
        return np.zeros(0, np.int64)
    rows, cols = [np.arange(C)], [np.arange(C)]
    a, b, sc = segments(curves)
    _touching_ends(curves, touch, a, b, sc, rows, cols)
    if len(a) >= 2:
        _crossing_curves(curves, a, b, sc, near, depth, rows, cols)
    r, c = np.concatenate(rows), np.concatenate(cols)
    g = coo_matrix((np.ones(len(r)), (r, c)), shape=(C, C))
    return connected_components(g, directed=False)[1]


def _touching_ends(curves: Curves, touch: float, a: np.ndarray, b: np.ndarray,
                   sc: np.ndarray, rows: list, cols: list) -> None:
    """Append to ``rows``/``cols`` the curve pairs of :func:`groups` that share an end:
    the same ``node``, ends within ``touch`` px, or an end on the other's segment (the
    :func:`segments` ``a`` -> ``b`` of curve ``sc``)."""
    from scipy.spatial import cKDTree
    C = curves.n_curves
    off = curves.offsets
    ends = np.r_[off[:-1], off[1:] - 1]
    owner = np.r_[np.arange(C), np.arange(C)]
    screen = curves.attrs["screen"]
    node = curves.attrs.get("node")
    if node is not None:
        nd = node[ends]
        has = nd >= 0
        order = np.argsort(nd[has], kind="stable")
        nds, own = nd[has][order], owner[has][order]
        same = np.flatnonzero(nds[1:] == nds[:-1])
        rows.append(own[same])
        cols.append(own[same + 1])
    pe = screen[ends]
    fin = np.all(np.isfinite(pe), axis=1)
    if fin.sum() >= 2:
        tree = cKDTree(pe[fin])
        pairs = tree.query_pairs(touch, output_type="ndarray")
        f = np.flatnonzero(fin)
        rows.append(owner[f[pairs[:, 0]]])
        cols.append(owner[f[pairs[:, 1]]])
    # T-junctions: an end point on another curve's segment
    if len(a) and fin.any():
        _, seg, dist = closest_segments(pe[fin], screen[a], screen[b], touch,
                                        owner[fin], sc)
        f = np.flatnonzero(fin)
        on = dist <= touch
        rows.append(owner[f[on]])
        cols.append(sc[seg[on]])


def _crossing_curves(curves: Curves, a: np.ndarray, b: np.ndarray, sc: np.ndarray,
                     near: float, depth: float | None, rows: list, cols: list) -> None:
    """Append to ``rows``/``cols`` the curve pairs of :func:`groups` whose segments (from
    point ``a`` to ``b``, of curve ``sc``) cross, and with ``depth`` those within ``near``
    px at camera depths within ``depth`` world units."""
    import shapely
    screen = curves.attrs["screen"]
    # crossing curves: the paper's clean-up splits them at the crossing, so they share an
    # end there too
    fin_s = np.all(np.isfinite(screen[a]), axis=1) & np.all(np.isfinite(screen[b]), 1)
    segs = shapely.linestrings(np.stack([np.where(fin_s[:, None], screen[a], 0),
                                         np.where(fin_s[:, None], screen[b], 0)], 1))
    tree = shapely.STRtree(segs)
    i, j = tree.query(segs, predicate="intersects")
    other = (sc[i] != sc[j]) & fin_s[i] & fin_s[j]
    rows.append(sc[i[other]])
    cols.append(sc[j[other]])
    if depth is None or not near > 0 or "depth" not in curves.attrs:
        return
    z = curves.attrs["depth"]
    zs = (z[a] + z[b]) / 2
    # bounding boxes grown by ``near`` find the candidates; only the few pairs of two
    # curves at about one depth need the distance (numpy, not GEOS: most candidates are
    # neighbours along one curve)
    pa, pb = np.where(fin_s[:, None], screen[a], 0), np.where(fin_s[:, None], screen[b], 0)
    lo, hi = np.minimum(pa, pb), np.maximum(pa, pb)
    i, j = tree.query(shapely.box(lo[:, 0] - near, lo[:, 1] - near,
                                  hi[:, 0] + near, hi[:, 1] + near))
    alike = (sc[i] < sc[j]) & fin_s[i] & fin_s[j] & (np.abs(zs[i] - zs[j]) <= depth)
    i, j = i[alike], j[alike]
    # two segments that do not cross are as far apart as the nearest end point of one to
    # the other (crossing ones are joined above)
    dist = np.minimum.reduce([point_segment_distance(pa[i], pa[j], pb[j]),
                              point_segment_distance(pb[i], pa[j], pb[j]),
                              point_segment_distance(pa[j], pa[i], pb[i]),
                              point_segment_distance(pb[j], pa[i], pb[i])])
    close = dist <= near
    rows.append(sc[i[close]])
    cols.append(sc[j[close]])


def closest_segments(pts: np.ndarray, seg_a: np.ndarray, seg_b: np.ndarray, within: float,
                     pt_curve=None, seg_curve=None):
    """For each point (P, 2) px, the nearest segment within ``within`` px (of another
    curve when ``pt_curve`` (P,) and ``seg_curve`` (S,) are given).

    :returns: (P,) point index, (P,) segment index (-1: none near), (P,) distance px (inf
        where none is near).
    """
    import shapely

    P = len(pts)
    seg = np.full(P, -1, np.int64)
    dist = np.full(P, np.inf)
    if P == 0 or len(seg_a) == 0:
        return np.arange(P), seg, dist
    tree = shapely.STRtree(shapely.linestrings(np.stack([seg_a, seg_b], axis=1)))
    i, j = tree.query(shapely.points(pts), predicate="dwithin", distance=within)
    if pt_curve is not None:
        other = pt_curve[i] != seg_curve[j]
        i, j = i[other], j[other]
    if len(i):
        d = point_segment_distance(pts[i], seg_a[j], seg_b[j])
        order = np.lexsort((j, d, i))  # per point the nearest (lowest index on ties)
        i, j, d = i[order], j[order], d[order]
        first = np.r_[True, i[1:] != i[:-1]]
        seg[i[first]], dist[i[first]] = j[first], d[first]
    return np.arange(P), seg, dist


def point_segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(M,) distance from points p to segments a -> b (M, 2 each), px."""
    e = b - a
    ee = np.einsum("ij,ij->i", e, e)
    t = np.clip(np.einsum("ij,ij->i", p - a, e) / np.maximum(ee, 1e-300), 0.0, 1.0)
    return np.linalg.norm(p - (a + t[:, None] * e), axis=1)


#: curve ends this close on screen are one junction, px
JOIN = 0.5


def mitred_pairs(curves: Curves, touch: float = JOIN) -> tuple[np.ndarray, np.ndarray]:
    """Pairs of curve ends that continue each other: exactly two ends at one place (no
    other end there, not on another curve: no T), with normals on the same side.  Their
    ribbons share the mean normal at that point (a mitre, what one joined curve would
    have), so the two strips neither overlap nor leave a notch, and the medial axis does
    not cut them there.  :returns: (K,) and (K,) point indices."""
    from scipy.spatial import cKDTree

    none = (np.zeros(0, np.int64), np.zeros(0, np.int64))
    if curves.n_curves == 0 or "normal" not in curves.attrs:
        return none
    screen, normal = curves.attrs["screen"], curves.attrs["normal"]
    off = curves.offsets
    closed = curves.curve_attrs.get("closed", np.zeros(curves.n_curves, bool))
    c = np.flatnonzero(~closed & (curves.sizes() >= 2))
    ends = np.r_[off[:-1][c], off[1:][c] - 1]
    owner = np.r_[c, c]
    ok = np.all(np.isfinite(screen[ends]), axis=1) & np.all(np.isfinite(normal[ends]), 1)
    ends, owner = ends[ok], owner[ok]
    if len(ends) < 2:
        return none
    pairs = cKDTree(screen[ends]).query_pairs(touch, output_type="ndarray")
    if len(pairs) == 0:
        return none
    degree = np.bincount(pairs.ravel(), minlength=len(ends))
    sa, sb, sc = segments(curves)
    _, seg, _ = closest_segments(screen[ends], screen[sa], screen[sb], touch, owner, sc)
    on_other = np.zeros(len(ends), bool)
    hit = np.flatnonzero(seg >= 0)
    if len(hit):  # near another curve's segment, but away from that curve's ends: a T
        oc = sc[seg[hit]]
        pe = screen[ends[hit]]
        far = np.minimum(np.linalg.norm(pe - screen[off[:-1][oc]], axis=1),
                         np.linalg.norm(pe - screen[off[1:][oc] - 1], axis=1)) > touch
        on_other[hit[far]] = True
    i, j = pairs[:, 0], pairs[:, 1]
    same_side = np.einsum("ij,ij->i", normal[ends[i]], normal[ends[j]]) > 0
    keep = (degree[i] == 1) & (degree[j] == 1) & ~on_other[i] & ~on_other[j] & same_side
    return ends[i[keep]], ends[j[keep]]
