"""The filled-region looks (vector-art paper Figs. 8 and 11) as a user sees them: the
built-in region styles on the cow lit from the upper left, their SVG structure, what
CairoSVG draws of shared boundaries, fitted and sloppy outlines, and stroke shapes."""
from __future__ import annotations

import functools
import io
import re
import xml.etree.ElementTree as ET

import numpy as np
import pytest
import shapely
from helpers import DATA, SVG_NS

import stylekit
from stylekit.model.camera import Camera
from stylekit.errors import StyleError
from stylekit.io.strokeshapes import parse_path

COW = str(DATA / "cow.obj")
SIZE = (480, 360)
REGION_STYLES = ("clipart-toon", "sketchy", "single-stroke", "vague-shading", "anatomy")
#: classes each style must show on the cow lit from the upper left
EXPECTED = {
    "clipart-toon": {"lit-0", "lit-1", "lit-2", "shaded", "shadow"},
    "sketchy": {"lit-0", "lit-1", "shaded", "shadow"},
    "single-stroke": {"lit-0", "lit-1", "shaded", "shadow"},
    "vague-shading": {"lit-0", "lit-1", "shaded", "shadow"},
    "anatomy": {"lit-0", "lit-1", "lit-2", "shaded", "shadow"},
}


def camera() -> Camera:
    import stylekit
    return Camera.framing(stylekit.load(COW), size=SIZE)


def upper_left(cam) -> tuple:
    d = -np.asarray(cam.right) + np.asarray(cam.true_up) - np.asarray(cam.forward)
    return tuple((d / np.linalg.norm(d)).tolist())


@functools.lru_cache(maxsize=None)
def render(style: str, **overrides):
    cam = camera()
    return stylekit.render(COW, style=style, camera=cam, lights=[upper_left(cam)],
                           overrides=overrides or None)


def layers(svg: str) -> list:
    """[(layer id, [path elements])] in drawing order."""
    root = ET.fromstring(svg)
    return [(g.get("id"), list(g.iter(f"{SVG_NS}path"))) for g in root.iter(f"{SVG_NS}g")
            if (g.get("id") or "").startswith("layer-")]


def shape_of(d: str):
    """The filled area of path data (rings filled even-odd), curves sampled, px."""
    out = shapely.Polygon()
    for ring in parse_path(d, "test"):
        if len(ring) >= 3:
            out = shapely.symmetric_difference(out, shapely.make_valid(shapely.Polygon(ring)))
    return out


def outline_points(d: str) -> np.ndarray:
    """(n, 2) points along path data: every M/L point and 8 per cubic, px."""
    return np.concatenate(parse_path(d, "test"))


@pytest.mark.parametrize("style", REGION_STYLES)
def test_region_style_renders_its_classes_under_the_lines(style):
    res = render(style)
    assert not res.warnings
    drawn = set(re.findall(r'data-region-class="([^"]+)"', res.svg))
    found = set(res.frame.regions.region_class.tolist()) - {"background"}
    assert EXPECTED[style] <= drawn <= found, (drawn, found)
    ids = [i for i, _ in layers(res.svg)]
    region_layers = [k for k, i in enumerate(ids) if i.startswith("layer-regions-")]
    line_layers = [k for k, i in enumerate(ids) if not i.startswith("layer-regions-")]
    assert region_layers, ids
    if line_layers:  # the ink goes over the fills
        assert min(line_layers) > max(region_layers), ids
    if style != "single-stroke":  # every region of a filled style is painted, not hollow
        painted = set()
        for _, paths in layers(res.svg):
            kinds = [(p.get("data-kind"), p.get("fill")) for p in paths]
            for k, (kind, fill) in enumerate(kinds):
                # its own fill, or its feathered blur levels paint it
                if kind == "region" and (fill not in (None, "none") or (
                        k + 1 < len(kinds) and kinds[k + 1][0] == "region-feather")):
                    painted.add(paths[k].get("data-region-class"))
        assert painted == drawn, (style, drawn - painted)


@pytest.mark.parametrize("style", ["sketchy", "anatomy"])
def test_hatch_strokes_stay_inside_their_region(style, manager):
    from stylekit.dsl.load import load_style
    res = render(style)
    fit = load_style(style, manager.registry).regions.settings.get("fit", 0.0)
    hatches = 0
    for _, paths in layers(res.svg):
        region = None
        for p in paths:
            if p.get("data-kind") == "region":
                region = shape_of(p.get("d"))
            elif p.get("data-kind") == "hatch":
                line = shapely.LineString(outline_points(p.get("d")))
                # clipped by the region's polygon; the drawn outline is fitted within `fit`
                assert region is not None and region.buffer(fit + 1e-3).contains(line)
                hatches += 1
    assert hatches >= 10


def test_single_stroke_draws_each_region_as_one_outline_of_its_class_colour():
    res = render("single-stroke")
    ids = [i for i, _ in layers(res.svg)]
    assert all(i.startswith("layer-regions-") for i in ids), ids  # no separate ink
    colours = {}
    n = 0
    for _, paths in layers(res.svg):
        for p in paths:
            assert p.get("data-kind") == "region"
            assert p.get("fill") == "none"
            assert re.fullmatch(r"#[0-9a-f]{6}", p.get("stroke") or "")
            assert float(p.get("stroke-width")) > 0
            assert p.get("d").count("M") == p.get("d").count("Z")  # closed rings only
            colours.setdefault(p.get("data-region-class"), set()).add(p.get("stroke"))
            n += 1
    assert n >= 10
    assert all(len(c) == 1 for c in colours.values()), colours  # one colour per class
    assert len(set.union(*colours.values())) == len(colours)  # and its own


def test_vague_shading_blurs_with_a_filter_in_defs_over_the_whole_canvas():
    res = render("vague-shading", feather="0")
    root = ET.fromstring(res.svg)
    filters = {f.get("id"): f for defs in root.iter(f"{SVG_NS}defs")
               for f in defs.iter(f"{SVG_NS}filter")}
    blurred = [g for g in root.iter(f"{SVG_NS}g") if g.get("filter")]
    assert len(blurred) >= 3
    for g in blurred:
        fid = re.fullmatch(r"url\(#(.+)\)", g.get("filter")).group(1)
        f = filters[fid]
        blur = f.find(f"{SVG_NS}feGaussianBlur")
        assert blur is not None and float(blur.get("stdDeviation")) >= 2
        # the filter region is the canvas: a blurred edge is never cut off by a box
        assert f.get("filterUnits") == "userSpaceOnUse"
        assert [float(f.get(k)) for k in ("x", "y", "width", "height")] == [0, 0, *SIZE]
        assert any(p.get("data-kind") == "region" for p in g.iter(f"{SVG_NS}path"))
    # the silhouettes stay, light and thin
    ink = [p for i, ps in layers(res.svg) if i == "layer-ink" for p in ps]
    assert ink and all(p.get("data-kind") == "silhouette" for p in ink)


def test_feathered_blur_is_nested_offsets_without_a_filter():
    """The default vague-shading draws its blur as nested translucent offsets, which
    CairoSVG draws too: a soft ramp across a region's edge instead of a hard step."""
    import cairosvg
    from PIL import Image
    res = render("vague-shading")
    assert "<filter" not in res.svg
    ramps = 0
    for _, paths in layers(res.svg):
        levels = []
        for p in paths + [None]:
            if p is not None and p.get("data-kind") == "region-feather":
                levels.append(p)
                continue
            if levels:
                alpha = [float(q.get("fill-opacity", 1)) for q in levels]
                assert alpha == sorted(alpha) and len(alpha) <= 8
                # the innermost is opaque, unless the region is too thin to hold it (a
                # blurred thin region never reaches full coverage either)
                assert alpha[-1] == 1.0 or len(alpha) < 8
                outer = [shape_of(q.get("d")) for q in levels]
                for a, b in zip(outer, outer[1:]):
                    assert a.buffer(0.01).contains(b)  # each level inside the previous
                ramps += 1
                levels = []
    assert ramps >= 5
    png = cairosvg.svg2png(bytestring=res.svg.encode(), background_color="white")
    grey = np.asarray(Image.open(io.BytesIO(png)).convert("L"))
    # many grey levels: the fills fade into each other (flat fills would give ~6)
    assert len(np.unique(grey[grey < 250])) > 40


def _style(tmp_path, body: str, name="t"):
    path = tmp_path / f"{name}.style"
    path.write_text(f'style "{name}"\n{body}\n')
    return str(path)


DARK = """regions {{
  bands 0.35, 0.75
  {setting}
  fill shadow #202020
  fill shaded #404040
  fill lit-0 #606060
  fill lit-1 #707070
  fill lit-2 #808080
}}"""


def _region_shapes(res) -> list:
    return [(p.get("data-region-class"), p.get("d")) for _, ps in layers(res.svg) for p in ps
            if p.get("data-kind") == "region"]


def test_fitted_outlines_stay_within_0_6_px_of_the_polygons(tmp_path):
    cam = camera()
    res = stylekit.render(COW, style=_style(tmp_path, DARK.format(setting="fit 0.5px")),
                          camera=cam, lights=[upper_left(cam)])
    R = res.frame.regions
    polys = R.polygons[R.region_class != "background"]
    tree = shapely.STRtree(polys)
    shapes = _region_shapes(res)
    assert len(shapes) == len(polys)
    curves = 0
    for _, d in shapes:
        curves += d.count("C")
        drawn = shape_of(d)
        hits = tree.query(drawn, predicate="intersects")
        poly = polys[hits[np.argmax(shapely.area(shapely.intersection(polys[hits], drawn)))]]
        pts = outline_points(d)
        gap = shapely.distance(shapely.points(pts), poly.boundary)
        assert gap.max() <= 0.6, gap.max()
        # and the polygon is not left behind: its corners lie on the fitted outline
        back = shapely.distance(shapely.points(shapely.get_coordinates(poly.boundary)),
                                shapely.MultiLineString(parse_path(d, "t")))
        assert back.max() <= 0.6 + 0.1, back.max()
    assert curves > len(shapes)  # really Bezier curves, not the polylines


def _cracks(res, fit: float) -> tuple:
    """(pixels well inside the drawn footprint, of those lighter than every fill); the
    footprint is eroded by 1.5 px of antialiasing plus the fit tolerance (a fitted
    silhouette may lie that far inside the polygon)."""
    import cairosvg
    from PIL import Image
    png = cairosvg.svg2png(bytestring=res.svg.encode(), background_color="white")
    im = np.asarray(Image.open(io.BytesIO(png)).convert("L")).astype(int)
    R = res.frame.regions
    inner = shapely.buffer(shapely.union_all(R.polygons[R.region_class != "background"]),
                           -1.5 - fit)
    ys, xs = np.mgrid[0:im.shape[0], 0:im.shape[1]]
    inside = shapely.contains_xy(inner, xs + 0.5, ys + 0.5)
    return int(inside.sum()), int((inside & (im > 0x80 + 6)).sum())


@pytest.mark.parametrize("setting", ["fit 0.5px", "fit 3px", ""])
def test_shared_boundaries_show_no_hairline_cracks_in_cairosvg(tmp_path, setting):
    cam = camera()
    res = stylekit.render(COW, style=_style(tmp_path, DARK.format(setting=setting)),
                          camera=cam, lights=[upper_left(cam)])
    fit = float(setting[4:-2]) if setting else 0.0
    inside, light = _cracks(res, fit)
    assert inside > 10000
    assert light == 0, f"{light} pixels of paper show between neighbouring regions"


def test_sloppy_moves_outlines_apart_by_about_its_size(tmp_path):
    cam = camera()
    text = "regions {\n bands 0.5\n sloppy 1.5px\n fill lit #c08040\n fill shaded #404080\n}"
    res = stylekit.render(COW, style=_style(tmp_path, text), camera=cam,
                          lights=[upper_left(cam)])
    R = res.frame.regions
    boundary = shapely.union_all(shapely.boundary(R.polygons[R.region_class != "background"]))
    gaps = np.concatenate([shapely.distance(shapely.points(outline_points(d)), boundary)
                           for _, d in _region_shapes(res)])
    assert 0.3 < np.median(gaps) < 3.0, np.median(gaps)  # loose, but still the shape
    assert np.percentile(gaps, 99) < 8.0
    # no underlay would hide the misalignment
    assert 'data-kind="region-underlay"' not in res.svg
    again = stylekit.render(COW, style=_style(tmp_path, text), camera=cam,
                            lights=[upper_left(cam)])
    assert again.svg == res.svg


@pytest.mark.parametrize("style", ["sketchy", "anatomy"])
def test_region_styles_are_byte_identical_twice(style):
    cam = camera()
    again = stylekit.render(COW, style=style, camera=cam, lights=[upper_left(cam)])
    assert again.svg == render(style).svg


def test_skeletal_strokes_follow_the_outline():
    res = render("anatomy")
    n = 0
    for _, paths in layers(res.svg):
        region = None
        for p in paths:
            if p.get("data-kind") == "region":
                region = shape_of(p.get("d"))
            elif p.get("data-kind") == "skeletal":
                pts = outline_points(p.get("d"))
                # brush 3 px wide across the outline (which is fitted within 1 px)
                far = shapely.distance(shapely.points(pts), region.boundary)
                assert far.max() <= 1.5 + 1.0 + 0.1, far.max()
                n += 1
    assert n >= 10


@pytest.mark.parametrize("content,suffix,message", [
    ("M0,0 L10,0 L10,2 Z", ".txt", "is not an .svg file"),
    ("this is not XML <<", ".svg", "cannot read the stroke shape"),
    ('<svg xmlns="http://www.w3.org/2000/svg"><rect width="4" height="2"/></svg>', ".svg",
     r"no <path d=\.\.\.>"),
])
def test_a_stroke_shape_that_is_not_an_svg_path_is_a_clear_error(tmp_path, content, suffix,
                                                                  message):
    shape = tmp_path / f"shape{suffix}"
    shape.write_text(content)
    style = _style(tmp_path, "regions {\n bands 0.5\n fill lit #ffffff pattern skeletal("
                             f'path = "{shape.name}") color #000000\n}}', name=f"s{suffix[1:]}")
    cam = camera()
    with pytest.raises(StyleError, match=message) as e:
        stylekit.render(COW, style=style, camera=cam, lights=[upper_left(cam)])
    assert shape.name in str(e.value)
