"""The planar map of visible boundary curves, in image space (vector-art paper, 3.2).

Every visible boundary segment goes into one GEOS overlay with snap rounding
(``shapely.union_all(..., grid_size=snap)``, the segments joined into few long lines by
:func:`trails`): it nodes the segments at every crossing,
robustly, and merges segments closer than ``snap`` px.  ``polygonize`` then gives the
faces of the arrangement, holes included; faces do not overlap and share their edges
exactly.  Faces thinner than the classifier's ``sliver`` (near-coincident curves: an
isophote beside a mesh-edge terminator) are merged into a neighbour after
classification.  A curve end that stops short of the curve it should meet (cast-shadow contours
are sampled) is joined to the nearest curve ahead of it within ``close`` px, so a gap
does not merge two regions.
"""
from __future__ import annotations

import numpy as np
import shapely


def boundary_segments(curves) -> tuple[np.ndarray, np.ndarray]:
    """(M, 2, 2) screen segments (px) of every visible boundary piece and (M,) the id of
    the curve each comes from; segments with a non-finite end are dropped."""
    if curves.n_points == 0:
        return np.zeros((0, 2, 2)), np.zeros(0, np.int64)
    S = curves.attrs["screen"]
    cid = curves.curve_of_point()
    a = np.flatnonzero(cid[1:] == cid[:-1])
    seg = np.stack([S[a], S[a + 1]], axis=1)
    ok = np.all(np.isfinite(seg), axis=(1, 2)) & np.any(seg[:, 0] != seg[:, 1], axis=1)
    return seg[ok], cid[a][ok]


def trails(segments: np.ndarray) -> np.ndarray:
    """The segments (M, 2, 2) px as few LineStrings as their graph allows, for the
    snap-rounding overlay, which pays per separate line far more than per vertex (knot2:
    its 2.1K merged lines took 87 ms, the same segments as 1.3K trails 69 ms, and with
    the spurs as detours, 0.6K lines, 57 ms).

    Segments meet where their ends are equal.  A spur (a segment with one end that no
    other segment shares: a gap connector's far end, a curve's free end) is set aside;
    at every point the other segments' ends there are paired up (one left over where
    their number is odd) and each trail follows the pairs, straight through crossings
    and junctions (``line_merge`` breaks every curve at each of them).  A spur then goes
    into a trail through its base as a detour there and back (a doubled segment changes
    neither the union nor its noding).  Every segment is in a trail, so the noded network
    of the trails is that of the segments."""
    m = len(segments)
    if m == 0:
        return np.zeros(0, object)
    ends = segments.reshape(-1, 2)  # end 2i + k is end k of segment i
    order = np.lexsort((ends[:, 1], ends[:, 0]))  # equal ends next to each other
    e = ends[order]
    node = np.empty(2 * m, np.int64)
    node[order] = np.cumsum(np.r_[0, ~np.all(e[1:] == e[:-1], axis=1)])
    deg = np.bincount(node)
    tip = (deg[node] == 1).reshape(-1, 2)
    pend = tip[:, 0] ^ tip[:, 1]
    base_end = 2 * np.arange(m) + tip[:, 0]  # the end of a spur that others share
    kept = deg - np.bincount(node[base_end[pend]], minlength=len(deg))
    spur = np.flatnonzero(pend & (kept[node[base_end]] > 0))  # a base other trails pass
    rest = np.setdiff1d(np.arange(m), spur)
    row_end, row_line = _walks(node, rest)
    if len(spur):  # each spur: base, tip, base again, after the base's first visit
        rn = node[row_end]
        _, first = np.unique(rn, return_index=True)
        where = np.searchsorted(rn[first], node[base_end[spur]])  # rn[first] is sorted
        at = first[where]
        k = len(spur)
        key_row = np.r_[np.arange(len(row_end)), at, at]
        key_sub = np.r_[np.zeros(len(row_end), np.int64), 2 * np.arange(k) + 1,
                        2 * np.arange(k) + 2]
        seq = np.lexsort((key_sub, key_row))
        row_end = np.r_[row_end, base_end[spur] ^ 1, base_end[spur]][seq]
        row_line = np.r_[row_line, row_line[at], row_line[at]][seq]
    return shapely.linestrings(ends[row_end], indices=row_line)


def _walks(node: np.ndarray, edges: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Edge-disjoint trails over ``edges`` (segment ids; segment i has the ends 2i,
    2i + 1 at points ``node`` (2M,)): per row of the trails' point sequences, the end
    it is at and the trail it is in (trails in order, each open one from an end)."""
    from scipy.sparse import csr_matrix  # scipy.sparse: imported when used (0.2 s)
    from scipy.sparse.csgraph import connected_components, depth_first_order
    if len(edges) == 0:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    glob = np.stack([2 * edges, 2 * edges + 1], axis=1).ravel()  # local end j: glob[j]
    n = len(glob)
    nl = node[glob]
    order = np.argsort(nl, kind="stable")
    ns = nl[order]
    same = ns[1:] == ns[:-1]
    first = np.r_[0, np.flatnonzero(~same) + 1]
    rank = np.arange(n) - np.repeat(first, np.diff(np.r_[first, n]))
    pair = np.flatnonzero((rank % 2 == 0) & np.r_[same, False])
    partner = np.full(n, -1)
    partner[order[pair]], partner[order[pair + 1]] = order[pair + 1], order[pair]
    # a walk enters a segment at end x, leaves it at x ^ 1 and enters the next segment at
    # that end's partner; each trail is such a chain, once in each direction
    ids = np.arange(n)
    x = np.flatnonzero(partner[ids ^ 1] >= 0)
    succ = partner[x ^ 1]
    graph = csr_matrix((np.ones(len(x)), (x, succ)), shape=(n, n))
    _, comp = connected_components(graph, directed=True, connection="weak")
    lowest = np.full(comp.max() + 1, n)
    np.minimum.at(lowest, comp, ids)
    # of the two directions of a trail, the one holding its lowest end
    forward = lowest[comp] < lowest[comp[ids ^ 1]]
    # where each chosen chain starts: an unpaired end (an open trail), else its lowest end
    cand = np.flatnonzero(forward & ((partner < 0) | (ids == lowest[comp])))
    cand = cand[np.lexsort((partner[cand] >= 0, comp[cand]))]
    head = cand[np.r_[True, comp[cand][1:] != comp[cand][:-1]]]
    # chains from a common root, depth first: every chain is walked whole, one by one
    g = csr_matrix((np.ones(len(x) + len(head)),
                    (np.r_[x, np.full(len(head), n)], np.r_[succ, head])),
                   shape=(n + 1, n + 1))
    walk = depth_first_order(g, n, directed=True, return_predecessors=False)[1:]
    starts = np.flatnonzero(np.isin(walk, head))
    # a trail's points: its first end, then the far end of every segment along it
    size = np.diff(np.r_[starts, len(walk)]) + 1
    line = np.repeat(np.arange(len(starts)), size)
    rows = np.empty(len(line), np.int64)
    pos0 = starts + np.arange(len(starts))
    rows[pos0] = glob[walk[starts]]
    rest = np.ones(len(line), bool)
    rest[pos0] = False
    rows[rest] = glob[walk ^ 1]
    return rows, line


def node(segments: np.ndarray, snap: float):
    """The noded, snap-rounded network of the ``segments`` (M, 2, 2) px: one geometry."""
    if len(segments) == 0:
        return shapely.MultiLineString()
    # One unary snap-rounding overlay of the segments as few long trails; plain
    # shapely.node is not robust here (it fails to converge on near-coincident
    # isophotes), snap rounding is.  (Simplifying the lines, even by 0.005 px, lost
    # closing vertices on the elephant: not done.)
    return shapely.union_all(shapely.multilinestrings(trails(segments)), grid_size=snap)


def _edges(network) -> np.ndarray:
    """The network's edges as an array of LineStrings."""
    parts = shapely.get_parts(network)
    return parts[shapely.get_type_id(parts) == 1]


def nearest_segments(points: np.ndarray, segments: np.ndarray, tol: float, tree=None):
    """For points (N, 2) px, the nearest of ``segments`` (M, 2, 2) px within ``tol`` px:
    (K,) point indices and (K,) segment indices, each point at most once.  ``tree``: an
    STRtree of the segments' LineStrings, if the caller has one (the tree only proposes
    pairs by their boxes; the distances are plain numpy, far cheaper than per-pair
    GEOS nearest queries)."""
    if len(points) == 0 or len(segments) == 0:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    tree = tree if tree is not None else shapely.STRtree(shapely.linestrings(segments))
    qi, si = tree.query(shapely.box(points[:, 0] - tol, points[:, 1] - tol,
                                    points[:, 0] + tol, points[:, 1] + tol))
    a, e = segments[si, 0], segments[si, 1] - segments[si, 0]
    ee = np.einsum("ij,ij->i", e, e)
    w = points[qi] - a
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.clip(np.where(ee > 0, np.einsum("ij,ij->i", w, e) / ee, 0.0), 0.0, 1.0)
    d = np.linalg.norm(w - t[:, None] * e, axis=1)
    ok = np.flatnonzero(d <= tol)
    b = ok[_best(qi[ok], d[ok])]
    return qi[b], si[b]


def _best(q: np.ndarray, d: np.ndarray) -> np.ndarray:
    """Indices of the pairs with the smallest ``d`` per query ``q`` (ties: the first)."""
    order = np.lexsort((d, q))
    return order[np.r_[True, q[order][1:] != q[order][:-1]]] if len(q) else order


def gap_connectors(segments: np.ndarray, close: float, tree=None) -> tuple[np.ndarray,
                                                                            np.ndarray]:
    """(K, 2, 2) px segments closing the gaps at free curve ends of ``segments``
    (M, 2, 2) px, and (K,) the free end each starts from.

    A free end (an end no other segment shares) is extended straight ahead, along its
    segment, up to ``close`` px, to the first segment it meets; it is joined to the
    nearest point of another segment within ``close`` px that lies less than 90 degrees
    off that direction; and to the nearest other free end within 2 ``close`` px that
    lies within 60 degrees ahead of it and looks back at it (the pieces of a curve that
    visibility broke into dashes).  ``tree``: an STRtree of the segments' LineStrings,
    if the caller has one.  The geometry is plain numpy on candidate pairs from the
    tree's boxes (shapely's per-pair intersection and shortest_line were most of the
    cost: knot2 65 ms, now 20 ms).
    """
    from scipy.spatial import cKDTree  # imported when used: scipy.spatial costs 0.2 s
    none = np.zeros((0, 2, 2)), np.zeros(0, np.int64)
    if len(segments) == 0 or close <= 0:
        return none
    ends = segments.reshape(-1, 2)
    key = np.round(ends / 1e-9).astype(np.int64)
    # ends shared by no other segment (a lexsort: np.unique along an axis is 5x slower)
    order = np.lexsort((key[:, 1], key[:, 0]))
    ks = key[order]
    same = np.all(ks[1:] == ks[:-1], axis=1)
    lone = ~(np.r_[same, False] | np.r_[False, same])
    free = np.sort(order[lone])
    if len(free) == 0:
        return none
    own, p = free // 2, ends[free]
    out_dir = p - ends[free ^ 1]  # from the segment's other end: straight ahead
    out_dir /= np.maximum(np.linalg.norm(out_dir, axis=1, keepdims=True), 1e-300)
    tree = tree if tree is not None else shapely.STRtree(shapely.linestrings(segments))
    qi, si = tree.query(shapely.box(p[:, 0] - close, p[:, 1] - close,
                                    p[:, 0] + close, p[:, 1] + close))
    keep = si != own[qi]
    qi, si = qi[keep], si[keep]
    a, e = segments[si, 0], segments[si, 1] - segments[si, 0]
    pq, dq = p[qi], out_dir[qi]
    found = []
    # 1. straight extensions: the nearest crossing ahead (p + s dir = a + u e)
    den = dq[:, 0] * e[:, 1] - dq[:, 1] * e[:, 0]
    w = a - pq
    with np.errstate(divide="ignore", invalid="ignore"):
        s = (w[:, 0] * e[:, 1] - w[:, 1] * e[:, 0]) / den
        u = (w[:, 0] * dq[:, 1] - w[:, 1] * dq[:, 0]) / den
    hit = np.flatnonzero((den != 0) & (s >= 1e-6) & (s <= close) & (u >= 0) & (u <= 1))
    b = hit[_best(qi[hit], s[hit])]
    found.append((qi[b], a[b] + u[b, None] * e[b]))
    # 2. and the nearest point ahead within close (a connector only ever splits a face,
    # so a second one where the first was enough costs nothing after merging)
    ee = np.einsum("ij,ij->i", e, e)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.clip(np.where(ee > 0, np.einsum("ij,ij->i", -w, e) / ee, 0.0), 0.0, 1.0)
    near = a + t[:, None] * e
    v = near - pq
    d = np.linalg.norm(v, axis=1)
    ok = np.flatnonzero((d <= close) & (d > 0) & (np.einsum("ij,ij->i", v, dq) > 0))
    b = ok[_best(qi[ok], d[ok])]
    found.append((qi[b], near[b]))
    # 3. and the nearest other free end within twice ``close`` that lies ahead and looks
    # back (a curve broken into dashes by visibility: its pieces join each other first)
    if len(free) > 1:
        pairs = cKDTree(p).query_pairs(2.0 * close, output_type="ndarray")
        qi = np.r_[pairs[:, 0], pairs[:, 1]]
        fi = np.r_[pairs[:, 1], pairs[:, 0]]
        keep = own[qi] != own[fi]
        qi, fi = qi[keep], fi[keep]
        v = p[fi] - p[qi]
        d = np.linalg.norm(v, axis=1)
        facing = (np.einsum("ij,ij->i", v, out_dir[qi]) > 0.5 * d) & \
            (np.einsum("ij,ij->i", -v, out_dir[fi]) > 0.5 * d)
        qi, fi, d = qi[facing], fi[facing], d[facing]
        b = _best(qi, d)
        found.append((qi[b], p[fi[b]]))
    which = np.concatenate([f[0] for f in found])
    to = np.concatenate([f[1] for f in found])
    return np.stack([p[which], to], axis=1), which


def faces(segments: np.ndarray, snap: float, close: float, lines=None,
          tree=None) -> tuple[np.ndarray, dict]:
    """The faces of the arrangement of ``segments`` (M, 2, 2) px as Polygons (px), and
    counts: input segments, noded edges, gap connectors.  ``lines``: the segments as
    (M,) LineStrings and ``tree`` an STRtree of them, if the caller has them."""
    lines = shapely.linestrings(segments) if lines is None else lines
    tree = shapely.STRtree(lines) if tree is None else tree
    # free ends are found on the raw segments (consecutive pieces of a curve share their
    # ends exactly), so the costly snap-rounding overlay runs once, connectors included
    joins, _ = gap_connectors(segments, close, tree)
    network = node(np.concatenate([segments, joins]), snap)
    # a line network goes to polygonize whole (splitting it into an array of edges first
    # costs a third of polygonize itself); a mixed collection is filtered to its lines
    lined = shapely.get_type_id(network) in (1, 5)
    edges = [network] if lined else _edges(network)
    n_edges = int(shapely.get_num_geometries(network)) if lined else len(edges)
    polys = shapely.get_parts(shapely.polygonize(edges)) if n_edges else np.zeros(0, object)
    polys = polys[shapely.area(polys) > 0] if len(polys) else polys
    return polys, {"segments": int(len(segments)), "edges": n_edges,
                   "gap_joins": int(len(joins)), "faces": int(len(polys))}
