"""Chaining (stage 4): join pieces into strokes, then split strokes at sharp angles.

``chain`` joins the pieces into maximal strokes with :func:`stylekit.geometry.chains.join`
(pieces sharing an end node and a kind; a path that returns to its start is a closed
stroke), free ends within ``snap`` px joined and junctions continued through by their
straightest pairs (:mod:`stylekit.plugins.chaining.continuation`), then splits strokes
where the interior angle between consecutive segments, in screen space, is below
``split_angle`` (ribbons paper section 3.1: 100 degrees; the default style: 0, never).
Every stroke gets a ``chain`` identity, kept from frame to frame of an animation where
its curve continues (:mod:`stylekit.plugins.chaining.tracking`).
"""
from __future__ import annotations

import numpy as np

from stylekit import hookimpl
from stylekit.model.curves import Curves
from stylekit.geometry.chains import join
from stylekit.geometry.polyline import interior_cosines
from stylekit.plugins.chaining.continuation import continued
from stylekit.plugins.chaining.outline import (no_outline, outline_chains, without_doubles,
                                               without_duplicates, without_inner_doubles)
from stylekit.plugins.chaining.tracking import with_chain_ids
from stylekit.registry import Algorithm, Param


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
    cos = interior_cosines(s, np.arange(n), np.maximum(prev, 0), np.maximum(nxt, 0))
    sharp = interior & (cos > np.cos(np.radians(split_angle)))  # NaN (a zero edge): never
    if "outline" in curves.curve_attrs:  # the outline is one curve, corners and all
        sharp &= ~curves.curve_attrs["outline"][curves.curve_of_point()]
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


def chain(ctx, curves: Curves, split_angle: float, outline: bool = True,
          probe: float = 1.5, gap: float = 8.0, duplicate: float = 1.5, snap: float = 2.0,
          junction_angle: float = 90.0) -> Curves:
    """Join pieces into maximal strokes (snapped across small gaps and continued through
    junctions: :mod:`stylekit.plugins.chaining.continuation`), chain the image's outline
    into closed loops (:mod:`stylekit.plugins.chaining.outline`), split the other strokes
    at sharp angles, and give each stroke its ``chain`` identity."""
    if curves.n_curves == 0:
        return with_chain_ids(ctx, curves)
    out = join(continued(curves, snap, junction_angle))
    if outline:  # the outline, and nothing drawn twice along it
        out = outline_chains(ctx, out, probe, gap, duplicate)
        if duplicate > 0:
            out = without_doubles(out, 2.0 * duplicate)
            out = without_duplicates(out, duplicate, 2.0 * duplicate)
            out = without_inner_doubles(out, duplicate, 2.0 * duplicate)
    else:
        out = no_outline(out)
    if split_angle > 0:
        out = _split_sharp(out, split_angle)
    return with_chain_ids(ctx, out)


@hookimpl
def stylekit_register_algorithms():
    return [
        Algorithm("chaining", "chain", chain, (
            Param("split_angle", "float", 100.0, "deg", 0.0, 180.0,
                  "split a stroke where its interior angle is below this (0: never; outline "
                  "chains are never split)"),
            Param("outline", "bool", True, "", doc="chain the image's outline (the boundary "
                  "of what the object covers) into closed loops across kinds and T-junctions"),
            Param("probe", "float", 1.5, "px", 0.25, 20.0,
                  "how far beside a segment the outline test looks for the background"),
            Param("gap", "float", 8.0, "px", 0.0, 50.0,
                  "the widest gap an outline chain steps over (T-junctions, visibility noise)"),
            Param("duplicate", "float", 1.5, "px", 0.0, 10.0,
                  "a curve within this of the outline for twice this length is a second line "
                  "along it and is left out, as is an outline chain within twice this of a "
                  "longer one all along, or the stretch of an outline run (or of a curve off "
                  "the outline) running beside a longer one (of its kind) within this for "
                  "twice this length (0: kept)"),
            Param("snap", "float", 2.0, "px", 0.0, 20.0,
                  "free ends of one kind this close are joined (the gaps visibility noise "
                  "leaves; 0: never)"),
            Param("junction_angle", "float", 90.0, "deg", 0.0, 180.0,
                  "at a junction of three pieces or more, two that meet at this angle or "
                  "wider continue into one stroke, straightest first (180: none)"),
        ), "Join pieces sharing a mesh vertex or position and a kind into maximal strokes; "
           "chain the outline into closed loops; split at sharp screen-space angles.",
            ("closed", "outline", "point_kind", "point_nature", "chain", "held_length",
             "chain_parent"),
            reads=("screen",)),
    ]
