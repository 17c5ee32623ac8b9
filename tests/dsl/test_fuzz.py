"""Fuzzing: random text and mutated valid styles only ever raise StyleError, located."""
from __future__ import annotations

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from stylekit.dsl.load import builtin_styles, load_style_text
from stylekit.errors import StyleError
from stylekit.manager import load_manager

REGISTRY = load_manager(autoload=False).registry
VALID = [p.read_text() for p in builtin_styles().values()] + [
    'style "x"\nparam a = 2px range 1px to 5px\nlayer l { select kind in {crease} and '
    'u < 0.5 or not (s > 3px)\n stroke color mix(#f00, hsl(200, 0.5, 0.5), smoothstep(0, 1, u)) '
    'width if depth < 2wu then a else max(a / 2, 1px) opacity clamp(noise(s / 10px), 0, 1) '
    'dash 2px cap butt join bevel }\nregions { bands 0.3, 0.6 fill lit #fff fill shadow pattern '
    'sketchy(angle = 45deg) color #333 }\npipeline { contours: silhouette, crease(angle = 120deg)'
    ' }',
]
TOKENS = ["{", "}", "(", ")", ",", "=", ":", "px", "deg", "%", "#", '"', "layer", "stroke",
          "width", "select", "param", "in", "and", "if", "then", "else", "-", "*", "/", "^",
          "1", "0.5", "u", "kind", "\n", " ", "pipeline", "contours", "ray", "taper(", "range",
          "to", "extends", "use", "//", "1e999", "nan", "#12", "{silhouette}", "..", "\\"]


def _check(text):
    try:
        load_style_text(text, REGISTRY, "fuzz.style")
    except StyleError as e:
        assert e.loc is not None, str(e)
        assert e.loc.line >= 1 and e.loc.col >= 1
        str(e)  # formatting never fails


@settings(max_examples=1500, deadline=None, suppress_health_check=list(HealthCheck))
@given(st.text(max_size=200))
def test_random_text(text):
    _check(text)


@settings(max_examples=2500, deadline=None, suppress_health_check=list(HealthCheck))
@given(st.sampled_from(VALID), st.lists(st.tuples(st.integers(0, 10_000),
                                                  st.sampled_from(["del", "ins", "rep"]),
                                                  st.sampled_from(TOKENS)), max_size=4))
@pytest.mark.slow
def test_mutated_valid_styles(src, edits):
    text = src
    for pos, kind, tok in edits:
        i = pos % (len(text) + 1)
        if kind == "del":
            text = text[:i] + text[i + len(tok):]
        elif kind == "ins":
            text = text[:i] + tok + text[i:]
        else:
            text = text[:i] + tok + text[i + 1:]
    _check(text)
