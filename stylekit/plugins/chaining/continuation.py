"""Where chains continue: the ends that joining by mesh connectivity would leave apart.

Pieces are joined where they share an end node (:func:`stylekit.geometry.chains.join`),
so a chain stops at every junction of three pieces or more and at every gap, however
small.  Before joining, two rules give ends a common node (in the ``node`` attribute):

1. **Snapping.** Two free ends (their node has no other piece of their kind) of one
   kind within ``snap`` px on screen are one node: the pieces of a curve that visibility
   noise cut (a hidden run under a pixel between two visible runs), and ends that miss
   each other by a rounding.  Nearest pairs first, each end once.
2. **Natural continuation.** At a junction of three ends of one kind or more, the two
   ends that continue each other most nearly straight (their directions, taken
   ``reach`` px into each piece, at least ``angle`` degrees apart: the angle a chain is
   not split at) keep the junction as one node, and so on; every other end there is a
   free end of its own.  A chain runs through the junction instead of stopping.
"""
from __future__ import annotations

import numpy as np

from stylekit.geometry.chains import end_nodes
from stylekit.geometry.polyline import close_pairs
from stylekit.model.curves import Curves

#: new node ids start here: above every vertex id, below every position id
_FRESH = 1 << 61


def continued(curves: Curves, snap: float, angle: float, reach: float = 3.0) -> Curves:
    """``curves`` with the ``node`` of their ends set so that joining them snaps and
    continues (see the module docstring); ``snap`` px (0: no snapping), ``angle`` deg
    (180: no continuation through junctions)."""
    if curves.n_curves == 0:
        return curves
    e = _ends(curves)
    new = np.full(len(e["pt"]), -1, np.int64)
    fresh = [_FRESH]
    moved = _snap(curves, e, new, fresh, snap) if snap > 0 else []
    if angle < 180:
        _continue(curves, e, new, fresh, np.cos(np.radians(angle)), reach)
    if not (new >= 0).any():
        return curves
    node = end_nodes(curves) if "node" not in curves.attrs else \
        curves.attrs["node"].astype(np.int64, copy=True)
    if "node" not in curves.attrs:
        inner = np.ones(curves.n_points, bool)
        inner[e["all"]] = False
        node[inner] = -1
    node[e["pt"][new >= 0]] = new[new >= 0]
    attrs = dict(curves.attrs, node=node)
    points = curves.points
    if moved:  # a snapped end becomes its partner, back-references and all, so joining
        # (which keeps one of two shared points) loses no segment
        src, dst = np.array(moved, np.int64).T
        points = points.copy()
        points[dst] = points[src]
        for k, v in attrs.items():
            if k != "node":
                attrs[k] = v.copy()
                attrs[k][dst] = v[src]
    return Curves(points, curves.offsets, attrs, dict(curves.curve_attrs))


def _ends(curves: Curves) -> dict:
    """The ends of the open curves: point ``pt``, ``curve``, ``last`` (the curve's last
    point), ``group`` (same node and kind) and the group's ``degree``."""
    c = curves.n_curves
    start, last = curves.offsets[:-1], curves.offsets[1:] - 1
    pts = np.r_[start, last]
    cur = np.r_[np.arange(c), np.arange(c)]
    is_last = np.r_[np.zeros(c, bool), np.ones(c, bool)]
    closed = curves.curve_attrs.get("closed", np.zeros(c, bool))
    ok = ~closed[cur] & (curves.sizes()[cur] >= 2)
    kind = curves.curve_attrs.get("kind", np.zeros(c, np.int8)).astype(np.int64)
    ident = end_nodes(curves)[pts]
    _, group = np.unique(np.stack([ident, kind[cur]], axis=1), axis=0, return_inverse=True)
    group = group.ravel()
    degree = np.bincount(group)[group]
    return {"all": pts, "pt": pts[ok], "curve": cur[ok], "last": is_last[ok],
            "group": group[ok], "degree": degree[ok], "kind": kind[cur][ok]}


def _snap(curves: Curves, e: dict, new: np.ndarray, fresh: list, tol: float) -> list:
    """Pair free ends of one kind within ``tol`` px, nearest first (``new`` node ids);
    ``[(point, point moved onto it)]``."""
    s = curves.attrs["screen"]
    free = np.flatnonzero((e["degree"] == 1) & np.all(np.isfinite(s[e["pt"]]), axis=1))
    if len(free) < 2:
        return []
    pairs = close_pairs(s[e["pt"][free]], tol)
    if len(pairs) == 0:
        return []
    i, j = free[pairs[:, 0]], free[pairs[:, 1]]
    length = curves.screen_lengths()
    # each end's other end (in ``e``, -1 for none) and its group: two pieces that already
    # meet there would snap into a loop of two (a visible piece and its neighbour, both
    # from one vertex, their free ends 2 px apart), as would two snapped at both ends (a
    # near-parallel copy under ``tol`` px moved onto the piece): one segment drawn twice,
    # back and forth
    end_of = np.full((curves.n_curves, 2), -1, np.int64)
    end_of[e["curve"], e["last"].astype(int)] = np.arange(len(e["pt"]))
    opposite = end_of[e["curve"], 1 - e["last"].astype(int)]
    far = np.where(opposite >= 0, e["group"][opposite], -1)
    ok = (e["kind"][i] == e["kind"][j]) & \
        ((e["curve"][i] != e["curve"][j]) | (length[e["curve"][i]] > 3 * tol)) & \
        ((far[i] != far[j]) | (far[i] < 0) | (e["curve"][i] == e["curve"][j]))
    i, j = i[ok], j[ok]
    d = np.linalg.norm(s[e["pt"][i]] - s[e["pt"][j]], axis=1)
    opposite = opposite.tolist()
    moved = []
    for k in np.lexsort((j, i, d)).tolist():
        a, b = int(i[k]), int(j[k])
        oa, ob = opposite[a], opposite[b]
        if oa >= 0 and ob >= 0 and new[oa] >= 0 and new[oa] == new[ob]:
            continue
        if new[a] < 0 and new[b] < 0:
            new[a] = new[b] = fresh[0]
            fresh[0] += 1
            moved.append((int(e["pt"][a]), int(e["pt"][b])))
    return moved


def _continue(curves: Curves, e: dict, new: np.ndarray, fresh: list, cos_max: float,
              reach: float) -> None:
    """At each junction (three ends of one group or more), pair the ends whose
    directions are most nearly opposite (cosine at most ``cos_max``); the others get
    nodes of their own (``new`` node ids)."""
    at = np.flatnonzero(e["degree"] >= 3)
    if len(at) == 0:
        return
    d = _directions(curves, e["pt"][at], e["last"][at], reach)
    order = np.argsort(e["group"][at], kind="stable")
    g = e["group"][at][order]
    cut = np.flatnonzero(np.r_[True, g[1:] != g[:-1], True])
    for lo, hi in zip(cut[:-1].tolist(), cut[1:].tolist()):
        mine = order[lo:hi]
        cos = d[mine] @ d[mine].T
        iu, ju = np.triu_indices(len(mine), 1)
        taken = set()
        for k in np.argsort(cos[iu, ju], kind="stable").tolist():
            a, b = int(iu[k]), int(ju[k])
            if cos[a, b] > cos_max:
                break
            if a in taken or b in taken:
                continue
            taken |= {a, b}
            new[at[mine[a]]] = new[at[mine[b]]] = fresh[0]
            fresh[0] += 1
        for a in range(len(mine)):
            if a not in taken:
                new[at[mine[a]]] = fresh[0]
                fresh[0] += 1


def _directions(curves: Curves, pts: np.ndarray, last: np.ndarray, reach: float):
    """(E, 2) unit screen direction from each end point into its curve, towards the
    first point ``reach`` px along it (or its other end)."""
    s = curves.attrs["screen"]
    cid = curves.curve_of_point()
    seg = np.r_[0.0, np.linalg.norm(np.diff(s, axis=0), axis=1)]
    seg[np.r_[True, cid[1:] != cid[:-1]]] = 0.0
    cum = np.cumsum(np.nan_to_num(seg, nan=0.0, posinf=0.0))
    lo, hi = curves.offsets[cid[pts]], curves.offsets[cid[pts] + 1] - 1
    fwd = np.minimum(np.searchsorted(cum, cum[pts] + reach, side="left"), hi)
    back = np.maximum(np.searchsorted(cum, cum[pts] - reach, side="right") - 1, lo)
    other = np.where(last, back, fwd)
    other = np.where(other == pts, np.where(last, pts - 1, pts + 1), other)
    v = s[other] - s[pts]
    n = np.linalg.norm(v, axis=1)
    return np.where(n[:, None] > 0, v / np.maximum(n, 1e-300)[:, None], 0.0)
