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
"""
from __future__ import annotations

import numpy as np

#: the smoothing's standard deviation along the curve, in widths of the point
SMOOTH_WIDTHS = 0.5
#: the Gaussian is cut off this many standard deviations out
CUTOFF = 3.0


def smoothed_edge(P: np.ndarray, N: np.ndarray, W: np.ndarray, sign: float,
                  loop: bool) -> np.ndarray:
    """(M, 2) outer edge, px, of a ribbon through points ``P`` (M, 2 px) with unit
    normals ``N`` (M, 2) and widths ``W`` (M,, px) on side ``sign`` (+1: along the
    normals); ``loop``: P is a closed loop whose last point repeats its first."""
    M = len(P)
    if M < 3:
        return P + (sign * W)[:, None] * N
    m = M - 1 if loop else M  # a loop's points once each
    p, n, w = P[:m], N[:m], W[:m]
    s = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(P, axis=0), axis=1))]
    sigma = SMOOTH_WIDTHS * np.maximum(w, 0.0)
    if not loop:  # the window stays inside the run: its ends stay where they are
        sigma = np.minimum(sigma, np.minimum(s, s[-1] - s) / CUTOFF)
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
