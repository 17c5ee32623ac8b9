"""``drop layer NAME``: a style that extends another leaves out one of its layers."""
from __future__ import annotations

import pytest

from stylekit.dsl.load import load_style, load_style_text
from stylekit.errors import StyleError


def test_a_dropped_layer_is_gone_and_the_others_keep_their_order(manager):
    base = [lay.name for lay in load_style("technical-pen", manager.registry).layers]
    assert "hidden" in base
    st = load_style_text('extends "technical-pen"\ndrop layer hidden\n', manager.registry)
    assert [lay.name for lay in st.layers] == [n for n in base if n != "hidden"]


def test_dropping_every_layer_and_adding_one(manager):
    st = load_style_text('extends "hidden-lines"\ndrop layer hidden\ndrop layer ink\n'
                         'layer rim { select kind in {silhouette} stroke width 3px }\n',
                         manager.registry)
    assert [lay.name for lay in st.layers] == ["rim"]


def test_dropping_a_layer_not_inherited_is_an_error_with_a_suggestion(manager):
    with pytest.raises(StyleError) as e:
        load_style_text('extends "technical-pen"\n\ndrop layer hiden\n', manager.registry)
    assert (e.value.loc.line, e.value.loc.col) == (3, 12)
    assert "no inherited layer" in e.value.message and "hidden" in str(e.value)


def test_dropping_and_defining_one_layer_is_an_error(manager):
    with pytest.raises(StyleError) as e:
        load_style_text('extends "ink"\ndrop layer ink\nlayer ink { stroke width 1px }\n',
                        manager.registry)
    assert e.value.loc.line == 2 and "dropped and defined" in e.value.message
