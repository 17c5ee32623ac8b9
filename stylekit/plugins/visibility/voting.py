"""Visibility by voting (stage 2; ribbons paper section 3.1).

The candidate pieces are joined into curves and sampled every ``spacing`` px.  Around
each curve point, ``samples`` points are scattered in two cylinders of radius ``radius``
px in camera-frustum space (screen x, screen y, depth scaled by the pixel footprint), each
running halfway along one of the point's two curve edges, and each sample gets one ray.
The likelihood is the visible fraction; the probability is ``min(1, likelihood + 0.5)``
where the likelihood is above zero, else 0.  Curves are split into sections at sharp
angles; a point is kept when its probability exceeds ``cutoff``, or when the mean over
its whole section does.  Pure silhouettes must also be a depth step, as in ``ray``.
A smooth silhouette's sample hidden only by faces within ``smooth_rings`` rings of the
curve's own face counts as seen: on a coarse mesh the facets next to an interpolated
silhouette cover it (the paper's "topologically adjacent" samples), no real occluder.

The sample pattern is one fixed low-discrepancy set, the same for every point and frame,
so results are deterministic and temporally stable.

Early stop (0 < ``early`` < ``samples``): the first ``early`` samples of the pattern
(spread over both cylinders) are cast at every point, and the rest only at points whose
first votes are split, where the unanimous verdict flips from one point to the next, and
within ``NEIGHBOURS`` points of either; every other point takes its unanimous verdict
(likelihood 1 or 0).  Two ray batches in all, whatever the curve count.
"""
from __future__ import annotations

import numpy as np

from stylekit import hookimpl
from stylekit.model.curves import Curves, needs_depth_step
from stylekit.parallel import beside
from stylekit.geometry.chains import join
from stylekit.geometry.polyline import touching_segments
from stylekit.plugins.visibility.rayrule import RAY_RULE_PARAMS, depth_step, visible_points
from stylekit.registry import Algorithm, Param

#: Samples cast first at every point (the ``early`` parameter's default).  Measured on the
#: 10 shared models x 2 cameras, face-normal and all-contours styles, 20 samples: from 3 up
#: the output (kept points and their probabilities) is identical to full voting's, with
#: 36 % of the rays for 4 (32 % for 3, 40 % for 5); 4 leaves a sample of margin.
EARLY = 4
#: Points within this many places along the curve of a split first vote (or of a flip in
#: the unanimous verdict) are voted in full too: a visibility change between points, and
#: the section mean there, need the full votes (1 was enough on the models; 2 for margin).
NEIGHBOURS = 2


def _pattern(n: int) -> np.ndarray:
    """(n, 3) fixed samples: (along -0.5..0.5 of the half-edge, disk u, disk v), half per
    half-edge side (the sign of ``along``: + towards the next point).

    The set is a golden-angle spiral.  Its order is progressive, for the early stop: it
    starts at the rim, sides alternate, and each sample is the one of its side farthest on
    the disk from those before it, so every prefix covers both cylinders and the disk (the
    first four lie on both sides of the curve on screen and in depth, for any n).  The
    spiral's own order grows outwards from the centre, so its prefixes all lie near the
    curve; starting from the centre, or counting ``along`` in the distance, left the first
    four on one side of the curve on screen for some n.  Reordering changes no vote total.
    """
    k = np.arange(n)
    golden = (np.sqrt(5) - 1) / 2
    along = ((k * golden) % 1.0) * 0.5
    r = np.sqrt((k + 0.5) / n)
    th = k * 2.399963229728653  # golden angle
    plus = k % 2 == 0  # which half-edge
    pat = np.stack([np.where(plus, along, -along), r * np.cos(th), r * np.sin(th)], axis=1)
    disk = pat[:, 1:]
    order = [n - 1]  # the outermost
    left = np.ones(n, bool)
    left[n - 1] = False
    gap = np.linalg.norm(disk - disk[n - 1], axis=1)  # to the nearest sample already ordered
    for _ in range(n - 1):
        cand = left & (plus != plus[order[-1]])
        cand = cand if cand.any() else left
        j = int(np.flatnonzero(cand)[np.argmax(gap[cand])])  # first of ties: deterministic
        order.append(j)
        left[j] = False
        gap = np.minimum(gap, np.linalg.norm(disk - disk[j], axis=1))
    return pat[order]


def _crossings(curves: Curves) -> np.ndarray:
    """(N,) bool: the point ends a segment that crosses another curve's segment in 2D."""
    cid = curves.curve_of_point()
    a = np.flatnonzero(cid[1:] == cid[:-1])
    out = np.zeros(curves.n_points, bool)
    out[a[touching_segments(curves.attrs["screen"], a, cid)] + 1] = True
    return out


def _sections(curves: Curves, split_angle: float) -> np.ndarray:
    """(N,) section id per point: curves split where the interior angle < split_angle and
    where another curve crosses them on screen (ribbons paper section 3.1)."""
    s = curves.attrs["screen"]
    n = curves.n_points
    cid = curves.curve_of_point()
    first = np.zeros(n, bool)
    first[curves.offsets[:-1]] = True
    last = np.zeros(n, bool)
    last[curves.offsets[1:] - 1] = True
    d0 = np.zeros((n, 2))
    d1 = np.zeros((n, 2))
    d0[1:] = s[:-1] - s[1:]
    d1[:-1] = s[1:] - s[:-1]
    with np.errstate(invalid="ignore", divide="ignore"):
        cos = np.einsum("ij,ij->i", d0, d1) / (np.linalg.norm(d0, axis=1) *
                                               np.linalg.norm(d1, axis=1))
    sharp = ~first & ~last & (np.nan_to_num(cos, nan=-1.0) > np.cos(np.radians(split_angle)))
    brk = first | np.r_[False, sharp[:-1]] | (_crossings(curves) & ~first)
    return np.cumsum(brk) - 1 + 0 * cid


def voting(ctx, curves: Curves, samples: int, radius: float, cutoff: float,
           split_angle: float, spacing: float, smooth_rings: int, tolerance: float,
           margin: float, gap: float, probe: float, early: int) -> Curves:
    """Visibility probabilities from sample votes (see the module docstring): ``samples``
    rays per point in cylinders of ``radius`` px, points every ``spacing`` px, kept above
    ``cutoff`` (or by their section's mean, sections split below ``split_angle`` deg)."""
    if curves.n_points == 0:
        return curves
    dense = _dense_curves(ctx, curves, spacing)
    prev, nxt, closed = _neighbours(dense)
    S = dense.attrs["screen"]
    tangent = S[nxt] - S[prev]
    tn = np.linalg.norm(tangent, axis=1, keepdims=True)
    perp = np.where(tn > 0, np.stack([-tangent[:, 1], tangent[:, 0]], axis=1) /
                    np.maximum(tn, 1e-12), [1.0, 0.0])
    smooth = curves.curve_attrs.get("smooth", np.zeros(curves.n_curves, bool))
    voter = _Voter(ctx, dense, prev, nxt, perp, radius, tolerance, margin, smooth_rings,
                   bool(smooth.any()))
    # the sections need only the dense curves: found beside the votes' rays
    sections = beside(_sections, dense, split_angle)
    likelihood = _likelihood(voter, _pattern(samples), early, prev, nxt)
    prob = np.where(likelihood > 0, np.minimum(1.0, likelihood + 0.5), 0.0)
    pure = dense.attrs["piece_step"] & (prob > 0)
    if gap > 0 and pure.any():
        idx = np.flatnonzero(pure)
        step = depth_step(ctx, dense.points[idx], perp[idx], probe, gap)
        prob[idx[~step]] = 0.0
    sec = sections()
    mean = np.bincount(sec, weights=prob) / np.maximum(np.bincount(sec), 1)
    keep = (prob > cutoff) | (mean[sec] > cutoff)
    dense.attrs["visibility"] = prob
    return _kept_runs(dense, keep, closed)


def _dense_curves(ctx, curves: Curves, spacing: float) -> Curves:
    """The pieces joined into curves, closed ones opened with their first point repeated
    (so the closing edge is sampled like the others), resampled every ``spacing`` px;
    each point tagged ``piece_step`` and ``piece_smooth`` from its piece."""
    # pieces keep their own kinds per point: a chain may join pure silhouettes with edges
    # that are also creases, and only pure silhouettes take the depth-step test
    pieces = Curves(curves.points, curves.offsets, dict(curves.attrs), dict(curves.curve_attrs))
    pieces.attrs["piece_step"] = needs_depth_step(curves)[curves.curve_of_point()]
    smooth = curves.curve_attrs.get("smooth", np.zeros(curves.n_curves, bool))
    pieces.attrs["piece_smooth"] = smooth[curves.curve_of_point()]
    joined = join(pieces)
    closed_in = joined.curve_attrs["closed"]
    idx = [np.r_[np.arange(a, b), a] if c else np.arange(a, b)
           for a, b, c in zip(joined.offsets[:-1], joined.offsets[1:], closed_in)]
    joined = joined.gather(np.concatenate(idx), np.array([len(i) for i in idx]),
                           np.arange(joined.n_curves))
    joined.curve_attrs["closed"] = np.zeros(joined.n_curves, bool)
    return joined.resample(spacing, ctx.scene)


def _neighbours(dense: Curves):
    """``(prev, nxt, closed)``: each point's neighbours within its curve (a curve end uses
    itself: its half-edge is empty; a closed curve wraps round) and (C,) closed."""
    n = dense.n_points
    prev = np.arange(n) - 1
    nxt = np.arange(n) + 1
    starts, ends = dense.offsets[:-1], dense.offsets[1:] - 1
    prev[starts] = starts
    nxt[ends] = ends
    closed = dense.curve_attrs.get("closed", np.zeros(dense.n_curves, bool))
    prev[starts[closed]] = ends[closed]
    nxt[ends[closed]] = starts[closed]
    return prev, nxt, closed


class _Voter:
    """Casts the votes of pattern rows around curve points, in camera-frustum
    coordinates (sx, sy px, depth in pixel footprints)."""

    def __init__(self, ctx, dense, prev, nxt, perp, radius, tolerance, margin,
                 smooth_rings, any_smooth: bool):
        self.ctx, self.prev, self.nxt, self.perp = ctx, prev, nxt, perp
        self.radius, self.tolerance, self.margin = radius, tolerance, margin
        self.smooth_rings, self.any_smooth = smooth_rings, any_smooth
        n = dense.n_points
        self.S, self.Z = dense.attrs["screen"], dense.attrs["depth"]
        self.face = dense.attrs.get("face", np.full(n, -1))
        self.face2 = dense.attrs.get("face2", np.full(n, -1))
        self.piece_smooth = dense.attrs["piece_smooth"]

    def cast(self, pat_rows, at):
        """(len(pat_rows), len(at)) bool votes of these pattern rows around points ``at``:
        one batch of rows x points rays, so the ray caster can use every core; filled in
        place, row by row (no concatenation of millions of rows)."""
        cam = self.ctx.scene.camera
        S, Z, face, face2 = self.S, self.Z, self.face, self.face2
        F = cam.focal
        eye, right, up, fwd = cam.eye_array, cam.right, cam.true_up, cam.forward
        p = len(at)
        m = len(pat_rows) * p
        world = np.empty((m, 3))
        screen = np.empty((m, 2))
        depth = np.empty(m)
        own0 = np.empty(m, face.dtype)
        own1 = np.empty(m, face2.dtype)
        near = np.empty(m, bool)
        S0, Z0, perp0 = S[at], Z[at], self.perp[at]
        for k, (along, du, dv) in enumerate(pat_rows):
            rows = slice(k * p, (k + 1) * p)
            nb = (self.nxt if along >= 0 else self.prev)[at]
            # a segment's own faces are those of its later point (see Curves.resample)
            seg_end = nb if along >= 0 else at
            a = abs(along)
            s = screen[rows] = S0 + a * (S[nb] - S0) + self.radius * du * perp0
            z = depth[rows] = Z0 + a * (Z[nb] - Z0) + self.radius * dv * Z0 / F
            # unproject (sx, sy, depth) to world
            x = (s[:, 0] - cam.width / 2) / F * z
            y = (cam.height / 2 - s[:, 1]) / F * z
            world[rows] = eye + np.outer(x, right) + np.outer(y, up) + np.outer(z, fwd)
            own0[rows] = face[seg_end]
            own1[rows] = face2[seg_end]
            near[rows] = self.piece_smooth[seg_end]
        vis = visible_points(self.ctx, world, own0, own1, self.tolerance, self.margin,
                             near if self.any_smooth else None, self.smooth_rings,
                             (screen, depth))
        return vis.reshape(len(pat_rows), p)


def _likelihood(voter: _Voter, pat: np.ndarray, early: int, prev, nxt) -> np.ndarray:
    """(N,) visible fraction of each point's votes, with the early stop: the first
    ``early`` samples everywhere; the rest only where those are split, where the
    unanimous verdict flips between neighbours, and within NEIGHBOURS points of either (a
    change between points, and a section's mean, need full votes)."""
    n = len(prev)
    first = early if 0 < early < len(pat) else len(pat)
    votes = voter.cast(pat[:first], np.arange(n)).sum(axis=0)
    likelihood = votes / first
    if first < len(pat):
        hidden = votes == 0
        full = ((votes > 0) & (votes < first)) | (hidden != hidden[nxt]) | \
            (hidden != hidden[prev])
        for _ in range(NEIGHBOURS):
            full = full | full[prev] | full[nxt]
        at = np.flatnonzero(full)
        if len(at):
            likelihood[at] = (votes[at] + voter.cast(pat[first:], at).sum(axis=0)) / len(pat)
    return likelihood


def _kept_runs(dense: Curves, keep: np.ndarray, closed: np.ndarray) -> Curves:
    """Runs of ``keep`` points within a curve (two points or more) as the output curves;
    a run that is a whole closed curve stays closed."""
    cid = dense.curve_of_point()
    brk = np.r_[True, (cid[1:] != cid[:-1]) | ~keep[:-1]]
    run = np.cumsum(brk) - 1
    run_k = run[keep]
    idx = np.flatnonzero(keep)
    if len(idx) == 0:
        return Curves.empty()
    _, start, sizes = np.unique(run_k, return_index=True, return_counts=True)
    ok = sizes >= 2
    sel = np.concatenate([idx[start[i]:start[i] + sizes[i]] for i in np.flatnonzero(ok)]) \
        if ok.any() else np.zeros(0, np.int64)
    out = dense.gather(sel, sizes[ok], cid[idx[start[ok]]])
    out.curve_attrs["closed"] = np.zeros(out.n_curves, bool)
    whole = (sizes[ok] == dense.sizes()[cid[idx[start[ok]]]]) & closed[cid[idx[start[ok]]]]
    out.curve_attrs["closed"] = whole
    out.attrs.pop("inserted", None)
    out.attrs.pop("piece_step", None)
    out.attrs.pop("piece_smooth", None)
    return out


@hookimpl
def stylekit_register_algorithms():
    return [
        Algorithm("visibility", "voting", voting, (
            Param("samples", "int", 20, "count", 2, 256, "ray samples per curve point"),
            Param("early", "int", EARLY, "count", 0, 256, "samples cast first at every point; "
                  "the rest only near split first votes (0: all samples at every point)"),
            Param("radius", "float", 0.3, "px", 0.0, 10.0,
                  "radius of the sampling cylinders around the curve"),
            Param("cutoff", "float", 0.8, "", 0.0, 1.0,
                  "a point, or a whole section by its mean, is kept above this probability"),
            Param("split_angle", "float", 100.0, "deg", 0.0, 180.0,
                  "sections split where the curve's interior angle is below this"),
            Param("spacing", "float", 1.0, "px", 0.1, 16.0, "curve sampling resolution"),
            Param("smooth_rings", "int", 1, "count", 0, 8,
                  "a smooth silhouette's sample is not hidden by the surface within this "
                  "many face rings of its own face (the mesh's facets, not a real occluder)"),
            *RAY_RULE_PARAMS,
        ), "Pixar's cylinder voting: per-point visibility probability from samples around "
           "the curve, kept by point or by whole section; smoother, less fragmented lines "
           "than one ray per point.", ("visibility",),
           reads=("screen", "depth")),
    ]
