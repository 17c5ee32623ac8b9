"""The lark internals stylekit.dsl.parser._tune relies on (lark is pinned exactly in
pyproject.toml for them).  When a lark or lark-cython upgrade changes them, the parser
stays correct but silently loses its speed-up: these tests fail instead, naming what
changed, so the pin is moved only together with _tune."""
from __future__ import annotations

import functools
from importlib.metadata import version

import pytest
from lark.grammar import Rule
from lark.parse_tree_builder import (ChildFilterLALR, ChildFilterLALR_NoPlaceholders,
                                     ExpandSingleChild)

from stylekit.dsl import parser as P


def test_lark_is_the_pinned_version():
    assert version("lark") == "1.3.1"


def test_rule_is_the_class_fast_rule_replaces():
    assert {"origin", "expansion"} <= set(Rule.__slots__)
    assert Rule.__eq__ is not object.__eq__  # what _FastRule makes an identity test


@pytest.mark.parametrize("use_cython", [False, True])
def test_tune_finds_the_parse_table_and_fuses_every_callback(use_cython):
    if use_cython and P.lark_cython is None:
        pytest.skip("lark-cython not installed")
    parser = P.Lark(P.GRAMMAR.read_text(), parser="lalr", transformer=P._BUILDER,
                    **({"_plugins": P.lark_cython.plugins} if use_cython else {}))
    inner = parser.parser.parser
    table = getattr(inner, "_parse_table", None) or getattr(inner, "parse_table", None)
    assert isinstance(table.states, dict)
    callbacks = inner.parser_conf.callbacks
    assert isinstance(callbacks, dict) and all(isinstance(k, Rule) for k in callbacks)
    # the wrappers' fields _fuse reads
    for cb in callbacks.values():
        if type(cb) is ChildFilterLALR:
            assert all(hasattr(cb, a) for a in ("to_include", "append_none", "node_builder"))
        elif type(cb) in (ChildFilterLALR_NoPlaceholders, ExpandSingleChild):
            assert hasattr(cb, "node_builder")
    # every callback is a wrapper chain _fuse knows, ending in the builder or lark's
    # default callback (a functools.partial of default_callback)
    unknown = [str(r) for r, cb in callbacks.items() if P._fuse(cb) is None]
    assert not unknown, f"callbacks _fuse does not recognise: {unknown[:5]}"
    assert any(isinstance(cb, functools.partial) or type(cb) in (
        ChildFilterLALR, ChildFilterLALR_NoPlaceholders, ExpandSingleChild)
        for cb in callbacks.values())
    assert P._tune(parser) is True
    rules = [a[1] for acts in table.states.values() for a in acts.values()
             if isinstance(a[1], Rule)]
    assert rules and all(type(r) is P._FastRule for r in rules)
    assert all(type(r.origin.name) is str for r in rules)
    # and the tuned parser still builds the AST
    tree = P.parse('layer ink { stroke width 1px * taper(u, 0.2) }', "t.style", parser)
    assert tree.layers[0].name == "ink"


def test_the_shared_parsers_are_tuned():
    for p in (P.get_parser(), P.error_parser()):
        inner = p.parser.parser
        table = getattr(inner, "_parse_table", None) or getattr(inner, "parse_table", None)
        assert all(type(a[1]) is P._FastRule for acts in table.states.values()
                   for a in acts.values() if isinstance(a[1], Rule))
