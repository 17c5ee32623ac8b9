"""The checker: names with suggestions, types and units, ranges, --set, includes, limits."""
from __future__ import annotations

import pytest

from stylekit.dsl.load import load_style, load_style_text
from stylekit.errors import StyleError


def err(manager, text, **kw):
    with pytest.raises(StyleError) as e:
        load_style_text(text, manager.registry, "t.style", **kw)
    return e.value


@pytest.mark.parametrize("text,message,hint,col", [
    ("pipeline { contorus: crease }", "unknown stage 'contorus'", "'contours'", 12),
    ("pipeline { contours: sihlouette }", "unknown contours algorithm 'sihlouette'",
     "'silhouette'", 22),
    ("pipeline { contours: crease(angel = 40deg) }", "has no parameter 'angel'", "'angle'", 29),
    ("layer a { select curvatur > 1 }", "unknown name 'curvatur'", "'curvature'", 18),
    ("layer a { stroke width taperr(u, 0.2) }", "unknown function 'taperr'", "'taper'", 24),
    ("layer a { stroke color blak }", "unknown name 'blak'", "'black'", 24),
    ("layer a { select kind in {silhuette} }", "unknown kind 'silhuette'", "'silhouette'", 27),
    ("layer a { stroke cap rund }", "cap is one of butt, round, square", "'round'", 22),
])
def test_unknown_names_suggest_the_nearest(manager, text, message, hint, col):
    e = err(manager, text)
    assert message in e.message and hint in e.hint and e.loc.col == col


@pytest.mark.parametrize("text,message", [
    ("layer a { stroke width 40deg }", "width takes a number in px, got a number in deg"),
    ("layer a { stroke width 2px * 3px }", "cannot multiply px by px"),
    ("layer a { stroke width 1px + 1 }", "'+' needs the same unit on both sides: px and none"),
    ("layer a { stroke opacity 2px }", "opacity takes a plain number, got a number in px"),
    ("layer a { stroke color 3px }", "color takes a colour"),
    ("layer a { select u }", "select needs a condition"),
    ("layer a { select u > 2px }", "'>' needs the same unit on both sides"),
    ("layer a { stroke width if u < 0.5 then 1px else 2deg }", "'then' gives"),
    ("layer a { stroke color mix(#000, 1px, u) }", "mix() blends two numbers"),
    ("layer a { stroke width sin(2px) * 1px }", "sin() takes deg or a plain number"),
    ("layer a { stroke width clamp(u, 0px, 1px) }", "clamp() needs one unit"),
    ("pipeline { visibility: ray(spacing = 2deg) }", "'spacing' takes a number in px"),
    ("pipeline { contours: crease(angle = 400deg) }", "out of range [0, 180]deg"),
    ("pipeline { chaining: chain, chain }", "stage 'chaining' takes one algorithm"),
    ("param w = 3px range 0px to 2px", "parameter 'w' = 3px is outside its range"),
    ("param w = 3px range 0deg to 2deg", "range of 'w' is a number in deg"),
    ("param w = u", "unknown name (only params and constants here) 'u'"),
    ("regions { fill lite #fff }", "unknown region class 'lite'"),
    ("regions { bands 0.5px }", "bands are plain numbers"),
    ("layer a { stroke width 1px }\nlayer b { stroke width 1px } layer c { offset along normal "
     "by 1deg }", "offset takes a number in px"),
])
def test_wrong_types_and_units(manager, text, message):
    assert message in err(manager, text).message


def test_set_overrides_are_type_and_range_checked(manager):
    st = load_style("ink", manager.registry, {"width": "3px", "ink": "#ff0000"})
    assert st.params["width"] == 3.0 and list(st.params["ink"]) == [1, 0, 0, 1]
    for sets, message in [({"widht": "2px"}, "no parameter 'widht'; did you mean 'width'"),
                          ({"width": "2deg"}, "'width' takes a number in px, got a number in deg"),
                          ({"width": "40px"}, "'width' = 40px is outside its range"),
                          ({"width": "2px +"}, "--set width=2px +: not a value")]:
        with pytest.raises(StyleError, match=message.replace("(", r"\(").replace("+", r"\+")):
            load_style("ink", manager.registry, sets)


def test_params_flow_into_algorithm_arguments(manager):
    st = load_style("ink", manager.registry, {"crease_angle": "150deg"})
    crease = dict((c.name, c.params) for c in st.pipeline["contours"])["crease"]
    assert crease["angle"] == pytest.approx(150.0)


def test_extends_overrides_and_use_mixes_in(manager, tmp_path):
    (tmp_path / "base.style").write_text('style "base"\nparam w = 1px\nlayer a { stroke width w }'
                                         '\nlayer b { stroke width 2px }')
    (tmp_path / "mix.style").write_text('param k = 0.5\nlayer m { stroke width k * 1px }\n'
                                        'pipeline { chaining: chain(split_angle = 10deg) }')
    child = tmp_path / "child.style"
    child.write_text('style "child"\nextends "base"\nuse "mix"\nparam w = 3px\n'
                     'layer b { stroke width 5px }')
    st = load_style(str(child), manager.registry)
    assert st.name == "child" and st.params == {"w": 3.0, "k": 0.5}
    assert [lay.name for lay in st.layers] == ["a", "b", "m"]
    # use brings params and layers, not the pipeline: chaining stays the default's
    from stylekit.model.style import default_style
    default = default_style().pipeline["chaining"][0].params["split_angle"]
    assert st.pipeline["chaining"][0].params["split_angle"] == default != 10.0


def test_include_cycles_and_missing_includes(manager, tmp_path):
    (tmp_path / "a.style").write_text('extends "b"')
    (tmp_path / "b.style").write_text('\n\nextends "a.style"')
    with pytest.raises(StyleError) as e:
        load_style(str(tmp_path / "a.style"), manager.registry)
    assert "include cycle: a.style -> b.style -> a.style" in str(e.value)
    assert e.value.loc.line == 3 and "extends \"a.style\"" in str(e.value)
    (tmp_path / "c.style").write_text('use "nothere"')
    with pytest.raises(StyleError, match="cannot find style 'nothere'"):
        load_style(str(tmp_path / "c.style"), manager.registry)


def test_include_depth_and_layer_count_limits(manager, tmp_path):
    for i in range(20):
        (tmp_path / f"s{i}.style").write_text(f'extends "s{i + 1}"' if i < 19 else "")
    with pytest.raises(StyleError, match="includes nest deeper than 16"):
        load_style(str(tmp_path / "s0.style"), manager.registry)
    many = "\n".join(f"layer l{i} {{ stroke width 1px }}" for i in range(300))
    with pytest.raises(StyleError, match="more than 256 layers"):
        load_style_text(many, manager.registry, "many.style")


def test_unknown_style_name_suggests_builtin(manager):
    with pytest.raises(StyleError, match="no such style file or built-in style; did you mean "
                                         "'ink'"):
        load_style("inkk", manager.registry)


def test_styles_compare_by_value(manager):
    # a style's resolved colour params are arrays; == compares them by value, not by
    # raising numpy's "truth value of an array is ambiguous"
    from stylekit.dsl.load import builtin_styles, load_style
    for spec in builtin_styles():
        name = getattr(spec, "name", spec)
        assert load_style(name, manager.registry) == load_style(name, manager.registry), name
    red = load_style("ink", manager.registry, overrides={"ink": "#ff0000"})
    assert red != load_style("ink", manager.registry)
    assert red == load_style("ink", manager.registry, overrides={"ink": "#f00"})
    assert load_style("ink", manager.registry) != load_style("brush", manager.registry)
