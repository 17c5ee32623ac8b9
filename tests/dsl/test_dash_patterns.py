"""Dash patterns (``dash 6px, 2px, 1px, 2px``) and ``dashoffset``: the SVG says them, the
variable-width outline pieces follow them, a renderer draws them, and misuse is an error
at its position."""
from __future__ import annotations

import io
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from helpers import render_cube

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
    res = render_cube(manager, 'layer a { stroke width 3px dash 12px, 4px, 2px, 4px cap butt }')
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
