"""Style expressions evaluated over real curves, and what they draw."""
from __future__ import annotations

import re
import xml.etree.ElementTree as ET

import numpy as np
import pytest
import trimesh
from helpers import DATA, make_scene, render_cube, run_cli, svg_paths

from stylekit.dsl.evaluate import Env, evaluate, value_noise
from stylekit.dsl.load import builtin_styles, load_style, load_style_text
from stylekit.dsl.parser import parse
from stylekit.pipeline import render_frame

NS = "{http://www.w3.org/2000/svg}"


def expr(text):
    return parse(f"param x = {text}", "e.style").params[0].default


def ev(text, **attrs):
    return evaluate(expr(text), Env(attrs=attrs, curve_id=np.zeros(len(next(iter(
        attrs.values()), [0])), np.int64)))


def test_functions():
    u = np.linspace(0, 1, 11)
    assert np.allclose(evaluate(parse("layer a { stroke width taper(u, 0.2) * 1px }", "t")
                                .layers[0].ops[0].props[0].value, Env({"u": u})),
                       [0, .5, 1, 1, 1, 1, 1, 1, 1, .5, 0])
    assert ev("sin(90deg)") == pytest.approx(1.0)
    assert ev("cos(0)") == pytest.approx(1.0)
    assert ev("clamp(5px, 0px, 2px)") == 2.0
    assert ev("max(1, 4, 2)") == 4.0 and ev("min(3px, 1px)") == 1.0
    assert ev("smoothstep(0, 1, 0.5)") == pytest.approx(0.5)
    assert ev("sqrt(-4)") == 0.0 and ev("pow(2, 10)") == 1024.0 and ev("2 ^ 3") == 8.0
    assert np.allclose(ev("mix(#000000, #ffffff, 0.25)"), [0.25, 0.25, 0.25, 1.0])
    assert np.allclose(ev("rgb(255, 0, 51)"), [1, 0, 0.2, 1])
    assert np.allclose(ev("hsl(120deg, 1, 0.5)"), [0, 1, 0, 1])
    assert ev("if 1px < 2px then 3 else 4") == 3.0
    assert np.allclose(ev("30%"), 0.3)


def test_noise_is_seeded_smooth_and_per_curve():
    x = np.linspace(0, 20, 2001)
    a = value_noise(x, np.zeros_like(x, np.int64), 7)
    assert np.all(np.abs(a) <= 1) and a.std() > 0.2
    assert np.array_equal(a, value_noise(x, np.zeros_like(x, np.int64), 7))
    assert np.abs(np.diff(a)).max() < 0.05  # continuous
    b = value_noise(x, np.ones_like(x, np.int64), 7)
    c = value_noise(x, np.zeros_like(x, np.int64), 8)
    assert not np.allclose(a, b) and not np.allclose(a, c)


def test_variable_width_is_a_filled_outline(manager):
    res = render_cube(manager, 'layer ink { stroke color #204060 width 4px * taper(u, 0.3) }')
    root = ET.fromstring(res.text)
    paths = list(root.iter(f"{NS}path"))
    assert paths and all(p.get("fill") == "#204060" and p.get("stroke") == "none"
                         for p in paths)
    assert all(p.get("data-kind") in ("silhouette", "crease") for p in paths)
    assert all(p.get("d").endswith("Z") for p in paths)


def test_varying_colour_is_drawn_as_segments(manager):
    res = render_cube(manager, 'layer ink { stroke color mix(#ff0000, #0000ff, u) width 2px }')
    fills = {p.get("fill") for p in ET.fromstring(res.text).iter(f"{NS}path")}
    assert len(fills) > 50  # one averaged colour per short segment


def test_constant_paint_is_a_plain_stroke_with_opacity_dash_cap(manager):
    res = render_cube(manager, 'layer ink { stroke color #ff8800 width 2px opacity 50% '
                                'dash 3px cap butt join bevel }')
    p = next(ET.fromstring(res.text).iter(f"{NS}path"))
    assert (p.get("stroke"), p.get("stroke-width"), p.get("stroke-opacity")) == \
        ("#ff8800", "2", "0.5")
    assert p.get("stroke-dasharray") == "3 3" and p.get("stroke-linecap") == "butt"
    assert p.get("stroke-linejoin") == "bevel" and p.get("fill") == "none"


def test_select_by_kind_and_per_point(manager):
    only = render_cube(manager, 'layer a { select kind in {silhouette} stroke width 1px }')
    full = render_cube(manager, 'layer a { stroke width 1px }')
    assert {k for k, _, _ in svg_paths(only.text)} == {"silhouette"}
    # segments, a closed path's closing one too: the outline is one closed hexagon
    assert sum(len(p) - 1 + c for _, p, c in svg_paths(only.text)) == 6
    assert sum(len(p) - 1 + c for _, p, c in svg_paths(full.text)) == 9
    half = render_cube(manager, 'layer a { select u < 0.5 stroke width 1px }')
    length = sum(np.linalg.norm(np.diff(p, axis=0), axis=1).sum()
                 for _, p, _ in svg_paths(half.text))
    full_len = sum(np.linalg.norm(np.diff(p, axis=0), axis=1).sum()
                   for _, p, _ in svg_paths(full.text))
    assert 0.45 * full_len < length < 0.55 * full_len


def test_division_by_zero_is_skipped_with_a_warning(manager):
    res = render_cube(manager, 'layer bad { stroke width 1px / (u - u) }')
    assert "<path" not in res.text and "nan" not in res.text.lower()
    assert len(res.warnings) == 1 and re.fullmatch(
        r"warning: layer 'bad': width is not a number at \d+ points \(line 1\); those points are "
        r"not drawn", res.warnings[0])


def test_ribbons_say_they_need_trimming(manager):
    from stylekit.errors import StyleError
    with pytest.raises(StyleError, match="ribbons need the trimming stage"):
        render_cube(manager, 'layer r { ribbon outside width 3px }')


def _needs():
    import sys
    docs = str(DATA.parent.parent / "docs")
    if docs not in sys.path:
        sys.path.insert(0, docs)
    from make_images import needs
    return needs


def test_every_builtin_style_checks_and_documents_itself():
    needs = _needs()
    files = sorted(builtin_styles().values())
    assert len(files) >= 12
    r = run_cli("check", *files)
    # check refuses what render refuses: the ribbon styles wait for the trimming stage
    waiting = {f.stem for f in files if "trimming" in needs(f)}
    assert r.returncode == (4 if waiting else 0), r.stderr
    assert {f.stem for f in files if f"{f}: ok" in r.stdout} == \
        {f.stem for f in files} - waiting, r.stdout
    gallery = (DATA.parent.parent / "docs" / "gallery.md").read_text()
    for f in files:
        head = f.read_text().splitlines()[0]
        assert re.match(rf"// {f.stem} — ", head), head
        assert f"`{f.stem}`" in gallery, f.stem


@pytest.mark.parametrize("name", sorted(builtin_styles()))
def test_every_builtin_style_renders_the_demo(manager, tmp_path, capsys, name):
    # the command line in this process (a subprocess per style cost a second each)
    from stylekit.cli import main
    f = builtin_styles()[name]
    root = DATA.parent.parent
    gallery = (root / "docs" / "gallery.md").read_text()
    missing = _needs()(f)
    out = tmp_path / f"{f.stem}.svg"
    code = main(["render", "--demo", "--style", f.stem, "-o", str(out)])
    stderr = capsys.readouterr().err
    if not missing:
        assert code == 0, stderr
        assert out.read_text().count("<path") > 10
        assert (root / "docs" / "styles" / f"{f.stem}.png").is_file(), f.stem
        assert f"(styles/{f.stem}.png)" in gallery, f.stem
        return
    # a style waiting for a stage: that stage really has no algorithm yet, and the
    # render says what is missing instead of drawing something else
    for stage in missing:
        assert not manager.registry.stage(stage), (f.stem, stage, "exists now: render it")
    if "trimming" in missing:
        assert code == 4 and "trimming stage" in stderr, stderr
    else:
        assert code == 0 and "regions block is not drawn" in stderr


def test_check_reports_errors_and_exit_code(tmp_path):
    bad = tmp_path / "bad.style"
    bad.write_text('style "bad"\n\nlayer ink {\n  stroke width 40deg\n}\n')
    r = run_cli("check", bad, DATA.parent.parent / "styles" / "ink.style")
    assert r.returncode == 4
    assert r.stderr.splitlines()[:3] == [
        f"{bad}:4:16: error: width takes a number in px, got a number in deg",
        "      stroke width 40deg", "                   ^^^^^"]
    assert "ink.style: ok" in r.stdout


def test_render_style_and_set_from_the_cli(tmp_path):
    out = tmp_path / "t.svg"
    r = run_cli("render", DATA / "cow.obj", "--style", "ink", "--set", "width=3px",
                "--set", "ink=#ff0000", "-o", out)
    assert r.returncode == 0, r.stderr
    text = out.read_text()
    assert 'stroke="#ff0000"' in text and 'stroke-width="3"' in text
    r = run_cli("render", DATA / "cow.obj", "--style", "ink", "--set", "width=3deg", "-o", out)
    assert r.returncode == 4 and "'width' takes a number in px" in r.stderr
    r = run_cli("styles")
    assert "tapered-ink" in r.stdout and "--set max_width=...  (default: 2.5px)" in r.stdout


def test_default_style_equals_builtin_ink(manager):
    scene = make_scene([("c", trimesh.creation.box())], (2.6, -3.4, 2.2), (0, 0, 0))
    from stylekit.model.style import default_style
    from stylekit.dsl.check import check_style
    a = render_frame(scene, check_style(default_style(), manager.registry), manager).text
    b = render_frame(scene, load_style("ink", manager.registry), manager).text
    assert [p[1].tolist() for p in svg_paths(a)] == [p[1].tolist() for p in svg_paths(b)]


def _sphere_render(manager, style_text):
    st = load_style_text(style_text, manager.registry, "t.style")
    scene = make_scene([("s", trimesh.creation.icosphere(subdivisions=4))],
                       (0, -5, 0), (0, 0, 0), size=(400, 400))
    return render_frame(scene, st, manager).text


def test_normal_points_away_from_the_object(manager):
    # red where the silhouette's normal points right, blue where it points up
    text = _sphere_render(manager, 'layer a { stroke width 2px color '
                          'rgb(255 * max(0, cos(normal)), 0, 255 * max(0, sin(normal))) }')
    root = ET.fromstring(text)
    right = up = 0
    for p in root.iter(f"{NS}path"):
        rgb = p.get("fill")
        nums = np.array([float(x) for x in re.findall(r"-?\d+(?:\.\d+)?", p.get("d"))])
        x, y = nums.reshape(-1, 2).mean(axis=0)
        r, b = int(rgb[1:3], 16), int(rgb[5:7], 16)
        if r > 200:
            assert x > 200, (rgb, x)
            right += 1
        if b > 200:
            assert y < 200, (rgb, y)  # up in the picture is smaller y
            up += 1
    assert right > 5 and up > 5


def test_area_is_the_enclosed_fraction_of_the_image(manager):
    plain = svg_paths(_sphere_render(manager, 'layer a { stroke width 1px }'))
    assert len(plain) == 1 and plain[0][2]  # one closed silhouette loop
    pts = plain[0][1]
    radius = np.linalg.norm(pts - pts.mean(axis=0), axis=1).mean()
    frac = np.pi * radius ** 2 / (400 * 400)
    hit = _sphere_render(manager, f'layer a {{ select area > {frac * 0.97} and '
                                  f'area < {frac * 1.03} stroke width 1px }}')
    assert len(svg_paths(hit)) == 1
    miss = _sphere_render(manager, f'layer a {{ select area > {frac * 1.03} stroke width 1px }}')
    assert len(svg_paths(miss)) == 0


def test_depth01_makes_nearer_strokes_wider_without_model_numbers(manager):
    """Two spheres, one near and one far: `width 1px + 3px * (1 - depth01)` draws the near
    one's outline about 4 px wide and the far one's about 1 px, at any model scale."""
    import re

    import numpy as np
    import trimesh
    from helpers import make_scene, render

    from stylekit.dsl.load import load_style_text
    style = load_style_text('layer a { select kind in {silhouette}\n'
                            '  stroke color black width 1px + 3px * (1 - depth01) }',
                            manager.registry)

    def widths(text):
        """(x centre, mean width px) of every outline polygon: 2 area / perimeter."""
        out = []
        for d in re.findall(r'<path d="([^"]+)"', text):
            p = np.array([float(v) for v in re.findall(r"-?\d+\.\d+", d)]).reshape(-1, 2)
            q = np.roll(p, -1, axis=0)
            area = abs(np.sum(p[:, 0] * q[:, 1] - q[:, 0] * p[:, 1])) / 2
            out.append((p[:, 0].mean(), 2 * area / np.linalg.norm(q - p, axis=1).sum()))
        return out
    texts = []
    for scale in (1.0, 1e3):
        near = trimesh.creation.icosphere(subdivisions=3, radius=0.5 * scale)
        far = trimesh.creation.icosphere(subdivisions=3, radius=0.5 * scale)
        near.apply_translation((-0.8 * scale, -1.5 * scale, 0))
        far.apply_translation((0.8 * scale, 3.0 * scale, 0))
        texts.append(render(make_scene([("near", near), ("far", far)], (0, -6 * scale, 0),
                                       (0, 0, 0), fov=40), manager, style))
    w = widths(texts[0])
    near_w = [v for x, v in w if x < 320]
    far_w = [v for x, v in w if x >= 320]
    assert near_w and far_w
    assert min(near_w) > 3.0 and max(far_w) < 1.6
    assert texts[0].count("<path") == texts[1].count("<path")  # the same at 1000x the size


def _length(pts):
    return float(np.linalg.norm(np.diff(pts, axis=0), axis=1).sum())


# -- per-curve quantities in select describe what is drawn (issue 13) -----------------
def test_length_in_select_is_the_drawn_pieces_length(manager):
    full = render_cube(manager, 'layer a { stroke width 1px }')
    longest = max(_length(p) for _, p, _ in svg_paths(full.text))
    # half of the longest stroke is shorter than 0.75 of it: nothing is drawn
    none = render_cube(manager, f'layer a {{ select u < 0.5 and length > {0.75 * longest}px '
                                f'stroke width 1px }}')
    assert svg_paths(none.text) == []
    some = render_cube(manager, f'layer a {{ select u < 0.5 and length > {0.4 * longest}px '
                                f'stroke width 1px }}')
    drawn = [_length(p) for _, p, _ in svg_paths(some.text)]
    assert drawn and all(L > 0.4 * longest for L in drawn)
