"""The language reference's examples: one per attribute, function, property and kind, and
each one a statement a style accepts."""
from __future__ import annotations

from pathlib import Path

import pytest

from stylekit.model.curves import KINDS
from stylekit.dsl.load import check_renderable, load_style_text
from stylekit.dsl.names import ATTRIBUTES, EXAMPLES, FUNCTIONS, KIND_DOCS, PROPS

NAMES = [*ATTRIBUTES, *FUNCTIONS, *PROPS, *KINDS]


def test_everything_has_an_example_and_a_kind_doc():
    assert set(NAMES) <= set(EXAMPLES), sorted(set(NAMES) - set(EXAMPLES))
    assert set(KINDS) == set(KIND_DOCS)


@pytest.mark.parametrize("name", NAMES)
def test_the_example_is_accepted_and_renderable(manager, name):
    text = ('style "e"\npipeline {\n  orientation: projected\n'
            '  trimming: medial_axis\n}\nlayer l {\n  ' + EXAMPLES[name] + '\n}\n')
    st = load_style_text(text, manager.registry, "e.style")
    check_renderable(st, manager.registry)
    src = EXAMPLES[name]
    assert name in src or name in ("ribbon-inside", "ribbon-outside") and "ribbon" in src


def test_every_statement_is_listed_with_an_example_that_parses(manager):
    import re

    from stylekit.dsl.names import STATEMENTS
    from stylekit.dsl.parser import parse
    grammar = (Path(__file__).resolve().parents[2] / "stylekit" / "dsl" /
               "style.lark").read_text()
    listed = " ".join(f"{syntax} {meaning}" for syntax, meaning, _ in STATEMENTS)
    # every keyword that starts a statement in the grammar is in the table
    starts = set(re.findall(r'^\??\w+(?:_stmt|_decl|_block)\s*:\s*"(\w+)"', grammar, re.M))
    starts |= {"smooth", "polygonize", "stretch", "chord"}  # the GEOM terminal's words
    assert starts and all(k in listed for k in starts), sorted(k for k in starts
                                                               if k not in listed)
    for syntax, _, example in STATEMENTS:
        text = ('layer l {\n  ' + example + '\n}\n') if syntax.startswith("  ") \
            else (example + '\n')
        parse(text, "e.style")
        load_style_text(text, manager.registry, "e.style")
