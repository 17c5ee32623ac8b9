"""A ribbon's outer edge, smoothed along its curve at the scale of its width.

A ribbon's points are extruded along their curve's 2D normals.  Where the curve zig-zags
at a scale finer than the ribbon is wide (a scan's border, a silhouette on a coarse or
noisy mesh), those normals swing by up to 90 degrees from one point to the next and the
outer edge steps out and back by the whole width: the strip reads as a row of blocks.
An artist draws the outer edge as one smooth line.  Here it is: each point's position
and normal are averaged along the curve with a Gaussian of arc length, its standard
deviation :data:`SMOOTH_WIDTHS` times the point's own width (px), and the point's width is
laid off from the averaged position along the averaged normal.  The width itself is not
averaged (a style's width may vary on purpose, e.g. ``wave``), and the inner edge stays
on the curve: the strip hugs the line it belongs to.  On a curve smooth at that scale
nothing moves by more than a fraction of a pixel (a circle of radius R shrinks by about
sigma^2 / 2R).  A point of width 0 (a pinch, a taper's tip) does not move, and neither
do an open run's two ends (the window shrinks near them: a mitre joins two runs at the
same edge point).

Nor does an edge point in contact with something the smoothing does not move with it
(:func:`contacts`): another curve, another ribbon's edge on the same side, or a stretch
of its own ribbon farther along the curve than its window (the other arm of a tight
U-bend).  Trimming put it there, on a boundary the two share; moved off it, they gap (a
white keyhole in the bend) or overlap.  The window of every other point stays short of
these anchors, so the edge leaves them smoothly.
"""
from __future__ import annotations

import numpy as np

from stylekit.geometry.polyline import arc_lengths

#: the smoothing's standard deviation along the curve, in widths of the point
SMOOTH_WIDTHS = 0.5
#: the Gaussian is cut off this many standard deviations out
CUTOFF = 3.0
#: px: an edge point this close to a curve point or another edge point is in contact
CONTACT = 2.0
#: px: ... when that point is farther along the same curve than the window and this
MARGIN = 2.0


def smoothed_edge(P: np.ndarray, N: np.ndarray, W: np.ndarray, sign: float,
                  loop: bool, fixed: np.ndarray | None = None) -> np.ndarray:
    """(M, 2) outer edge, px, of a ribbon through points ``P`` (M, 2 px) with unit
    normals ``N`` (M, 2) and widths ``W`` (M,, px) on side ``sign`` (+1: along the
    normals); ``loop``: P is a closed loop whose last point repeats its first; the
    points ``fixed`` (M,) bool (anchors: see the module docstring) keep their edge
    point."""
    M = len(P)
    if M < 3:
        return P + (sign * W)[:, None] * N
    m = M - 1 if loop else M  # a loop's points once each
    p, n, w = P[:m], N[:m], W[:m]
    s = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(P, axis=0), axis=1))]
    sigma = SMOOTH_WIDTHS * np.maximum(w, 0.0)
    anchor = np.zeros(m, bool) if fixed is None else np.asarray(fixed[:m], bool).copy()
    if not loop:  # the window stays inside the run: its ends stay where they are
        anchor[[0, -1]] = True
    if anchor.any():  # every window stops short of the anchors
        sigma = np.minimum(sigma, _to_nearest(s[:m], anchor, float(s[-1]) if loop else None)
                           / CUTOFF)
    if not np.any(sigma > 1e-6):
        return P + (sign * W)[:, None] * N
    total = float(s[-1]) if loop else 0.0
    s = s[:m]
    reach = CUTOFF * sigma
    if loop:  # three copies end to end: every window lies inside them
        ss = np.r_[s - total, s, s + total]
        pp, nn = np.tile(p, (3, 1)), np.tile(n, (3, 1))
        centre = np.arange(m) + m
    else:
        ss, pp, nn, centre = s, p, n, np.arange(m)
    lo = np.searchsorted(ss, ss[centre] - reach, "left")
    hi = np.searchsorted(ss, ss[centre] + reach, "right")
    k = int(np.max(hi - lo))
    j = lo[:, None] + np.arange(k)[None, :]  # (m, k) each point's window
    inside = j < hi[:, None]
    j = np.minimum(j, len(ss) - 1)
    d = (ss[j] - ss[centre][:, None]) / np.maximum(sigma, 1e-12)[:, None]
    wt = np.where(inside, np.exp(-0.5 * d * d), 0.0)
    wt /= wt.sum(axis=1, keepdims=True)
    ps = np.einsum("mk,mkc->mc", wt, pp[j])
    ns = np.einsum("mk,mkc->mc", wt, nn[j])
    length = np.linalg.norm(ns, axis=1, keepdims=True)
    # normals that cancel out (a hairpin the window spans) keep their own direction
    ns = np.where(length > 1e-6, ns / np.maximum(length, 1e-300), n)
    edge = ps + (sign * w)[:, None] * ns
    return np.r_[edge, edge[:1]] if loop else edge


def _to_nearest(s: np.ndarray, anchor: np.ndarray, loop_length) -> np.ndarray:
    """(m,) arc distance, px, from each point at arc length ``s`` (sorted) to the nearest
    ``anchor`` point (round a loop of ``loop_length`` px both ways; None: open)."""
    a = s[anchor]
    k = np.searchsorted(a, s)
    d = np.minimum(np.abs(s - a[np.maximum(k - 1, 0)]), np.abs(a[np.minimum(k, len(a) - 1)] - s))
    if loop_length is not None:  # past the loop's start: the last anchor and the first
        d = np.minimum(d, np.minimum(s - a[-1] + loop_length, a[0] + loop_length - s))
    return d


def contacts(screen: np.ndarray, normal: np.ndarray, w: np.ndarray, sign: float,
             cid: np.ndarray, closed: np.ndarray, offsets: np.ndarray,
             arc: np.ndarray | None = None) -> np.ndarray:
    """(N,) True where a point's unsmoothed edge (``screen + sign w normal``, px; points
    of width > 0) lies within :data:`CONTACT` px of a curve point or of another edge
    point that is not its own neighbour: on another curve, or on its own curve farther
    along it (px, round a closed curve the shorter way) than its smoothing window plus
    :data:`MARGIN`.  ``cid`` (N,) each point's curve, ``closed`` (C,), ``offsets``
    (C + 1,) the curves' point ranges, ``arc`` (N,) px along each point's own curve
    (:func:`stylekit.geometry.polyline.arc_lengths` of ``screen``, made when None)."""
    from scipy.spatial import cKDTree

    n = len(screen)
    out = np.zeros(n, bool)
    live = np.flatnonzero((w > 0) & np.all(np.isfinite(screen), axis=1) &
                          np.all(np.isfinite(normal), axis=1))
    if len(live) == 0:
        return out
    if arc is None:
        arc = arc_lengths(screen, offsets)
    first, last = offsets[:-1], offsets[1:] - 1
    total = arc[last] + np.where(closed, np.linalg.norm(screen[last] - screen[first], axis=1),
                                 0.0)  # a loop's length, its closing segment too
    ok = np.all(np.isfinite(screen), axis=1)
    edge = screen[live] + (sign * w[live])[:, None] * normal[live]
    pts = np.flatnonzero(ok)  # every curve point, then every edge point
    owner = np.r_[pts, live]
    near = cKDTree(edge).sparse_distance_matrix(cKDTree(np.r_[screen[pts], edge]), CONTACT,
                                                output_type="ndarray")
    a, b = live[near["i"]], owner[near["j"]]
    along = np.abs(arc[b] - arc[a])
    along = np.where(closed[cid[a]], np.minimum(along, total[cid[a]] - along), along)
    far = (cid[b] != cid[a]) | (along > CUTOFF * SMOOTH_WIDTHS * w[a] + MARGIN)
    out[a[far]] = True
    return out
