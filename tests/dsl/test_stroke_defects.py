"""Issue 13's defects: varying dashes, dashes and caps on variable strokes, check = render,
messages, per-curve quantities after select, syntax error positions, built-in headers."""
from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from dataclasses import replace

import numpy as np
import pytest
from helpers import render_cube, run_cli, svg_paths

from stylekit.dsl.load import builtin_styles, load_style, load_style_text
from stylekit.dsl.parser import parse
from stylekit.errors import StyleError, StyleSyntaxError

NS = "{http://www.w3.org/2000/svg}"


def _length(pts):
    return float(np.linalg.norm(np.diff(pts, axis=0), axis=1).sum())


# -- 1: a dash that varies along a stroke ----------------------------------------------
def test_a_dash_that_varies_is_taken_per_stroke_run(manager):
    res = render_cube(manager, 'layer a { stroke width 1px dash if kind in {silhouette} then 5px '
                               'else 2px }')
    dashes = {(p.get("data-kind"), p.get("stroke-dasharray"))
              for p in ET.fromstring(res.text).iter(f"{NS}path")}
    assert dashes == {("crease", "2 2"), ("silhouette", "5 5")}
    res = render_cube(manager, 'layer a { stroke width 1px dash 2px + 6px * noise(s / 10px) }')
    values = [p.get("stroke-dasharray") for p in ET.fromstring(res.text).iter(f"{NS}path")]
    assert values and all(re.fullmatch(r"[\d.]+ [\d.]+", v) for v in values)
    assert all(0.1 <= float(v.split()[0]) <= 8 for v in values)


# -- 2: dashes and caps on variable-width and variable-opacity strokes -----------------
def test_variable_width_outline_has_round_and_square_caps():
    from stylekit.plugins.stylize.layers import _variable_stroke
    pts = np.array([[0.0, 0.0], [5.0, 0.0], [10.0, 0.0]])
    w, col, op = np.array([2.0, 3.0, 2.0]), np.tile([0.0, 0, 0, 1], (3, 1)), np.ones(3)
    xs = {cap: np.vstack([p.points for p in _variable_stroke(pts, w, col, op, "x", cap)])[:, 0]
          for cap in ("butt", "round", "square")}
    assert (xs["butt"].min(), xs["butt"].max()) == pytest.approx((0.0, 10.0))
    assert (xs["round"].min(), xs["round"].max()) == pytest.approx((-1.0, 11.0))
    assert (xs["square"].min(), xs["square"].max()) == pytest.approx((-1.0, 11.0))
    # varying opacity: per-segment quads plus one cap polygon at each end
    quads = _variable_stroke(pts, w, col, np.array([1.0, 0.5, 1.0]), "x", "round")
    assert len(quads) == 2 + 2


def test_variable_width_dashes_are_outline_pieces(manager):
    from stylekit.plugins.stylize.layers import _dash_pieces
    pts = np.array([[0.0, 0.0], [10.0, 0.0]])
    pieces = _dash_pieces(pts, np.array([1.0, 3.0]), np.tile([0.0, 0, 0, 1], (2, 1)),
                          np.ones(2), 2.0)
    assert [(p[0][0, 0], p[0][-1, 0]) for p in pieces] == [(0, 2), (4, 6), (8, 10)]
    assert [p[1][0] for p in pieces] == pytest.approx([1.0, 1.8, 2.6])  # widths follow
    plain = render_cube(manager, 'layer a { stroke width 2px + 2px * u cap butt }')
    dashed = render_cube(manager, 'layer a { stroke width 2px + 2px * u dash 4px cap butt }')
    n_plain = len(list(ET.fromstring(plain.text).iter(f"{NS}path")))
    n_dashed = len(list(ET.fromstring(dashed.text).iter(f"{NS}path")))
    assert n_dashed > 3 * n_plain
    for _, p, _ in svg_paths(dashed.text):  # each piece spans at most one dash (+ width)
        assert np.ptp(p, axis=0).max() <= 4 + 4 + 1e-3


# -- 3: check runs render's checks, with --set -----------------------------------------
def test_check_refuses_what_render_refuses(tmp_path):
    rib = tmp_path / "rib.style"
    rib.write_text('style "rib"\nlayer r {\n  ribbon outside width 3px\n}\n')
    r = run_cli("check", rib)
    assert r.returncode == 4 and r.stderr.startswith(f"{rib}:3:") and \
        "ribbons need the trimming stage" in r.stderr, r.stderr
    r = run_cli("render", "--demo", "--style", rib, "-o", tmp_path / "o.svg")
    assert r.returncode == 4 and "ribbons need the trimming stage" in r.stderr
    ink = builtin_styles()["ink"]
    r = run_cli("check", "--set", "width=30px", ink)
    assert r.returncode == 4 and "outside its range 0.1px to 20px" in r.stderr, r.stderr
    r = run_cli("check", "--set", "width=3px", "--set", "visibility.tolerance=2px", ink)
    assert r.returncode == 0 and f"{ink}: ok" in r.stdout, r.stderr
    r = run_cli("check", builtin_styles()["sketchy"])  # regions are drawn now: no warning
    assert r.returncode == 0 and "regions block is not drawn" not in r.stderr, r.stderr


def test_check_renderable_needs_orientation_for_offset_and_normal(manager):
    from stylekit.dsl.load import check_renderable
    text = ('style "n"\nlayer a {\n  select cos(normal) > 0\n  stroke width 1px\n}\n'
            'layer b {\n  stroke width 1px\n  offset along normal by 2px\n}\n')
    st = load_style_text(text, manager.registry, "n.style")
    assert check_renderable(st, manager.registry) == []
    bare = replace(st, pipeline={k: v for k, v in st.pipeline.items() if k != "orientation"})
    with pytest.raises(StyleError, match="orientation stage is empty") as e:
        check_renderable(bare, manager.registry)
    assert (e.value.loc.line, e.value.loc.col) == (3, 10)
    bare = replace(bare, layers=bare.layers[1:])
    with pytest.raises(StyleError, match="offset needs 2D normals") as e:
        check_renderable(bare, manager.registry)
    assert e.value.loc.line == 8


# -- 4: messages -----------------------------------------------------------------------
def test_render_errors_say_error_once_and_set_values_read_well(tmp_path):
    bad = tmp_path / "bad.style"
    bad.write_text('style "bad"\n\nlayer ink {\n  stroke width 40deg\n}\n')
    r = run_cli("render", "--demo", "--style", bad, "-o", tmp_path / "o.svg")
    first = r.stderr.splitlines()[0]
    assert r.returncode == 4 and first == \
        f"stylekit: {bad}:4:16: error: width takes a number in px, got a number in deg"
    r = run_cli("render", "--demo", "--style", "ink", "--set", "width=abc", "-o",
                tmp_path / "o.svg")
    assert r.returncode == 4 and r.stderr.startswith(
        "stylekit: error: --set width=abc: not a value: "), r.stderr
    assert "--set:1" not in r.stderr
    r = run_cli("render", "--demo", "--style", "ink", "--set", "width=30px", "-o",
                tmp_path / "o.svg")
    assert r.returncode == 4 and "parameter 'width' = 30px is outside its range 0.1px to " \
        "20px" in r.stderr


def test_out_of_range_param_shows_the_range(manager):
    with pytest.raises(StyleError) as e:
        load_style_text('param a = 200deg range 0deg to 180deg\nlayer x { stroke width 1px }',
                        manager.registry, "r.style")
    assert e.value.message == "parameter 'a' = 200deg is outside its range 0deg to 180deg"
    assert (e.value.loc.line, e.value.loc.col) == (1, 11)


# -- 5: per-curve quantities in select describe what is drawn --------------------------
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


# -- 6: syntax errors ------------------------------------------------------------------
def _syntax(text):
    with pytest.raises(StyleSyntaxError) as e:
        parse(text, "s.style")
    return e.value


def test_unclosed_parenthesis_is_reported_at_the_open_bracket():
    e = _syntax("layer a {\n  stroke width taper(u, 0.2\n}\n")
    assert (e.loc.line, e.loc.col) == (2, 21)
    assert "unclosed '(': no ')' before '}' at line 3, column 1" in e.message


def test_missing_brace_and_unterminated_string_read_well():
    e = _syntax("layer ink {\n  stroke width 1px\n")
    assert "the end of the file" not in e.message and "the '{' at line 1, column 11 is " \
        "never closed (unexpected end of file)" in e.message
    e = _syntax('style "ink\n')
    assert e.message.startswith("unterminated string") and (e.loc.line, e.loc.col) == (1, 7)
    assert _syntax("style 'ink'").message.startswith("strings need double quotes")


def test_misspelt_property_gets_did_you_mean():
    assert _syntax("layer a { stroke colour #000 }").hint == "did you mean 'color'?"
    assert _syntax("layer a { colour #000 }").hint == "did you mean 'stroke color'?"
    assert _syntax("layer a { ribbon outsde width 1px }").hint == "did you mean 'outside'?"


# -- 7: every override a built-in style's header suggests is accepted ------------------
def test_header_suggestions_are_accepted(manager):
    seen = 0
    for name, path in builtin_styles().items():
        header = [ln for ln in path.read_text().splitlines() if ln.startswith("//")]
        for key, value in re.findall(r"--set ([\w.]+)=(\S+)", "\n".join(header)):
            load_style(name, manager.registry, {key: value})
            seen += 1
    assert seen >= 3


def test_independent_layer_errors_are_all_reported(manager):
    text = ('style "m"\nlayer a {\n  stroke width 40deg\n}\nlayer b {\n  stroke color 3px\n}\n'
            'layer c {\n  select u\n  stroke width 1px\n}\nlayer d { stroke width 1px }\n')
    with pytest.raises(StyleError) as e:
        load_style_text(text, manager.registry, "m.style")
    found = [(x.loc.line, x.loc.col) for x in (e.value, *e.value.also)]
    assert found == [(3, 16), (6, 16), (9, 10)]
    shown = str(e.value)
    assert shown.count(": error: ") == 3 and "      stroke color 3px" in shown
