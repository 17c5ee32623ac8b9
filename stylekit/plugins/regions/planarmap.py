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


def node(segments: np.ndarray, snap: float):
    """The noded, snap-rounded network of ``segments`` (M, 2, 2) px: one geometry."""
    if len(segments) == 0:
        return shapely.MultiLineString()
    # Pieces are first merged into long lines where they meet end to end (line_merge):
    # the overlay's cost grows with the number of separate lines far more than with their
    # vertices (bunny00: 2.2 s for 18K two-point lines, 0.3 s merged).  (Simplifying them
    # too, even by 0.005 px, lost closing vertices on the elephant: not done.)  Then one
    # unary snap-rounding overlay nodes it; plain shapely.node is not robust here (it
    # fails to converge on near-coincident isophotes), snap rounding is.
    ml = shapely.line_merge(shapely.multilinestrings(shapely.linestrings(segments)))
    return shapely.union_all(ml, grid_size=snap)


def _edges(network) -> np.ndarray:
    """The network's edges as an array of LineStrings."""
    parts = shapely.get_parts(network)
    return parts[shapely.get_type_id(parts) == 1]


def gap_connectors(network, close: float) -> np.ndarray:
    """(K, 2, 2) px segments closing the gaps at free curve ends.

    A free end (an end no other edge shares) is extended straight ahead, along the
    direction of its last pixel of curve, up to ``close`` px, to the first edge it meets;
    it is joined to the nearest point of another edge within ``close`` px that lies less
    than 90 degrees off that direction; and to the nearest other free end within
    2 ``close`` px that lies within 60 degrees ahead of it and looks back at it (the
    pieces of a curve that visibility broke into dashes).
    """
    lines = _edges(network)
    if len(lines) == 0 or close <= 0:
        return np.zeros((0, 2, 2))
    coords, which = shapely.get_coordinates(lines, return_index=True)
    first = np.r_[0, np.flatnonzero(which[1:] != which[:-1]) + 1]
    last = np.r_[first[1:] - 1, len(which) - 1]
    ends = np.concatenate([first, last])
    key = np.round(coords[ends] / 1e-9).astype(np.int64)
    _, inv, count = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    free = np.flatnonzero(count[inv.ravel()] == 1)
    if len(free) == 0:
        return np.zeros((0, 2, 2))
    own = which[ends[free]]
    at_start = free < len(first)
    p = coords[ends[free]]
    length = shapely.length(lines[own])
    back = shapely.get_coordinates(shapely.line_interpolate_point(
        lines[own], np.where(at_start, np.minimum(1.0, length), np.maximum(length - 1.0, 0.0))))
    out_dir = p - back
    out_dir /= np.maximum(np.linalg.norm(out_dir, axis=1, keepdims=True), 1e-300)
    tree = shapely.STRtree(lines)
    # 1. straight extensions: the nearest crossing ahead
    probe = shapely.linestrings(np.stack([p + 1e-6 * out_dir, p + close * out_dir], axis=1))
    qi, li = tree.query(probe, predicate="intersects")
    keep = li != own[qi]
    qi, li = qi[keep], li[keep]
    joins = {}
    if len(qi):
        hit = shapely.intersection(probe[qi], lines[li])
        d = shapely.distance(shapely.points(p[qi]), hit)
        order = np.lexsort((d, qi))
        qi, hit, d = qi[order], hit[order], d[order]
        best = np.r_[True, qi[1:] != qi[:-1]]
        for q, h in zip(qi[best], hit[best]):
            pts = shapely.get_coordinates(h)
            k = np.argmin(np.linalg.norm(pts - p[q], axis=1))
            joins[int(q)] = pts[k]
    # 2. and the nearest point ahead within close (a connector only ever splits a face,
    # so a second one where the first was enough costs nothing after merging)
    near_joins = {}
    rest = np.arange(len(free))
    if len(rest):
        pts = shapely.points(p[rest])
        qi, li = tree.query(pts, predicate="dwithin", distance=close)
        keep = li != own[rest[qi]]
        qi, li = qi[keep], li[keep]
        if len(qi):
            near = shapely.get_coordinates(shapely.shortest_line(pts[qi], lines[li])) \
                .reshape(-1, 2, 2)
            v = near[:, 1] - near[:, 0]
            d = np.linalg.norm(v, axis=1)
            ahead = (np.einsum("ij,ij->i", v, out_dir[rest[qi]]) > 0) & (d > 0)
            qi, near, d = qi[ahead], near[ahead], d[ahead]
            order = np.lexsort((d, qi))
            qi, near = qi[order], near[order]
            best = np.r_[True, qi[1:] != qi[:-1]] if len(qi) else np.zeros(0, bool)
            for q, n in zip(qi[best], near[best]):
                near_joins[int(rest[q])] = n[1]
    # 3. and the nearest other free end within twice ``close`` that lies ahead and looks
    # back (a curve broken into dashes by visibility: its pieces join each other first)
    end_joins = {}
    if len(free) > 1:
        ftree = shapely.STRtree(shapely.points(p))
        qi, fi = ftree.query(shapely.points(p), predicate="dwithin", distance=2.0 * close)
        keep = (qi != fi) & (own[qi] != own[fi])
        qi, fi = qi[keep], fi[keep]
        v = p[fi] - p[qi]
        d = np.linalg.norm(v, axis=1)
        facing = (np.einsum("ij,ij->i", v, out_dir[qi]) > 0.5 * d) & \
            (np.einsum("ij,ij->i", -v, out_dir[fi]) > 0.5 * d)
        qi, fi, d = qi[facing], fi[facing], d[facing]
        order = np.lexsort((d, qi))
        qi, fi = qi[order], fi[order]
        best = np.r_[True, qi[1:] != qi[:-1]] if len(qi) else np.zeros(0, bool)
        for q, f in zip(qi[best], fi[best]):
            end_joins[int(q)] = p[f]
    out = [np.stack([p[i], j]) for d_ in (joins, near_joins, end_joins)
           for i, j in sorted(d_.items())]
    return np.asarray(out).reshape(-1, 2, 2)


def faces(segments: np.ndarray, snap: float, close: float) -> tuple[np.ndarray, dict]:
    """The faces of the arrangement of ``segments`` (M, 2, 2) px as Polygons (px), and
    counts: input segments, noded edges, gap connectors."""
    # free ends are found on the raw segments (consecutive pieces of a curve share their
    # ends exactly), so the costly snap-rounding overlay runs once, connectors included
    joins = gap_connectors(shapely.linestrings(segments), close) if len(segments) else \
        np.zeros((0, 2, 2))
    network = node(np.concatenate([segments, joins]) if len(joins) else segments, snap)
    edges = _edges(network)
    polys = shapely.get_parts(shapely.polygonize(edges)) if len(edges) else np.zeros(0, object)
    polys = polys[shapely.area(polys) > 0] if len(polys) else polys
    return polys, {"segments": int(len(segments)), "edges": int(len(edges)),
                   "gap_joins": int(len(joins)), "faces": int(len(polys))}
