"""Stroke shape files: the first ``<path>`` of an SVG, read for skeletal strokes.

Absolute or relative ``M L H V C Q Z`` commands; curves are sampled.  The shape is
normalised to its bounding box (x in [0, 1] along the stroke, y in [-0.5, 0.5] across it),
which :mod:`stylekit.plugins.stylize.strokeshape` bends along outlines and strokes.  The
style loader reads a shape where the style names it, so a bad file is reported there.
"""
from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from functools import lru_cache

import numpy as np

from stylekit.errors import StyleError

_TOKEN = re.compile(r"[MmLlHhVvCcQqZz]|[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")
_MAX_BYTES = 1 << 20


@lru_cache(maxsize=16)
def stroke_shape(path: str) -> tuple:
    """The shape's subpaths as (n, 2) arrays normalised to x in [0, 1], y in
    [-0.5, 0.5] (a tuple, cached per file)."""
    try:
        data = open(path, "rb").read(_MAX_BYTES + 1)
        if len(data) > _MAX_BYTES:
            raise StyleError(f"{path}: stroke shape larger than 1 MiB")
        root = ET.fromstring(data)
    except (OSError, ET.ParseError) as e:
        raise StyleError(f"{path}: cannot read the stroke shape: {e}") from None
    el = next((e for e in root.iter() if e.tag.rsplit("}", 1)[-1] == "path"), None)
    if el is None or not el.get("d"):
        raise StyleError(f"{path}: no <path d=...> in the stroke shape")
    subs = parse_path(el.get("d"), path)
    pts = np.concatenate(subs)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    span = np.maximum(hi - lo, 1e-12)
    return tuple(np.column_stack([(s[:, 0] - lo[0]) / span[0],
                                  (s[:, 1] - lo[1]) / span[1] - 0.5]) for s in subs)


def parse_path(d: str, where: str) -> list:
    """Subpaths (n, 2) of SVG path data (curves sampled at 8 points each)."""
    toks = _TOKEN.findall(d)
    subs, cur, pos, start, cmd, i = [], [], np.zeros(2), np.zeros(2), None, 0
    t = np.linspace(0, 1, 9)[1:, None]

    def nums(k):
        nonlocal i
        vals = toks[i:i + k]
        if len(vals) < k or any(v.isalpha() for v in vals):
            raise StyleError(f"{where}: bad path data near {' '.join(toks[i - 1:i + 3])!r}")
        i += k
        return np.array(vals, float)
    while i < len(toks):
        if toks[i].isalpha():
            cmd = toks[i]
            i += 1
        if cmd is None:
            raise StyleError(f"{where}: path data must start with M")
        rel = cmd.islower()
        c = cmd.upper()
        base = pos if rel else np.zeros(2)
        if c == "Z":
            if cur:
                subs.append(np.array(cur))
            cur, pos = [], start.copy()
            cmd = None
            continue
        if c == "M":
            if len(cur) > 1:
                subs.append(np.array(cur))
            pos = base + nums(2)
            start, cur = pos.copy(), [pos.copy()]
            cmd = "l" if rel else "L"
        elif c == "L":
            pos = base + nums(2)
            cur.append(pos.copy())
        elif c in "HV":
            v = nums(1)[0]
            pos = pos.copy()
            k = 0 if c == "H" else 1
            pos[k] = (pos[k] if rel else 0.0) + v
            cur.append(pos.copy())
        elif c == "C":
            p1, p2, p3 = base + nums(2), base + nums(2), base + nums(2)
            cur.extend(((1 - t) ** 3 * pos + 3 * (1 - t) ** 2 * t * p1 + 3 * (1 - t) * t ** 2 * p2
                        + t ** 3 * p3).tolist())
            pos = p3
        elif c == "Q":
            p1, p2 = base + nums(2), base + nums(2)
            cur.extend(((1 - t) ** 2 * pos + 2 * (1 - t) * t * p1 + t ** 2 * p2).tolist())
            pos = p2
        else:
            raise StyleError(f"{where}: path command {cmd!r} is not supported (M L H V C Q Z)")
    if len(cur) > 1:
        subs.append(np.array(cur))
    if not subs:
        raise StyleError(f"{where}: the stroke shape's path is empty")
    return [np.asarray(s, float) for s in subs]
