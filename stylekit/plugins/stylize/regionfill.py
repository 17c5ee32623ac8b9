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
by D px (negative shrinks).  Patterns: :mod:`stylekit.patterns`.
"""
from __future__ import annotations

import numpy as np
import shapely

from stylekit.drawing import DrawingLayer, Element, Path, Shape
from stylekit.plugins.stylize.regionpaths import ring_paths
from stylekit.plugins.stylize.strokeshape import skeletal_strokes
from stylekit.regions import absorb, class_rank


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


def region_layers(ctx, regions) -> tuple[list, list]:
    """(DrawingLayers, defs Elements) for the regions (screen px)."""
    spec = ctx.style.regions
    if regions is None or spec is None or len(regions) == 0:
        return [], []
    polys, cls, mat = regions.polygons, regions.region_class, regions.material
    fg = cls != "background"
    polys, cls, mat = polys[fg], cls[fg], mat[fg]
    settings = spec.settings
    if settings.get("elide", 0) > 0:
        polys, cls, mat = absorb(polys, cls, mat, shapely.area(polys) < settings["elide"])
    grow = settings.get("grow", 0.0)
    if grow:
        polys = shapely.buffer(polys, grow, join_style="mitre", mitre_limit=2.0)
    d = ring_paths(ctx, polys, settings.get("fit", 0.0), settings.get("sloppy", 0.0))
    layers, defs = [], []
    # fill statements in order; each draws the regions whose class it paints
    plan = {}
    for i in sorted(range(len(cls)), key=lambda j: class_rank(cls[j])):
        for f in fill_for(cls[i], spec.fills):
            plan.setdefault(spec.fills.index(f), []).append(int(i))
    for fi, fill in enumerate(spec.fills):
        members = plan.get(fi, [])
        if not members:
            continue
        name = f"regions-{fill.region_class}" + (f"-{fi}" if any(
            g.region_class == fill.region_class for g in spec.fills[:fi]) else "")
        paint = {}
        layer = DrawingLayer(name, paint)
        pattern = fill.pattern[0] if fill.pattern else None
        pp = fill.pattern[1] if fill.pattern else {}
        if pattern in ("blur", "turbulence"):
            fid = f"filter-{name}"
            defs.append(_filter(fid, pattern, pp, ctx.style.seed))
            paint["filter"] = f"url(#{fid})"
        for i in members:
            shape_paint = {"fill": fill.color or "none", "fill-rule": "evenodd",
                           "stroke": fill.stroke or "none"}
            if fill.stroke:
                shape_paint["stroke-width"] = fill.width
                shape_paint["stroke-linejoin"] = "round"
            if fill.opacity < 1:
                shape_paint["opacity"] = round(fill.opacity, 4)
            if pattern in ("gradient", "radial") and fill.color:
                gid = f"grad-{name}-{i}"
                defs.append(_gradient(gid, pattern, pp, fill.color, polys[i]))
                shape_paint["fill"] = f"url(#{gid})"
            data = {"region-class": str(cls[i]), "material": str(mat[i])}
            layer.items.append(Shape(d[i], "region", shape_paint, data))
            if pattern in ("hatch", "sketchy"):
                layer.items.extend(_hatch(ctx, polys[i], pattern, pp, fill, i))
            elif pattern == "skeletal":
                layer.items.extend(skeletal_strokes(polys[i], pp, fill.stroke or "#000000"))
        if pattern == "sketchy" and pp["blur"] > 0:
            fid = f"filter-{name}"
            defs.append(_filter(fid, "blur", {"radius": pp["blur"]}, ctx.style.seed))
            paint["filter"] = f"url(#{fid})"
        layers.append(layer)
    return layers, defs


def _filter(fid: str, kind: str, p: dict, seed: int) -> Element:
    box = {"id": fid, "x": "-10%", "y": "-10%", "width": "120%", "height": "120%"}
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
