"""Stage 6, trimming: per-point width limits for one-sided ribbons (ribbons paper §3.3).

A *width edge* is the segment from a curve point along its 2D ``normal`` (outside) or
against it (inside).  Each algorithm (``medial_axis``, ``depth``, ``tjunction``) shortens
width edges and writes the result as ``ribbon_outside`` / ``ribbon_inside`` (px): the
widest ribbon the point may have on that side.  They compose in the style's order, each
narrowing what the previous ones left (``trimming: medial_axis, depth, tjunction``).

Limits are distances to the first trim point along the edge, so they do not depend on
the width the style asks for, as long as it is within :func:`reach` (the longest width
edge looked at: the widest ribbon the style draws, with a margin).  The 2D segment
library they share is :mod:`stylekit.geometry.segments`.
"""
from __future__ import annotations

import numpy as np

from stylekit.model.curves import Curves

#: reach (px) when the style draws no ribbons (trimming used by another stylizer)
DEFAULT_REACH = 16.0
#: the two sides: attribute name and sign along ``normal``
SIDES = (("ribbon_outside", 1.0), ("ribbon_inside", -1.0))
LIMITS = tuple(name for name, _ in SIDES)


def reach(ctx, curves: Curves) -> float:
    """The longest width edge looked at, px: 1.25 x the widest ribbon the style's layers
    ask for on these curves, plus 1 px (or :data:`DEFAULT_REACH` without ribbons)."""
    from stylekit.dsl.env import requested_widths
    out, ins = requested_widths(ctx, curves)
    widest = max(float(out.max(initial=0.0)), float(ins.max(initial=0.0)))
    return 1.25 * widest + 1.0 if widest > 0 else DEFAULT_REACH


def with_limits(ctx, curves: Curves) -> tuple[Curves, float]:
    """A copy of ``curves`` carrying both limit attributes (px; the earlier trims' values,
    or the reach where no trimming ran yet), and the reach."""
    out = Curves(curves.points, curves.offsets, dict(curves.attrs), dict(curves.curve_attrs))
    if all(name in curves.attrs for name in LIMITS):
        r = max(float(curves.attrs[name].max(initial=0.0)) for name in LIMITS)
        r = max(r, reach(ctx, curves)) if curves.n_points else DEFAULT_REACH
    else:
        r = reach(ctx, curves) if curves.n_points else DEFAULT_REACH
    for name in LIMITS:
        out.attrs[name] = np.array(curves.attrs[name], np.float64) if name in curves.attrs \
            else np.full(curves.n_points, r)
    return out, r
