"""Clean-up (stage 3; ribbons paper section 3.1, Table 1 defaults).

``pixar`` simplifies the visible curves so that offsets and ribbons built on them do not
clutter: the pieces are joined into curves and sampled 1 px apart, then

1. points within ``merge_distance`` px on screen and ``merge_depth`` world units of camera
   depth of another curve's edge move to that edge's midpoint (near curves become one);
2. collinear switchbacks — an interior angle below ``switchback_angle`` — are removed:
   the end segment when the sharp turn is at a curve's end, else the apex point;
3. closed loops smaller than ``loop_area`` of the image area are deleted, unless they are
   near-straight (longer than twice the side of a square of that area);
4. points closer than ``min_edge`` px to their predecessor are dropped (curve ends are
   kept), and curves shorter than ``min_edge`` px are deleted;

and the result is chained again, which reconnects curves that were broken at their
crossings.  Every step is vectorised over all curves.
"""
from __future__ import annotations

import itertools

import numpy as np

from stylekit import hookimpl
from stylekit.model.attributes import SURFACE, interpolate
from stylekit.model.curves import Curves
from stylekit.geometry.chains import join
from stylekit.geometry.polyline import interior_cosines
from stylekit.registry import Algorithm, Param


def merge_near(curves: Curves, distance: float, depth: float, camera, scene=None) -> Curves:
    """Step 1: snap points lying near another curve's edge to that edge's midpoint.

    A moved point takes the back-references of the place it moved to (the midpoint of
    that edge, located on the mesh when ``scene`` is given, else -1); its other
    attributes, ``node`` included, stay its own."""
    from scipy.spatial import cKDTree

    s, z = curves.attrs["screen"], curves.attrs["depth"]
    cid = curves.curve_of_point()
    a = np.flatnonzero(cid[1:] == cid[:-1])
    if len(a) == 0:
        return curves
    mid = (s[a] + s[a + 1]) / 2
    half = np.linalg.norm(s[a + 1] - s[a], axis=1).max() / 2
    tree = cKDTree(mid)
    hits = tree.query_ball_point(s, half + distance)
    # every (point, candidate edge) pair, in query order: candidates are few per point
    lens = np.fromiter((len(h) for h in hits), np.int64, len(hits))
    c = np.fromiter(itertools.chain.from_iterable(hits), np.int64, int(lens.sum()))
    i = np.repeat(np.arange(len(hits)), lens)
    other = cid[a[c]] != cid[i]  # another curve's edge
    i, c = i[other], c[other]
    p0, p1 = s[a[c]], s[a[c] + 1]
    d = p1 - p0
    t = np.clip(np.einsum("ij,ij->i", s[i] - p0, d) / np.maximum((d * d).sum(1), 1e-12), 0, 1)
    dist = np.linalg.norm(p0 + t[:, None] * d - s[i], axis=1)
    ok = (dist <= distance) & (np.abs((z[a[c]] + z[a[c] + 1]) / 2 - z[i]) <= depth)
    i, c, dist = i[ok], c[ok], dist[ok]
    pts = curves.points.copy()
    moved = np.zeros(curves.n_points, bool)
    target = np.zeros(curves.n_points, np.int64)
    if len(i):
        # the later curve moves onto the earlier: decided by the point's first candidate
        pts_i, first = np.unique(i, return_index=True)
        later = cid[a[c[first]]] < cid[pts_i]
        # ... onto its nearest candidate edge (the first of equals)
        order = np.lexsort((np.arange(len(i)), dist, i))
        _, at = np.unique(i[order], return_index=True)
        k = c[order[at]]
        pts_i, k = pts_i[later], k[later]
        pts[pts_i] = (curves.points[a[k]] + curves.points[a[k] + 1]) / 2
        moved[pts_i] = True
        target[pts_i] = a[k]
    if not moved.any():
        return curves
    out = Curves(pts, curves.offsets, dict(curves.attrs), dict(curves.curve_attrs))
    out.attrs["screen"], out.attrs["depth"] = camera.project(pts)
    i = np.flatnonzero(moved)
    _, where = interpolate(curves, target[i], target[i] + 1, np.full(len(i), 0.5), scene,
                           only=SURFACE)
    for name, v in where.items():
        out.attrs[name] = v_new = out.attrs[name].copy()
        v_new[i] = v
    return out


def _interior_angle(s, prev, nxt):
    cos = interior_cosines(s, prev + 1, prev, nxt)
    return np.degrees(np.arccos(np.clip(np.nan_to_num(cos, nan=-1.0), -1, 1)))


def remove_switchbacks(curves: Curves, angle: float, passes: int = 4) -> Curves:
    """Step 2: drop the end segment or the apex point of turns sharper than ``angle``."""
    for _ in range(passes):
        n = curves.n_points
        if n < 3:
            return curves
        s = curves.attrs["screen"]
        first = np.zeros(n, bool)
        first[curves.offsets[:-1]] = True
        last = np.zeros(n, bool)
        last[curves.offsets[1:] - 1] = True
        interior = ~first & ~last
        ang = np.full(n, 180.0)
        ii = np.flatnonzero(interior)
        ang[ii] = _interior_angle(s, ii - 1, ii + 1)
        sharp = interior & (ang < angle)
        if not sharp.any():
            return curves
        drop = np.zeros(n, bool)
        at_start = sharp & np.r_[False, first[:-1]]  # the turn's first segment is an end
        # (a curve of one turn, both segments ends: only its first segment goes)
        at_end = sharp & np.r_[last[1:], False] & ~at_start
        drop[np.flatnonzero(at_start) - 1] = True
        drop[np.flatnonzero(at_end) + 1] = True
        drop |= sharp & ~at_start & ~at_end
        # never drop two neighbours at once: the earlier one wins
        drop &= ~np.r_[False, drop[:-1]]
        curves = _keep_points(curves, ~drop)
    return curves


def _keep_points(curves: Curves, keep: np.ndarray) -> Curves:
    cid = curves.curve_of_point()
    idx = np.flatnonzero(keep)
    sizes = np.bincount(cid[idx], minlength=curves.n_curves)
    good = sizes >= 2
    idx = idx[good[cid[idx]]]
    return curves.gather(idx, sizes[good], np.flatnonzero(good))


def delete_small_loops(curves: Curves, fraction: float, width: int, height: int) -> Curves:
    """Step 3: delete closed loops smaller than ``fraction`` of the image area."""
    closed = curves.curve_attrs.get("closed", np.zeros(curves.n_curves, bool))
    if not closed.any():
        return curves
    s = curves.attrs["screen"]
    cid = curves.curve_of_point()
    nxt = np.arange(curves.n_points) + 1
    last = curves.offsets[1:] - 1
    nxt[last] = curves.offsets[:-1]
    cross = s[:, 0] * s[nxt, 1] - s[nxt, 0] * s[:, 1]
    area = np.abs(np.bincount(cid, weights=cross, minlength=curves.n_curves)) / 2
    limit = fraction * width * height
    lo = np.full((curves.n_curves, 2), np.inf)
    hi = np.full((curves.n_curves, 2), -np.inf)
    np.minimum.at(lo, cid, s)
    np.maximum.at(hi, cid, s)
    extent = np.linalg.norm(hi - lo, axis=1)
    small = closed & (area < limit) & (extent < 2 * np.sqrt(limit))
    return curves.select_curves(~small)


def drop_short_edges(curves: Curves, min_edge: float) -> Curves:
    """Step 4: no edge shorter than ``min_edge`` px; curves shorter than it go.

    A greedy walk along each curve: from the last point kept (the anchor), the inner
    points closer than ``min_edge`` to it are dropped and the first one farther becomes
    the next anchor; the curve's end stays, and its too-close predecessor goes.  Each
    point's next anchor is found for all points at once (:func:`_next_anchors`); the walk
    then only follows them."""
    lengths = curves.screen_lengths()
    curves = curves.select_curves(lengths >= min_edge)
    if curves.n_points == 0:
        return curves
    s = curves.attrs["screen"]
    off = curves.offsets
    inner = np.ones(curves.n_points, bool)
    inner[off[:-1]] = inner[off[1:] - 1] = False
    keep = ~inner
    nxt = _next_anchors(curves, s, min_edge).tolist()
    anchors, last = [], []
    for a in off[:-1].tolist():
        anchor = a
        while nxt[anchor] >= 0:
            anchor = nxt[anchor]
            anchors.append(anchor)
        last.append(anchor)
    keep[anchors] = True
    # the end point stays; its too-close predecessor goes
    last = np.asarray(last, np.int64)
    d = s[off[1:] - 1] - s[last]
    near = (curves.sizes() > 2) & (last != off[:-1]) & (np.hypot(d[:, 0], d[:, 1]) < min_edge)
    keep[last[near]] = False
    return _keep_points(curves, keep)


def _next_anchors(curves: Curves, s: np.ndarray, min_edge: float) -> np.ndarray:
    """(N,) for each point, the first inner point after it on its curve that is not
    closer than ``min_edge`` px to it (-1: none), searched for all points at once one
    step farther at a time (screen points ``s`` (N, 2))."""
    n = curves.n_points
    cid = curves.curve_of_point()
    lim = curves.offsets[1:][cid] - 2  # the last inner point of each point's curve
    nxt = np.full(n, -1, np.int64)
    pending = np.flatnonzero(np.arange(n) + 1 <= lim)
    k = 1
    while len(pending):
        j = pending + k
        d = s[j] - s[pending]
        far = ~(np.hypot(d[:, 0], d[:, 1]) < min_edge)
        nxt[pending[far]] = j[far]
        pending = pending[~far & (j + 1 <= lim[pending])]
        k += 1
    return nxt


def pixar(ctx, curves: Curves, merge_distance: float, merge_depth: float,
          switchback_angle: float, loop_area: float, min_edge: float) -> Curves:
    """All four clean-up steps, then re-chaining (see the module docstring)."""
    if curves.n_curves == 0:
        return curves
    cam = ctx.scene.camera
    c = join(curves)
    # the paper's thresholds assume curves sampled about 1 px apart (an edge's midpoint
    # is then near any point on it)
    c = c.resample(1.0, ctx.scene)
    c.attrs.pop("inserted", None)
    c = merge_near(c, merge_distance, merge_depth, cam, ctx.scene)
    c = remove_switchbacks(c, switchback_angle)
    c = delete_small_loops(c, loop_area / 100.0, cam.width, cam.height)
    c = drop_short_edges(c, min_edge)
    if not c.n_curves:
        return c
    # joined again, curves can turn back where they meet (two pieces of a 4 px loop that
    # dropping short edges brought to one segment each: there and back)
    return remove_switchbacks(join(c), switchback_angle)


@hookimpl
def stylekit_register_algorithms():
    return [Algorithm("cleanup", "pixar", pixar, (
        Param("merge_distance", "float", 0.15, "px", 0.0, 10.0,
              "points this close to another curve's edge merge onto it"),
        Param("merge_depth", "float", 0.15, "world", 0.0, None,
              "... if their camera depths differ by less than this"),
        Param("switchback_angle", "float", 30.0, "deg", 0.0, 90.0,
              "turns with an interior angle below this are removed"),
        Param("loop_area", "float", 0.4, "", 0.0, 100.0,
              "closed loops smaller than this percentage of the image area are deleted"),
        Param("min_edge", "float", 2.0, "px", 0.0, 100.0,
              "no edge shorter than this remains"),
    ), "Ribbons-paper clean-up: merge near curves, remove switchbacks, small loops and "
       "short edges, then reconnect.", (), reads=("screen", "depth"))]
