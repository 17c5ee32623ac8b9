"""Pen-plotter output (``--plotter``): the drawing as strokes only, ordered for a pen.

A plotter draws lines with a pen; it cannot fill.  :func:`plotter_svg` turns a
:class:`~stylekit.model.drawing.Drawing` into an SVG a plotter driver (vpype, AxiDraw, Inkscape)
plots well:

* **Occlusion first.**  An opaque fill hides what lies under it in drawing order (as
  the SVG renderer paints over it), so fills under it, and lines under it of another
  colour, are clipped away rather than plotted through it.  A line under a fill of its
  own colour is kept whole: the ink is the same, and cutting it would only add pen lifts.
* **Fills become hatching.**  Each visible filled area is hatched with parallel lines
  (shapely clips them to the area) in the fill's colour.  The spacing follows the
  fill's darkness ``k`` (1 - luminance, times its opacity): ``hatch_spacing * (4 - 3 k)``
  px, so a black fill is hatched every ``hatch_spacing`` px and a near-white one four
  times as sparsely (with one black pen in every holder, density alone carries the
  tone); below 5 % darkness (paper white) a fill is left unhatched.  Offsets are
  multiples of the spacing from the canvas origin, so neighbouring areas of one tone
  continue each other's lines.  Region fills (``data-kind`` ``region...``) are hatched
  only (the style's ink draws their edges).  Other filled outlines -- variable-width
  strokes, ribbons, skeletal strokes -- become the **outline** of their union per pen
  and kind, holes smaller than the pen closed (the pen cannot vary its width, and the
  drawing keeps no centre line for them), hatched too where wider than four spacings.
  Dashed strokes are cut into their dashes.
* **One layer per pen.**  A pen is a colour and a width (stroke-width rounded to 0.01 px;
  outlines and hatching use ``pen_width``).  Each pen is ``<g id="layer-pen-N">`` (an
  Inkscape layer), every path keeps ``data-kind`` (hatching is ``data-kind="hatch"``
  with the region's ``data-region-class``).
* **vpype does the path work**: overlapping duplicates are removed first (a stretch an
  earlier path of the pen drew, to 0.01 px, is cut out by shapely: two identical paths
  become one; paths that merely cross stay whole), then per pen
  and tag :meth:`vpype.LineCollection.merge` joins paths whose ends meet (within
  ``merge_tolerance`` px, flipping as needed), the lines are simplified as vpype's
  ``linesimplify`` does (shapely, ``simplify_tolerance`` px), and ordered greedily by
  nearest end with :class:`vpype.LineIndex` (vpype's ``linesort``, reversing lines where
  that shortens the travel) across all the pen's lines, keeping each line's tag.  The
  library calls are used rather than ``vpype_cli.execute`` because a pipeline string
  returns bare geometry: the ``data-kind`` of each path would be lost.

Pen-up distance (:class:`PlotterStats`) is vpype's :meth:`~vpype.LineCollection.pen_up_length`
summed over pens (travel between pens, a pen change, is not counted), in px (SVG user
units, 1/96 inch; ``px * 25.4 / 96`` is mm), before (each pen's strokes in drawing
order) and after.  The output is deterministic: the same drawing gives the same bytes.

vpype is an optional extra: ``pip install 'stylekit[plotter]'``.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely
import shapely.ops

from stylekit.model.drawing import Path, Polygon, Shape
from stylekit.errors import BackendUnavailable

#: Coordinates are snapped to this grid (px) when outlines are united.
GRID = 1e-3
#: Lines closer than this are the same line, px.
NEAR = 0.01
#: A stretch two paths share is a duplicate from this length on, px (shorter ones are
#: crossings).
MIN_OVERLAP = 0.5
#: Fills lighter than this darkness (0 white .. 1 black) are left unhatched.
MIN_DARKNESS = 0.05


@dataclass(frozen=True)
class PlotterStats:
    """What :func:`plotter_svg` did: path counts and pen-up travel, px.

    :param paths_before: stroke paths before optimisation (lines, outlines and hatch
        lines as the drawing gives them).  :param paths_after: paths written.
    :param pen_up_before: pen-up travel in drawing order, px.  :param pen_up_after: after
        merging and sorting, px.  :param pens: layers (colour, width) written.
    """

    paths_before: int
    paths_after: int
    pen_up_before: float
    pen_up_after: float
    pens: int

    def line(self) -> str:
        """The one-line report the CLI prints, e.g. ``plotter: 412 paths -> 87, pen-up
        10234 px -> 1520 px (2 pens)``."""
        pens = f"{self.pens} pen" + ("" if self.pens == 1 else "s")
        return (f"plotter: {self.paths_before} paths -> {self.paths_after}, pen-up "
                f"{self.pen_up_before:.0f} px -> {self.pen_up_after:.0f} px ({pens})")


def available() -> None:
    """Check that vpype can be imported, before any render.

    :raises BackendUnavailable: vpype is not installed.
    """
    _vpype()


def _vpype():
    try:
        import vpype
    except ImportError:
        raise BackendUnavailable("--plotter needs vpype: pip install 'stylekit[plotter]'") \
            from None
    return vpype


def plotter_svg(drawing, *, pen_width: float = 1.0, hatch_spacing: float = 2.0,
                hatch_angle: float = 45.0, merge_tolerance: float = 0.1,
                simplify_tolerance: float = 0.05, min_length: float = 0.5) -> tuple:
    """The drawing as a pen-plotter SVG (see the module docstring) and its statistics.

    :param drawing: a :class:`~stylekit.model.drawing.Drawing` (``RenderResult.frame.drawing``).
    :param pen_width: width of the pen drawing hatching and outlines, px.
    :param hatch_spacing: distance between hatch lines of a black fill, px (lighter fills:
        up to four times this).
    :param hatch_angle: direction of the hatch lines, degrees counter-clockwise from the
        x axis (on screen, 45 rises to the right).
    :param merge_tolerance: paths whose ends lie this close are joined, px.
    :param simplify_tolerance: simplified points stay this close to the path, px.
    :param min_length: paths shorter than this after merging are left out, px (the
        corner a hatch line clips, a sliver of a line: a pen-down for a dot).
    :returns: ``(svg_text, PlotterStats)``.
    :raises BackendUnavailable: vpype is not installed.
    """
    vp = _vpype()
    defs = {el.attrs.get("id"): el for el in drawing.defs}
    entries = _entries(drawing, defs, pen_width, hatch_spacing, np.radians(hatch_angle))
    # pen -> ({tag: [LineString or, for an outline, the filled area]}, lines in order)
    pens = {}
    for pen, tag, lines, area in entries:
        tags, order = pens.setdefault(pen, ({}, []))
        tags.setdefault(tag, []).extend(lines if area is None else [area])
        order.extend(lines)
    before = after = 0.0
    n_before = n_after = 0
    layers = []
    start = 0j  # the plotter's home: the top-left corner
    for pen, (tags, order) in pens.items():
        n_before += len(order)
        before += vp.LineCollection(order).pen_up_length()[0]
        lines, line_tags = _merged(vp, tags, merge_tolerance, simplify_tolerance, pen_width,
                                   min_length)
        lines, line_tags = _sorted(vp, lines, line_tags, start)
        if lines:
            start = lines[-1][-1]
        n_after += len(lines)
        after += vp.LineCollection(lines).pen_up_length()[0]
        layers.append((pen, lines, line_tags))
    stats = PlotterStats(n_before, n_after, float(before), float(after), len(layers))
    return _svg(drawing, layers), stats


def _entries(drawing, defs, pen_width, spacing, angle) -> list:
    """``(pen, tag, [LineString], area)`` for every item, in drawing order, after
    occlusion.  pen: ``(colour, width px)``; tag: ``(data-kind, region class or "",
    outline)``; area: the visible filled area an outline goes round, else None."""
    items = []
    for layer in drawing.layers:
        for item in layer.items:
            paint = {**layer.paint, **item.paint}
            area = _area(item)
            fill = _fill_colour(paint, defs, item) if area is not None else None
            if fill is not None:
                alpha = fill[1] * float(paint.get("fill-opacity", 1.0)) \
                    * float(paint.get("opacity", 1.0))
                fill = (fill[0], alpha)
            items.append((item, paint, area, fill))
    # what lies over an item: the opaque fills after it in drawing order that overlap it
    # (an STRtree finds them), so a region is clipped by the few that cover part of it
    opaque = [i for i, (_, _, area, fill) in enumerate(items)
              if fill is not None and fill[1] >= 0.999]
    tree = shapely.STRtree([items[i][2] for i in opaque])
    out = []
    for i, (item, paint, area, fill) in enumerate(items):
        stroke = _colour(paint.get("stroke", "none"), defs)
        lines = _outline(item, area) if stroke is not None else None
        shown = area if fill is not None else None
        probe = shown if lines is None else lines if shown is None else area
        if probe is not None and opaque:
            near = tree.query(probe, predicate="intersects")
            near = near[np.array([opaque[j] > i for j in near], bool)] if len(near) else near
            # neighbours of a planar map only touch: nothing of this item is under them
            above = sorted(opaque[j] for j in
                           near[~shapely.touches(probe, tree.geometries[near])])
            # a fill of the pen's own colour over it hides nothing the plot would show
            # differently: cutting the line there would only add pen lifts
            if lines is not None:
                lines = _uncovered(lines, [items[j][2] for j in above
                                           if items[j][3][0] != stroke])
            if shown is not None:
                shown = _uncovered(shown, [items[j][2] for j in above])
        if lines is not None and not lines.is_empty:
            width = round(float(paint.get("stroke-width", 1.0)), 2)
            if width > 0:
                dash = paint.get("stroke-dasharray")
                out.append(((stroke, width), (item.kind, "", False),
                            _dashed(lines, dash, float(paint.get("stroke-dashoffset", 0)))
                            if dash else _lines(lines), None))
        shown = None if shown is None else _polygonal(shown)
        if shown is not None:
            rgb, alpha = fill
            cls = str(item.data.get("region-class", ""))
            if not item.kind.startswith("region"):
                # a filled outline: its outline, and hatching where wide
                out.append(((rgb, pen_width), (item.kind, "", True),
                            _lines(shapely.boundary(shown)), shown))
                shown = _polygonal(shapely.buffer(shapely.buffer(shown, -2 * spacing),
                                                  2 * spacing))
            darkness = (1.0 - _luminance(rgb)) * alpha
            if darkness >= MIN_DARKNESS and shown is not None:
                out.append(((rgb, pen_width), ("hatch", cls, False),
                            _hatch(shown, spacing * (4.0 - 3.0 * darkness), angle), None))
    return [e for e in out if e[2]]


def _uncovered(geom, covers: list):
    """``geom`` less the union of ``covers`` (areas, px)."""
    return shapely.difference(geom, shapely.union_all(covers)) if covers else geom


def _polygonal(geom):
    """The polygons of a geometry (clipping can leave slivers as lines or points), or
    None when there are none."""
    parts = []
    for p in shapely.get_parts(geom):
        if p.geom_type in ("MultiPolygon", "GeometryCollection"):
            p = _polygonal(p)
            parts.extend([] if p is None else shapely.get_parts(p))
        elif p.geom_type == "Polygon" and p.area > 0:
            parts.append(p)
    if not parts:
        return None
    return parts[0] if len(parts) == 1 else shapely.MultiPolygon(parts)


def _area(item):
    """The filled area of an item (a shapely geometry, px), or None."""
    if isinstance(item, Shape):
        return _shape_area(item.d)
    if isinstance(item, Polygon) or (isinstance(item, Path) and item.closed):
        pts = np.asarray(item.points, float)
        if len(pts) < 3:
            return None
        holes = [np.asarray(h, float) for h in getattr(item, "holes", ())]
        return shapely.make_valid(shapely.Polygon(pts, holes or None))
    return None


def _outline(item, area):
    """The stroked geometry of an item (LineString / MultiLineString, px), or None;
    ``area`` is the item's :func:`_area`."""
    if isinstance(item, Shape) or getattr(item, "holes", ()):
        return None if area is None else shapely.boundary(area)
    pts = np.asarray(item.points, float)
    if len(pts) < 2:
        return None
    if item.closed or isinstance(item, Polygon):
        pts = np.vstack([pts, pts[:1]])
    return shapely.LineString(pts)


def _shape_area(d: str):
    """Path data (``M L C Z``, rings even-odd) as a shapely geometry, Béziers flattened
    to about 0.5 px segments (svgelements parses the data)."""
    import svgelements
    rings = []
    for sub in svgelements.Path(d).as_subpaths():
        pts = []
        for seg in sub:
            if isinstance(seg, svgelements.Move):
                pts.append(complex(seg.end))
            elif isinstance(seg, (svgelements.Line, svgelements.Close)):
                if seg.end is not None:
                    pts.append(complex(seg.end))
            else:
                # a Bezier's control polygon is at least as long as the curve: cheap
                ctrl = [complex(q) for q in [seg.start] + [
                    getattr(seg, k) for k in ("control", "control1", "control2")
                    if hasattr(seg, k)] + [seg.end]]
                n = max(4, int(np.ceil(sum(abs(q - p) for p, q in zip(ctrl, ctrl[1:])) / 0.5)))
                pts.extend(complex(x, y) for x, y in seg.npoint(np.linspace(0, 1, n + 1)[1:]))
        if len(pts) >= 3:
            rings.append(shapely.make_valid(shapely.Polygon([(p.real, p.imag)
                                                             for p in pts])))
    if not rings:
        return None
    area = rings[0]
    for r in rings[1:]:  # even-odd: a ring inside another is a hole
        area = shapely.symmetric_difference(area, r)
    return None if area.is_empty else area


def _colour(value, defs):
    """``#rrggbb`` of an SVG paint, a gradient's first stop for ``url(#id)``; None for
    ``none`` or transparent."""
    import svgelements
    value = str(value).strip()
    if value.startswith("url("):
        el = defs.get(value[4:-1].strip().lstrip("#"))
        stops = [c for c in (el.children if el is not None else []) if c.tag == "stop"]
        value = str(stops[0].attrs.get("stop-color", "#000000")) if stops else "#000000"
    if value in ("none", "transparent", ""):
        return None
    c = svgelements.Color(value)
    if c.value is None or c.alpha == 0:
        return None
    return f"#{c.red:02x}{c.green:02x}{c.blue:02x}"


def _fill_colour(paint, defs, item):
    """``(#rrggbb, alpha)`` of an item's fill, or None.  SVG fills black by default, but a
    stylekit :class:`Path` is a stroke: its fill counts only when given."""
    import svgelements
    value = paint.get("fill", None if isinstance(item, Path) else "#000000")
    if value is None:
        return None
    rgb = _colour(value, defs)
    if rgb is None:
        return None
    alpha = 1.0 if str(value).startswith("url(") else svgelements.Color(str(value)).alpha / 255
    return rgb, alpha


def _luminance(rgb: str) -> float:
    r, g, b = (int(rgb[i:i + 2], 16) / 255.0 for i in (1, 3, 5))
    return 0.2126 * r + 0.7152 * g + 0.0722 * b  # Rec. 709 weights


def _lines(geom) -> list:
    """The LineStrings of a geometry (rings as closed lines; points and polygons left
    out), pieces that continue each other joined (shapely ``line_merge``)."""
    flat = []

    def walk(g):
        for p in shapely.get_parts(g):
            if p.geom_type in ("MultiLineString", "GeometryCollection"):
                walk(p)
            elif p.geom_type in ("LineString", "LinearRing") and p.length > 0:
                flat.append(shapely.LineString(p.coords) if p.geom_type == "LinearRing"
                            else p)
    walk(geom)
    if len(flat) < 2:
        return flat
    return [p for p in shapely.get_parts(shapely.line_merge(shapely.MultiLineString(flat)))
            if p.length > 0]


def _dashed(geom, dasharray, offset: float) -> list:
    """The dashes of a stroke with ``stroke-dasharray`` (px on/off lengths)."""
    pattern = [float(v) for v in str(dasharray).replace(",", " ").split()]
    if len(pattern) % 2:
        pattern = pattern * 2  # SVG repeats an odd list
    period = sum(pattern)
    if period <= 0:
        return _lines(geom)
    out = []
    for ln in _lines(geom):
        start = -(offset % period)
        while start < ln.length:
            on = start
            for j in range(0, len(pattern), 2):
                a, b = max(on, 0.0), min(on + pattern[j], ln.length)
                if b > a:
                    out.append(shapely.ops.substring(ln, a, b))
                on += pattern[j] + pattern[j + 1]
            start += period
    return [d for d in out if d.geom_type == "LineString" and d.length > 0]


def _hatch(area, spacing: float, angle: float) -> list:
    """Parallel lines ``spacing`` px apart at ``angle`` radians clipped to ``area``.

    Offsets are multiples of ``spacing`` from the origin (areas of one tone line up)."""
    d = np.array([np.cos(angle), -np.sin(angle)])  # along the lines (y down on screen)
    n = np.array([-d[1], d[0]])  # across
    pts = shapely.get_coordinates(shapely.boundary(area))
    across, along = pts @ n, pts @ d
    offs = np.arange(np.ceil(across.min() / spacing), np.floor(across.max() / spacing) + 1) \
        * spacing
    if len(offs) == 0:
        return []
    lo, hi = along.min() - 1.0, along.max() + 1.0
    segs = np.stack([offs[:, None] * n + lo * d, offs[:, None] * n + hi * d], axis=1)
    clipped = shapely.intersection(shapely.linestrings(segs), area)
    out = []
    for g in clipped[~shapely.is_empty(clipped)]:
        out.extend(_lines(g))
    return out


def _merged(vp, tags: dict, tolerance: float, simplify: float, pen_width: float,
            min_length: float) -> tuple:
    """A pen's lines with duplicates removed (:func:`_deduped`), then per tag ends joined
    by :meth:`vpype.LineCollection.merge` and simplified as vpype's ``linesimplify``.
    Outlines go round the union of their areas, holes under ``(2 pen_width)^2`` px^2
    filled (the pen inks them going round).  Returns (lines as complex arrays, tags)."""
    geoms, geom_tags = [], []
    for tag, gs in tags.items():
        if tag[2]:  # outlines: round the union of the areas, not crossing each other
            gs = _lines(shapely.boundary(_filled_holes(shapely.union_all(gs, grid_size=GRID),
                                                       4 * pen_width ** 2)))
        geoms.extend(gs)
        geom_tags.extend([tag] * len(gs))
    by_tag = {}
    for g, tag in zip(_deduped(geoms), geom_tags):
        by_tag.setdefault(tag, []).extend(g)
    lines, line_tags = [], []
    for tag, parts in by_tag.items():
        if not parts:
            continue
        lc = vp.LineCollection(parts)
        lc.merge(tolerance=tolerance, flip=True)
        # linesimplify: preserve_topology=False, else self-crossing lines stay as they are
        lc = vp.LineCollection(lc.as_mls().simplify(simplify, preserve_topology=False))
        for ln in lc:
            if len(ln) >= 2 and np.abs(np.diff(ln)).sum() >= min_length:
                lines.append(ln)
                line_tags.append(tag)
    return lines, line_tags


def _filled_holes(geom, min_area: float):
    """``geom``'s polygons without their holes smaller than ``min_area`` px^2."""
    polys = []
    for p in shapely.get_parts(_polygonal(geom) or shapely.Polygon()):
        holes = [r for r in p.interiors if shapely.Polygon(r).area >= min_area]
        polys.append(shapely.Polygon(p.exterior, holes))
    return shapely.MultiPolygon(polys) if polys else shapely.Polygon()


def _deduped(geoms: list) -> list:
    """For each line, its parts not drawn by an earlier one (``[LineString]``; empty for
    a duplicate).  A stretch running within :data:`NEAR` px of earlier lines for at least
    :data:`MIN_OVERLAP` px (or all of a shorter line) is cut out; a line that crosses,
    touches or grazes earlier ones stays whole, not split into pieces the pen would have
    to join again.  (Buffers, not exact line overlays: collinear floating-point lines
    rarely intersect exactly.)"""
    tree = shapely.STRtree(geoms)
    out = []
    for i, g in enumerate(geoms):
        earlier = [geoms[j] for j in sorted(tree.query(g, "dwithin", NEAR)) if j < i]
        if earlier:
            near = shapely.buffer(shapely.MultiLineString(earlier), NEAR, quad_segs=2)
            least = min(MIN_OVERLAP, 0.99 * g.length)  # a short line: all of it
            shared = [p for p in _lines(shapely.intersection(g, near)) if p.length >= least]
            if shared:
                cut = shapely.buffer(shapely.MultiLineString(shared), NEAR, quad_segs=2)
                rest = shapely.difference(g, cut)
                out.append([p for p in _lines(rest) if p.length >= MIN_OVERLAP])
                continue
        out.append([g])
    return out


def _sorted(vp, lines: list, tags: list, start: complex) -> tuple:
    """vpype's ``linesort`` over all of a pen's lines from ``start``: repeatedly the line
    whose start or end (then reversed) is nearest the pen, by :class:`vpype.LineIndex`;
    the drawing order is kept if that is shorter."""
    if len(lines) < 2:
        return lines, tags
    tag_of = {id(ln): t for ln, t in zip(lines, tags)}
    index = vp.LineIndex(lines, reverse=True)
    out, out_tags = [], []
    pos = start
    while len(index) > 0:
        idx, reverse = index.find_nearest(pos)
        line = index.pop(idx)
        if line is None:
            continue
        out_tags.append(tag_of[id(line)])
        line = np.flip(line) if reverse else line
        out.append(line)
        pos = line[-1]
    if vp.LineCollection(out).pen_up_length()[0] > vp.LineCollection(lines).pen_up_length()[0]:
        return lines, tags
    return out, out_tags


def _svg(drawing, layers) -> str:
    """The plotter SVG: one Inkscape layer per pen, paths tagged (see the module
    docstring); written by the emit stage's writer (:mod:`stylekit.io.svg`)."""
    from stylekit.io.svg import add_path, document, path_data, serialise
    pens = [(f"pen {k} {colour} {width:g}px", f"layer-pen-{k}",
             {"fill": "none", "stroke": colour, "stroke-width": f"{width:g}",
              "stroke-linecap": "round", "stroke-linejoin": "round"})
            for k, ((colour, width), _, _) in enumerate(layers, 1)]
    root, groups = document(drawing.width, drawing.height, drawing.title, pens)
    for (_, lines, tags), g in zip(layers, groups):
        for line, (kind, cls, _) in zip(lines, tags):
            pts = np.column_stack([line.real, line.imag])
            attrs = {"data-kind": kind, "d": path_data(pts, False)}
            if cls:
                attrs["data-region-class"] = cls
            add_path(g, attrs)
    return serialise(root)
