"""Short sequences made longer: in-between frames and loops.

A handful of key meshes (a 6-key walk cycle) plays jerkily at 24 fps; ``inbetween`` puts N
frames between every two keys on a Catmull-Rom spline through the keys' vertex positions
(uniform, so it passes through every key with a continuous velocity: no jolt at the keys,
as linear blending gives).  ``loop`` makes the sequence cyclic: the last key runs on into
the first (its in-betweens too), and the spline and the per-point velocities wrap, so a
cycle repeats without a seam.
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from stylekit.errors import UsageError

#: most in-between frames between two keys
MAX_INBETWEEN = 64


def retime(seq, inbetween: int = 0, loop: bool = False):
    """``seq`` (a ``MeshSequence``, as ``load_sequence`` gives) with ``inbetween``
    frames between every two keys (Catmull-Rom through the keys' positions); with
    ``loop``, between the last key and the first too.  Sources of in-between frames read
    ``"FIRST ~ SECOND"``.

    :raises UsageError: ``inbetween`` outside 0..64, or ``loop``/``inbetween`` on fewer
        than two keys.
    """
    if inbetween != int(inbetween) or not 0 <= inbetween <= MAX_INBETWEEN:
        raise UsageError(f"inbetween takes a whole number of frames, 0 to {MAX_INBETWEEN}; "
                         f"got {inbetween}")
    inbetween = int(inbetween)
    if not inbetween and not loop:
        return seq
    keys = seq.positions
    n = len(keys)
    if n < 2:
        raise UsageError("--inbetween and --loop take a mesh sequence of two or more frames")
    spans = n if loop else n - 1
    positions, sources = [], []
    for k in range(spans):
        positions.append(keys[k])
        sources.append(seq.sources[k])
        if not inbetween:
            continue
        p0, p1, p2, p3 = (keys[_key(j, n, loop)] for j in (k - 1, k, k + 1, k + 2))
        for j in range(1, inbetween + 1):
            positions.append(catmull_rom(p0, p1, p2, p3, j / (inbetween + 1)))
            sources.append(f"{seq.sources[k]} ~ {seq.sources[(k + 1) % n]}")
    if not loop:
        positions.append(keys[-1])
        sources.append(seq.sources[-1])
    return replace(seq, positions=positions, sources=sources)


def _key(j: int, n: int, loop: bool) -> int:
    """Key ``j`` of ``n``: wrapped round a loop, else clamped to the ends."""
    return j % n if loop else min(max(j, 0), n - 1)


def catmull_rom(p0: np.ndarray, p1: np.ndarray, p2: np.ndarray, p3: np.ndarray,
                t: float) -> np.ndarray:
    """(V, 3) the uniform Catmull-Rom point at ``t`` in 0..1 between ``p1`` and ``p2``
    (``p0``, ``p3``: the keys before and after; world units)."""
    t2, t3 = t * t, t * t * t
    return 0.5 * ((2.0 * p1) + (p2 - p0) * t + (2.0 * p0 - 5.0 * p1 + 4.0 * p2 - p3) * t2
                  + (3.0 * p1 - p0 - 3.0 * p2 + p3) * t3)
