"""The planar map of visible boundary curves, in image space (vector-art paper, 3.2).

Every visible boundary segment goes into one GEOS overlay with snap rounding
(``shapely.union_all(..., grid_size=snap)``): it nodes the segments at every crossing,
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
from scipy.spatial import cKDTree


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


def node(lines: np.ndarray, snap: float, extra=()):
    """The noded, snap-rounded network of ``lines`` (M,) LineStrings px, which are merged
    where they meet end to end, and of the ``extra`` LineStrings: one geometry."""
    if len(lines) == 0 and len(extra) == 0:
        return shapely.MultiLineString()
    # Pieces are first merged into long lines where they meet end to end (line_merge):
    # the overlay's cost grows with the number of separate lines far more than with their
    # vertices (bunny00: 2.2 s for 18K two-point lines, 0.3 s merged).  (Simplifying them
    # too, even by 0.005 px, lost closing vertices on the elephant: not done.)  Then one
    # unary snap-rounding overlay nodes it; plain shapely.node is not robust here (it
    # fails to converge on near-coincident isophotes), snap rounding is.
    ml = shapely.line_merge(shapely.multilinestrings(lines))
    if len(extra):
        ml = shapely.multilinestrings(np.concatenate([shapely.get_parts(ml), extra]))
    return shapely.union_all(ml, grid_size=snap)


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
    none = np.zeros((0, 2, 2)), np.zeros(0, np.int64)
    if len(segments) == 0 or close <= 0:
        return none
    ends = segments.reshape(-1, 2)
    key = np.round(ends / 1e-9).astype(np.int64)
    _, inv, count = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    free = np.flatnonzero(count[inv.ravel()] == 1)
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
    joins, end = gap_connectors(segments, close, tree)
    # the overlay pays per separate line: a free end's first connector continues its curve
    # (line_merge joins them), its other ones become one line through the end
    order = np.argsort(end, kind="stable")
    joins, end = joins[order], end[order]
    first = np.r_[True, end[1:] != end[:-1]] if len(end) else np.zeros(0, bool)
    rest = np.flatnonzero(~first)
    extra = []
    if len(rest):
        two = np.r_[end[rest[1:]] == end[rest[:-1]], False]  # a second and a third
        pair = rest[two]
        single = np.setdiff1d(rest, np.r_[pair, pair + 1])
        extra = np.concatenate([
            shapely.linestrings(np.stack([joins[pair, 1], joins[pair, 0], joins[pair + 1, 1]],
                                         axis=1)),
            shapely.linestrings(joins[single])])
    network = node(np.concatenate([lines, shapely.linestrings(joins[first])]), snap, extra)
    # a line network goes to polygonize whole (splitting it into an array of edges first
    # costs a third of polygonize itself); a mixed collection is filtered to its lines
    lined = shapely.get_type_id(network) in (1, 5)
    edges = [network] if lined else _edges(network)
    n_edges = int(shapely.get_num_geometries(network)) if lined else len(edges)
    polys = shapely.get_parts(shapely.polygonize(edges)) if n_edges else np.zeros(0, object)
    polys = polys[shapely.area(polys) > 0] if len(polys) else polys
    return polys, {"segments": int(len(segments)), "edges": n_edges,
                   "gap_joins": int(len(joins)), "faces": int(len(polys))}
