"""Chaining's graph walk: the vectorised pointer-jumping walk gives exactly the chains of
the straightforward walk (kept here as the reference) on random piece graphs."""
from __future__ import annotations

import numpy as np
import pytest

from stylekit.geometry.chains import _walk


def _reference_walk(u, v):
    """Walk from every end at a node of degree != 2 (nodes in order), through degree-2
    nodes; what is left is closed loops, each from its smallest curve's start."""
    c = len(u)
    ends = np.r_[u, v]
    order = np.argsort(ends, kind="stable").tolist()
    deg = np.bincount(ends).tolist()
    offs = np.r_[0, np.cumsum(deg)].tolist()
    used = [False] * c
    chains = []

    def follow(e, rev):
        seq, used[e] = [(e, rev)], True
        start_node = v[e] if rev else u[e]
        node = u[e] if rev else v[e]
        while deg[node] == 2:
            exit_end = seq[-1][0] if seq[-1][1] else seq[-1][0] + c
            a, b = order[offs[node]], order[offs[node] + 1]
            other = a if b == exit_end else b
            if used[other % c]:
                break
            seq.append((other % c, other >= c))
            used[other % c] = True
            node = u[other % c] if other >= c else v[other % c]
        return seq, node == start_node

    for node in range(len(deg)):
        if deg[node] != 2:
            for j in range(offs[node], offs[node + 1]):
                if not used[order[j] % c]:
                    chains.append((follow(order[j] % c, order[j] >= c)[0], False))
    for e in range(c):
        if not used[e]:
            chains.append(follow(e, False))
    return chains


@pytest.mark.parametrize("seed", range(60))
def test_walk_matches_the_reference(seed):
    rng = np.random.default_rng(seed)
    c = int(rng.integers(1, 80))
    nodes = int(rng.integers(1, max(2, c)))
    u = rng.integers(0, nodes, c)
    v = rng.integers(0, nodes, c)
    if seed % 3 == 0:  # long chains and loops: mostly degree-2 nodes
        perm = rng.permutation(c)
        u, v = perm, np.roll(perm, -1)
        cut = rng.random(c) < 0.1
        v = np.where(cut, c + np.arange(c), v)
    _, u = np.unique(u, return_inverse=True) if seed % 3 else (None, u)
    members, rev, lens, closed = _walk(np.asarray(u).ravel(), np.asarray(v).ravel())
    ref = _reference_walk(np.asarray(u).ravel().tolist(), np.asarray(v).ravel().tolist())
    got, at = [], 0
    for n, cl in zip(lens.tolist(), closed.tolist()):
        got.append(([(int(m), bool(r)) for m, r in zip(members[at:at + n], rev[at:at + n])],
                    cl))
        at += n
    assert got == [(seq, bool(cl)) for seq, cl in ref]


@pytest.mark.parametrize("u, v", [
    ([0, 0, 2], [1, 1, 2]),           # two pieces between the same nodes; a lone loop
    ([0, 1, 2, 3], [1, 2, 3, 0]),     # one closed loop
    ([5, 0, 0, 0], [5, 1, 2, 3]),     # a loop piece; a junction of three
    ([0, 1, 1, 2], [1, 2, 1, 3]),     # a loop piece hanging at a junction
])
def test_walk_small_cases(u, v):
    members, rev, lens, closed = _walk(np.array(u), np.array(v))
    got, at = [], 0
    for n, cl in zip(lens.tolist(), closed.tolist()):
        got.append(([(int(m), bool(r)) for m, r in zip(members[at:at + n], rev[at:at + n])],
                    cl))
        at += n
    assert got == [(seq, bool(cl)) for seq, cl in _reference_walk(u, v)]
