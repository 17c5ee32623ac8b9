"""Dash patterns (``dash 6px, 2px, 1px, 2px``) and ``dashoffset``: the SVG says them, the
variable-width outline pieces follow them, a renderer draws them, and misuse is an error
at its position."""
from __future__ import annotations

import io
import re
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from helpers import render_cube, svg_paths

from stylekit.dsl.load import load_style_text
from stylekit.errors import StyleError

NS = "{http://www.w3.org/2000/svg}"


def _paths(text):
    return list(ET.fromstring(text).iter(f"{NS}path"))


def test_a_pattern_and_offset_are_written_for_constant_strokes(manager):
    res = render_cube(manager, 'layer a { stroke width 1px dash 6px, 2px, 1px, 2px '
                               'dashoffset 3px }')
    paths = _paths(res.text)
    assert paths and {p.get("stroke-dasharray") for p in paths} == {"6 2 1 2"}
    assert {p.get("stroke-dashoffset") for p in paths} == {"3"}


def test_an_odd_pattern_is_repeated_as_svg_does():
    from stylekit.plugins.stylize.layers import _run_pattern
    assert _run_pattern(3.0, [np.array([1.0]), np.array([1.0])]) == [3, 1, 1, 3, 1, 1]
    assert _run_pattern(2.0, []) == [2.0, 2.0]
    assert _run_pattern(0.0, [np.array([1.0])]) == []


def test_variable_width_pieces_follow_the_pattern_and_offset():
    from stylekit.plugins.stylize.layers import _dash_pieces
    pts = np.array([[0.0, 0.0], [30.0, 0.0]])
    args = (np.array([1.0, 3.0]), np.tile([0.0, 0, 0, 1], (2, 1)), np.ones(2))
    pieces = _dash_pieces(pts, *args, [6.0, 2.0, 1.0, 2.0])
    spans = [(round(p[0][0, 0], 6), round(p[0][-1, 0], 6)) for p in pieces]
    assert spans == [(0, 6), (8, 9), (11, 17), (19, 20), (22, 28)]
    shifted = _dash_pieces(pts, *args, [6.0, 2.0, 1.0, 2.0], offset=3.0)
    assert [(round(p[0][0, 0], 6), round(p[0][-1, 0], 6)) for p in shifted][:3] == \
        [(0, 3), (5, 6), (8, 14)]


def test_cairo_draws_the_pattern_along_a_line(manager):
    cairosvg = pytest.importorskip("cairosvg")
    from PIL import Image
    # on the cube's inner edges, straight lines (on the outline, one closed path, a dash
    # runs on round a corner)
    # (strokes split at the cube's corners, as chain's default does: the default style
    # joins them, and a dash would run on round the corner)
    res = render_cube(manager, 'pipeline { chaining: chain(outline = off) }\n'
                               'layer a { select not outline stroke width 3px '
                               'dash 12px, 4px, 2px, 4px cap butt }')
    png = cairosvg.svg2png(bytestring=res.text.encode(), background_color="white")
    img = np.asarray(Image.open(io.BytesIO(png)).convert("L")) < 128
    # the longest ink run along any row or column is one 12 px dash (cap butt), and there
    # are 2 px dashes too: the pattern is drawn, not one dash length
    runs = []
    for line in list(img) + list(img.T):
        edges = np.flatnonzero(np.diff(np.r_[0, line.astype(int), 0]))
        runs += list(edges[1::2] - edges[0::2])
    runs = np.asarray(runs)
    assert 10 <= runs.max() <= 14
    assert np.any((runs >= 1) & (runs <= 3))


@pytest.mark.parametrize("text,message,col", [
    ("layer a { stroke width 1px, 2px }", "width takes one value; only dash takes several",
     29),
    ("layer a { stroke dash 2px, 30deg }", "dash takes a number in px, got a number in deg",
     28),
    ("layer a { ribbon outside width 2px dash 2px }", "dash applies to strokes, not ribbons",
     36),
])
def test_misused_patterns_are_errors_at_their_position(manager, text, message, col):
    with pytest.raises(StyleError) as e:
        load_style_text(text, manager.registry, "t.style")
    assert e.value.message.startswith(message), e.value.message
    assert (e.value.loc.line, e.value.loc.col) == (1, col)


def test_a_minus_after_a_value_is_still_a_subtraction(manager):
    # commas separate a pattern's lengths: `1px - 0.5px` stays one width, not two values
    res = render_cube(manager, 'layer a { stroke width 1px - 0.5px dash 3px, 1px }')
    assert {p.get("stroke-width") for p in _paths(res.text)} == {"0.5"}


# -- a dash that varies along a stroke (issue 13) -------------------------------------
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


# -- dashes and caps on variable-width and variable-opacity strokes (issue 13) --------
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
