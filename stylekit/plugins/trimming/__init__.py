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

Obstacles (``obstacles``, a parameter of each algorithm): a width edge is cut by the
curves some layer of the style gives a ribbon (``ribboned``, the default: trimming cuts
only where a ribbon would overlap another ribbon; a 1 px crease crossing a silhouette's
ribbon is drawn over it, not cut into it), by the curves some layer draws at all
(``drawn``: a stroke or a ribbon selects them, :func:`stylekit.dsl.env.drawn_points`),
or by every curve the contour stage found (``all``: the behaviour before issue 21, where
a crease no layer draws cut a silhouette's ribbon on knot2 from 15,425 to 3,636 px^2).
Otherwise than with ``all`` the algorithm runs on the runs of such points alone, each
run a curve (a curve's other stretch is not there, so the run ends where its ribbon or
stroke ends); the other points keep the limits they had.  The curves trimmed are the
same either way: a ribbon's points are ribboned.  A style without line layers (the
trimming used by another stylizer) takes every curve as an obstacle, and one without
ribbons every drawn curve.
"""
from __future__ import annotations

import numpy as np

from stylekit.model.curves import Curves
from stylekit.registry import Param

#: reach (px) when the style draws no ribbons (trimming used by another stylizer)
DEFAULT_REACH = 16.0
#: the two sides: attribute name and sign along ``normal``
SIDES = (("ribbon_outside", 1.0), ("ribbon_inside", -1.0))
LIMITS = tuple(name for name, _ in SIDES)
#: the curves a width edge can be cut by (see the module docstring)
OBSTACLES = ("ribboned", "drawn", "all")
#: the ``obstacles`` parameter every trimming algorithm declares
OBSTACLES_PARAM = Param(
    "obstacles", "choice", "ribboned", "",
    doc="the curves that cut width edges: ribboned (those some layer gives a ribbon: "
        "ribbons are trimmed only against ribbons), drawn (those some layer strokes or "
        "gives a ribbon) or all (every curve found, drawn or not: the behaviour before "
        "issue 21)", choices=OBSTACLES)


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


def drawn_runs(curves: Curves, drawn: np.ndarray) -> tuple[Curves | None, np.ndarray]:
    """The runs of at least two consecutive ``drawn`` (N,) points within a curve, each a
    curve (closed only when it is a whole closed curve) with every attribute (None if
    there are none), and (M,) each of their points' index in ``curves``."""
    cid = curves.curve_of_point()
    brk = np.r_[True, (cid[1:] != cid[:-1]) | ~drawn[:-1]] if curves.n_points else \
        np.zeros(0, bool)
    run = np.cumsum(brk) - 1
    idx = np.flatnonzero(drawn)
    size = np.bincount(run[idx], minlength=int(run[-1]) + 1 if len(run) else 0)
    idx = idx[size[run[idx]] >= 2]
    if len(idx) == 0:
        return None, idx
    starts = np.r_[0, np.flatnonzero(np.diff(run[idx])) + 1]
    sizes = np.diff(np.r_[starts, len(idx)])
    owner = cid[idx[starts]]
    sub = curves.gather(idx, sizes, owner)
    closed = curves.curve_attrs.get("closed", np.zeros(curves.n_curves, bool))
    sub.curve_attrs["closed"] = closed[owner] & (sizes == curves.sizes()[owner])
    return sub, idx


def on_obstacles(ctx, curves: Curves, obstacles: str, trim) -> Curves:
    """``trim(curves) -> Curves`` (a trimming algorithm's body) with ``obstacles``
    (:data:`OBSTACLES`): ``all`` runs it on every curve; ``ribboned`` on the
    :func:`drawn_runs` of the points some layer gives a ribbon (``drawn``: the points some
    layer draws), the limits (px) written back to those points, the others keeping the
    ones they had (or the reach).  A style with no line layers (trimming for another
    stylizer) draws nothing we can see: every curve counts then; one with no ribbons
    takes its drawn curves."""
    if obstacles not in OBSTACLES:
        raise ValueError(f"obstacles must be one of {OBSTACLES}, got {obstacles!r}")
    from stylekit.dsl.env import drawn_points, line_layers, requested_widths
    if obstacles == "all" or curves.n_points == 0 or not line_layers(ctx.style):
        return trim(curves)
    drawn = None
    if obstacles == "ribboned":
        wide = requested_widths(ctx, curves)
        drawn = (wide[0] > 0) | (wide[1] > 0)
        drawn = drawn if drawn.any() else None  # no ribbons: the drawn curves count
    if drawn is None:
        drawn = drawn_points(ctx, curves)
    if drawn.all():
        return trim(curves)
    out, _ = with_limits(ctx, curves)
    sub, idx = drawn_runs(curves, drawn)
    if sub is None:
        return out
    done = trim(sub)
    for name in LIMITS:
        out.attrs[name][idx] = done.attrs[name]
    return out
