"""Joining pieces into maximal chains: the graph walk that chaining, cleanup and voting
share.

Every input curve is a graph edge between its two end points.  Ends are the same node
when they are the same mesh vertex (``vertex`` attribute), or else exactly the same world
position, and the curves have the same kind.  Maximal paths through nodes of degree two
become chains, so a chain stops at junctions (degree three or more) and at free ends; a
path that returns to its start is closed.
"""
from __future__ import annotations

import numpy as np

from stylekit.geometry.sorting import byte_ranks, lex_ranks
from stylekit.model.curves import Curves


def join(curves: Curves) -> Curves:
    """Maximal chains of ``curves`` (see the module docstring): one curve per chain, with
    ``closed`` (C,) bool, and ``nature`` the OR of its pieces' natures.  Curve attributes
    other than ``nature`` and ``closed`` are the chain's first piece's."""
    if curves.n_curves == 0:
        return curves
    u, v = _end_nodes(curves)
    members, rev, lens, chain_closed = _walk(u, v)
    idx, sizes, first, closed = _assemble(curves, members, rev, lens, chain_closed)
    out = curves.gather(idx, np.asarray(sizes), np.asarray(first))
    if "nature" in curves.curve_attrs:  # a chain has every nature of its pieces
        starts = np.r_[0, np.cumsum(lens)[:-1]].astype(np.int64)
        out.curve_attrs["nature"] = np.bitwise_or.reduceat(
            curves.curve_attrs["nature"][members], starts).astype(np.int32)
    out.curve_attrs["closed"] = np.asarray(closed, bool)
    return out


#: Node ids made from positions are at or above this; vertex ids are below it.
POSITION_NODES = 1 << 62


def position_nodes(points: np.ndarray) -> np.ndarray:
    """(M,) int64 node ids of points (M, 3) that are no mesh vertex: a hash of the exact
    position bits (splitmix64), >= ``POSITION_NODES`` (2**62; vertex ids are below).
    Given once, when a point
    becomes a curve end (a generator's end point, a visibility cut), and carried from
    then on in the ``node`` attribute, so a later stage that moves the point keeps it."""
    bits = np.ascontiguousarray(points, np.float64).reshape(-1, 3).view(np.uint64)
    h = np.full(len(bits), 0x9E3779B97F4A7C15, np.uint64)
    with np.errstate(over="ignore"):
        for j in range(3):
            h = h ^ (bits[:, j] + np.uint64(0x9E3779B97F4A7C15) + (h << np.uint64(6)) +
                     (h >> np.uint64(2)))
            h = (h ^ (h >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
            h = (h ^ (h >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
            h = h ^ (h >> np.uint64(31))
    return (h >> np.uint64(2)).astype(np.int64) | np.int64(POSITION_NODES)


def end_nodes(curves: Curves) -> np.ndarray:
    """(N,) node id of every point: ``node`` where the curves carry one, else the mesh
    ``vertex``, else a hash of the position (interior points get ids too; only curve
    ends are used)."""
    n = curves.n_points
    node = curves.attrs.get("node")
    vert = curves.attrs.get("vertex")
    out = np.full(n, -1, np.int64) if node is None else node.astype(np.int64, copy=True)
    if vert is not None:
        out = np.where(out < 0, vert, out)
    free = np.flatnonzero(out < 0)
    if len(free):
        out[free] = position_nodes(curves.points[free])
    return out


def _end_nodes(curves: Curves) -> tuple[np.ndarray, np.ndarray]:
    """Node labels of each curve's first and last point: ends are the same node when they
    carry the same ``node`` (see :func:`end_nodes`) and the curves have the same kind.
    Labels are ranks ordered as the chains come out: vertex nodes by vertex id, then the
    others by their position's bytes (the order chaining has always produced), so the
    output order does not depend on how node ids were made."""
    start = curves.offsets[:-1]
    last = curves.offsets[1:] - 1
    ends = np.r_[start, last]
    ident = end_nodes(curves)[ends]
    vert = curves.attrs.get("vertex")
    vert = vert[ends] if vert is not None else np.full(len(ends), -1)
    order = vert.astype(np.int64).copy()
    free = np.flatnonzero(order < 0)
    if len(free):  # ranked by the bytes of the position
        base = int(vert.max()) + 1 if len(vert) else 0
        order[free] = base + 1 + byte_ranks(curves.points[ends[free]])
    kind = curves.curve_attrs.get("kind", np.zeros(curves.n_curves, np.int8)).astype(np.int64)
    kind2 = np.r_[kind, kind]  # same node, different kind: different node
    # one label per (identity, kind), ordered by the group's smallest order key
    group, srt = lex_ranks([ident, kind2])
    starts = np.flatnonzero(np.r_[True, np.diff(group[srt]) != 0])
    gkey = np.minimum.reduceat((order * 64 + kind2)[srt], starts)
    rank = np.empty(len(gkey), np.int64)
    rank[np.lexsort((np.arange(len(gkey)), gkey))] = np.arange(len(gkey))
    node = rank[group]
    c = curves.n_curves
    return node[:c], node[c:]


def _walk(u: np.ndarray, v: np.ndarray):
    """Chains through degree-2 nodes, as arrays: ``members`` (M,) curve at each position,
    ``rev`` (M,) traversed from its last point, ``lens`` (K,) pieces per chain, ``closed``
    (K,).  Open chains come first, in the order of their first end by (node, end id),
    then closed loops by their smallest curve id, each starting at that curve's start.

    A walk state is a curve entered at one of its ends (end x < C: curve x's start,
    else curve x - C's last point); each state has at most one successor (leave by the
    other end; at a degree-2 node enter the one other curve there) and one predecessor,
    so the states form simple paths and cycles, ranked here by pointer jumping (log C
    numpy rounds instead of a Python loop over the pieces)."""
    c = len(u)
    ends = np.r_[u, v].astype(np.int64)
    order = np.argsort(ends, kind="stable")
    deg = np.bincount(ends)
    pos = np.empty(2 * c, np.int64)
    pos[order] = np.arange(2 * c)
    first = np.r_[0, np.cumsum(deg)[:-1]]
    two = np.flatnonzero(deg == 2)
    partner = np.full(2 * c, -1, np.int64)
    pa, pb = order[first[two]], order[first[two] + 1]
    partner[pa], partner[pb] = pb, pa
    opp = np.r_[np.arange(c, 2 * c), np.arange(c)]  # the same curve's other end
    nxt = partner[opp]
    pred = np.full(2 * c, -1, np.int64)
    has = np.flatnonzero(nxt >= 0)
    pred[nxt[has]] = has
    rounds = int(np.ceil(np.log2(2 * c + 1))) + 1
    top, dist, open_ = _rank(pred, rounds)
    # open paths: one per pair of mirror paths, from the end met first
    tails = np.flatnonzero(open_ & (nxt < 0))
    heads = top[tails]
    keep = pos[heads] < pos[opp[tails]]
    heads, tails = heads[keep], tails[keep]
    by_pos = np.argsort(pos[heads], kind="stable")
    heads, tails = heads[by_pos], tails[by_pos]
    # cycles: of the two orientations, the one through the smallest curve's start
    cyc = np.flatnonzero(~open_)
    starts = np.zeros(0, np.int64)
    if len(cyc):
        low, rep = cyc % c, cyc.copy()
        lo_full = np.zeros(2 * c, np.int64)
        rep_full = np.zeros(2 * c, np.int64)
        step = nxt.copy()
        for _ in range(rounds):
            lo_full[cyc], rep_full[cyc] = low, rep
            low = np.minimum(low, lo_full[step[cyc]])
            rep = np.minimum(rep, rep_full[step[cyc]])
            step[cyc] = step[step[cyc]]
        lo_full[cyc], rep_full[cyc] = low, rep
        mine = rep_full[cyc] == rep_full[lo_full[cyc]]
        starts = np.unique(lo_full[cyc[mine]])
        cut = pred.copy()
        cut[starts] = -1
        cut[cyc[~mine]] = -1  # the other orientation: unused
        sub = np.zeros(2 * c, bool)
        sub[cyc[mine]] = True
        ctop, cdist, _ = _rank(np.where(sub, cut, -1), rounds)
        top = np.where(sub, ctop, top)
        dist = np.where(sub, cdist, dist)
    chain_heads = np.r_[heads, starts]
    chain_of = np.full(2 * c, -1, np.int64)
    chain_of[chain_heads] = np.arange(len(chain_heads))
    member_states = np.flatnonzero(chain_of[top] >= 0)
    member_states = member_states[(open_[member_states]) | np.isin(top[member_states], starts)]
    k = chain_of[top[member_states]]
    member_states = member_states[np.lexsort((dist[member_states], k))]
    lens = np.bincount(chain_of[top[member_states]], minlength=len(chain_heads))
    closed = np.r_[np.zeros(len(heads), bool), np.ones(len(starts), bool)]
    return member_states % c, member_states >= c, lens, closed


def _rank(pred: np.ndarray, rounds: int):
    """Pointer jumping along ``pred`` (-1: a head): each state's head, its distance from
    it, and whether it reached a head at all (False on cycles)."""
    n = len(pred)
    top = np.where(pred >= 0, pred, np.arange(n))
    dist = (pred >= 0).astype(np.int64)
    jump = pred.copy()
    for _ in range(rounds):
        act = np.flatnonzero(jump >= 0)
        if len(act) == 0:
            break
        j = jump[act]
        dist[act] += dist[j]
        top[act] = top[j]
        jump[act] = jump[j]
    return top, dist, jump < 0


def _assemble(curves: Curves, members: np.ndarray, rev: np.ndarray, lens: np.ndarray,
              closed: np.ndarray) -> tuple[np.ndarray, list, list, list]:
    """Point indices of every chain (consecutive pieces share their joining point, a closed
    chain does not repeat its first point), chain sizes, first piece, closed flags."""
    chain_of = np.repeat(np.arange(len(lens)), lens)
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
    sizes = np.bincount(np.repeat(chain_of, take), minlength=len(lens))
    closed = np.asarray(closed, bool) & (sizes > 2)
    if closed.any():  # the closing point repeats the first: drop it
        ends = np.cumsum(sizes) - 1
        keep = np.ones(len(idx), bool)
        keep[ends[closed]] = False
        idx = idx[keep]
        sizes = sizes - closed
    first = members[head]
    return idx.astype(np.int64), sizes.tolist(), first.tolist(), closed.tolist()
