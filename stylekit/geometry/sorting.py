"""Sorting and exact grouping of large integer/float arrays at memory speed.

numpy's ``np.sort`` of int64 is vectorised (AVX-512/AVX2 on x86) and several times faster
than ``np.argsort``, and much faster than a stable argsort.  When a key and its row index
fit together in 63 bits, sorting ``key << bits | index`` gives exactly what a stable
argsort would (ties in file order), at the cost of a plain sort.
"""
from __future__ import annotations

import numpy as np

_MIX = (np.uint64(0x9E3779B97F4A7C15), np.uint64(0xC2B2AE3D27D4EB4F),
        np.uint64(0x165667B19E3779F9))


def stable_argsort(key: np.ndarray, key_max: int | None = None) -> np.ndarray:
    """The permutation ``np.argsort(key, kind="stable")``, by one packed ``np.sort`` when
    ``key`` (non-negative ints) and the row index fit in 63 bits together.

    :param key: (N,) non-negative integers.
    :param key_max: an upper bound of ``key`` if known (saves a pass).
    :returns: (N,) int64 indices: ``key`` ascending, equal keys in index order.
    """
    return sort_with_order(key, key_max)[0]


def sort_with_order(key: np.ndarray, key_max: int | None = None):
    """``(order, key[order])`` with ``order = np.argsort(key, kind="stable")``; see
    :func:`stable_argsort` (the sorted keys come out of the packed sort for free)."""
    n = len(key)
    if n == 0:
        return np.zeros(0, np.int64), key[:0]
    kmax = int(key.max()) if key_max is None else int(key_max)
    ibits = max(int(n - 1).bit_length(), 1)
    if kmax < 0 or kmax.bit_length() + ibits > 63:
        order = np.argsort(key, kind="stable")
        return order, key[order]
    packed = key.astype(np.int64) << ibits
    packed |= np.arange(n, dtype=np.int64)
    packed.sort()
    order = packed & ((1 << ibits) - 1)
    packed >>= ibits
    return order, packed.astype(key.dtype, copy=False)


def group_rows(rows: np.ndarray, hash_bits: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Group the identical rows of an (N, k) array of 8-byte values, exactly.

    A hash of each row, packed with the row index, is sorted with one ``np.sort``; rows
    in one hash run are compared bit for bit, and the rare runs that mix different rows
    (hash collisions) are re-sorted by their values, so the grouping is exact.

    :param rows: (N, k) int64, uint64 or float64 (compared bitwise: normalise ``-0.0``
        and make sure there is no NaN first if float equality is meant).
    :param hash_bits: keep only this many bits of the hash (tests use it to force
        collisions); by default all that fit beside the row index.
    :returns: ``(label, first)``: (N,) int64 group of each row, groups numbered in order
        of first appearance, and (G,) int64 the row index of each group's first row
        (ascending) -- what ``np.unique(rows, axis=0, return_index=True,
        return_inverse=True)`` gives after renumbering its groups by first appearance.
    """
    rows = np.ascontiguousarray(rows)
    n = len(rows)
    if n == 0:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    u = rows.view(np.uint64).reshape(n, -1)
    h = np.zeros(n, np.uint64)
    for j in range(u.shape[1]):
        h ^= u[:, j] * _MIX[j % 3]
        h ^= h >> np.uint64(29)
        h *= _MIX[(j + 1) % 3]
    h ^= h >> np.uint64(32)
    ibits = max(int(n - 1).bit_length(), 1)
    keep = 63 - ibits if hash_bits is None else min(hash_bits, 63 - ibits)
    packed = (h >> np.uint64(64 - keep)).astype(np.int64) << ibits
    packed |= np.arange(n, dtype=np.int64)
    packed.sort()
    idx = packed & ((1 << ibits) - 1)
    hs = packed >> ibits
    cols = [np.ascontiguousarray(u[:, j])[idx] for j in range(u.shape[1])]  # 1-D gathers:
    srt = np.stack(cols, axis=1)  # several times faster than u[idx] on (N, 3)
    differ = _rows_differ(cols)
    collide = differ & (hs[1:] == hs[:-1])  # different rows in one hash run
    if collide.any():
        run = np.cumsum(np.r_[True, hs[1:] != hs[:-1]]) - 1
        bad = np.isin(run, run[1:][collide])
        at = np.flatnonzero(bad)
        keys = [idx[at]] + [srt[at, j] for j in range(u.shape[1] - 1, -1, -1)] + [run[at]]
        o = at[np.lexsort(keys)]  # by run, then the row's values, then the index
        idx[at], srt[at] = idx[o], srt[o]
        differ = _rows_differ([srt[:, j] for j in range(u.shape[1])])
    start = np.r_[True, differ]
    gid = np.cumsum(start) - 1  # a group id in hash order
    first_h = idx[start]  # each group's first row: its runs list rows by index
    label_h = np.empty(n, np.int64)
    label_h[idx] = gid
    # renumber groups by first appearance without a sort: mark the first rows in file order
    mark = np.zeros(n, bool)
    mark[first_h] = True
    rank = np.cumsum(mark) - 1
    return rank[first_h][label_h], np.flatnonzero(mark)


def _rows_differ(cols: list) -> np.ndarray:
    """(N-1,) bool: row i+1 differs from row i, from the columns (1-D compares)."""
    out = cols[0][1:] != cols[0][:-1]
    for c in cols[1:]:
        out |= c[1:] != c[:-1]
    return out


def lex_ranks(cols: list) -> tuple[np.ndarray, np.ndarray]:
    """Rank of each row among the distinct rows, in lexicographic order of the columns
    (``cols[0]`` first): what ``np.unique(np.stack(cols, axis=1), axis=0,
    return_inverse=True)[1]`` gives, by one ``np.lexsort`` of the 1-D columns instead of
    a sort of rows.

    :param cols: 1-D integer arrays of one length N.
    :returns: ``(rank, order)``: (N,) int64 rank of each row's value and the (N,) order
        that sorts the rows (stable).
    """
    order = np.lexsort(cols[::-1])
    n = len(order)
    if n == 0:
        return np.zeros(0, np.int64), order
    new = np.zeros(n, bool)
    new[0] = True
    for c in cols:
        s = c[order]
        new[1:] |= s[1:] != s[:-1]
    rank = np.empty(n, np.int64)
    rank[order] = np.cumsum(new) - 1
    return rank, order


def byte_ranks(rows: np.ndarray) -> np.ndarray:
    """(N,) int64 rank of each row of an (N, k) float64 or 8-byte int array among its
    distinct rows in the order of their bytes (memcmp): what ``np.unique`` of the rows
    viewed as ``k * 8``-byte voids gives as ``return_inverse``.  The bytes read as
    big-endian words compare as the bytes do, so one lexsort of k words does it."""
    rows = np.ascontiguousarray(rows)
    words = rows.view(">u8").reshape(len(rows), -1).astype(np.uint64)
    return lex_ranks([words[:, j] for j in range(words.shape[1])])[0]
