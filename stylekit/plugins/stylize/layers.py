"""Stylize (stage 8a): evaluate the style's layers into drawing primitives.

``layers`` draws, for every layer of the style in order, each curve one of whose natures
the layer selects, as a polyline path tagged with the first selected kind (in
:data:`~stylekit.model.kinds.KINDS` order).  Paint is shared by the layer's ``<g>``.
"""
from __future__ import annotations

import numpy as np

from stylekit import hookimpl
from stylekit.model.curves import KINDS, kind_bit
from stylekit.dsl.env import NORMAL_MESSAGE, layer_env, point_natures
from stylekit.dsl.evaluate import evaluate
from stylekit.model.drawing import Drawing, DrawingLayer, Path, Polygon
from stylekit.errors import StyleError
from stylekit.geometry.polyline import perpendicular
from stylekit.plugins.stylize import strokegeometry
from stylekit.plugins.stylize.paint import (chain_tags, fill_paint, hex_rgb, lowest_bit_index,
                                            tag_chain)
from stylekit.plugins.stylize.regionfill import region_layers
from stylekit.plugins.stylize.ribbons import ribbon_polygons
from stylekit.plugins.stylize.strokeshape import bend_shape
from stylekit.io.strokeshapes import stroke_shape
from stylekit.dsl.load import unmade_kinds
from stylekit.registry import Algorithm, Param


def layers(ctx, curves, regions=None, sample: float = 2.0) -> Drawing:
    """One DrawingLayer per style layer; one Path per selected curve (screen px)."""
    cam = ctx.scene.camera
    drawing = Drawing(cam.width, cam.height, title=ctx.style.name)
    if ctx.style.regions is not None and regions is None:
        ctx.warn(f"warning: style '{ctx.style.name}': its regions block is not drawn: the "
                 f"style's regions stage is empty")
    for w in unmade_kinds(ctx.style, ctx.registry):  # a layer that can draw nothing
        ctx.warn(w)
    # filled regions first: the line layers are drawn over them
    drawing.layers, drawing.defs = region_layers(ctx, regions)
    dense = None
    for layer in ctx.style.layers:
        if layer.program is not None:
            if dense is None:  # expressions vary along curves: sample them densely
                dense = curves.resample(sample, ctx.scene) if curves.n_curves else curves
            drawing.layers.append(program_layer(ctx, dense, layer))
            continue
        drawing.layers.append(kind_layer(curves, layer, chain_tags(ctx, curves)))
    return drawing


def kind_layer(curves, layer, chains=None) -> DrawingLayer:
    """A layer that selects kinds: every curve with a selected kind, whole, as one path;
    on an outline chain (which crosses kinds) the runs of points of a selected kind.  A
    path is tagged with the selected kind most of its points have (the first in
    :data:`~stylekit.model.kinds.KINDS` order on a tie), and with its curve's chain
    (``chains``, :func:`~stylekit.plugins.stylize.paint.chain_tags`) in an animation."""
    bits = 0
    for k in layer.kinds:
        bits |= kind_bit(k)
    s = layer.stroke
    paint = {"fill": "none", "stroke": s.color, "stroke-width": s.width,
             "stroke-linecap": s.linecap, "stroke-linejoin": s.linejoin}
    if s.opacity < 1:
        paint["stroke-opacity"] = s.opacity
    out = DrawingLayer(layer.name, paint)
    if curves.n_curves == 0:
        return out
    closed = curves.curve_attrs.get("closed", np.zeros(curves.n_curves, bool))
    screen = curves.attrs["screen"]
    cid = curves.curve_of_point()
    nature = point_natures(curves) & bits
    tag = lowest_bit_index(nature)
    kidx, starts, ends = _runs(cid, nature != 0)
    sizes, lengths = curves.sizes(), curves.screen_lengths()
    for a, b in zip(starts.tolist(), ends.tolist()):
        idx = kidx[a:b]
        pts = screen[idx]
        ci = int(cid[idx[0]])
        whole = len(idx) == sizes[ci]  # its length with a closed curve's closing segment
        length = lengths[ci] if whole else _polyline_length(pts)
        if len(idx) < 2 or not np.all(np.isfinite(pts)) or length < layer.min_length:
            continue
        kind = np.bincount(tag[idx], minlength=len(KINDS)).argmax()
        out.items.extend(tag_chain([Path(pts, bool(closed[ci]) and whole, KINDS[int(kind)],
                                         {})], chains, ci))
    return out


def _polyline_length(pts) -> float:
    return float(np.linalg.norm(np.diff(pts, axis=0), axis=1).sum())


def program_layer(ctx, curves, layer) -> DrawingLayer:
    """A .style layer: select per point, then width / colour / opacity per point.

    ``select`` runs per point; when it reads ``length`` or ``area`` it runs a second time
    with those measured on the runs the first pass kept.  ``dash`` (px) is one value per
    stroke run (the median along it); dashes and caps are drawn on variable-width and
    variable-opacity strokes too (outline pieces, half-disc or half-square end caps)."""

    prog = layer.program
    out = DrawingLayer(layer.name, {})
    if prog.ribbons:  # below the layer's stroke, which runs along the ribbons' base
        out.items.extend(ribbon_polygons(ctx, curves, layer))
    if curves.n_curves == 0 or not prog.stroke:
        return out
    # repeat N: the stroke drawn N times, each pass with its own noise seed and `pass`
    for k in range(prog.repeat):
        out.items.extend(_stroke_items(ctx, curves, layer, k))
    return out


def _stroke_items(ctx, curves, layer, pass_index: int) -> list:
    """The primitives of one pass of a .style layer's stroke (see :func:`program_layer`)."""
    prog = layer.program
    items = []
    cid = curves.curve_of_point()
    env, keep = layer_env(ctx, curves, prog, pass_index)
    paint = _stroke_paint(ctx, layer, env, keep)
    screen, by, in_place = _offset_points(curves, layer, env)
    closed = curves.curve_attrs.get("closed", np.zeros(curves.n_curves, bool))
    kinds = lowest_bit_index(env.nature)  # per point: an outline chain's points' own
    kidx, starts, ends = _runs(cid, keep)
    if len(kidx) == 0:
        return items
    constant = _constant_runs(kidx, starts, paint)
    sizes = curves.sizes()
    inserted = curves.attrs.get("inserted")
    marks = []  # (first item, curve) of every run
    for a, b, const in zip(starts.tolist(), ends.tolist(), constant.tolist()):
        if b - a < 2:
            continue
        idx = kidx[a:b]
        ci = int(cid[idx[0]])
        marks.append((len(items), ci))
        whole = b - a == sizes[ci]
        pts = screen[idx]
        w, col, op = paint["width"][idx], paint["color"][idx], paint["opacity"][idx]
        kind = KINDS[int(np.bincount(kinds[idx]).argmax())]  # the most points' kind
        reshaped = bool(prog.geometry)
        if reshaped:  # smooth, polygonize, stretch, chord (and offset): in the layer's order
            extra = {"by": by[idx], "nrm": curves.attrs["normal"][idx]} if in_place else {}
            pts, w, col, op = _reshape(prog.geometry, pts, bool(closed[ci]) and whole,
                                       (w, col, op), extra)
        pattern, shift = _run_dashes(paint, idx)
        if paint["shape"] is not None:  # a skeletal stroke: the shape bent along each dash
            ring = bool(closed[ci]) and whole and not pattern
            run = tuple(np.concatenate([v, v[:1]]) if ring else v for v in (pts, w, col, op))
            pieces = _dash_pieces(*run, pattern, shift) if pattern else [run]
            period = float(np.nanmedian(paint["period"][idx]))
            for piece in pieces:
                items.extend(_shaped_stroke(*piece, kind, paint["shape"], period))
            continue
        if not const:
            pieces = _dash_pieces(pts, w, col, op, pattern, shift) if pattern else \
                [(pts, w, col, op)]
            for piece in pieces:
                items.extend(_variable_stroke(*piece, kind, paint["cap"]))
            continue
        if w[0] <= 0:
            continue
        if inserted is not None and not reshaped:  # constant paint: the sampled points
            # add nothing
            ins = inserted[idx]
            ins[0] = ins[-1] = False
            pts = pts[~ins]
        items.append(Path(pts, bool(closed[ci]) and whole, kind,
                          _path_paint(paint, col[0], w[0], op[0], pattern, shift)))
    chains = chain_tags(ctx, curves)
    for (first, ci), (last, _) in zip(marks, marks[1:] + [(len(items), -1)]):
        tag_chain(items[first:last], chains, ci)
    return items


def _stroke_paint(ctx, layer, env, keep) -> dict:
    """A stroke's per-point paint: ``width`` (N,) px, ``color`` (N, 4) 0..1, ``opacity``
    (N,) 0..1 (times the colour's alpha), ``dash`` (N,) px or None, ``dash_more`` (the
    pattern's further lengths, each (N,) px), ``dash_offset`` (N,) px or None, and the
    ``cap`` and ``join`` names; ``shape`` (a skeletal stroke's shape,
    :func:`~stylekit.io.strokeshapes.stroke_shape`, or None) and ``period`` (N,) px, the
    length of one copy of it (0: one along the whole stroke).  Points where a value is
    not a number are dropped from ``keep`` (in place), with a warning."""
    stroke = layer.program.stroke
    n = len(keep)

    def per_point(name, default, shape=()):
        node = stroke.get(name)
        if node is None:
            return np.broadcast_to(np.asarray(default, float), (n,) + shape)
        v = np.broadcast_to(np.asarray(evaluate(node, env), float), (n,) + shape)
        bad = ~np.all(np.isfinite(v.reshape(n, -1)), axis=1) & keep
        if bad.any():
            ctx.warn(f"warning: layer '{layer.name}': {name} is not a number at "
                     f"{int(bad.sum())} points (line {node.loc.line}); those points are "
                     f"not drawn")
            keep[bad] = False
        return v

    width = per_point("width", 1.5)
    color = per_point("color", (0.0, 0.0, 0.0, 1.0), (4,))
    opacity = per_point("opacity", 1.0)
    dash = per_point("dash", 0.0) if "dash" in stroke else None
    # a dash pattern's further lengths (dash 6px, 2px, 1px, 2px) and its offset
    more = sorted((int(k.split(".")[1]), k) for k in stroke if k.startswith("dash."))
    dash_more = [per_point(k, 0.0) for _, k in more]
    dash_offset = per_point("dashoffset", 0.0) if "dashoffset" in stroke else None
    color = np.clip(color, 0.0, 1.0)
    shape = stroke.get("shape")
    return {"shape": stroke_shape(shape.value) if shape is not None else None,
            "period": np.clip(per_point("period", 0.0), 0.0, 1e5),
            "width": np.clip(width, 0.0, 1e4), "color": color,
            "opacity": np.clip(opacity, 0.0, 1.0) * color[:, 3],
            "cap": getattr(stroke.get("cap"), "id", "round"),
            "join": getattr(stroke.get("join"), "id", "round"),
            "dash": dash, "dash_more": dash_more, "dash_offset": dash_offset}


def _offset_points(curves, layer, env) -> tuple:
    """``(screen, by, in_place)``: the points (N, 2) px, displaced by the layer's
    ``offset`` along the orientation stage's 2D normal when it comes before every
    geometry statement; the offset (N,) px (None without one); whether it is instead
    applied in its place among the geometry statements, per stroke."""
    prog = layer.program
    screen = curves.attrs["screen"]
    in_place = any(g[0] == "offset" for g in prog.geometry)  # offset after a shape statement
    if prog.offset is None:
        return screen, None, in_place
    if "normal" not in curves.attrs:
        raise StyleError(NORMAL_MESSAGE.format(layer=layer.name, what="offset"),
                         prog.offset.loc)
    n = curves.n_points
    by = np.broadcast_to(np.asarray(evaluate(prog.offset, env), float), (n,))
    by = np.where(np.isfinite(by), by, 0.0)
    if not in_place:
        screen = screen + by[:, None] * curves.attrs["normal"]
    return screen, by, in_place


def _runs(cid, keep) -> tuple:
    """Runs of consecutive kept points within one curve (each becomes a stroke):
    ``(kidx, starts, ends)``, the kept points' indices and each run's slice of them."""
    brk = np.r_[True, (cid[1:] != cid[:-1]) | ~keep[:-1]]
    run_id = np.cumsum(brk) - 1
    kidx = np.flatnonzero(keep)
    if len(kidx) == 0:
        return kidx, kidx, kidx
    starts = np.r_[0, np.flatnonzero(np.diff(run_id[kidx])) + 1]
    ends = np.r_[starts[1:], len(kidx)]
    return kidx, starts, ends


def _constant_runs(kidx, starts, paint) -> np.ndarray:
    """(R,) bool: runs whose width, colour and opacity do not vary (a stroked path)."""
    def spread(v):  # per run: max - min (all columns)
        v = v[kidx]
        d = np.maximum.reduceat(v, starts) - np.minimum.reduceat(v, starts)
        return d.reshape(len(starts), -1).max(axis=1)
    return (spread(paint["width"]) < 1e-6) & (spread(paint["color"]) < 1e-6) & \
        (spread(paint["opacity"]) < 1e-6)


def _reshape(geometry, pts, ring: bool, values: tuple, extra: dict) -> tuple:
    """``(points, *values)`` of one stroke after the layer's geometry statements, in
    order; per-point ``values`` follow the new shape by arc length.  ``extra`` holds the
    in-place offset (``by``, px) and normals (``nrm``) when an ``offset`` is among them."""
    for g in geometry:
        if g[0] == "offset":  # along the new shape's normal, on the curve's side
            pts = pts + extra["by"][:, None] * strokegeometry.side_normals(pts, extra["nrm"])
            continue
        new = strokegeometry.apply([g], pts, ring)
        values = tuple(strokegeometry.follow(pts, new, v) for v in values)
        extra = {k: strokegeometry.follow(pts, new, v) for k, v in extra.items()}
        pts = new
    return (pts, *values)


def _run_dashes(paint, idx) -> tuple:
    """``(pattern, shift)`` of one stroke run, px: a dash that varies along the stroke
    is one dash length per run, the median of its points' values (SVG dashes are one
    pattern per path)."""
    dash, offset = paint["dash"], paint["dash_offset"]
    dash_px = _run_dash(dash[idx]) if dash is not None else 0.0
    pattern = _run_pattern(dash_px, [d[idx] for d in paint["dash_more"]])
    shift = float(np.nanmedian(offset[idx])) if offset is not None else 0.0
    return pattern, shift


def _path_paint(paint, color, width, opacity, pattern, shift) -> dict:
    """SVG paint of a constant-paint stroke: ``color`` RGBA 0..1, ``width`` px,
    ``opacity`` 0..1, dash ``pattern`` and ``shift`` px."""
    out = {"fill": "none", "stroke": hex_rgb(color), "stroke-width": round(float(width), 4),
           "stroke-linecap": paint["cap"], "stroke-linejoin": paint["join"]}
    if opacity < 1:
        out["stroke-opacity"] = round(float(opacity), 4)
    if pattern:
        out["stroke-dasharray"] = " ".join(f"{v:g}" for v in pattern)
        if shift:
            out["stroke-dashoffset"] = round(shift, 4)
    return out


#: shortest dash drawn, px: a shorter positive dash is drawn this long (zero or less: solid)
MIN_DASH = 0.1


def _run_dash(values) -> float:
    """One stroke run's dash length, px: the median of its points' values (0: not dashed).
    The median rather than the first point's value, so a dash that varies along the
    stroke takes its typical value, not an end's."""
    v = values[np.isfinite(values)]
    if len(v) == 0:
        return 0.0
    d = float(np.median(v))
    return max(d, MIN_DASH) if d > 0 else 0.0


def _run_pattern(first: float, more: list) -> list:
    """A run's dash pattern, px: [] when not dashed; one length d is ``d d`` (on, off);
    several are on, off, on, off ... lengths (each the median along the run; a positive
    length under MIN_DASH is drawn MIN_DASH long, zero or less in a gap is no gap)."""
    if first <= 0:
        return []
    if not more:
        return [first, first]
    rest = [_run_dash(v) for v in more]
    pattern = [first] + rest
    return pattern + pattern if len(pattern) % 2 else pattern  # SVG repeats an odd list


def _dash_pieces(pts, w, col, op, pattern, offset: float = 0.0) -> list:
    """Cut a stroke into its dashes, as SVG's ``stroke-dasharray`` and
    ``stroke-dashoffset`` would: ``pattern`` (px) alternates on and off lengths from the
    stroke's start, shifted back by ``offset`` px.  Each piece is (points, widths, colours,
    opacities), interpolated linearly at the cuts."""
    if np.isscalar(pattern):
        pattern = [float(pattern), float(pattern)]
    seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    s = np.r_[0.0, np.cumsum(seg)]
    total = s[-1]
    period = float(sum(pattern))
    out = []
    if total <= 0 or period <= 0:
        return out
    # the on intervals of the repeated pattern that overlap [0, total]
    bounds = np.cumsum([0.0] + list(pattern))
    start = -(offset % period)
    intervals = []
    while start < total:
        for j in range(0, len(pattern), 2):
            a, b = start + bounds[j], start + bounds[j + 1]
            a, b = max(a, 0.0), min(b, total)
            if b - a > 1e-9:
                intervals.append((a, b))
        start += period
    for a, b in intervals:
        inner = np.flatnonzero((s > a) & (s < b))
        at = np.r_[a, s[inner], b]

        def lerp(v, at=at):
            if v.ndim == 1:
                return np.interp(at, s, v)
            return np.stack([np.interp(at, s, v[:, j]) for j in range(v.shape[1])], axis=1)
        out.append((lerp(pts), lerp(w), lerp(col), lerp(op)))
    return out


def _shaped_stroke(pts, w, col, op, kind, shape: tuple, period: float) -> list:
    """A skeletal stroke: ``shape`` bent along the stroke ``pts`` (n, 2) px, as wide as
    ``w`` (n,) px across (:func:`~stylekit.plugins.stylize.strokeshape.bend_shape`), one
    filled polygon per copy and subpath, painted with the colour and opacity at the
    copy's middle."""
    s = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))]
    out = []
    for q, mid in bend_shape(pts, w, shape, period):
        if len(q) < 3 or not np.all(np.isfinite(q)):
            continue
        c = np.array([np.interp(mid, s, col[:, j]) for j in range(col.shape[1])])
        out.append(Polygon(q, kind, fill_paint(c, float(np.interp(mid, s, op)))))
    return out


def _cap_points(p, n, o, r: float, cap: str) -> np.ndarray:
    """The outline of an end cap from ``p + n r`` round to ``p - n r`` past ``p + o r``
    (``o``: unit direction out of the stroke; ``r``: half the width, px); empty for butt."""
    if cap == "butt" or r <= 1e-9:
        return np.zeros((0, 2))
    if cap == "square":
        return np.array([p + (n + o) * r, p + (o - n) * r])
    th = np.linspace(0.0, np.pi, 9)[1:-1]  # the end points are the outline's own corners
    return p + r * (np.cos(th)[:, None] * n + np.sin(th)[:, None] * o)


def _variable_stroke(pts, w, col, op, kind, cap: str = "butt") -> list:
    """A variable-width stroke as filled quads between consecutive points (one polygon when
    colour and opacity are constant), so every SVG renderer draws the same thing.  Round
    and square caps are half-discs / half-squares of the end's width: part of the one
    outline polygon, or polygons of their own beside the quads."""
    d = np.diff(pts, axis=0)
    seg_n = perpendicular(d)
    # vertex normals: average of the adjacent segment normals
    vn = np.vstack([seg_n[:1], seg_n[:-1] + seg_n[1:], seg_n[-1:]])
    vn /= np.maximum(np.linalg.norm(vn, axis=1, keepdims=True), 1e-12)
    left = pts + vn * (w[:, None] / 2)
    right = pts - vn * (w[:, None] / 2)
    t0, t1 = d[0], d[-1]
    t0 = t0 / max(float(np.linalg.norm(t0)), 1e-12)
    t1 = t1 / max(float(np.linalg.norm(t1)), 1e-12)
    end_cap = _cap_points(pts[-1], vn[-1], t1, float(w[-1]) / 2, cap)
    start_cap = _cap_points(pts[0], -vn[0], -t0, float(w[0]) / 2, cap)
    same_paint = np.ptp(col, axis=0).max() < 1e-6 and np.ptp(op) < 1e-6
    if same_paint:
        poly = np.vstack([left, end_cap, right[::-1], start_cap])
        return [Polygon(poly, kind, fill_paint(col[0], op[0]))]
    out = []
    for i in range(len(pts) - 1):
        quad = np.array([left[i], left[i + 1], right[i + 1], right[i]])
        c = (col[i] + col[i + 1]) / 2
        out.append(Polygon(quad, kind, fill_paint(c, (op[i] + op[i + 1]) / 2)))
    if len(end_cap):
        out.append(Polygon(np.vstack([left[-1:], end_cap, right[-1:]]), kind,
                           fill_paint(col[-1], op[-1])))
    if len(start_cap):
        out.append(Polygon(np.vstack([right[:1], start_cap, left[:1]]), kind,
                           fill_paint(col[0], op[0])))
    return out


@hookimpl
def stylekit_register_algorithms():
    return [Algorithm("stylize", "layers", layers, (
        Param("sample", "float", 2.0, "px", 0.1, 100.0,
              "curves are resampled to this spacing before a .style layer's expressions "
              "are evaluated per point"),
    ), "Draw each style layer's selected curves: constant paint as stroked paths, varying "
       "width as filled outlines, varying colour as per-segment quads.", reads=("screen",))]
