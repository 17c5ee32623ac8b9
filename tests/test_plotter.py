"""--plotter: pen-plotter SVG (strokes only, fills hatched, paths merged and sorted by vpype)."""
from __future__ import annotations

import io
import re
import sys
import xml.etree.ElementTree as ET

import numpy as np
import pytest
import shapely
from helpers import DATA, SVG_NS

import stylekit
from stylekit.cli import main
from stylekit.model.drawing import Drawing, DrawingLayer, Path, Polygon
from stylekit.errors import BackendUnavailable

pytest.importorskip("vpype")
from stylekit.plotter import _area, plotter_svg  # noqa: E402

COW = str(DATA / "cow.obj")
FANDISK = str(DATA / "fandisk.off")
SIZE = (640, 480)

# the renders fixture: four renders once for the module, so on one worker
pytestmark = pytest.mark.xdist_group("plotter")


@pytest.fixture(scope="module")
def renders():
    """(mesh, style) -> RenderResult, rendered once for the module."""
    out = {}
    for mesh in (COW, FANDISK):
        for style in ("ink", "clipart-toon"):
            out[mesh, style] = stylekit.render(mesh, style=style, size=SIZE)
    return out


def paths_of(svg: str) -> list:
    """[(layer id, attrs with inherited fill/stroke, (n, 2) points)] of every <path>."""
    root = ET.fromstring(svg)
    out = []
    for g in root.iter(f"{SVG_NS}g"):
        for el in g.findall(f"{SVG_NS}path"):
            attrs = {k: g.get(k) for k in ("fill", "stroke", "stroke-width") if g.get(k)}
            attrs.update(el.attrib)
            nums = [float(x) for x in re.findall(r"-?\d+(?:\.\d+)?", el.get("d"))]
            out.append((g.get("id"), attrs, np.array(nums).reshape(-1, 2)))
    return out


def grey(svg: str) -> np.ndarray:
    """(H, W) grey levels 0..255 of the drawing rendered on white (CairoSVG)."""
    cairosvg = pytest.importorskip("cairosvg")
    from PIL import Image
    png = cairosvg.svg2png(bytestring=svg.encode(), background_color="white")
    return np.asarray(Image.open(io.BytesIO(png)).convert("L")).astype(float)


def ink(svg: str) -> np.ndarray:
    """Boolean (H, W) mask of the pixels a renderer inks."""
    return grey(svg) < 250


def grown(mask: np.ndarray, r: int) -> np.ndarray:
    from scipy.ndimage import binary_dilation
    return binary_dilation(mask, iterations=r)


@pytest.mark.parametrize("mesh", [COW, FANDISK])
@pytest.mark.parametrize("style", ["ink", "clipart-toon"])
def test_strokes_only_and_pen_up_shorter(renders, mesh, style):
    r = renders[mesh, style]
    svg, st = plotter_svg(r.frame.drawing)
    paths = paths_of(svg)
    assert paths and len(paths) == st.paths_after
    for _, attrs, pts in paths:
        assert attrs["fill"] == "none" and attrs["stroke"].startswith("#")
        assert len(pts) >= 2
    assert st.pen_up_after < st.pen_up_before
    assert st.paths_after <= st.paths_before
    # the reported travel is the travel of the file written: end of one path to the start
    # of the next, within each pen's layer
    travel = 0.0
    for layer in dict.fromkeys(lid for lid, _, _ in paths):
        ps = [p for lid, _, p in paths if lid == layer]
        travel += sum(np.hypot(*(b[0] - a[-1])) for a, b in zip(ps, ps[1:]))
    assert travel == pytest.approx(st.pen_up_after, rel=1e-3, abs=0.5)


@pytest.mark.parametrize("mesh", [COW, FANDISK])
def test_region_style_is_hatched_inside_its_regions(renders, mesh):
    r = renders[mesh, "clipart-toon"]
    svg, _ = plotter_svg(r.frame.drawing)
    regions = {}
    for layer in r.frame.drawing.layers:
        for item in layer.items:
            if item.kind == "region" and item.paint.get("fill", "none") != "none":
                regions.setdefault(item.data["region-class"], []).append(_area(item))
    # (the gaps an underlay fills between regions are hatched without a class)
    hatch = [(a.get("data-region-class", ""), p) for _, a, p in paths_of(svg)
             if a["data-kind"] == "hatch"]
    assert len(hatch) > 50
    density = {}
    for cls, geoms in regions.items():
        area = shapely.union_all(geoms)
        lines = [shapely.LineString(p) for c, p in hatch if c == cls]
        # every hatch line of a class lies inside that class's regions (1 px slack)
        inside = shapely.covered_by(shapely.points(np.vstack([p for c, p in hatch
                                                              if c == cls] or [[-1, -1]])),
                                    area.buffer(1.0))
        if lines:
            assert inside.mean() > 0.99, cls
        density[cls] = sum(ln.length for ln in lines) / area.area
    # darker tones are hatched more densely: the shadow class beats the brightest lit band
    lit = sorted(c for c in density if c.startswith("lit"))
    assert density.get("shadow", density.get("shaded")) > density[lit[-1]]
    # and a line style keeps its data-kind tags
    kinds = {a["data-kind"] for _, a, _ in paths_of(svg)}
    assert "hatch" in kinds and "silhouette" in kinds


def test_duplicates_merge_into_one_path():
    line = np.array([[10.0, 10.0], [50.0, 12.0], [90.0, 40.0]])
    black = {"fill": "none", "stroke": "#000000", "stroke-width": 1}
    dwg = Drawing(100, 100, [DrawingLayer("ink", {}, [
        Path(line, False, "silhouette", black),
        Path(line.copy(), False, "silhouette", black),        # identical
        Path(line[::-1].copy(), False, "crease", black),       # the same, reversed
        Path(line[1:].copy(), False, "silhouette", black),     # a part of it
    ])])
    svg, st = plotter_svg(dwg)
    paths = paths_of(svg)
    assert st.paths_before == 4 and st.paths_after == 1 == len(paths)
    got = shapely.LineString(paths[0][2])
    assert got.length == pytest.approx(shapely.LineString(line).length, abs=0.01)
    assert paths[0][1]["data-kind"] == "silhouette"  # the first drawn keeps the stroke


def test_doubled_real_drawing_plots_the_same_lines(renders):
    """A drawing whose ink layer is there twice plots exactly as the drawing itself."""
    d = renders[COW, "ink"].frame.drawing
    doubled = Drawing(d.width, d.height, list(d.layers) + list(d.layers), d.title)
    single, s1 = plotter_svg(d)
    twice, s2 = plotter_svg(doubled)
    assert s2.paths_before == 2 * s1.paths_before
    assert s2.paths_after == s1.paths_after
    length = [sum(shapely.LineString(p).length for _, _, p in paths_of(t))
              for t in (single, twice)]
    assert length[1] == pytest.approx(length[0], rel=1e-3)


def test_opaque_fills_hide_what_lies_under_them():
    black = {"fill": "none", "stroke": "#000000", "stroke-width": 1}
    square = np.array([[40.0, 0], [60, 0], [60, 100], [40, 100]])
    dwg = Drawing(100, 100, [
        DrawingLayer("under", {}, [Path(np.array([[0.0, 30], [100, 30]]), False, "crease",
                                        black)]),
        DrawingLayer("fill", {}, [Polygon(square, "ribbon-inside", {"fill": "#ffffff"})]),
        DrawingLayer("over", {}, [Path(np.array([[0.0, 70], [100, 70]]), False,
                                       "silhouette", black)]),
    ])
    svg, _ = plotter_svg(dwg)
    by_kind = {}
    for _, a, p in paths_of(svg):
        by_kind.setdefault(a["data-kind"], []).append(shapely.LineString(p))
    under = shapely.union_all(by_kind["crease"])
    assert under.length == pytest.approx(80.0, abs=0.01)  # 20 px hidden by the square
    assert shapely.union_all(by_kind["silhouette"]).length == pytest.approx(100.0, abs=0.01)
    # the white square itself is its outline (a pen stroke), not hatched
    assert shapely.union_all(by_kind["ribbon-inside"]).length == pytest.approx(240, abs=0.1)


def test_deterministic_bytes(renders, tmp_path):
    d = renders[COW, "clipart-toon"].frame.drawing
    assert plotter_svg(d)[0] == plotter_svg(d)[0]
    outs = []
    for i in range(2):
        out = tmp_path / f"{i}.svg"
        assert main(["render", FANDISK, "--style", "clipart-toon", "--size", "320x240",
                     "--plotter", "-o", str(out), "-q"]) == 0
        outs.append(out.read_bytes())
    assert outs[0] == outs[1]


def test_cli_reports_vpype_numbers(renders, tmp_path, capsys):
    out = tmp_path / "cow.svg"
    assert main(["render", COW, "--style", "ink", "--size", "640x480", "--plotter", "-o",
                 str(out)]) == 0
    err = capsys.readouterr().err
    m = re.search(r"^stylekit: plotter: (\d+) paths -> (\d+), pen-up (\d+) px -> (\d+) px "
                  r"\((\d+) pens?\)$", err, re.M)
    assert m, err
    svg, st = plotter_svg(renders[COW, "ink"].frame.drawing)
    assert out.read_text() == svg
    assert [int(v) for v in m.groups()] == [st.paths_before, st.paths_after,
                                            round(st.pen_up_before), round(st.pen_up_after),
                                            st.pens]
    assert [p.name for p in tmp_path.iterdir()] == ["cow.svg"]  # written atomically
    assert main(["render", COW, "--style", "ink", "--size", "320x240", "--plotter", "-q",
                 "-o", str(tmp_path / "q.svg")]) == 0
    assert "plotter" not in capsys.readouterr().err


@pytest.mark.parametrize("style", ["ink", "tapered-ink"])
def test_line_styles_ink_the_same_pixels(style):
    """The plotter drawing inks where the SVG does (variable-width strokes: outlines)."""
    r = stylekit.render(COW, style=style, size=SIZE)
    normal, plot = ink(r.svg), ink(plotter_svg(r.frame.drawing)[0])
    assert normal.sum() > 2000
    assert (normal & grown(plot, 2)).sum() / normal.sum() > 0.97  # every line is drawn
    assert (plot & grown(normal, 2)).sum() / plot.sum() > 0.97  # and nothing else


@pytest.mark.parametrize("mesh", [COW, FANDISK])
def test_region_style_covers_the_same_area(renders, mesh):
    """Cells of 8 x 8 px: where the SVG paints a tone darker than paper white, the
    plotter inks; where the SVG leaves the paper blank, so does the plotter."""
    r = renders[mesh, "clipart-toon"]
    normal, plot = grey(r.svg), ink(plotter_svg(r.frame.drawing)[0])
    h, w = (s // 8 * 8 for s in normal.shape)

    def cells(m):
        return m[:h, :w].reshape(h // 8, 8, w // 8, 8).mean(axis=(1, 3))
    cn, cp = cells(normal), cells(plot)
    # wholly painted, at least 5 % darker than white (paler fills are left to the paper)
    painted = cells(normal < 250) > 0.99
    painted &= cn < 255 * 0.95
    assert painted.sum() > 200
    assert (cp[painted] > 0).mean() > 0.98
    blank = cells(normal < 250) == 0
    assert (cp[blank] > 0).mean() < 0.01  # nothing outside the drawing


def test_missing_vpype_is_one_line(monkeypatch, tmp_path, capsys):
    monkeypatch.setitem(sys.modules, "vpype", None)
    from stylekit import plotter
    with pytest.raises(BackendUnavailable, match=r"stylekit\[plotter\]"):
        plotter.available()
    code = main(["render", COW, "--plotter", "-o", str(tmp_path / "a.svg")])
    err = capsys.readouterr().err
    assert code != 0 and err.count("\n") == 1 and "pip install 'stylekit[plotter]'" in err
    assert not list(tmp_path.iterdir())  # refused before the render: nothing written


def test_batch_writes_plotter_drawings(tmp_path, capsys):
    import dataclasses
    import io
    import json
    import shutil

    from stylekit.batching import BatchProgress, batch
    lib = tmp_path / "lib"
    lib.mkdir()
    shutil.copy(FANDISK, lib / "fandisk.off")
    log = io.StringIO()
    report = batch(lib, "ink", tmp_path / "out", jobs=1, plotter=True,
                   progress=BatchProgress(log))
    assert [r.status for r in report.results] == ["ok"]
    got = (tmp_path / "out" / "fandisk.off.svg").read_text()
    want, stats = plotter_svg(stylekit.render(FANDISK, style="ink").frame.drawing)
    assert got == want
    # what the plotter pass did, per model: in the manifest and under its log line
    entry = json.loads((tmp_path / "out" / "manifest.json").read_text())["models"][0]
    assert entry["plotter"] == dataclasses.asdict(stats) and report.results[0].plotter
    assert f"  fandisk.off: {stats.line()}" in log.getvalue().splitlines()
    # the option is part of the inputs: without it the model is rendered again
    again = batch(lib, "ink", tmp_path / "out", jobs=1, plotter=True)
    assert [r.status for r in again.results] == ["skipped"]
    plain = batch(lib, "ink", tmp_path / "out", jobs=1)
    assert [r.status for r in plain.results] == ["ok"]
    assert (tmp_path / "out" / "fandisk.off.svg").read_text() != got
    assert main(["batch", str(lib), "-s", "ink", "-o", str(tmp_path / "cli"), "--jobs", "1",
                 "--plotter", "-q"]) == 0
    assert (tmp_path / "cli" / "fandisk.off.svg").read_text() == got


def test_render_result_plotter_is_the_cli_drawing(renders):
    r = renders[FANDISK, "ink"]
    svg, st = r.plotter(hatch_spacing=3.0)
    assert (svg, st) == plotter_svg(r.frame.drawing, hatch_spacing=3.0)
    assert st.pens == 1 and st.line().startswith("plotter: ")


@pytest.mark.parametrize("style", ["ink", "clipart-toon"])
def test_vpype_reads_back_the_layers_paths_and_travel(renders, tmp_path, style):
    """What a plotter driver sees: vpype's own SVG reader finds one layer per pen with its
    colour, every path, and the pen-up travel reported."""
    import vpype
    svg, st = plotter_svg(renders[COW, style].frame.drawing)
    (tmp_path / "p.svg").write_text(svg)
    doc = vpype.read_multilayer_svg(str(tmp_path / "p.svg"), quantization=0.1)
    assert len(doc.layers) == st.pens
    assert sum(len(layer) for layer in doc.layers.values()) == st.paths_after
    assert doc.pen_up_length() == pytest.approx(st.pen_up_after, rel=1e-3)
    colours = {str(layer.property("vp_color")) for layer in doc.layers.values()}
    assert "#000000" in colours and (style == "ink") == (len(colours) == 1)
