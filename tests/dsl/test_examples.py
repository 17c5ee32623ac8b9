"""The language reference's examples: one per attribute, function, property and kind, and
each one a statement a style accepts."""
from __future__ import annotations

import pytest

from stylekit.curves import KINDS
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
