"""Ribbons (ribbons paper §3.3): one-sided strips extruded from the curves along their 2D
normal, as filled polygons.

A ``ribbon outside|inside|both width W color C opacity O cap taper|round|butt``
statement of a layer draws one ribbon per run of selected points of a curve (a chain):
every point extruded along +``normal`` (outside) or -``normal`` (inside) by its width W
(px, an expression evaluated per point like a stroke's), limited by the trimming stage's
``ribbon_outside`` / ``ribbon_inside``.  Width, colour and opacity follow the curve's
attributes, ``u`` and ``s`` among them, which run along the whole curve (no restart where
``select`` cuts it); ``v`` runs across the ribbon, 0 at the curve and 1 at its outer
edge as its width sets it (trimming cuts a fade off, it does not squeeze it: a trimmed
edge has ``v`` < 1), for colour and opacity only: a statement whose paint reads ``v`` is
cut into up to :data:`MAX_BANDS` bands across (at least :data:`BAND_WIDTH` px wide), each
painted at its middle ``v``, and one that does not keeps a single band.

Shape, in order:

- spikes: a width edge much longer than its neighbours' (a limit the medial axis left
  high between two low ones) is cut to theirs by a grey opening of 3 points along the
  curve (:func:`_despike`);
- joins: two curve ends that continue each other share their mean position and normal
  and the smaller width (:func:`stylekit.geometry.segments.mitred_pairs`), a mitre;
- caps, at a ribbon's open ends (not at a mitre, not on a closed loop; the two ends of
  a closed curve's run that wraps past its start are joined): ``taper`` (the default,
  as the paper's figures) narrows the width linearly to 0 over the last
  min(:data:`TAPER_WIDTHS` x the widest width near that end, :data:`TAPER_SHARE` of the
  ribbon's length) px, ``round`` adds the ribbon's side of a round stroke cap (a quarter
  disc of the end's width beyond the end), ``butt`` ends square;
- the outer edge: positions and normals averaged along the curve at the scale of each
  point's width (:mod:`stylekit.plugins.stylize.ribbonedge`), so a curve that zig-zags
  finer than the ribbon is wide (a scan's border) gets one smooth edge, not a row of
  blocks; the inner edge stays on the curve;
- polygons: the strip's quads are made valid (a quad whose width edges cross folds into
  two triangles) and joined; a ribbon round a closed loop keeps its hole (one strip, one
  path of two rings drawn even-odd);
  where colour or opacity varies along the ribbon consecutive quads are grouped into
  pieces of at least :data:`GROUP_AREA` px^2 (area-weighted mean paint), and no polygon
  under :data:`MIN_AREA` px^2 is drawn (specks).

Points where width, colour or opacity is not a number are not drawn.  Every polygon is
simple and valid (shapely ``is_valid``), tagged ``ribbon-outside`` / ``ribbon-inside``
with the source curve's kind in ``data-source-kind`` (and, in an animation, its chain in
``data-chain``).
"""
from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from stylekit.dsl import ast as A
from stylekit.dsl.env import (DEFAULT_RIBBON_WIDTH, NORMAL_MESSAGE, RIBBON_MESSAGE,
                              drawn_points, layer_env, prop_values, ribbon_sides)
from stylekit.dsl.names import DEFAULT_RIBBON_CAP
from stylekit.errors import StyleError
from stylekit.geometry.coverage import covered
from stylekit.geometry.polyline import arc_lengths, segment_samples
from stylekit.geometry.segments import mitred_pairs
from stylekit.model.curves import KINDS
from stylekit.model.drawing import Polygon
from stylekit.plugins.stylize.paint import chain_tags, fill_paint, lowest_bit_index, tag_chain
from stylekit.plugins.stylize.ribbonedge import contacts, smoothed_edge
from stylekit.plugins.stylize.ribbongaps import filled_gaps

#: no ribbon polygon smaller than this is drawn, px^2
MIN_AREA = 4.0
#: where paint varies along a ribbon, consecutive quads are grouped to at least this, px^2
GROUP_AREA = 8.0
#: a ribbon piece trimming cut off shorter than this many times its width is a stub
STUB_WIDTHS = 2.0
#: px: a ribbon piece nowhere wider than this is a hairline, not drawn
HAIRLINE = 1.0
#: a quad below this area (twice it, summed over its two triangles) is degenerate, px^2
DEGENERATE = 1e-6
#: a taper is at most this many times the widest width near its end long
TAPER_WIDTHS = 2.0
#: ... and at most this share of the ribbon's length
TAPER_SHARE = 0.25
#: samples along a taper, and along a round cap's quarter circle
CAP_STEPS = 8
#: most bands across a ribbon whose paint reads v
MAX_BANDS = 8
#: narrowest band across, px
BAND_WIDTH = 2.0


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
    fr = _frame(curves)
    chains = chain_tags(ctx, curves)
    n = curves.n_points
    items = []
    widest = 0.0
    for side, props, _ in prog.ribbons:
        width = prop_values(env, props, "width", DEFAULT_RIBBON_WIDTH, n)
        paint = _Paint(env, props, n)
        cap = props["cap"].id if "cap" in props else DEFAULT_RIBBON_CAP
        ok = keep & np.isfinite(width) & paint.ok & \
            np.all(np.isfinite(fr.screen), axis=1) & np.all(np.isfinite(fr.normal), axis=1)
        runs = _runs(curves, fr, ok)
        for sd in ribbon_sides(side):
            own = np.clip(np.where(ok, width, 0.0), 0.0, 1e4)
            widest = max(widest, float(own.max(initial=0.0)))
            w = np.clip(np.minimum(own, curves.attrs[f"ribbon_{sd}"]), 0.0, 1e4)
            w = _undip(_despike(w, fr), fr)
            w[fr.ma] = w[fr.mb] = np.minimum(w[fr.ma], w[fr.mb])  # one edge at a mitre
            w = _without_stubs(w, fr, runs)
            sign = 1.0 if sd == "outside" else -1.0
            touch = contacts(fr.screen, fr.normal, w, sign, fr.cid, fr.closed,
                             curves.offsets, fr.arc)
            kept = np.clip(np.where(own > 0, w / np.maximum(own, 1e-300), 0.0), 0.0, 1.0)
            kind = f"ribbon-{sd}"
            for pts, loop, caps in runs:
                if not np.any(w[pts] > 0):
                    continue
                data = {"source-kind": KINDS[fr.kinds[fr.cid[pts[0]]]]}
                for (poly, holes), c, o in _ribbon(fr, pts, w, sign,
                                                   cap if not loop else "butt", caps, paint,
                                                   kept, loop, touch):
                    fill = fill_paint(c, o)
                    if holes:
                        fill["fill-rule"] = "evenodd"
                    items.append(tag_chain([Polygon(poly, kind, fill, dict(data),
                                                    holes=holes)], chains,
                                           int(fr.cid[pts[0]]))[0])
    if not items:
        return items
    return filled_gaps(items, widest, _along(fr.screen, curves.offsets, fr.closed,
                                             drawn_points(ctx, curves)),
                       lambda xy: covered(ctx, xy))


def _along(screen, offsets, closed, keep, step: float = 0.5) -> np.ndarray:
    """(K, 2) points every ``step`` px (at most) along the segments of the curves (px; a
    closed one's closing segment too) both of whose ends ``keep`` (N,) marks."""
    nxt = np.arange(len(screen)) + 1
    last = offsets[1:] - 1
    nxt[last] = np.where(closed, offsets[:-1], last)
    ok = np.all(np.isfinite(screen), axis=1) & np.all(np.isfinite(screen[nxt]), axis=1) & \
        keep & keep[nxt] & (nxt != np.arange(len(screen)))
    return segment_samples(screen[ok], screen[nxt[ok]], step)[0]


def _frame(curves) -> SimpleNamespace:
    """What every ribbon statement of a layer shares: screen points and normals with the
    mitred ends merged (``ma``/``mb``, each pair at their mean position and normal: ends
    a fraction of a pixel apart would overlap, or gap, by that much), the points next to
    them that the strip skips (:func:`_next_to`), each point's neighbours along its curve
    (``prev``/``next``; a closed curve wraps, an open one's ends are their own), each
    point's arc length px along its curve (``arc``) and each curve's kind and
    closedness."""
    cid = curves.curve_of_point()
    nature = curves.curve_attrs.get("nature", np.zeros(curves.n_curves, np.int32))
    closed = curves.curve_attrs.get("closed", np.zeros(curves.n_curves, bool))
    screen, normal = curves.attrs["screen"].copy(), curves.attrs["normal"].copy()
    ma, mb = mitred_pairs(curves)  # ends continuing each other share one normal
    mean = normal[ma] + normal[mb]
    mean /= np.maximum(np.linalg.norm(mean, axis=1, keepdims=True), 1e-300)
    normal[ma] = normal[mb] = mean
    screen[ma] = screen[mb] = (screen[ma] + screen[mb]) / 2
    mitred = np.zeros(curves.n_points, bool)
    mitred[ma] = mitred[mb] = True
    first, last = curves.offsets[:-1], curves.offsets[1:] - 1
    prev, nxt = np.arange(curves.n_points) - 1, np.arange(curves.n_points) + 1
    prev[first] = np.where(closed, last, first)
    nxt[last] = np.where(closed, first, last)
    return SimpleNamespace(cid=cid, kinds=lowest_bit_index(nature), closed=closed,
                           screen=screen, normal=normal, ma=ma, mb=mb, mitred=mitred,
                           skip=_next_to(curves, np.r_[ma, mb]), prev=prev, next=nxt,
                           first=first, last=last, sizes=curves.sizes(),
                           arc=arc_lengths(screen, curves.offsets))


def _despike(w, fr) -> np.ndarray:
    """(N,) widths (px) with their spikes cut: a grey opening of 3 points along each
    curve (min over a point and its neighbours, then max of that), so a width edge above
    both its neighbours' comes down to the higher of theirs and the rest is kept; it only
    lowers widths."""
    e = np.minimum(np.minimum(w[fr.prev], w), w[fr.next])
    d = np.maximum(np.maximum(e[fr.prev], e), e[fr.next])
    return np.minimum(w, d)


def _undip(w, fr) -> np.ndarray:
    """(N,) widths (px) with their narrow dips filled: a grey closing of 3 points along
    each curve (max over a point and its neighbours, then min of that), so a dip one or
    two points wide rises to the narrower width beside it; only between nonzero widths (a
    pinch to 0 cuts the ribbon on purpose, and the widths leading to it stay); it only
    raises widths.  The end of a short curve beside the strip (a silhouette stopping
    1.5 px from the outline) limited one width edge to 1.7 px between two of 6 px, a white
    slit across the strip (the man's neck)."""
    d = np.maximum(np.maximum(w[fr.prev], w), w[fr.next])
    e = np.minimum(np.minimum(d[fr.prev], d), d[fr.next])
    inner = (w > 0) & (w[fr.prev] > 0) & (w[fr.next] > 0)
    return np.where(inner, np.maximum(w, e), w)


def _without_stubs(w, fr, runs) -> np.ndarray:
    """(N,) widths (px) with the stubs trimming leaves set to 0: a piece of a ribbon
    between points of width 0 (or a pinch and the ribbon's end) shorter along its curve
    than :data:`STUB_WIDTHS` times its widest width is all cap, a stray dash beside the
    ribbon it gave way to.  A whole ribbon (no pinch) is kept whatever its length: which
    curves get one is the style's ``select``.  A piece, or a whole ribbon, nowhere wider
    than :data:`HAIRLINE` px is a hairline beside its curve (trimmed in a gap narrower
    than the ribbon), not a ribbon: set to 0 too."""
    w = w.copy()
    for pts, loop, _ in runs:
        p = pts[:-1] if loop else pts
        zero = w[p] <= 0
        if zero.all():
            continue
        if not zero.any():
            if w[p].max() < HAIRLINE:
                w[p] = 0.0
            continue
        if loop:  # start at a pinch, so no piece wraps past the run's start
            p = np.roll(p, -int(np.argmax(zero)))
            zero = w[p] <= 0
        step = np.linalg.norm(np.diff(fr.screen[p], axis=0), axis=1)
        along = np.r_[0.0, np.cumsum(step)]
        d = np.diff(np.r_[0, (~zero).astype(np.int8), 0])
        for a, b in zip(np.flatnonzero(d == 1).tolist(), np.flatnonzero(d == -1).tolist()):
            lo, hi = max(a - 1, 0), min(b, len(p) - 1)  # to the pinches either side
            widest = float(w[p[a:b]].max())
            if along[hi] - along[lo] < STUB_WIDTHS * widest or widest < HAIRLINE:
                w[p[a:b]] = 0.0
    return w


def _runs(curves, fr, ok) -> list:
    """The ribbons to draw: (point indices (M,), whether it is a whole closed loop (its
    first point repeated at the end), (capped at its start, capped at its end)) per run
    of consecutive ``ok`` points of a curve, without the points :func:`_next_to` skips.
    A closed curve's run through its last point continues into its run from its first,
    as one ribbon; an end at a mitre has no cap."""
    cid = fr.cid
    brk = np.r_[True, (cid[1:] != cid[:-1]) | ~ok[:-1]]
    run = np.cumsum(brk) - 1
    idx = np.flatnonzero(ok)
    if len(idx) == 0:
        return []
    starts = np.r_[0, np.flatnonzero(np.diff(run[idx])) + 1]
    ends = np.r_[starts[1:], len(idx)]
    pieces = [idx[a:b] for a, b in zip(starts.tolist(), ends.tolist())]
    curve = cid[[pts[0] for pts in pieces]]
    out = []
    for c in np.unique(curve).tolist():
        mine = [pieces[k] for k in np.flatnonzero(curve == c).tolist()]
        if fr.closed[c] and len(mine[0]) == fr.sizes[c]:
            if len(mine[0]) >= 3:
                pts = mine[0][~fr.skip[mine[0]]]
                out.append((np.r_[pts, pts[0]], True, (False, False)))
            continue
        if fr.closed[c] and len(mine) > 1 and mine[0][0] == fr.first[c] and \
                mine[-1][-1] == fr.last[c]:
            mine = [np.r_[mine[-1], mine[0]]] + mine[1:-1]  # on past the start
        for pts in mine:
            pts = pts[~fr.skip[pts]]
            if len(pts) >= 2:
                out.append((pts, False, (not fr.mitred[pts[0]], not fr.mitred[pts[-1]])))
    return out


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


class _Paint:
    """A ribbon statement's colour (N, 4; 0..1) and opacity (N,; 0..1, the colour's alpha
    folded in) per point, at a given ``v`` across the ribbon: evaluated once per ``v`` it
    is asked at when the expressions read ``v``, once in all otherwise."""

    def __init__(self, env, props: dict, n: int):
        self.env, self.props, self.n = env, props, n
        self.uses_v = any("v" in A.names_in(props[k]) for k in ("color", "opacity")
                          if k in props)
        self._at = {}
        col, op = self.at(0.0)
        self.ok = np.all(np.isfinite(col), axis=1) & np.isfinite(op)

    def at(self, v: float) -> tuple:
        key = round(float(v), 6) if self.uses_v else 0.0
        if key not in self._at:
            env = self.env.with_attr("v", np.full(self.n, key)) if self.uses_v else self.env
            col = np.clip(prop_values(env, self.props, "color", (0.0, 0.0, 0.0, 1.0), self.n,
                                      (4,)), 0, 1)
            op = np.clip(prop_values(env, self.props, "opacity", 1.0, self.n), 0, 1)
            self._at[key] = (col, op * col[:, 3])
        return self._at[key]


def _ribbon(fr, pts, w, sign, cap, caps, paint, kept=None, loop=False,
            touch=None) -> list:
    """(points, colour, opacity) triples of one ribbon: the run ``pts`` of curve points
    with widths ``w`` (px) on side ``sign`` (+1 outside), its ends capped by ``cap``
    where ``caps`` says, cut into bands across when its paint reads ``v``.  ``kept``
    (N,) is the share of each point's own width that trimming left (1: none cut): ``v``
    runs across the untrimmed width, so trimming cuts a fade off where it meets another
    ribbon instead of squeezing all of it into what is left (two fades meeting at a
    concave corner each faded out on the bisector, a white seam between them).  The
    outer edge is smoothed at the scale of the width (:mod:`.ribbonedge`); a band's
    edges lie on the straight line from each curve point to its outer edge point; the
    points ``touch`` (N,) marks (:func:`.ribbonedge.contacts`) keep theirs."""
    P, N, W = fr.screen[pts], fr.normal[pts], w[pts]
    t = np.arange(len(pts), dtype=float)  # position along the run, in points
    if cap in ("taper", "round") and any(caps):
        P, N, W, t = (_taper if cap == "taper" else _round)(P, N, W, t, caps)
    share = np.ones(len(t)) if kept is None else np.interp(t, np.arange(len(pts)), kept[pts])
    full = np.where(share > 0, W / np.maximum(share, 1e-300), 0.0)  # the untrimmed width
    k = _bands(P, full) if paint.uses_v else 1
    fixed = None if touch is None else \
        np.interp(t, np.arange(len(pts)), touch[pts].astype(float)) > 0
    reach = smoothed_edge(P, N, W, sign, loop, fixed) - P  # (M, 2): each point to its edge
    along = np.where(W > 0, 1.0 / np.maximum(W, 1e-300), 0.0)[:, None] * reach
    out = []
    for j in range(k):
        v0, v1 = j / k, (j + 1) / k
        inner, outer = (np.minimum(v * full, W) for v in (v0, v1)) if k > 1 else (0 * W, W)
        if not np.any(outer - inner > 1e-9):
            continue  # this band is trimmed away all along
        col, op = paint.at((v0 + v1) / 2)
        c = np.stack([np.interp(t, np.arange(len(pts)), col[pts, i]) for i in range(4)], 1)
        o = np.interp(t, np.arange(len(pts)), op[pts])
        out.extend(_strip(P + inner[:, None] * along, P + outer[:, None] * along, c, o))
    return out


def _bands(P, W) -> int:
    """How many bands across a ribbon through points P (M, 2 px) of widths W (M, px) is
    cut into: up to :data:`MAX_BANDS`, none narrower than :data:`BAND_WIDTH` px, and few
    enough that each band of it covers :data:`GROUP_AREA` px^2."""
    seg = np.linalg.norm(np.diff(P, axis=0), axis=1)
    area = float(np.sum(seg * (W[1:] + W[:-1]) / 2))
    return int(max(1, min(MAX_BANDS, np.ceil(W.max() / BAND_WIDTH), area // GROUP_AREA)))


def _arc(P) -> np.ndarray:
    """(M,) arc length along the polyline P (M, 2), px."""
    return np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(P, axis=0), axis=1))]


def _resample(P, N, W, t, at) -> tuple:
    """P, N, W, t at arc lengths ``at`` (px along P, sorted): positions, widths and
    run positions linearly, normals linearly and renormalised."""
    s = _arc(P)
    keep = np.r_[True, np.diff(s) > 1e-9]  # repeated points: one of them
    s, P, N, W, t = s[keep], P[keep], N[keep], W[keep], t[keep]
    if len(s) < 2:
        return P, N, W, t
    P2 = np.stack([np.interp(at, s, P[:, i]) for i in range(2)], 1)
    N2 = np.stack([np.interp(at, s, N[:, i]) for i in range(2)], 1)
    N2 /= np.maximum(np.linalg.norm(N2, axis=1, keepdims=True), 1e-300)
    return P2, N2, np.interp(at, s, W), np.interp(at, s, t)


def _taper(P, N, W, t, caps) -> tuple:
    """The run narrowed linearly to width 0 at each capped end over min(TAPER_WIDTHS x
    the widest width within TAPER_SHARE of the length of that end, TAPER_SHARE x the
    length) px, with CAP_STEPS samples along each taper."""
    s = _arc(P)
    total = float(s[-1])
    if total <= 0:
        return P, N, W * 0, t
    near = total * TAPER_SHARE
    lens = []
    for capped, mask in zip(caps, (s <= near, s >= total - near)):
        lens.append(min(TAPER_WIDTHS * float(W[mask].max()), near) if capped else 0.0)
    extra = [s]
    if lens[0] > 0:
        extra.append(np.linspace(0, lens[0], CAP_STEPS + 1))
    if lens[1] > 0:
        extra.append(total - np.linspace(0, lens[1], CAP_STEPS + 1))
    at = np.unique(np.clip(np.concatenate(extra), 0, total))
    P, N, W, t = _resample(P, N, W, t, at)
    f = np.ones(len(at))
    if lens[0] > 0:
        f = np.minimum(f, at / lens[0])
    if lens[1] > 0:
        f = np.minimum(f, (total - at) / lens[1])
    return P, N, W * np.clip(f, 0, 1), t


def _round(P, N, W, t, caps) -> tuple:
    """The run with the ribbon's side of a round stroke cap at each capped end: a quarter
    disc of radius the end's width, centred on the end point, beyond it (CAP_STEPS
    samples: the curve side runs on straight, the outer edge turns down to it)."""
    a = np.linspace(0, np.pi / 2, CAP_STEPS + 1)[1:]
    parts = [(P, N, W, t)]
    for end, capped in zip((0, -1), caps):
        step = P[end] - P[1 if end == 0 else -2]
        length = np.linalg.norm(step)
        if not capped or length <= 0 or W[end] <= 0:
            continue
        out = step / length
        cp = P[end] + (W[end] * np.sin(a))[:, None] * out
        cap = (cp, np.repeat(N[end][None], len(a), 0), W[end] * np.cos(a),
               np.full(len(a), t[end]))
        if end == 0:
            parts.insert(0, tuple(x[::-1] for x in cap))
        else:
            parts.append(cap)
    return tuple(np.concatenate([p[i] for p in parts]) for i in range(4))


def _strip(p, q, col, op) -> list:
    """Valid polygons (with their holes), none under MIN_AREA px^2, covering the strip between
    curve points p and their offsets q (M, 2 px each): (points, colour, opacity) triples.
    One paint for the whole strip when colour and opacity are constant along it, else
    one per group of consecutive quads of at least GROUP_AREA px^2 (the area-weighted
    mean of its quads' paint)."""
    quads = np.stack([p[:-1], p[1:], q[1:], q[:-1]], axis=1)
    area = (np.abs(_cross(quads[:, 1] - quads[:, 0], quads[:, 3] - quads[:, 0])) +
            np.abs(_cross(quads[:, 2] - quads[:, 1], quads[:, 3] - quads[:, 1]))) / 2
    real = area > DEGENERATE
    if not real.any() or area.sum() < MIN_AREA:
        return []
    if np.ptp(col, axis=0).max() < 1e-6 and np.ptp(op) < 1e-6:
        return [(ring, col[0], op[0]) for ring in _rings(_union(p, q, quads, real))]
    qc, qo = (col[:-1] + col[1:]) / 2, (op[:-1] + op[1:]) / 2
    out = []
    for a, b in _groups(area):
        wt = area[a:b] / max(area[a:b].sum(), 1e-300)
        c, o = wt @ qc[a:b], float(wt @ qo[a:b])
        geom = _union(p[a:b + 1], q[a:b + 1], quads[a:b], real[a:b])
        out.extend((ring, c, o) for ring in _rings(geom))
    return out


def _groups(area) -> list:
    """(start, end) quad ranges, consecutive, each of at least GROUP_AREA px^2 (a short
    last one joins the one before)."""
    cum = np.cumsum(area)
    out, a, base = [], 0, 0.0
    while a < len(area):
        b = int(np.searchsorted(cum, base + GROUP_AREA)) + 1
        b = min(max(b, a + 1), len(area))
        out.append((a, b))
        base, a = float(cum[b - 1]), b
    if len(out) > 1 and area[out[-1][0]:].sum() < GROUP_AREA:
        out[-2:] = [(out[-2][0], len(area))]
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
    if not pieces:
        return shapely.Polygon()
    return pieces[0] if len(pieces) == 1 else shapely.union_all(pieces)


def _cross(a, b):
    return a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]


def _rings(geom) -> list:
    """``(outline, holes)`` of the polygonal parts of ``geom`` (rings (K, 2) px, not
    repeating their first point; the outline counter-clockwise, y up, holes the other
    way): a ribbon round a closed loop is one strip with its hole (drawn even-odd), not
    pieces cut across it; one pinched where the hole touches a ring is cut into
    hole-free pieces (:func:`_hole_free`).  Holes of folds (:func:`_folds_filled`) and
    pin-pricks under MIN_AREA px^2 are filled; no part under MIN_AREA px^2
    (:func:`_merge_small`)."""
    import shapely

    out = []
    for g in _polygons(geom):
        g = _folds_filled(g)
        g = shapely.Polygon(g.exterior, [h for h in g.interiors
                                         if shapely.Polygon(h).area >= MIN_AREA])
        if not g.interiors:
            pieces = _merge_small([g])
        elif _touching(g):  # a pinched loop: written to 1/1000 px its rings could cross
            pieces = _merge_small(_hole_free(g))
        else:
            pieces = [g] if g.area >= MIN_AREA else []
        for piece in pieces:
            piece = shapely.geometry.polygon.orient(piece)  # counter-clockwise, y up
            out.append((np.asarray(piece.exterior.coords)[:-1],
                        tuple(np.asarray(h.coords)[:-1] for h in piece.interiors)))
    return out


#: px: rings of a ribbon closer than this touch (SVG coordinates are rounded to 1/1000 px)
TOUCH = 0.01


def _touching(poly) -> bool:
    """Whether a ring of ``poly`` (valid) comes within :data:`TOUCH` of another: a strip
    pinched to width 0 where its hole touches its outline."""
    import shapely

    rings = [poly.exterior, *poly.interiors]
    shapely.prepare(rings)  # a prepared ring tests distance on an index of its segments
    return any(shapely.dwithin(a, b, TOUCH) for i, a in enumerate(rings) for b in rings[i + 1:])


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


def _merge_small(pieces) -> list:
    """Hole-free polygons with those under MIN_AREA px^2 merged into the neighbour they
    share the most edge with (where the merged outline is one polygon without holes) or,
    with none to join, dropped (specks)."""
    big = [p for p in pieces if p.area >= MIN_AREA]
    for small in (p for p in pieces if p.area < MIN_AREA):
        touch = [small.boundary.intersection(b.boundary).length for b in big]
        if not touch or max(touch) <= 0:
            continue
        k = int(np.argmax(touch))
        merged = big[k].union(small)
        if merged.geom_type == "Polygon" and not merged.interiors and merged.is_valid:
            big[k] = merged
    return big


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
    """``poly`` cut by straight lines through its holes into pieces without holes (an SVG
    path item here is one outline): through the first hole, vertical or horizontal, at
    its representative point or a quarter, half or three quarters across it, whichever
    leaves the largest smallest piece (a cut grazing a tip of the outline leaves
    specks).  Holes under MIN_AREA px^2 (pin-pricks) are filled."""
    import shapely
    from shapely.ops import split

    if any(shapely.Polygon(h).area < MIN_AREA for h in poly.interiors):
        poly = shapely.Polygon(poly.exterior, [h for h in poly.interiors
                                               if shapely.Polygon(h).area >= MIN_AREA])
    if not poly.interiors or depth > 64:
        return [poly] if not poly.interiors else [shapely.Polygon(poly.exterior)]
    hole = shapely.Polygon(poly.interiors[0])
    best, best_small = None, -1.0
    for cut in _cuts(poly, hole):
        parts = _polygons(split(poly, cut))
        small = min((g.area for g in parts), default=-1.0) if len(parts) > 1 else -1.0
        if small > best_small:
            best, best_small = parts, small
        if best_small >= MIN_AREA:
            break
    out = []
    for g in best or [shapely.Polygon(poly.exterior)]:
        out.extend(_hole_free(g, depth + 1))
    return out


def _cuts(poly, hole) -> list:
    """Candidate cutting lines through ``hole`` across ``poly`` (shapely LineStrings)."""
    from shapely.geometry import LineString

    x0, y0, x1, y1 = poly.bounds
    hx0, hy0, hx1, hy1 = hole.bounds
    rep = hole.representative_point()
    out = []
    for f in (None, 0.5, 0.25, 0.75):
        x = rep.x if f is None else hx0 + f * (hx1 - hx0)
        y = rep.y if f is None else hy0 + f * (hy1 - hy0)
        out.append(LineString([(x, y0 - 1.0), (x, y1 + 1.0)]))
        out.append(LineString([(x0 - 1.0, y), (x1 + 1.0, y)]))
    return out
