"""Cubic Bézier fitting of screen-space polylines (px), for region boundaries and strokes.

Schneider's algorithm ("An Algorithm for Automatically Fitting Digitized Curves",
Graphics Gems, 1990), angle-thresholded as in Eisemann et al. ("Stylized Vector Art from
3D Models with Region Support", 2008): the polyline is cut at its corners (:func:`corners`),
and each piece between corners is fitted with chord-length parameters, least-squares
inner control points along fixed end tangents, Newton-Raphson reparametrisation, and a
split at the point of largest error, where both halves share one tangent (G1).

All pieces of all polylines are fitted together: one numpy pass per round of splitting
over every segment still open, so the Python overhead does not grow with the number of
segments.  A segment is accepted when every input point it covers lies within
``tolerance`` px of the curve point at that point's parameter (an upper bound on its
distance to the curve), and the curve halfway between two consecutive points lies within
``tolerance`` of their chord (so it cannot loop away between points that it meets);
a span between two adjacent points is always accepted (it has nothing to split).

Deterministic: no randomness, and every sum runs over one polyline's own values in a
fixed order, so a polyline gives the same bits whatever it is batched with.
"""
from __future__ import annotations

import numpy as np

#: half-width of the neighbourhood (px of arc length) that directions are measured over,
#: so that sub-pixel noise on a dense polyline neither makes corners nor tilts tangents
SUPPORT_PX = 2.0
#: segments whose error is within this many tolerances are reparametrised before splitting
_REPARAM_FACTOR = 4.0
_TINY = 1e-12


def corners(points, closed: bool, angle_deg: float, support_px: float = SUPPORT_PX) -> np.ndarray:
    """Indices of the points of an (N, 2) px polyline where it turns by more than
    ``angle_deg`` degrees, sorted.

    The turn at a point is the angle between the chord from the point ``support_px``
    px of arc length behind it and the chord to the point ``support_px`` ahead (the
    adjacent points where segments are longer; a ring's support is capped at a third of
    its length), so noise much smaller than the support does not register.  Of the
    points above the threshold only the largest turn strictly inside its support is kept
    (the first one on ties).  An open polyline's two ends are always included; a closed
    one is a ring (its last point joins its first).

    >>> sq = np.array([[0, 0], [10, 0], [10, 10], [0, 10]], float)
    >>> corners(sq, True, 60.0).tolist(), corners(sq[:3], False, 60.0).tolist()
    ([0, 1, 2, 3], [0, 1, 2])
    """
    p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    offsets = np.array([0, len(p)])
    mask, _ = _corner_mask(p, offsets, np.array([bool(closed)]), angle_deg, support_px)
    return np.flatnonzero(mask)


def _corner_mask(P, offsets, closed, angle_deg, s):
    """Corners of many polylines at once (CSR: points ``offsets[k]:offsets[k + 1]`` of
    P (N, 2) px, ``closed`` (K,)): (N,) bool, and (N, 2) unit tangents at the points
    (the chord between their support neighbours; zero where undefined)."""
    n = np.diff(offsets)
    K = len(n)
    if len(P) == 0:
        return np.zeros(0, bool), np.zeros((0, 2))
    pid = np.repeat(np.arange(K), n)
    local = np.arange(len(P)) - offsets[pid]
    ring = closed & (n >= 2)
    nxt = np.where(local + 1 < n[pid], np.arange(len(P)) + 1, offsets[pid])
    step = np.linalg.norm(P[nxt] - P, axis=1)
    step[~ring[pid] & (local == n[pid] - 1)] = 0.0  # an open end closes nothing
    cum = _seg_cumsum(np.where(local > 0, np.r_[0.0, step[:-1]], 0.0), offsets[:-1], n)
    length = np.bincount(pid, step, K)
    # rings are laid out three times (laps -1, 0, 1) so the support can wrap around
    laps = np.where(ring, 3, 1)
    ext_n = laps * n
    ext_start = np.r_[0, np.cumsum(ext_n)[:-1]]
    epid = np.repeat(np.arange(K), ext_n)
    elocal = np.arange(ext_n.sum()) - ext_start[epid]
    ept = offsets[:-1][epid] + elocal % n[epid]
    lap = elocal // n[epid] - ring[epid]
    ecum = cum[ept] + lap * length[epid]
    sup = np.where(ring, np.minimum(s, length / 3.0), s)
    q = ext_start[pid] + np.where(ring[pid], n[pid], 0) + local  # each point's ext index
    sq = sup[pid]
    behind = _seg_search(epid, ecum, pid, ecum[q] - sq, "right") - 1
    ahead = _seg_search(epid, ecum, pid, ecum[q] + sq, "left")
    lo_b = np.where(ring[pid], q - n[pid] + 1, ext_start[pid])
    hi_a = np.where(ring[pid], q + n[pid] - 1, ext_start[pid] + n[pid] - 1)
    behind = np.clip(behind, lo_b, np.maximum(q - 1, lo_b))
    ahead = np.clip(ahead, np.minimum(q + 1, hi_a), hi_a)
    pb, pa = P[ept[behind]], P[ept[ahead]]
    d_in, d_out = P - pb, pa - P
    cross = d_in[:, 0] * d_out[:, 1] - d_in[:, 1] * d_out[:, 0]
    turn = np.abs(np.arctan2(cross, np.einsum("ij,ij->i", d_in, d_out)))
    ok = (np.linalg.norm(d_in, axis=1) > _TINY) & (np.linalg.norm(d_out, axis=1) > _TINY)
    turn = np.where(ok, turn, 0.0)  # a coincident neighbour or an open end: no direction
    # keep a point only if its turn is the largest strictly inside its support
    eturn = np.r_[turn[ept], -1.0]
    before = _range_max(eturn, behind + 1, q)
    after = _range_max(eturn, q + 1, ahead)
    mask = (turn > np.radians(angle_deg)) & (turn > before) & (turn >= after)
    mask |= ~closed[pid] & ((local == 0) | (local == n[pid] - 1))
    return mask, _unit(pa - pb)


def _range_max(x, a, b) -> np.ndarray:
    """max(x[a_i:b_i]) for each i, -inf for an empty range (x ends with a sentinel)."""
    if len(a) == 0:
        return np.zeros(0)
    idx = np.empty(2 * len(a), np.int64)
    idx[0::2], idx[1::2] = a, np.maximum(a, b)
    m = np.maximum.reduceat(x, np.minimum(idx, len(x) - 1))[0::2]
    return np.where(b > a, m, -np.inf)


def fit_polyline(points, closed: bool = False, tolerance: float = 0.5,
                 corner_angle: float = 60.0, max_iter: int = 4) -> np.ndarray:
    """Fit an (N, 2) px polyline with cubic Béziers: (M, 4, 2) segments (P0, C1, C2, P3) px.

    Consecutive segments share end points exactly (a closed one's last segment ends
    exactly at its first one's start); every input point lies within ``tolerance`` px
    of the curve; the :func:`corners` turning more than ``corner_angle`` degrees are
    segment joints, and the curve is G1 everywhere else (a closed ring without corners
    starts at its point 0 and is G1 there too).  Repeated points are dropped; a single
    distinct point gives one zero-length segment, two give a straight one.
    ``max_iter`` bounds the Newton-Raphson reparametrisations before a segment is split.

    >>> seg = fit_polyline(np.array([[0.0, 0.0], [3.0, 0.0]]))
    >>> seg.round(6).tolist()
    [[[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [3.0, 0.0]]]
    """
    return fit_shared([points], [closed], tolerance, corner_angle, max_iter)[0]


def fit_shared(polylines, closed_flags, tolerance: float = 0.5, corner_angle: float = 60.0,
               max_iter: int = 4) -> list:
    """:func:`fit_polyline` for many polylines at once: a list of (M_i, 4, 2) px arrays.

    Each polyline is fitted independently, exactly as :func:`fit_polyline` would (so a
    boundary two regions share, passed once, gives both the very same curve: the caller
    dedups shared boundaries and reuses the result); they are only batched together so
    that corner finding and fitting run as a few vectorised passes over all of them.
    """
    if not tolerance > 0:
        raise ValueError(f"tolerance must be positive (px), got {tolerance}")
    arrays = [_checked(p) for p in polylines]
    closed = np.array([bool(c) for c in closed_flags], dtype=bool)
    if len(closed) != len(arrays):
        raise ValueError("one closed flag per polyline")
    if not arrays:
        return []
    P, offsets, closed = _clean(arrays, closed)
    run_pts, sizes, run_pid, ring_t = _runs(P, offsets, closed, corner_angle)
    segs, seg_run = _fit_runs(run_pts, sizes, ring_t, float(tolerance), int(max_iter))
    bounds = np.searchsorted(run_pid[seg_run], np.arange(len(arrays) + 1))
    return [segs[bounds[k]:bounds[k + 1]] for k in range(len(arrays))]


def _checked(points) -> np.ndarray:
    p = np.asarray(points, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 2 or len(p) == 0:
        raise ValueError(f"points must be a non-empty (N, 2) array of px, got {p.shape}")
    if not np.all(np.isfinite(p)):
        raise ValueError("points must be finite")
    return p


def _clean(arrays, closed):
    """Concatenate the polylines (CSR) without repeated points: consecutive repeats carry
    no direction, and a ring's repeated first point is its closure.  A single point
    becomes a ring (it gives one zero-length segment either way)."""
    P = np.concatenate(arrays)
    n = np.array([len(a) for a in arrays])
    first = np.r_[0, np.cumsum(n)[:-1]]
    keep = np.ones(len(P), bool)
    keep[1:] = np.any(P[1:] != P[:-1], axis=1)
    keep[first] = True
    pid = np.repeat(np.arange(len(n)), n)
    kept = np.bincount(pid[keep], minlength=len(n))
    last = np.maximum.reduceat(np.where(keep, np.arange(len(P)), -1), first)
    drop = closed & (kept > 1) & np.all(P[last] == P[first], axis=1)
    keep[last[drop]] = False
    P, n = P[keep], kept - drop
    return P, np.r_[0, np.cumsum(n)], closed | (n == 1)


def _runs(P, offsets, closed, corner_angle):
    """The pieces between corners: their points end to end (each piece from joint to
    joint, so joints appear in both pieces), (R,) number of points of each, (R,)
    polyline of each, and (R, 2) the unit tangent both ends of a ring without corners
    share (NaN for the other runs, whose end tangents are one-sided)."""
    n = np.diff(offsets)
    K = len(n)
    mask, tangent = _corner_mask(P, offsets, closed, corner_angle, SUPPORT_PX)
    pid = np.repeat(np.arange(K), n)
    # a ring without corners starts (and ends) at its point 0
    has = np.bincount(pid[mask], minlength=K) > 0
    smooth = closed & ~has
    mask[offsets[:-1][smooth]] = True
    joint = np.flatnonzero(mask)
    jp = pid[joint]
    same = np.r_[jp[1:] == jp[:-1], False]
    first_joint = joint[np.searchsorted(jp, jp)]
    # the next joint along the same polyline; a ring's last one wraps to its first
    nxt = np.where(same, np.r_[joint[1:], 0], first_joint + n[jp])
    start = same | closed[jp]  # an open polyline's last joint starts no run
    a, b, rp = joint[start], nxt[start], jp[start]
    sizes = b - a + 1
    rid = np.repeat(np.arange(len(a)), sizes)
    k = a[rid] + np.arange(sizes.sum()) - np.r_[0, np.cumsum(sizes)[:-1]][rid]
    base = offsets[:-1][rp][rid]
    idx = base + (k - base) % n[rp][rid]
    ring_t = np.where(smooth[rp][:, None], tangent[a], np.nan)
    # a ring without corners needs a join direction even where none is defined
    ring_t[smooth[rp] & ~np.any(ring_t != 0, axis=1)] = (1.0, 0.0)
    return P[idx], sizes, rp, ring_t


def _seg_cumsum(x, first, sizes) -> np.ndarray:
    """Cumulative sums of x (N,) restarted at every segment ``first[k]`` (``sizes[k]``
    long), each summed from its own start: a segment's sums never depend on the other
    segments (so fitting in a batch gives the very same bits as fitting alone).  Rows
    of equal-ish length (by powers of two) are summed as one padded 2D block."""
    out = np.empty(len(x))
    bucket = np.ceil(np.log2(np.maximum(sizes, 1))).astype(np.int64)
    for b in np.unique(bucket):
        sel = np.flatnonzero(bucket == b)
        width = np.arange(1 << int(b))
        valid = width < sizes[sel][:, None]
        idx = np.where(valid, first[sel][:, None] + width, 0)
        sums = np.cumsum(np.where(valid, x[idx], 0.0), axis=1)
        out[idx[valid]] = sums[valid]
    return out


def _seg_search(gid, val, qid, qval, side: str) -> np.ndarray:
    """``np.searchsorted`` of queries (qid, qval) in elements (gid, val) sorted by group
    then value, comparing within a group exactly (no global offsets to round)."""
    E = len(gid)
    first_q = side == "left"  # "left": a query goes before equal elements
    kind = np.r_[np.full(E, 1 if first_q else 0), np.full(len(qid), 0 if first_q else 1)]
    order = np.lexsort((kind, np.r_[val, qval], np.r_[gid, qid]))
    elements_before = np.cumsum(order < E)
    out = np.empty(len(qid), np.int64)
    is_q = order >= E
    out[order[is_q] - E] = elements_before[is_q]
    return out


def _unit(v) -> np.ndarray:
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return np.where(n > _TINY, v / np.maximum(n, _TINY), 0.0)


def _fit_runs(P, sizes, ring_t, tol, max_iter):
    """Fit every run (``sizes`` points each, end to end in P); returns (M, 4, 2)
    segments in run order and (M,) run of each."""
    if len(sizes) == 0:
        return np.zeros((0, 4, 2)), np.zeros(0, np.int64)
    start = np.r_[0, np.cumsum(sizes)[:-1]]
    end = start + sizes - 1
    T = _split_tangents(P, start, end)
    lo, hi = start.copy(), end.copy()
    t1, t2 = T[start], -T[end]
    ring = ~np.isnan(ring_t[:, 0])  # a ring without corners: one tangent at its join (G1)
    t1[ring], t2[ring] = ring_t[ring], -ring_t[ring]
    done_lo, done_ctrl = [], []
    while len(lo):
        ctrl, err, split = _fit_batch(P, lo, hi, t1, t2, tol, max_iter)
        ok = (err <= tol) | (hi - lo == 1)  # two points: nothing left to split
        done_lo.append(lo[ok])
        done_ctrl.append(ctrl[ok])
        bad = ~ok
        lo, hi, t1, t2, s = lo[bad], hi[bad], t1[bad], t2[bad], split[bad]
        s = np.clip(s, lo + 1, hi - 1)  # an interior point: both halves are smaller
        tc = T[s]
        lo, hi = np.r_[lo, s], np.r_[s, hi]
        t1, t2 = np.r_[t1, tc], np.r_[-tc, t2]
    seg_lo = np.concatenate(done_lo)
    order = np.argsort(seg_lo, kind="stable")
    segs = np.concatenate(done_ctrl)[order]
    seg_run = np.searchsorted(start, seg_lo[order], side="right") - 1
    return segs, seg_run


def _split_tangents(P, start, end):
    """(N, 2) unit forward tangents of the concatenated runs: the chord between the
    points SUPPORT_PX behind and ahead along the same run (one-sided at run ends)."""
    sizes = end - start + 1
    rid = np.repeat(np.arange(len(start)), sizes)
    step = np.r_[0.0, np.linalg.norm(np.diff(P, axis=0), axis=1)]
    step[start] = 0.0  # no arc length across runs
    cum = _seg_cumsum(step, start, sizes)
    i = np.arange(len(P))
    behind = np.clip(_seg_search(rid, cum, rid, cum - SUPPORT_PX, "right") - 1, start[rid],
                     np.maximum(i - 1, start[rid]))
    ahead = np.clip(_seg_search(rid, cum, rid, cum + SUPPORT_PX, "left"),
                    np.minimum(i + 1, end[rid]), end[rid])
    T = _unit(P[ahead] - P[behind])
    bad = ~np.any(T != 0, axis=1)
    if bad.any():  # a switchback or a zero-length run: the run's chord, else +x
        chord = _unit(P[end] - P[start])[rid[bad]]
        chord[~np.any(chord != 0, axis=1)] = (1.0, 0.0)
        T[bad] = chord
    return T


def _bernstein(u):
    v = 1.0 - u
    return v * v * v, 3 * u * v * v, 3 * u * u * v, u * u * u


def _eval(c, u):
    """Points (K, 2) of cubics c (K, 4, 2) at parameters u (K,)."""
    return np.einsum("kj,kjd->kd", np.stack(_bernstein(u), axis=1), c)


def _fit_batch(P, lo, hi, t1, t2, tol, max_iter):
    """One Schneider attempt on every segment lo..hi (inclusive indices into P) with
    unit end tangents t1 (forward at lo) and t2 (backward at hi): (S, 4, 2) control
    points, (S,) max error px (see :func:`_errors`) and (S,) index (into P) of the point
    to split at."""
    S = len(lo)
    sizes = hi - lo + 1
    first = np.r_[0, np.cumsum(sizes)[:-1]]
    sid = np.repeat(np.arange(S), sizes)
    local = np.arange(sizes.sum()) - first[sid]
    d = P[lo[sid] + local]
    # chord-length parameters
    step = np.r_[0.0, np.linalg.norm(np.diff(d, axis=0), axis=1)]
    step[first] = 0.0
    cum = _seg_cumsum(step, first, sizes)
    total = cum[first + sizes - 1]
    with np.errstate(invalid="ignore", divide="ignore"):
        u = np.where(total[sid] > _TINY, cum / total[sid], local / (sizes[sid] - 1.0))
    p0, p3 = P[lo], P[hi]
    ctrl = _generate(d, u, sid, S, p0, p3, t1, t2, total)
    err, worst = _errors(ctrl, d, u, sid, first, S, tol)
    last = first + sizes - 1
    for _ in range(max_iter):
        active = (err > tol) & (err < _REPARAM_FACTOR * tol)
        if not active.any():
            break
        pm = active[sid]
        pm[first] = pm[last] = False  # the ends stay at u = 0 and 1
        u[pm] = _newton(ctrl[sid[pm]], d[pm], u[pm])
        pts = active[sid]
        sub = np.flatnonzero(active)
        remap = np.cumsum(active) - 1
        c_new = _generate(d[pts], u[pts], remap[sid[pts]], len(sub), p0[sub], p3[sub],
                          t1[sub], t2[sub], total[sub])
        ctrl[sub] = c_new
        e_new, w_new = _errors(c_new, d[pts], u[pts], remap[sid[pts]],
                               np.r_[0, np.cumsum(sizes[sub])[:-1]], len(sub), tol)
        err[sub] = e_new
        worst[sub] = w_new
    return ctrl, err, lo + worst


def _generate(d, u, sid, S, p0, p3, t1, t2, arc):
    """Schneider's least-squares inner control points along the fixed unit end tangents;
    the Wu-Barsky chord/3 handles where the system is singular, a handle does not point
    along its tangent, the handles cross (projected on the chord, as paper.js checks) or
    together exceed twice the data's arc length ``arc`` (S,) px: few points can be hit
    exactly by a curve that loops far away between them."""
    b0, b1, b2, b3 = _bernstein(u)
    # the normal equations, with unit tangents: A1.A1 = b1^2, A1.A2 = b1 b2 (t1.t2), ...
    c00 = np.bincount(sid, b1 * b1, S)
    c11 = np.bincount(sid, b2 * b2, S)
    c01 = np.bincount(sid, b1 * b2, S) * np.einsum("ij,ij->i", t1, t2)
    tmp = d - p0[sid] * (b0 + b1)[:, None] - p3[sid] * (b2 + b3)[:, None]
    x0 = np.bincount(sid, b1 * np.einsum("ij,ij->i", tmp, t1[sid]), S)
    x1 = np.bincount(sid, b2 * np.einsum("ij,ij->i", tmp, t2[sid]), S)
    det = c00 * c11 - c01 * c01
    chord = np.linalg.norm(p3 - p0, axis=1)
    scale = np.maximum(c00 * c11, _TINY)
    good = np.abs(det) > 1e-12 * scale
    safe = np.where(good, det, 1.0)
    al = np.where(good, (x0 * c11 - x1 * c01) / safe, 0.0)
    ar = np.where(good, (c00 * x1 - c01 * x0) / safe, 0.0)
    eps = 1e-6 * chord
    line = p3 - p0
    cross_over = (al * np.einsum("ij,ij->i", t1, line) - ar * np.einsum("ij,ij->i", t2, line)
                  > chord * chord + _TINY)
    fallback = ~good | (al <= eps) | (ar <= eps) | cross_over | (al + ar > 2.0 * arc)
    al = np.where(fallback, chord / 3.0, al)
    ar = np.where(fallback, chord / 3.0, ar)
    return np.stack([p0, p0 + al[:, None] * t1, p3 + ar[:, None] * t2, p3], axis=1)


def _errors(ctrl, d, u, sid, first, S, tol):
    """(S,) error px of each segment and (S,) local index of its point to split at.

    The error is the largest distance between a point and the curve at its parameter,
    and, where that is within ``tol``, between the curve halfway (in parameter) between
    two consecutive points and their chord, so that a curve meeting the points but
    bulging away between them is rejected too.  A worst chord splits at its end nearer
    the segment's middle.
    """
    c = ctrl[sid]
    e = np.linalg.norm(_eval(c, u) - d, axis=1)
    emax = np.maximum.reduceat(e, first)
    j = np.flatnonzero((sid[1:] == sid[:-1]) & (emax[sid[:-1]] <= tol))  # pairs j, j + 1
    mid = np.zeros(len(e))
    mid[j] = _chord_distance(_eval(c[j], 0.5 * (u[j] + u[j + 1])), d[j], d[j + 1])
    total = np.maximum(e, mid)
    emax = np.maximum.reduceat(total, first)
    local = np.arange(len(e)) - first[sid]
    pos = np.where(total == emax[sid], local, np.iinfo(np.int64).max)
    w = np.minimum.reduceat(pos, first)
    sizes = np.diff(np.r_[first, len(e)])
    on_chord = mid[first + w] > e[first + w]
    return emax, np.where(on_chord & (w + 0.5 < (sizes - 1) / 2.0), w + 1, w)


def _chord_distance(q, a, b) -> np.ndarray:
    """(K,) px distance of points q from segments a-b (all (K, 2))."""
    ab, aq = b - a, q - a
    den = np.einsum("ij,ij->i", ab, ab)
    t = np.clip(np.einsum("ij,ij->i", aq, ab) / np.maximum(den, _TINY), 0.0, 1.0)
    return np.linalg.norm(aq - t[:, None] * ab, axis=1)


def _newton(c, d, u):
    """One Newton-Raphson step towards each point's nearest curve parameter, in [0, 1]."""
    v = 1.0 - u
    q = _eval(c, u)
    q1 = 3 * ((v * v)[:, None] * (c[:, 1] - c[:, 0]) + (2 * u * v)[:, None] *
              (c[:, 2] - c[:, 1]) + (u * u)[:, None] * (c[:, 3] - c[:, 2]))
    q2 = 6 * (v[:, None] * (c[:, 2] - 2 * c[:, 1] + c[:, 0]) +
              u[:, None] * (c[:, 3] - 2 * c[:, 2] + c[:, 1]))
    r = q - d
    num = np.einsum("ij,ij->i", r, q1)
    den = np.einsum("ij,ij->i", q1, q1) + np.einsum("ij,ij->i", r, q2)
    ok = np.abs(den) > _TINY
    step = np.where(ok, num / np.where(ok, den, 1.0), 0.0)
    return np.clip(u - step, 0.0, 1.0)


def sample_cubic(segments, n_per_segment: int) -> np.ndarray:
    """(M * n + 1, 2) px points along (M, 4, 2) cubic segments: n per segment at
    t = 0, 1/n, ..., (n-1)/n, then the last segment's end, so a chain of segments gives
    one continuous polyline (a closed one ends at its start)."""
    c = np.asarray(segments, dtype=np.float64).reshape(-1, 4, 2)
    if len(c) == 0:
        return np.zeros((0, 2))
    n = int(n_per_segment)
    if n < 1:
        raise ValueError(f"n_per_segment must be at least 1, got {n}")
    t = np.arange(n) / n
    b = np.stack(_bernstein(t), axis=1)  # (n, 4)
    pts = np.einsum("tk,mkd->mtd", b, c).reshape(-1, 2)
    return np.concatenate([pts, c[-1:, 3]])


def path_data(segments, closed: bool, decimals: int = 3) -> str:
    """SVG path data for a chain of (M, 4, 2) px cubic segments (each starting where the
    previous one ends, as :func:`fit_polyline` gives them): ``Mx,y Cx,y x,y x,y ... [Z]``,
    with ``decimals`` fixed decimals (as :func:`stylekit.io.svg.path_data`).

    >>> path_data(np.array([[[0, 0], [1, 0], [2, 1], [3, 1]]]), False, 1)
    'M0.0,0.0 C1.0,0.0 2.0,1.0 3.0,1.0'
    """
    c = np.asarray(segments, dtype=np.float64).reshape(-1, 4, 2)
    if len(c) == 0:
        return ""
    f = f"%.{decimals}f,%.{decimals}f"
    tmpl = "M" + f + (" C" + f + " " + f + " " + f) * len(c) + (" Z" if closed else "")
    # rounded first and +0.0 so a tiny negative never prints as "-0.000"
    vals = np.r_[c[0, 0], c[:, 1:].reshape(-1)]
    vals = np.round(vals, decimals) + 0.0
    return tmpl % tuple(vals.tolist())


def rings_path_data(rings, decimals: int = 3) -> str:
    """One SVG path data string of several subpaths, e.g. a polygon's exterior and its
    holes (fill with ``fill-rule="evenodd"`` or orient holes opposite): ``rings`` is a
    list of ((M, 4, 2) px segments, closed) pairs; empty ones are left out."""
    return " ".join(s for s in (path_data(seg, closed, decimals) for seg, closed in rings) if s)
