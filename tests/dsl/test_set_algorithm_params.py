"""--set STAGE.PARAM=VALUE (and STAGE.ALGORITHM.PARAM) sets a parameter of the algorithm
the style chose, checked like an argument written in the style."""
from __future__ import annotations

import pytest
from helpers import run_cli

from stylekit.dsl.load import load_style, load_style_text
from stylekit.errors import StyleError

TWO_LEVEL_SETS = """
pipeline {
  contours: silhouette, isophote(value = 0.2), crease
  visibility: voting
}
"""


def _params(style, stage, i=0):
    return style.choices(stage)[i].params


def test_stage_param_sets_the_chosen_algorithm(manager):
    st = load_style("ink", manager.registry, {"visibility.tolerance": "2px",
                                              "contours.angle": "150deg"})
    assert _params(st, "visibility")["tolerance"] == 2.0  # ray: the default stage choice
    assert _params(st, "contours", 1)["angle"] == pytest.approx(150.0)
    # the style's own arguments and the other defaults stay
    assert _params(st, "visibility")["spacing"] == 0.5
    assert load_style("ink", manager.registry).choices("visibility")[0].params[
        "tolerance"] == 1.0


def test_stage_algorithm_param_and_every_value_type(manager):
    st = load_style_text(TWO_LEVEL_SETS, manager.registry, "t.style", {
        "contours.isophote.value": "-0.5", "contours.crease.which": "convex",
        "visibility.voting.samples": "12", "visibility.radius": "0.5px"})
    assert _params(st, "contours", 1)["value"] == -0.5
    assert _params(st, "contours", 2)["which"] == "convex"
    assert _params(st, "visibility")["samples"] == 12
    assert isinstance(_params(st, "visibility")["samples"], int)
    assert _params(st, "visibility")["radius"] == 0.5
    st = load_style("hidden-lines", manager.registry, {"visibility.hidden": "off"})
    assert _params(st, "visibility")["hidden"] is False


def test_an_override_wins_over_the_style_argument_and_may_name_a_style_param(manager):
    # ink writes crease(angle = crease_angle); the override replaces the argument
    st = load_style("ink", manager.registry, {"crease_angle": "100deg",
                                              "contours.crease.angle": "120deg"})
    assert _params(st, "contours", 1)["angle"] == pytest.approx(120.0)
    st = load_style("ink", manager.registry, {"visibility.tolerance": "width"})
    assert _params(st, "visibility")["tolerance"] == 1.0  # ink's width is 1px


@pytest.mark.parametrize("override,message", [
    ({"visibility.tolerance": "2"}, "--set visibility.tolerance=2: 'tolerance' takes a "
                                    "number in px, got a plain number"),
    ({"visibility.tolerance": "200px"}, "--set visibility.tolerance=200px: parameter "
                                        "'tolerance' = 200px is out of range"),
    ({"visibility.refine": "2.5"}, "takes a whole number, got 2.5"),
    ({"visibility.hidden": "2"}, "'hidden' takes on/off"),
    ({"contours.crease.which": "convx"}, "must be one of both, convex, concave; got 'convx'; "
                                         "did you mean 'convex'?"),
    ({"visibility.tolrance": "2px"}, "no visibility algorithm the style uses (ray) has a "
                                     "parameter 'tolrance'; did you mean 'tolerance'?"),
    ({"visiblity.tolerance": "2px"}, "unknown stage 'visiblity'; did you mean 'visibility'?"),
    ({"contours.creese.angle": "1deg"}, "the style's contours stage does not use 'creese' "
                                        "(it uses silhouette, crease, border, intersection); "
                                        "did you mean 'crease'?"),
    ({"contours.silhouette.angle": "1deg"}, "contours algorithm 'silhouette' has no "
                                            "parameter 'angle' (parameters: none)"),
    ({"cleanup.merge_distance": "1px"}, "the style selects no cleanup algorithm"),
    ({"a.b.c.d": "1"}, "an algorithm parameter is STAGE.PARAM or STAGE.ALGORITHM.PARAM"),
    ({"visibility.tolerance": "2px +"}, "--set visibility.tolerance=2px +: "),
    ({"tolerance": "2px"}, "the style has no parameter 'tolerance' (parameters: ink, width, "
                           "crease_angle, crease_size); an algorithm's parameter is --set "
                           "visibility.tolerance=..."),
])
def test_bad_overrides_say_what_and_where(manager, override, message):
    with pytest.raises(StyleError) as e:
        load_style("ink", manager.registry, override)
    assert message in str(e.value)
    assert e.value.loc is None  # no caret into a one-line pseudo-file


def test_ambiguous_stage_param_asks_for_the_algorithm(manager):
    text = "pipeline {\n  contours: isophote(value = 0.2), isophote(value = 0.6)\n}\n"
    with pytest.raises(StyleError, match="several algorithms with 'value'; give one of "
                                         r"contours\.isophote\.value"):
        load_style_text(text, manager.registry, "t.style", {"contours.value": "0.1"})
    with pytest.raises(StyleError, match="uses 'isophote' 2 times"):
        load_style_text(text, manager.registry, "t.style", {"contours.isophote.value": "0.1"})


def test_the_command_line_renders_with_an_algorithm_override(tmp_path):
    out = tmp_path / "d.svg"
    small = ("--size", "400x300")
    r = run_cli("render", "--demo", *small, "--style", "ink", "--set",
                "contours.crease.angle=170deg", "--set", "visibility.tolerance=2px", "-o", out)
    assert r.returncode == 0, r.stderr
    plain = tmp_path / "p.svg"
    assert run_cli("render", "--demo", *small, "--style", "ink", "-o", plain).returncode == 0
    assert out.read_text() != plain.read_text()  # more creases at 170 degrees
    r = run_cli("render", "--demo", *small, "--style", "ink", "--set",
                "visibility.tolerance=2", "-o", out)
    assert r.returncode == 4 and r.stderr.strip().endswith(
        "'tolerance' takes a number in px, got a plain number")
