"""Stylize regions (stage 8a): the planar map as filled, tagged SVG shapes.

Each ``fill`` statement of the style's regions block becomes one layer
``regions-CLASS`` (statements in order, the first at the bottom) holding one shape per
region of that class, tagged ``data-kind="region"``, ``data-region-class`` and
``data-material``.  A class without a fill of its own borrows the nearest one (a lit
band the ``lit`` fill or the nearest band's, ``specular`` the brightest lit fill,
``shadow`` and ``shaded`` each other's), so the regions always cover the model.

Outlines are fitted with cubic Beziers when the block says ``fit TOL`` (px): each
boundary arc between two junctions is fitted once and shared by both regions along it,
so neighbours stay aligned unless ``sloppy`` moves them apart.  ``elide A`` merges
regions smaller than A px^2 into their main neighbour; ``grow D`` offsets every region
by D px (negative shrinks).  Patterns: :mod:`stylekit.patterns`; for the stroke
patterns (hatch, sketchy, skeletal) the fill's ``color`` paints the strokes, not an
outline of the region.

Under each opaque layer's regions lies one ``region-underlay`` shape of the same colour
reaching a little way (1.5 px, plus three blur radii, plus the fit tolerance) under the
regions drawn above it, so antialiased edges between neighbours blend the two colours
instead of letting the paper through (hairline cracks in CairoSVG), and blurred edges
fade into the neighbour rather than into white.  ``sloppy`` drops it: its gaps are the
look.  A blur is an SVG filter whose region is the whole canvas (never cut off by a
box), or with ``feather = N`` N nested translucent offsets that every renderer draws
alike.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely

from stylekit.model.drawing import DrawingLayer, Element, Path, Shape
from stylekit.plugins.stylize.regionpaths import ring_paths
from stylekit.plugins.stylize.strokeshape import skeletal_strokes
from stylekit.model.regions import absorb, class_rank


def fill_for(cls: str, fills: tuple):
    """The fill statements that paint class ``cls`` (see the module docstring)."""
    own = [f for f in fills if f.region_class == cls]
    if own:
        return own
    base, _, band = cls.partition("-")
    if base == "lit" or cls == "specular":
        lit = [f for f in fills if f.region_class == "lit"]
        if lit:
            return lit
        bands = sorted({int(f.region_class[4:]) for f in fills
                        if f.region_class.startswith("lit-")})
        if bands:
            want = int(band) if band.isdigit() else bands[-1]
            near = min(bands, key=lambda b: (abs(b - want), -b))
            return [f for f in fills if f.region_class == f"lit-{near}"]
    swap = {"shadow": "shaded", "shaded": "shadow"}.get(cls)
    if swap:
        return [f for f in fills if f.region_class == swap]
    return []


def _lighter(hex_color: str, amount: float) -> str:
    rgb = np.array([int(hex_color[i:i + 2], 16) for i in (1, 3, 5)], float)
    rgb = rgb + (255.0 - rgb) * amount
    return "#" + "".join(f"{int(round(v)):02x}" for v in rgb)


def _paint_color(color: str) -> tuple:
    """(``#rrggbb``, opacity) of a ``#rrggbb[aa]`` colour: SVG 1.1 renderers (CairoSVG)
    do not read 8-digit colours."""
    if len(color) == 9:
        return color[:7], round(int(color[7:], 16) / 255.0, 4)
    return color, 1.0


def _per_region(ctx, fill, polys) -> tuple:
    """(R,) outline widths (px) and opacities of ``fill`` for every region: constants, or
    its expressions of the region's ``area`` and ``radius``."""
    from stylekit.dsl.ast import Node
    from stylekit.dsl.env import fill_values
    n = len(polys)
    if not any(isinstance(v, Node) for v in (fill.width, fill.opacity)):
        return np.full(n, float(fill.width)), np.full(n, float(fill.opacity))
    area = shapely.area(polys)
    mic = shapely.maximum_inscribed_circle(polys, 0.1)
    radius = shapely.length(mic)
    return fill_values(fill, ctx.style.params, area, radius)


@dataclass
class _Plan:
    """What every fill layer of a regions block draws from: the regions (Shapely
    ``polys``, their ``cls`` and ``mat``, fitted paths ``d``), which regions each fill
    paints (``members``, by fill index, in ``order``), each fill's per-region ``values``
    (widths px, opacities), whether it is ``opaque``, its ``blurs`` and ``feathers``, the
    ``inset`` underlays stay inside, and the block's ``fit`` and ``sloppy`` (px)."""

    polys: np.ndarray
    cls: np.ndarray
    mat: np.ndarray
    d: list
    members: dict
    order: list
    values: dict
    opaque: dict
    blurs: dict
    feathers: dict
    inset: object
    fit: float
    sloppy: float


def region_layers(ctx, regions) -> tuple[list, list]:
    """(DrawingLayers, defs Elements) for the regions (screen px)."""
    spec = ctx.style.regions
    if regions is None or spec is None or len(regions) == 0:
        return [], []
    settings = spec.settings
    polys, cls, mat = _drawn_regions(regions, settings)
    fit, sloppy = settings.get("fit", 0.0), settings.get("sloppy", 0.0)
    d = ring_paths(ctx, polys, fit, sloppy)
    # fill statements in order; each draws the regions whose class it paints
    members = {}
    for i in sorted(range(len(cls)), key=lambda j: class_rank(cls[j])):
        for f in fill_for(cls[i], spec.fills):
            members.setdefault(spec.fills.index(f), []).append(int(i))
    order = [fi for fi in range(len(spec.fills)) if members.get(fi)]
    # a layer that paints an opaque fill hides what lies under its regions
    values = {fi: _per_region(ctx, spec.fills[fi], polys) for fi in order}
    opaque = {fi: bool(spec.fills[fi].color) and values[fi][1].min(initial=1.0) >= 1
              and _paint_color(spec.fills[fi].color)[1] >= 1 for fi in order}
    # underlays stay `fit` px inside the model's outline, where the fitted regions over
    # them always reach, so they can stay polylines (fitting them would cost more than
    # all the regions) without peeking out past the curves
    inset = shapely.buffer(shapely.union_all(polys), -fit, quad_segs=2) \
        if fit > 0 and not sloppy and any(opaque.values()) else None
    plan = _Plan(polys, cls, mat, d, members, order, values, opaque,
                 {fi: _blur_of(spec.fills[fi]) for fi in order},
                 {fi: _feather_of(spec.fills[fi]) for fi in order}, inset, fit, sloppy)
    defs: list = []
    layers = [_fill_layer(ctx, spec.fills, fi, pos, plan, defs) for pos, fi in enumerate(order)]
    return _background(ctx, spec.fills) + layers, defs


def _background(ctx, fills) -> list:
    """The ``fill background`` layer: the whole frame in the fill's colour, under every
    region and line (what shows round the model and through its holes); [] without one.
    Only its colour and opacity are used (a pattern there would cover the picture)."""
    fill = next((f for f in fills if f.region_class == "background"), None)
    if fill is None or not fill.color:
        return []
    cam = ctx.scene.camera
    color, alpha = _paint_color(fill.color)
    paint = {"fill": color, "stroke": "none"}
    opacity = float(fill.opacity) if isinstance(fill.opacity, (int, float)) else 1.0
    if alpha * opacity < 1:
        paint["fill-opacity"] = round(alpha * opacity, 4)
    frame = f"M0,0 H{cam.width} V{cam.height} H0 Z"
    return [DrawingLayer("regions-background", {}, [
        Shape(frame, "region", paint, {"region-class": "background", "material": ""})])]


def _drawn_regions(regions, settings) -> tuple:
    """``(polys, cls, mat)`` of the regions drawn: no background, small ones absorbed by
    a neighbour (``elide``, px^2), grown or shrunk by ``grow`` px (emptied ones dropped)."""
    polys, cls, mat = regions.polygons, regions.region_class, regions.material
    fg = cls != "background"
    polys, cls, mat = polys[fg], cls[fg], mat[fg]
    if settings.get("elide", 0) > 0:
        polys, cls, mat = absorb(polys, cls, mat, shapely.area(polys) < settings["elide"])
    grow = settings.get("grow", 0.0)
    if grow:
        polys = shapely.buffer(polys, grow, join_style="mitre", mitre_limit=2.0)
        keep = ~shapely.is_empty(polys)
        polys, cls, mat = polys[keep], cls[keep], mat[keep]
    return polys, cls, mat


def _fill_layer(ctx, fills, fi: int, pos: int, plan: _Plan, defs: list) -> DrawingLayer:
    """The DrawingLayer of fill ``fi`` (``pos``-th drawn); its filters and gradients are
    appended to ``defs``."""
    fill, members = fills[fi], plan.members[fi]
    name = f"regions-{fill.region_class}" + (f"-{fi}" if any(
        g.region_class == fill.region_class for g in fills[:fi]) else "")
    paint = {}
    layer = DrawingLayer(name, paint)
    pattern = fill.pattern[0] if fill.pattern else None
    pp = fill.pattern[1] if fill.pattern else {}
    blur, feather = plan.blurs[fi], plan.feathers[fi]
    # a feathered blur is drawn as nested translucent outlines below, not filtered
    if (blur > 0 and not feather) or pattern == "turbulence":
        cam = ctx.scene.camera
        fid = f"filter-{name}"
        kind = "turbulence" if pattern == "turbulence" else "blur"
        defs.append(_filter(fid, kind, pp if kind == "turbulence" else {"radius": blur},
                            ctx.style.seed, cam.width, cam.height))
        paint["filter"] = f"url(#{fid})"
    color, alpha = _paint_color(fill.color) if fill.color else ("none", 1.0)
    if plan.opaque.get(fi) and not plan.sloppy:
        order = plan.order
        above = [i for f2 in order[pos + 1:] if plan.opaque[f2] for i in plan.members[f2]]
        # wide enough to reach past every blurred edge that fades over it
        reach = 1.5 + 3.0 * max(plan.blurs[f2] for f2 in order[pos:]) + plan.fit
        soft = max(((plan.blurs[f2], plan.feathers[f2]) for f2 in order[pos:]
                    if plan.feathers[f2]), default=None)
        layer.items.extend(_underlay_items(ctx, plan.polys, members, above, reach, plan.inset,
                                           soft, color))
    for i in members:
        layer.items.extend(_region_items(ctx, fill, fi, i, name, plan, (color, alpha), defs))
    return layer


def _region_items(ctx, fill, fi: int, i: int, name: str, plan: _Plan, paint_color: tuple,
                  defs: list) -> list:
    """The items of region ``i`` in fill ``fi``'s layer ``name``: its tagged shape, and
    its feather levels or pattern strokes; ``paint_color`` is the fill's ``(#rrggbb,
    alpha)``."""
    color, alpha = paint_color
    pattern = fill.pattern[0] if fill.pattern else None
    pp = fill.pattern[1] if fill.pattern else {}
    # patterns drawn with strokes take the fill's `color` for their strokes, so the
    # region itself is not outlined
    stroked = pattern not in ("hatch", "sketchy", "skeletal")
    shape_paint = {"fill": color, "fill-rule": "evenodd", "stroke": "none"}
    width, opacity = float(plan.values[fi][0][i]), float(plan.values[fi][1][i])
    if fill.stroke and stroked:
        shape_paint["stroke"] = fill.stroke
        shape_paint["stroke-width"] = round(width, 4)
        shape_paint["stroke-linejoin"] = "round"
    if alpha < 1:
        shape_paint["fill-opacity"] = alpha
    if opacity < 1:
        shape_paint["opacity"] = round(opacity, 4)
    poly = plan.polys[i]
    if pattern in ("gradient", "radial") and fill.color:
        gid = f"grad-{name}-{i}"
        defs.append(_gradient(gid, pattern, pp, color, poly))
        shape_paint["fill"] = f"url(#{gid})"
    data = {"region-class": str(plan.cls[i]), "material": str(plan.mat[i])}
    feather = plan.feathers[fi]
    if feather:
        # the region keeps its tagged outline; the feather levels carry the paint
        return [Shape(plan.d[i], "region", {"fill": "none", "stroke": "none"}, data),
                *_feather(ctx, poly, plan.blurs[fi], feather, shape_paint)]
    items = [Shape(plan.d[i], "region", shape_paint, data)]
    if pattern in ("hatch", "sketchy"):
        items.extend(_hatch(ctx, poly, pattern, pp, fill, i))
    elif pattern == "skeletal":
        items.extend(skeletal_strokes(poly, pp, fill.stroke or "#000000"))
    return items


def _feather(ctx, poly, sigma: float, levels: int, paint: dict,
             kind: str = "region-feather") -> list:
    """A Gaussian blur of ``poly``'s edge (standard deviation ``sigma`` px) drawn without
    a filter: ``levels`` nested offsets of the region, outermost first, each painting
    1/levels of the coverage.  Level k (1-based) sits where a blurred straight edge
    reaches coverage (k - 1/2)/levels and has opacity 1/(levels - k + 1), so after it the
    stack covers k/levels; the innermost is opaque.  Every SVG renderer draws it alike."""
    from scipy.special import ndtri
    k = np.arange(1, levels + 1)
    offsets = -sigma * ndtri((k - 0.5) / levels)  # px outwards, decreasing
    out = []
    for kk, t in zip(k, offsets):
        g = shapely.buffer(poly, float(t), quad_segs=4)
        if g.is_empty or g.area < 1e-3:
            continue
        p = dict(paint)
        a = 1.0 / (levels - kk + 1)
        if a < 1:
            p["fill-opacity"] = round(a * float(paint.get("fill-opacity", 1.0)), 4)
        out.append(Shape(ring_paths(ctx, [g], 0.0, 0.0)[0], kind, p))
    return out


def _feather_of(fill) -> int:
    """How many feather levels draw a fill's blur (0: an SVG filter, or no blur)."""
    if not fill.pattern or fill.pattern[0] != "blur" or _blur_of(fill) <= 0:
        return 0
    return int(fill.pattern[1].get("feather", 0))


def _blur_of(fill) -> float:
    """Gaussian blur standard deviation (px) a fill's pattern asks for, 0 for none."""
    if not fill.pattern:
        return 0.0
    name, p = fill.pattern
    return float({"blur": p.get("radius", 0.0), "sketchy": p.get("blur", 0.0)}.get(name, 0.0))


def _underlay_items(ctx, polys, members, above, width, inset, soft, color) -> list:
    """The ``region-underlay`` Shapes of one layer (see :func:`_underlay`): clipped to
    ``inset`` (a Polygon, or None), feathered like the layers over it when ``soft`` is
    (blur px, feather levels), painted ``color``."""
    under = _underlay(polys, members, above, width)
    if under is not None and inset is not None:
        under = shapely.intersection(under, inset)
        under = None if under.is_empty or under.area < 1e-3 else under
    if under is None:
        return []
    paint = {"fill": color, "fill-rule": "evenodd", "stroke": "none"}
    if soft:
        # feathered like the regions over it, so the model's outline fades evenly
        return _feather(ctx, under, soft[0], soft[1], paint, "region-underlay")
    return [Shape(ring_paths(ctx, [under], 0.0, 0.0)[0], "region-underlay", paint)]


def _underlay(polys: np.ndarray, members: list, above: list, width: float):
    """The members' regions (px) grown by ``width`` px into the regions drawn above
    them, as one shape: painted in the members' colour under them, so antialiased or
    blurred edges between neighbours blend the two colours instead of letting the paper
    through (a hairline crack, or a light halo around a blurred region).  One shape
    that contains the members themselves, so it has no seams of its own.  None when
    nothing opaque is drawn above."""
    above = sorted(set(above) - set(members))
    if not above:
        return None
    own = shapely.union_all(polys[members])
    reach = shapely.intersection(shapely.buffer(own, width, quad_segs=4),
                                 shapely.union_all(polys[above]))
    under = shapely.make_valid(shapely.union_all([own, reach]))
    parts = [g for g in shapely.get_parts(under) if shapely.get_type_id(g) == 3 and g.area > 1e-3]
    if not parts:
        return None
    return shapely.union_all(parts) if len(parts) > 1 else parts[0]


def _filter(fid: str, kind: str, p: dict, seed: int, width: int, height: int) -> Element:
    # the filter region is the whole canvas (px), not the layer's box plus a margin:
    # a blur wider than the margin would be cut off in straight lines
    box = {"id": fid, "filterUnits": "userSpaceOnUse", "x": 0, "y": 0,
           "width": int(width), "height": int(height)}
    if kind == "blur":
        return Element("filter", box, [Element("feGaussianBlur",
                                               {"stdDeviation": float(p["radius"])})])
    return Element("filter", box, [
        Element("feTurbulence", {"type": "fractalNoise", "baseFrequency": float(p["frequency"]),
                                 "numOctaves": 2, "seed": int(seed) % 100000,
                                 "result": "noise"}),
        Element("feDisplacementMap", {"in": "SourceGraphic", "in2": "noise",
                                      "scale": float(p["scale"]) * 2.0,
                                      "xChannelSelector": "R", "yChannelSelector": "G"}),
    ])


def _gradient(gid: str, kind: str, p: dict, color: str, poly) -> Element:
    light = _lighter(color[:7], float(p["amount"]))
    if kind == "radial":
        x0, y0, x1, y1 = poly.bounds
        c = shapely.get_coordinates(shapely.maximum_inscribed_circle(poly, 0.1))[0]
        fx = (c[0] - x0) / max(x1 - x0, 1e-9)
        fy = (c[1] - y0) / max(y1 - y0, 1e-9)
        attrs = {"id": gid, "cx": round(fx, 4), "cy": round(fy, 4), "r": 0.75}
        stops = [(0, light), (1, color[:7])]
        tag = "radialGradient"
    else:
        a = np.radians(p["angle"])
        dx, dy = np.cos(a) / 2.0, -np.sin(a) / 2.0  # y down on screen: 90 deg is upwards
        attrs = {"id": gid, "x1": round(0.5 - dx, 4), "y1": round(0.5 - dy, 4),
                 "x2": round(0.5 + dx, 4), "y2": round(0.5 + dy, 4)}
        stops = [(0, color[:7]), (1, light)]
        tag = "linearGradient"
    return Element(tag, attrs, [Element("stop", {"offset": o, "stop-color": c})
                                for o, c in stops])


def _hatch(ctx, poly, kind: str, p: dict, fill, index: int) -> list:
    """Hatch strokes clipped by ``poly`` (px): straight for ``hatch``, jittered and
    turned for ``sketchy`` (seeded by the style seed and the region's position)."""
    a = np.radians(p["angle"])
    d = np.array([np.cos(a), -np.sin(a)])  # along the strokes
    n = np.array([-d[1], d[0]])  # across
    pts = shapely.get_coordinates(poly.exterior)
    across, along = pts @ n, pts @ d
    offs = np.arange(np.floor(across.min() / p["spacing"]) * p["spacing"], across.max(),
                     p["spacing"])
    if len(offs) == 0:
        return []
    lo, hi = along.min() - p["spacing"], along.max() + p["spacing"]
    a0 = offs[:, None] * n + lo * d
    a1 = offs[:, None] * n + hi * d
    if kind == "sketchy":
        # identity from the region's position, not its index: stable when others change
        key = tuple(np.round(poly.representative_point().coords[0], 1).tolist())
        rng = ctx.rng("sketchy", fill.region_class, key)
        turn = np.radians(rng.uniform(-p["wobble"], p["wobble"], len(offs)))
        mid = (a0 + a1) / 2.0
        half = (hi - lo) / 2.0
        dirs = np.stack([np.cos(a + turn), -np.sin(a + turn)], axis=1)
        shift = rng.normal(0.0, p["jitter"], (len(offs), 2))
        a0 = mid - half * dirs + shift
        a1 = mid + half * dirs + rng.normal(0.0, p["jitter"], (len(offs), 2))
    lines = shapely.intersection(shapely.linestrings(np.stack([a0, a1], axis=1)), poly)
    paint = {"fill": "none", "stroke": fill.stroke or "#000000",
             "stroke-width": p["width"], "stroke-linecap": "round"}
    out = []
    for part in shapely.get_parts(lines[~shapely.is_empty(lines)]):
        if shapely.get_type_id(part) == 1 and part.length > 0.5:
            out.append(Path(np.asarray(part.coords), False, "hatch", dict(paint)))
    return out
