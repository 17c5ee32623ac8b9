"""Style errors (issue 13): check refuses what render refuses, messages that read well,
syntax error positions, every override a built-in style's header suggests is accepted,
independent errors all reported."""
from __future__ import annotations

import re
from dataclasses import replace

import pytest
from helpers import run_cli

from stylekit.dsl.load import builtin_styles, load_style, load_style_text
from stylekit.dsl.parser import parse
from stylekit.errors import StyleError, StyleSyntaxError

# -- check runs render's checks, with --set -----------------------------------------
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


# -- messages -----------------------------------------------------------------------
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


# -- syntax errors ------------------------------------------------------------------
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


# -- every override a built-in style's header suggests is accepted ------------------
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


# -- the style writer's messages (issue 22) -----------------------------------------
def test_an_unclosed_brace_mid_file_names_that_brace():
    e = _syntax('style "b"\nlayer ink {\n  stroke width 1px\n\nlayer two {\n'
                '  stroke width 2px\n}\n')
    assert "the '{' at line 2, column 11 is not closed before 'layer'" in e.message
    assert "geom" not in e.message and (e.loc.line, e.loc.col) == (5, 1)


def test_a_dash_pattern_without_commas_says_to_use_commas():
    e = _syntax("layer a {\n  stroke width 1px dash 4px 2px\n}\n")
    assert e.hint == "dash lengths are separated by commas: dash 4px, 2px"
    assert _syntax("layer a { stroke width 2px 3px }").hint is None


def test_a_stroke_with_a_colon_is_not_told_it_has_no_property():
    e = _syntax("layer a {\n  stroke: width 1px color #000 opacity 1\n}\n")
    assert e.message.startswith("no ':' after stroke") and "at least one" not in e.message
    assert (e.loc.line, e.loc.col) == (2, 9)


def test_a_number_is_not_offered_a_colour_name(manager):
    text = 'style "w"\nlayer ink {\n  stroke width value color #000000\n}\n'
    with pytest.raises(StyleError) as e:
        load_style_text(text, manager.registry)
    assert "unknown name 'value'" in e.value.message and "blue" not in str(e.value.hint)
    with pytest.raises(StyleError) as e:
        load_style_text(text.replace("width value color #000000", "color bleu"),
                        manager.registry)
    assert e.value.hint == "did you mean 'blue'?"
