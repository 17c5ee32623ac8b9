"""A binary pairwise MRF solver: roof duality (QPBO) by one min cut of a doubled graph.

Hammer, Hansen and Simeone 1984; Kolmogorov and Rother 2007, with
``scipy.sparse.csgraph.maximum_flow`` on capacities quantised to int32.  Where the energy
is submodular up to flips (no frustrated cycle) every variable is labelled and the answer
is the exact optimum; variables the relaxation leaves undecided (half-integral: ties, or
frustrated cycles) get, with the decided ones held fixed, an ordinary min cut without
their non-submodular pairs (exact for ties), then iterated conditional modes over all
their pairs, which only lowers the energy.  Used by the ``mrf`` orientation.
"""
from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # imported where used: scipy.sparse costs a render 0.2 s
    from scipy import sparse

#: Iterated-conditional-mode rounds for the points the relaxation leaves undecided.
ICM_ROUNDS = 50


def solve_binary_mrf(cost: np.ndarray, i: np.ndarray, j: np.ndarray,
                     w: np.ndarray) -> np.ndarray:
    """(N,) labels 0/1 minimising ``sum(cost[x == 1]) + sum over pairs k of w[k] *
    [x[i] != x[j]]`` (``w[k] < 0``: ``-w[k] * [x[i] == x[j]]``, the non-submodular
    terms).  ``cost`` (N,) is label 1's cost over label 0's (either sign).

    Roof duality (QPBO) by one min cut of the doubled graph:
    exact where the energy is submodular up to flipping variables.  The points it leaves
    undecided, with the decided ones held fixed, get one ordinary min cut without their
    non-submodular pairs (exact for ties, which have none), then iterated conditional
    modes over all their pairs (which only lowers the energy)."""
    n = len(cost)
    keep = (i != j) & (w != 0)
    i, j, w = i[keep], j[keep], w[keep]
    x = roof_dual(cost, i, j, w)
    free = np.flatnonzero(x < 0)
    if len(free) == 0:
        return x
    from scipy import sparse
    W = sparse.coo_matrix((np.r_[w, w], (np.r_[i, j], np.r_[j, i])), shape=(n, n)).tocsr()
    fixed = np.where(x < 0, 0.5, x)  # undecided neighbours add nothing yet
    # energy of 1 minus energy of 0 at a point, from its decided neighbours: w (1 - 2 x_q)
    local = cost[free] + W[free] @ np.where(x < 0, 0.0, 1.0 - 2.0 * fixed)
    where = np.full(n, -1, np.int64)
    where[free] = np.arange(len(free))
    inner = (where[i] >= 0) & (where[j] >= 0) & (w > 0)
    x[free] = _min_cut(local, where[i[inner]], where[j[inner]], w[inner])
    # coordinate descent, one colour class of the undecided points' graph at a time (no
    # two of a class are neighbours, so each class's update lowers the energy exactly)
    colour = _colouring(W[free][:, free].tocsr())
    for _ in range(ICM_ROUNDS):
        changed = False
        for c in range(int(colour.max()) + 1):
            f = free[colour == c]
            delta = cost[f] + W[f] @ (1.0 - 2.0 * x)  # energy of 1 minus energy of 0
            new = np.where(delta < 0, 1, np.where(delta > 0, 0, x[f]))
            changed |= bool(np.any(new != x[f]))
            x[f] = new
        if not changed:
            break
    return x


def _colouring(graph: sparse.csr_matrix) -> np.ndarray:
    """(N,) greedy colours of a graph's nodes, in index order: neighbours differ."""
    n = graph.shape[0]
    colour = np.full(n, -1, np.int64)
    for k in range(n):
        used = set(colour[graph.indices[graph.indptr[k]:graph.indptr[k + 1]]].tolist())
        c = 0
        while c in used:
            c += 1
        colour[k] = c
    return colour


def _residual(rows, cols, caps, size: int, src: int, snk: int) -> sparse.csr_matrix:
    """The residual graph (1 where capacity is left) of a maximum flow from ``src`` to
    ``snk`` over arcs ``rows -> cols`` with float capacities ``caps`` (>= 0).  scipy's
    max flow takes int32 capacities: they are scaled so that no sum can overflow."""
    from scipy import sparse
    from scipy.sparse.csgraph import maximum_flow
    total = float(caps.sum())
    scale = min(2.0 ** 20, (2.0 ** 31 - 1) / 2.0 / max(total, 1e-300))
    q = np.rint(caps * scale).astype(np.int64)
    nz = q > 0
    cap = sparse.coo_matrix((q[nz].astype(np.int32), (rows[nz], cols[nz])),
                            shape=(size, size)).tocsr()
    cap.sum_duplicates()
    flow = maximum_flow(cap, src, snk).flow
    residual = (cap.astype(np.int64) - flow.astype(np.int64)).tocsr()
    residual.data = (residual.data > 0).astype(np.int8)
    residual.eliminate_zeros()
    return residual


def _reached(graph: sparse.csr_matrix, start: int) -> np.ndarray:
    """(size,) bool: nodes reachable from ``start`` along the graph's arcs."""
    from scipy.sparse.csgraph import breadth_first_order
    out = np.zeros(graph.shape[0], bool)
    out[breadth_first_order(graph, start, directed=True, return_predecessors=False)] = True
    return out


def _min_cut(cost, i, j, w) -> np.ndarray:
    """(N,) labels 0/1 of an exact minimum of a submodular energy (all ``w`` > 0; see
    :func:`solve_binary_mrf`): label 1 for the points that must take it (the smallest
    sink side), so ties keep label 0, the bisector."""
    n = len(cost)
    if n == 0:
        return np.zeros(0, np.int64)
    src, snk = n, n + 1
    p = np.arange(n)
    rows = np.r_[np.full(n, src), p, i, j]
    cols = np.r_[p, np.full(n, snk), j, i]
    caps = np.r_[np.maximum(cost, 0.0), np.maximum(-cost, 0.0), w, w]
    residual = _residual(rows, cols, caps, n + 2, src, snk)
    return _reached(residual.T.tocsr(), snk)[:n].astype(np.int64)


def roof_dual(cost, i, j, w) -> np.ndarray:
    """(N,) labels 0/1 from one min cut of the QPBO graph, -1 where undecided.  Node p
    stands for x_p = 0 on the source side, node n + p for x_p = 1 on the source side."""
    n = len(cost)
    src, snk = 2 * n, 2 * n + 1
    p = np.arange(n)
    up, dn = np.maximum(cost, 0.0) / 2.0, np.maximum(-cost, 0.0) / 2.0
    h = np.abs(w) / 2.0
    sub = w > 0
    ia, ja, ha = i[sub], j[sub], h[sub]
    ib, jb, hb = i[~sub], j[~sub], h[~sub]
    rows = np.r_[np.full(n, src), n + p, p, np.full(n, src),
                 ia, ja, n + ia, n + ja,
                 ib, n + jb, jb, n + ib]
    cols = np.r_[p, np.full(n, snk), np.full(n, snk), n + p,
                 ja, ia, n + ja, n + ia,
                 n + jb, ib, n + ib, jb]
    caps = np.r_[up, up, dn, dn, ha, ha, ha, ha, hb, hb, hb, hb]
    reach = _reached(_residual(rows, cols, caps, 2 * n + 2, src, snk), src)
    x = np.full(n, -1, np.int64)
    x[reach[p] & ~reach[n + p]] = 0
    x[~reach[p] & reach[n + p]] = 1
    return x
