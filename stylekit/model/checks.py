"""Structural checks of a :class:`~stylekit.model.curves.Curves` value: its layout
(points, offsets), every attribute array against the schema, and ``kind``/``nature``.

Shared by the dispatcher, which checks what a plugin's algorithm returns where it
receives it, and by :func:`stylekit.testing.check_curves`, the contract suite.  Each
problem is a ``(check, message)`` pair: ``check`` one of ``shape``, ``dtype``.
"""
from __future__ import annotations

import numpy as np

from stylekit.model.attributes import CURVE, POINT


def structure_problems(curves, schema: dict, kinds) -> list:
    """(check, message) pairs of ``curves``'s layout, its attributes against ``schema``
    (name -> :class:`~stylekit.model.attributes.Attribute`) and its ``kind`` against
    ``kinds`` (the kind names ``kind`` indexes); empty when sound."""
    out = _layout_problems(curves)
    if out and out[-1][0] == "layout":
        return out[:-1]  # no points or offsets to check the attributes against
    return out + _schema_problems(curves, schema) + _kind_problems(curves, kinds)


def _layout_problems(curves) -> list:
    """(check, message) pairs for ``points`` and ``offsets``; a last ``("layout", "")``
    pair when they are too broken to check anything else against."""
    P, off = curves.points, curves.offsets
    if P.ndim != 2 or P.shape[1] != 3 or P.dtype != np.float64:
        return [("shape", f"points must be (N, 3) float64, got {P.shape} {P.dtype}"),
                ("layout", "")]
    out = []
    if not np.all(np.isfinite(P)):
        out.append(("shape", f"{int((~np.isfinite(P).all(axis=1)).sum())} points are not "
                             f"finite"))
    if off.ndim != 1 or len(off) < 1 or off.dtype != np.int64:
        return out + [("shape", f"offsets must be (C + 1,) int64, got {off.shape} "
                                f"{off.dtype}"), ("layout", "")]
    n, c = len(P), len(off) - 1
    falls = bool(np.any(np.diff(off) < 0))
    if off[0] != 0 or off[-1] != n or falls:
        return out + [("shape", f"offsets must rise from 0 to N = {n}; got {off[0]} .. "
                                f"{off[-1]}{', falling somewhere' if falls else ''}"),
                      ("layout", "")]
    short = int(np.sum(np.diff(off) < 2))
    if short:
        out.append(("shape", f"{short} of {c} curves have fewer than 2 points"))
    return out


def _schema_problems(curves, schema: dict) -> list:
    """(check, message) pairs for every attribute array against its declaration."""
    out = []
    n, c = len(curves.points), len(curves.offsets) - 1
    for per, table, count in ((POINT, curves.attrs, n), (CURVE, curves.curve_attrs, c)):
        where = "attrs" if per == POINT else "curve_attrs"
        for key, v in table.items():
            if not isinstance(v, np.ndarray):
                out.append(("dtype", f"{where}['{key}'] is a {type(v).__name__}, not a numpy "
                                     f"array"))
                continue
            if v.ndim == 0 or len(v) != count:
                out.append(("shape", f"{where}['{key}'] has first dimension "
                                     f"{v.shape[:1] or '()'}, expected {count} "
                                     f"({'N' if per == POINT else 'C'})"))
                continue
            decl = schema.get(key)
            if decl is None:
                continue  # not declared: the contract check decides whether it may be there
            if decl.per != per:
                out.append(("shape", f"'{key}' is declared per {decl.per} but is in "
                                     f"{where}"))
                continue
            if v.shape[1:] != tuple(decl.shape) or v.dtype != np.dtype(decl.dtype):
                want = f"{decl.shape_text()} {np.dtype(decl.dtype)}"
                out.append(("dtype", f"{where}['{key}'] is {v.shape} {v.dtype}; the schema "
                                     f"declares {want}"))
    return out


def _kind_problems(curves, names) -> list:
    """(check, message) pairs for ``kind`` (an index into ``names``) and its bit in
    ``nature``."""
    c = len(curves.offsets) - 1
    kind = curves.curve_attrs.get("kind")
    if not (isinstance(kind, np.ndarray) and kind.shape == (c,) and c):
        return []
    bad = (kind < 0) | (kind >= len(names))
    if bad.any():
        return [("shape", f"{int(bad.sum())} curves have a kind outside KINDS "
                          f"(0..{len(names) - 1}: the built-in kinds and the loaded "
                          f"plugins')")]
    nature = curves.curve_attrs.get("nature")
    if isinstance(nature, np.ndarray) and nature.shape == (c,):
        lost = (nature.astype(np.int64) >> kind.astype(np.int64)) & 1 == 0
        if lost.any():
            return [("shape", f"{int(lost.sum())} curves lack their own kind's bit in "
                              f"nature")]
    return []
