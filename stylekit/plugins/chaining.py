"""Chaining (stage 4): join pieces into strokes, then split strokes at sharp angles.

``chain`` treats every input curve as a graph edge between its two end points.  Ends are
the same node when they are the same mesh vertex (``vertex`` attribute), or else exactly
the same world position, and the curves have the same kind.  Maximal paths through nodes
of degree two become strokes, so a stroke stops at junctions (degree three or more) and
at free ends.  A path that returns to its start is a closed stroke.  Strokes are then split
where the interior angle between consecutive segments, in screen space, is below
``split_angle`` (ribbons paper section 3.1: 100 degrees).
"""
from __future__ import annotations

import numpy as np

from stylekit import hookimpl
from stylekit.curves import Curves
from stylekit.registry import Algorithm, Param


def _end_nodes(curves: Curves) -> tuple[np.ndarray, np.ndarray]:
    """Node ids of each curve's first and last point (see the module docstring)."""
    start = curves.offsets[:-1]
    last = curves.offsets[1:] - 1
    ends = np.r_[start, last]
    vert = curves.attrs.get("vertex")
    vert = vert[ends] if vert is not None else np.full(len(ends), -1)
    node = vert.astype(np.int64).copy()
    free = np.flatnonzero(node < 0)
    if len(free):
        pos = np.ascontiguousarray(curves.points[ends[free]])
        key = pos.view(np.dtype((np.void, pos.dtype.itemsize * 3))).ravel()
        _, inv = np.unique(key, return_inverse=True)
        base = int(vert.max()) + 1 if len(vert) else 0
        node[free] = base + 1 + inv.ravel()
    kind = curves.curve_attrs.get("kind", np.zeros(curves.n_curves, np.int8)).astype(np.int64)
    node = node * 64 + np.r_[kind, kind]  # same point, different kind: different node
    _, node = np.unique(node, return_inverse=True)
    c = curves.n_curves
    return node[:c].ravel(), node[c:].ravel()


def _walk(u: np.ndarray, v: np.ndarray) -> list:
    """Chains as lists of (curve, reversed) plus a closed flag, in a deterministic order."""
    n_nodes = int(max(u.max(), v.max())) + 1
    ends = np.r_[u, v]
    order = np.argsort(ends, kind="stable")
    counts = np.bincount(ends, minlength=n_nodes)
    offs = np.r_[0, np.cumsum(counts)]
    inc = order.tolist()  # curve-end ids: e < C is curve e's start, else curve e - C's end
    offs_l, deg = offs.tolist(), counts.tolist()
    ul, vl = u.tolist(), v.tolist()
    c = len(ul)
    used = [False] * c
    chains = []

    def follow(e, rev):
        # Walk from curve e (entered at its start if not rev) through degree-2 nodes.
        seq = [(e, rev)]
        used[e] = True
        start_node = vl[e] if rev else ul[e]
        node = ul[e] if rev else vl[e]
        while deg[node] == 2:
            exit_end = seq[-1][0] if seq[-1][1] else seq[-1][0] + c
            a, b = inc[offs_l[node]], inc[offs_l[node] + 1]
            other = a if b == exit_end else b
            ce = other % c
            if used[ce]:
                break
            r = other >= c  # entered at its last point: traverse it reversed
            seq.append((ce, r))
            used[ce] = True
            node = ul[ce] if r else vl[ce]
        return seq, node == start_node

    for node in range(n_nodes):
        if deg[node] == 2:
            continue
        for j in range(offs_l[node], offs_l[node + 1]):
            end = inc[j]
            e = end % c
            if not used[e]:
                seq, _ = follow(e, end >= c)
                chains.append((seq, False))
    for e in range(c):  # what is left is made of closed loops
        if not used[e]:
            seq, closed = follow(e, False)
            chains.append((seq, closed))
    return chains


def _assemble(curves: Curves, chains: list) -> tuple[np.ndarray, list, list, list]:
    """Point indices of every chain (consecutive pieces share their joining point, a closed
    chain does not repeat its first point), chain sizes, first piece, closed flags."""
    lens = np.fromiter((len(seq) for seq, _ in chains), np.int64, len(chains))
    members = np.fromiter((e for seq, _ in chains for e, _ in seq), np.int64, lens.sum())
    rev = np.fromiter((r for seq, _ in chains for _, r in seq), bool, lens.sum())
    chain_of = np.repeat(np.arange(len(chains)), lens)
    head = np.zeros(len(members), bool)
    head[np.r_[0, np.cumsum(lens)[:-1]]] = True
    n_pts = np.diff(curves.offsets)[members]
    take = n_pts - (~head)  # later pieces skip the point they share with the one before
    # position k (0-based, after the skipped point) of each output point in its piece
    k = np.arange(take.sum()) - np.repeat(np.cumsum(take) - take, take) + \
        np.repeat(~head, take)
    start = np.repeat(curves.offsets[:-1][members], take)
    last = np.repeat(curves.offsets[1:][members] - 1, take)
    idx = np.where(np.repeat(rev, take), last - k, start + k)
    sizes = np.bincount(np.repeat(chain_of, take), minlength=len(chains))
    closed = np.fromiter((c for _, c in chains), bool, len(chains)) & (sizes > 2)
    if closed.any():  # the closing point repeats the first: drop it
        ends = np.cumsum(sizes) - 1
        keep = np.ones(len(idx), bool)
        keep[ends[closed]] = False
        idx = idx[keep]
        sizes = sizes - closed
    first = members[head]
    return idx.astype(np.int64), sizes.tolist(), first.tolist(), closed.tolist()


def _split_sharp(curves: Curves, split_angle: float) -> Curves:
    """Split curves where the screen-space interior angle is below ``split_angle`` deg."""
    s = curves.attrs["screen"]
    n = curves.n_points
    closed = curves.curve_attrs["closed"]
    prev = np.arange(n) - 1
    nxt = np.arange(n) + 1
    first, last = curves.offsets[:-1], curves.offsets[1:] - 1
    prev[first] = np.where(closed, last, -1)
    nxt[last] = np.where(closed, first, -1)
    interior = (prev >= 0) & (nxt >= 0)
    d0 = s[np.maximum(prev, 0)] - s
    d1 = s[np.maximum(nxt, 0)] - s
    n0, n1 = np.linalg.norm(d0, axis=1), np.linalg.norm(d1, axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        cos = np.einsum("ij,ij->i", d0, d1) / (n0 * n1)
    sharp = interior & (n0 > 0) & (n1 > 0) & (cos > np.cos(np.radians(split_angle)))
    if not sharp.any():
        return curves
    # Rebuild point index runs: an open curve breaks at each sharp point (the point ends one
    # piece and starts the next); a closed curve is first opened at its first sharp point.
    idx, sizes, owner, closed_out = [], [], [], []
    off = curves.offsets.tolist()
    sharp_l = sharp.tolist()
    for ci in range(curves.n_curves):
        a, b = off[ci], off[ci + 1]
        pts = list(range(a, b))
        cuts = [i for i in pts if sharp_l[i]]
        if not cuts:
            idx.extend(pts)
            sizes.append(len(pts))
            owner.append(ci)
            closed_out.append(bool(closed[ci]))
            continue
        if closed[ci]:
            k = cuts[0] - a
            pts = pts[k:] + pts[:k] + [pts[k]]
        run = [pts[0]]
        for p in pts[1:]:
            run.append(p)
            if sharp_l[p] and p != pts[-1]:
                idx.extend(run)
                sizes.append(len(run))
                owner.append(ci)
                closed_out.append(False)
                run = [p]
        if len(run) > 1:
            idx.extend(run)
            sizes.append(len(run))
            owner.append(ci)
            closed_out.append(False)
    out = curves.gather(np.asarray(idx, np.int64), np.asarray(sizes), np.asarray(owner))
    out.curve_attrs["closed"] = np.asarray(closed_out, bool)
    return out


def chain(ctx, curves: Curves, split_angle: float) -> Curves:
    """Join pieces into maximal strokes and split them at sharp angles."""
    if curves.n_curves == 0:
        return curves
    u, v = _end_nodes(curves)
    chains = _walk(u, v)
    idx, sizes, first, closed = _assemble(curves, chains)
    out = curves.gather(idx, np.asarray(sizes), np.asarray(first))
    if "nature" in curves.curve_attrs:  # a stroke has every nature of its pieces
        members = np.fromiter((e for seq, _ in chains for e, _ in seq), np.int64)
        starts = np.r_[0, np.cumsum([len(seq) for seq, _ in chains])[:-1]].astype(np.int64)
        out.curve_attrs["nature"] = np.bitwise_or.reduceat(
            curves.curve_attrs["nature"][members], starts).astype(np.int32)
    out.curve_attrs["closed"] = np.asarray(closed, bool)
    if split_angle > 0:
        out = _split_sharp(out, split_angle)
    return out


@hookimpl
def stylekit_register_algorithms():
    return [
        Algorithm("chaining", "chain", chain, (
            Param("split_angle", "float", 100.0, "deg", 0.0, 180.0,
                  "split a stroke where its interior angle is below this (0: never)"),
        ), "Join pieces sharing a mesh vertex or position and a kind into maximal strokes; "
           "split at sharp screen-space angles.", ("closed",)),
    ]
