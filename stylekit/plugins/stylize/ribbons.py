"""Ribbons (ribbons paper §3.3): one-sided strips extruded from the curves along their 2D
normal, as filled polygons.

A ``ribbon outside|inside|both width W color C opacity O`` statement of a layer extrudes
every selected point along +``normal`` (outside) or -``normal`` (inside) by its width W
(px, an expression evaluated per point like a stroke's), limited by the trimming stage's
``ribbon_outside`` / ``ribbon_inside``; two curve ends that continue each other share
their mean position and normal (:func:`stylekit.geometry.segments.mitred_pairs`).  The
strip's expressions see the curve's attributes as strokes do, u (the arc-length fraction
along the curve) among them, so colour and opacity may vary along it (one polygon per
quad then); a parameter across the strip (v) is not a style attribute yet, so there are
no gradients across.  Points where width, colour or opacity is not a number are not
drawn.  Every ribbon becomes one or more simple, valid polygons (shapely ``is_valid``):
the strip's quads are made valid one by one (a quad whose width edges cross folds into
two triangles) and joined, and a strip that closes on itself (the ribbon of a closed
curve) is cut into hole-free pieces.  Each polygon is
tagged ``ribbon-outside`` / ``ribbon-inside`` with the source curve's kind in
``data-source-kind``.
"""
from __future__ import annotations

import numpy as np

from stylekit.dsl.env import (DEFAULT_RIBBON_WIDTH, NORMAL_MESSAGE, RIBBON_MESSAGE, layer_env,
                              prop_values, ribbon_sides)
from stylekit.errors import StyleError
from stylekit.geometry.segments import mitred_pairs
from stylekit.model.curves import KINDS
from stylekit.model.drawing import Polygon
from stylekit.plugins.stylize.paint import fill_paint, lowest_bit_index

#: polygons smaller than this are dropped, px^2
MIN_AREA = 1e-6


def ribbon_polygons(ctx, curves, layer) -> list:
    """The layer's ribbons as :class:`~stylekit.model.drawing.Polygon` items (screen px), in
    the order of its ribbon statements (``both``: outside, then inside)."""
    prog = layer.program
    if curves.n_curves == 0:
        return []
    if "normal" not in curves.attrs:
        raise StyleError(NORMAL_MESSAGE.format(layer=layer.name, what="a ribbon"),
                         prog.ribbons[0][2])
    if "ribbon_outside" not in curves.attrs or "ribbon_inside" not in curves.attrs:
        raise StyleError(RIBBON_MESSAGE.format(layer=layer.name), prog.ribbons[0][2])
    env, keep = layer_env(ctx, curves, prog)
    n = curves.n_points
    cid = curves.curve_of_point()
    nature = curves.curve_attrs.get("nature", np.zeros(curves.n_curves, np.int32))
    kinds = lowest_bit_index(nature)
    closed = curves.curve_attrs.get("closed", np.zeros(curves.n_curves, bool))
    screen, normal = curves.attrs["screen"], curves.attrs["normal"].copy()
    ma, mb = mitred_pairs(curves)  # ends continuing each other share one normal
    mean = normal[ma] + normal[mb]
    mean /= np.maximum(np.linalg.norm(mean, axis=1, keepdims=True), 1e-300)
    normal[ma] = normal[mb] = mean
    # and one point: ends a fraction of a pixel apart would overlap (or gap) by that much
    screen = screen.copy()
    screen[ma] = screen[mb] = (screen[ma] + screen[mb]) / 2
    skip = _next_to(curves, np.r_[ma, mb])
    sizes = curves.sizes()
    items = []
    for side, props, _ in prog.ribbons:
        width = prop_values(env, props, "width", DEFAULT_RIBBON_WIDTH, n)
        color = np.clip(prop_values(env, props, "color", (0.0, 0.0, 0.0, 1.0), n, (4,)), 0, 1)
        opacity = np.clip(prop_values(env, props, "opacity", 1.0, n), 0, 1) * color[:, 3]
        ok = keep & np.isfinite(width) & np.all(np.isfinite(color), axis=1) & \
            np.isfinite(opacity) & np.all(np.isfinite(screen), axis=1) & \
            np.all(np.isfinite(normal), axis=1)
        for sd in ribbon_sides(side):
            limit = curves.attrs[f"ribbon_{sd}"]
            w = np.clip(np.minimum(np.where(ok, width, 0.0), limit), 0.0, 1e4)
            w[ma] = w[mb] = np.minimum(w[ma], w[mb])  # one shared edge at a mitre
            sign = 1.0 if sd == "outside" else -1.0
            edge = screen + (sign * w)[:, None] * normal
            brk = np.r_[True, (cid[1:] != cid[:-1]) | ~ok[:-1]]
            run = np.cumsum(brk) - 1
            idx = np.flatnonzero(ok)
            if len(idx) == 0:
                continue
            starts = np.r_[0, np.flatnonzero(np.diff(run[idx])) + 1]
            ends = np.r_[starts[1:], len(idx)]
            for a, b in zip(starts.tolist(), ends.tolist()):
                pts = idx[a:b]
                pts = pts[~skip[pts]]
                ci = int(cid[pts[0]])
                if bool(closed[ci]) and b - a == sizes[ci] and b - a >= 3:
                    pts = np.r_[pts, pts[0]]  # the whole loop: its closing quad too
                if len(pts) < 2 or not np.any(w[pts] > 0):
                    continue
                data = {"source-kind": KINDS[kinds[ci]]}
                kind = f"ribbon-{sd}"
                for poly, c, o in _strip(screen[pts], edge[pts], color[pts], opacity[pts]):
                    items.append(Polygon(poly, kind, fill_paint(c, o), dict(data)))
    return items


def _next_to(curves, ends) -> np.ndarray:
    """(N,) True for the points resampling inserted between each of ``ends`` and the
    nearest original point of its curve.  At a mitre the end's normal turns to the
    bisector, which the width limits between (interpolated from the end's) do not
    follow: the strip there is drawn from the original points' trimmed edges alone (the
    inserted points lie on the straight screen segment, so the outline keeps its shape).
    """
    n = curves.n_points
    skip = np.zeros(n, bool)
    inserted = curves.attrs.get("inserted")
    if inserted is None or len(ends) == 0:
        return skip
    off = curves.offsets
    cid = curves.curve_of_point()
    for e in np.asarray(ends).tolist():
        c = int(cid[e])
        step = 1 if e == off[c] else -1
        k = e + step
        while off[c] <= k < off[c + 1] and inserted[k]:
            skip[k] = True
            k += step
    return skip


def _strip(p, q, col, op) -> list:
    """Valid, hole-free polygons covering the strip between curve points p and their
    offsets q (M, 2 px each): (points, colour, opacity) triples.  One paint for the whole
    strip when colour and opacity are constant along it, else one per quad."""
    import shapely

    quads = np.stack([p[:-1], p[1:], q[1:], q[:-1]], axis=1)
    area2 = np.abs(_cross(quads[:, 1] - quads[:, 0], quads[:, 3] - quads[:, 0])) + \
        np.abs(_cross(quads[:, 2] - quads[:, 1], quads[:, 3] - quads[:, 1]))
    real = area2 > 2 * MIN_AREA
    if not real.any():
        return []
    const = np.ptp(col, axis=0).max() < 1e-6 and np.ptp(op) < 1e-6
    if const:
        return [(ring, col[0], op[0]) for ring in _rings(_union(p, q, quads, real))]
    geoms = shapely.make_valid(shapely.polygons(quads[real]))
    out = []
    for k, g in zip(np.flatnonzero(real).tolist(), geoms):
        c, o = (col[k] + col[k + 1]) / 2, (op[k] + op[k + 1]) / 2
        out.extend((ring, c, o) for ring in _rings(g))
    return out


def _union(p, q, quads, real):
    """The union of a strip's ``real`` quads, without the cost of a union of hundreds
    of them: each run of quads turning one way at all four corners (convex, not folded)
    and all the same way, between points of width 0, is the polygon through its curve
    points and back through their offsets, when that is simple: its quads' windings
    add up to the outline's, so each point lies in at most one of them and they tile
    it.  Only those few outlines and the other quads (made valid) are joined."""
    import shapely

    e = np.roll(quads, -1, axis=1) - quads  # each quad's four edges
    turn = _cross(e.reshape(-1, 2), np.roll(e, -1, axis=1).reshape(-1, 2)).reshape(-1, 4)
    way = np.where(np.all(turn >= 0, axis=1), 1, np.where(np.all(turn <= 0, axis=1), -1, 0))
    way[~real] = 0
    # runs break where the way changes, at bad quads and at points of width 0 (where
    # the outline would touch itself)
    pinch = np.all(p[1:-1] == q[1:-1], axis=1)
    brk = np.r_[True, (way[1:] != way[:-1]) | pinch]
    pieces, loose = [], []
    starts = np.flatnonzero(brk)
    ends = np.r_[starts[1:], len(way)]
    for a, b in zip(starts.tolist(), ends.tolist()):
        if way[a] == 0:
            loose.extend(k for k in range(a, b) if real[k])
            continue
        poly = shapely.Polygon(np.r_[p[a:b + 1], q[a:b + 1][::-1]])
        if poly.is_valid:
            pieces.append(poly)
        else:  # a run that folds over itself farther along: its quads, one by one
            loose.extend(range(a, b))
    if loose:
        pieces.extend(shapely.make_valid(shapely.polygons(quads[loose])))
    return pieces[0] if len(pieces) == 1 else shapely.union_all(pieces)


def _cross(a, b):
    return a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]


def _rings(geom) -> list:
    """The exterior rings (K, 2 px, not repeating the first point) of the polygonal parts
    of ``geom``, holes cut away by :func:`_hole_free`."""
    import shapely

    out = []
    for g in _polygons(geom):
        for piece in _hole_free(_folds_filled(g)):
            if piece.area <= MIN_AREA:
                continue
            piece = shapely.geometry.polygon.orient(piece)  # counter-clockwise, y up
            out.append(np.asarray(piece.exterior.coords)[:-1])
    return out


#: holes of a ribbon smaller than this are folds of the strip (where it turns tighter than
#: its width), not gaps between ribbons: filled, px^2
FOLD_AREA = 64.0


def _folds_filled(poly):
    """``poly`` without its holes smaller than :data:`FOLD_AREA`: a strip that folds over
    itself at a tight turn encloses slivers that would otherwise cut it into confetti."""
    import shapely

    keep = [r for r in poly.interiors if shapely.Polygon(r).area >= FOLD_AREA]
    if len(keep) == len(poly.interiors):
        return poly
    return shapely.Polygon(poly.exterior, keep)


def _polygons(geom) -> list:
    """The Polygon parts of any shapely geometry (lines and points dropped)."""
    if geom.is_empty:
        return []
    if geom.geom_type == "Polygon":
        return [geom]
    if hasattr(geom, "geoms"):
        out = []
        for g in geom.geoms:
            out.extend(_polygons(g))
        return out
    return []


def _hole_free(poly, depth: int = 0) -> list:
    """``poly`` cut by vertical lines through its holes into pieces without holes (an SVG
    path item here is one outline)."""
    import shapely
    from shapely.geometry import LineString
    from shapely.ops import split

    if not poly.interiors or depth > 64:
        return [poly] if not poly.interiors else [shapely.Polygon(poly.exterior)]
    hole = shapely.Polygon(poly.interiors[0])
    x = hole.representative_point().x
    _, y0, _, y1 = poly.bounds
    pieces = split(poly, LineString([(x, y0 - 1.0), (x, y1 + 1.0)]))
    out = []
    for g in _polygons(pieces):
        out.extend(_hole_free(g, depth + 1))
    return out
