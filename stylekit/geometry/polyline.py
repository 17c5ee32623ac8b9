"""2D polyline geometry over all curves at once (screen space, px): segment normals,
per-point normals and turning angles, and segment crossings.  Curves are CSR
polylines: point ranges ``offsets[i]:offsets[i + 1]``.
"""
from __future__ import annotations

import numpy as np


def perpendicular(d: np.ndarray) -> np.ndarray:
    """(M, 2) unit left-hand perpendiculars (-dy, dx) of 2D vectors ``d`` (M, 2); a zero
    vector gives a zero row.

    >>> perpendicular(np.array([[2.0, 0.0]])).tolist()
    [[-0.0, 1.0]]
    """
    p = np.stack([-d[:, 1], d[:, 0]], axis=1)
    return p / np.maximum(np.linalg.norm(p, axis=1, keepdims=True), 1e-300)


def point_normals(screen: np.ndarray, offsets: np.ndarray) -> np.ndarray:
    """(N, 2) unit perpendiculars of each curve's tangent at its points: central
    differences inside a curve, one-sided at its ends (units: none; y down as ``screen``).
    """
    n = len(screen)
    cid = np.repeat(np.arange(len(offsets) - 1), np.diff(offsets))
    nxt = np.minimum(np.arange(n) + 1, offsets[1:][cid] - 1)
    prv = np.maximum(np.arange(n) - 1, offsets[:-1][cid])
    return perpendicular(screen[nxt] - screen[prv])


def interior_cosines(screen: np.ndarray, here: np.ndarray, prev: np.ndarray,
                     nxt: np.ndarray) -> np.ndarray:
    """(M,) cosine of the interior angle at points ``here`` between the directions to
    ``prev`` and to ``nxt`` (point indices into ``screen`` (N, 2) px); NaN where a
    neighbour coincides with the point.  -1 is straight on, 1 a full switchback."""
    d0, d1 = screen[prev] - screen[here], screen[nxt] - screen[here]
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.einsum("ij,ij->i", d0, d1) / (np.linalg.norm(d0, axis=1) *
                                               np.linalg.norm(d1, axis=1))


def crossing_params(screen: np.ndarray, a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Where segments a -> a + 1 (point indices into ``screen`` (N, 2) px) cross the
    others: (K,) segment index (into ``a``) and (K,) screen fraction in (0, 1) along it,
    one row per proper crossing.  The STRtree proposes pairs by their boxes only; the
    exact segment-segment test is numpy on all pairs at once (GEOS's per-pair
    ``intersects`` predicate was most of the cost, and the parameters are needed anyway)."""
    import shapely

    if len(a) < 2:
        return np.zeros(0, np.int64), np.zeros(0)
    p0, p1 = screen[a], screen[a + 1]
    ok = np.all(np.isfinite(p0), axis=1) & np.all(np.isfinite(p1), axis=1)
    p0, p1 = np.where(ok[:, None], p0, 0.0), np.where(ok[:, None], p1, 0.0)
    segs = shapely.linestrings(np.stack([p0, p1], axis=1))
    i, j = shapely.STRtree(segs).query(segs)  # envelopes only
    # each pair once: the pair (j, i) has the parameters (u, t) of (i, j) bit for bit
    # (only signs flip), so both segments' crossings come from one computation
    keep = (i < j) & ok[i] & ok[j]
    i, j = i[keep], j[keep]
    d1, d2 = p1[i] - p0[i], p1[j] - p0[j]
    den = d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]
    w = p0[j] - p0[i]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (w[:, 0] * d2[:, 1] - w[:, 1] * d2[:, 0]) / den
        u = (w[:, 0] * d1[:, 1] - w[:, 1] * d1[:, 0]) / den
    big = np.abs(den) > 1e-12
    on_i = big & (t > 1e-9) & (t < 1 - 1e-9) & (u >= 0) & (u <= 1)
    on_j = big & (u > 1e-9) & (u < 1 - 1e-9) & (t >= 0) & (t <= 1)
    return np.r_[i[on_i], j[on_j]], np.r_[t[on_i], u[on_j]]


def touching_segments(screen: np.ndarray, a: np.ndarray, cid: np.ndarray) -> np.ndarray:
    """Segments a -> a + 1 that touch or cross another segment on screen (not the ones
    next to them along their own curve): (K,) unique indices into ``a``.  The textbook
    orientation test, with touching and collinear overlaps counted.

    :param cid: (N,) curve of each point.
    """
    import shapely

    if len(a) < 2:
        return np.zeros(0, np.int64)
    s = screen
    segs = shapely.linestrings(np.stack([s[a], s[a + 1]], axis=1))
    # box candidates from shapely's tree; neighbours along a curve always touch and are
    # dropped before the exact test, which is done here for all pairs at once (shapely's
    # per-pair predicate was 80 % of the time)
    i, j = shapely.STRtree(segs).query(segs)
    keep = (i < j) & ~((cid[a[i]] == cid[a[j]]) & (np.abs(a[i] - a[j]) <= 1))
    i, j = i[keep], j[keep]
    p0, p1, q0, q1 = s[a[i]], s[a[i] + 1], s[a[j]], s[a[j] + 1]

    def orient(u, v, w):
        return np.sign((v[:, 0] - u[:, 0]) * (w[:, 1] - u[:, 1]) -
                       (v[:, 1] - u[:, 1]) * (w[:, 0] - u[:, 0]))

    def within(u, v, w):  # w inside the box of u..v (w collinear with them)
        return np.all((np.minimum(u, v) <= w) & (w <= np.maximum(u, v)), axis=1)
    o1, o2, o3, o4 = orient(p0, p1, q0), orient(p0, p1, q1), orient(q0, q1, p0), \
        orient(q0, q1, p1)
    proper = ((o1 * o2 < 0) & (o3 * o4 < 0)) | ((o1 == 0) & within(p0, p1, q0)) | \
        ((o2 == 0) & within(p0, p1, q1)) | ((o3 == 0) & within(q0, q1, p0)) | \
        ((o4 == 0) & within(q0, q1, p1))
    return np.unique(np.r_[i[proper], j[proper]])


def close_pairs(points: np.ndarray, r: float) -> np.ndarray:
    """(K, 2) int64 pairs ``i < j`` of 2D points (N, 2) at most ``r`` apart (px; squared
    distance ``dx*dx + dy*dy <= r*r``: the pairs ``cKDTree.query_pairs`` finds), sorted.

    Points are binned in cells of side ``r``; each point meets the points of its own
    cell and of the 8 around it (numpy only: importing scipy.spatial costs a short
    render 0.2-0.3 s).  Non-finite points pair with nothing."""
    points = np.asarray(points, np.float64).reshape(-1, 2)
    ok = np.flatnonzero(np.all(np.isfinite(points), axis=1))
    if len(ok) < 2 or not r >= 0:
        return np.zeros((0, 2), np.int64)
    p = points[ok]
    lo = p.min(axis=0)
    # cells at least r wide (any wider size finds the same pairs, only slower), and no
    # more than 2**28 of them across, so that the keys fit in int64
    size = max(r, float(np.max(p.max(axis=0) - lo)) / 2.0 ** 28, 1e-300)
    cell = np.floor((p - lo) / size).astype(np.int64)
    width = int(cell[:, 1].max()) + 3  # a row and a column of empty cells all round
    key = (cell[:, 0] + 1) * width + cell[:, 1] + 1
    order = np.argsort(key, kind="stable")
    ks = key[order]
    out = []
    for dx in (-1, 0, 1):
        for dy in (-1, 0, 1):
            want = key + dx * width + dy
            lo = np.searchsorted(ks, want, "left")
            cnt = np.searchsorted(ks, want, "right") - lo
            a = np.repeat(np.arange(len(p)), cnt)
            b = order[np.repeat(lo - np.cumsum(cnt) + cnt, cnt) + np.arange(cnt.sum())]
            keep = a < b
            a, b = a[keep], b[keep]
            d = p[a] - p[b]
            near = d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1] <= r * r
            out.append(np.stack([a[near], b[near]], axis=1))
    pairs = ok[np.concatenate(out)]
    return pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))]


def segment_samples(a: np.ndarray, b: np.ndarray, step: float, offset: float = 0.0):
    """Points along the segments ``a[i]`` -> ``b[i]`` ((S, 2) each, px), each segment cut
    into ``n = ceil(length / step)`` (at least 1) equal pieces: the points at
    ``t = (j + offset) / n``, j = 0 .. n - 1 (``offset`` 0: the pieces' starts, 0.5: their
    middles), (K, 2) px, and the length each piece stands for, (K,) px."""
    d = b - a
    length = np.linalg.norm(d, axis=1)
    n = np.maximum(np.ceil(length / step), 1).astype(int)
    k = np.repeat(np.arange(len(a)), n)
    t = (np.arange(n.sum()) - np.repeat(np.cumsum(n) - n, n) + offset) / n[k]
    return a[k] + t[:, None] * d[k], length[k] / n[k]


def arc_lengths(points: np.ndarray, offsets: np.ndarray) -> np.ndarray:
    """(N,) px along each polyline of a set (``points`` (N, 2) px, polyline ``c`` being
    ``points[offsets[c]:offsets[c + 1]]``) from its first point; a step to or from a
    non-finite point counts 0."""
    n = len(points)
    step = np.zeros(n)
    if n > 1:
        step[1:] = np.linalg.norm(np.diff(points, axis=0), axis=1)
    step[offsets[:-1][offsets[:-1] < n]] = 0.0  # no length across polylines
    step[~np.isfinite(step)] = 0.0
    arc = np.cumsum(step)
    return arc - arc[np.repeat(offsets[:-1], np.diff(offsets))]
