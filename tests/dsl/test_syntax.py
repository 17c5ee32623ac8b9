"""Syntax: the grammar is LALR-clean, every error example gives its label and location."""
from __future__ import annotations

import pytest
from lark import Lark

from stylekit.dsl.parser import GRAMMAR, SYNTAX_EXAMPLES, parse
from stylekit.errors import StyleSyntaxError


def test_grammar_has_no_collisions():
    Lark(GRAMMAR.read_text(), parser="lalr", strict=True)  # needs interegular


CASES = [(label, s) for label, snippets in SYNTAX_EXAMPLES for s in snippets]


@pytest.mark.parametrize("label,snippet", CASES, ids=[s for _, s in CASES])
def test_each_example_snippet_gives_its_label(label, snippet):
    with pytest.raises(StyleSyntaxError) as e:
        parse(snippet, "x.style")
    assert e.value.message.startswith(label + ":")


def test_error_names_file_line_column_with_the_source_line_and_a_caret():
    src = 'style "demo"\n\nlayer ink {  stroke width 2px 3px }\n'
    with pytest.raises(StyleSyntaxError) as e:
        parse(src, "styles/demo.style")
    e.value.source = src
    lines = str(e.value).splitlines()
    assert lines[0].startswith("styles/demo.style:3:31: error: two values without an "
                               "operator between them: unexpected '3'; expected ")
    assert lines[1] == "    layer ink {  stroke width 2px 3px }"
    assert lines[2] == "    " + " " * 30 + "^"


def test_labels_hold_after_other_statements():
    src = 'style "a"\nparam w = 1px\npipeline { contours: silhouette }\nlayer a { width 2px }'
    with pytest.raises(StyleSyntaxError) as e:
        parse(src, "a.style")
    assert e.value.message.startswith("a layer statement must start with select, stroke")
    assert (e.value.loc.line, e.value.loc.col) == (4, 11)


def test_end_of_file_points_after_the_last_character():
    with pytest.raises(StyleSyntaxError) as e:
        parse("layer ink {\n  stroke width 1px\n", "a.style")
    assert e.value.message.startswith("unclosed block")
    assert (e.value.loc.line, e.value.loc.col) == (2, 19)


def test_values_and_comments():
    f = parse('// header\nstyle "a\\"b" // trailing\nparam c = #abc\nparam d = 50%\n'
              'param e = -1.5e1px\nlayer x { select kind in {shadow-boundary, crease} and '
              'not (u < 0.5 or s >= 3px) }', "a.style")
    assert f.name.value == 'a"b'
    assert f.params[0].default.rgba == (0xaa / 255, 0xbb / 255, 0xcc / 255, 1.0)
    assert f.params[1].default.value == 0.5 and f.params[1].default.unit == ""
    assert f.params[2].default.operand.value == 15.0
    assert f.layers[0].select.left.right.items == ("shadow-boundary", "crease")


def test_hostile_limits():
    with pytest.raises(StyleSyntaxError, match="larger than 256 KiB"):
        parse("// " + "x" * 300_000, "big.style")
    deep = "layer a { stroke width " + "(" * 200 + "1px" + ")" * 200 + " }"
    with pytest.raises(StyleSyntaxError, match="nests deeper than 64"):
        parse(deep, "deep.style")
    with pytest.raises(StyleSyntaxError, match="bad colour '#12345'"):
        parse("param c = #12345", "c.style")


def test_operator_chains_are_limited_at_their_location():
    # no parentheses: the depth comes from the chain itself; the error points into it
    chain = "layer a { stroke width " + " + ".join(["1px"] * 100) + " }"
    with pytest.raises(StyleSyntaxError, match="nests deeper than 64") as e:
        parse(chain, "chain.style")
    assert e.value.loc.line == 1 and e.value.loc.col == len("layer a { stroke width ") + 1
    with pytest.raises(StyleSyntaxError, match="nests deeper than 64"):
        parse("param x = " + "- " * 100 + "1", "neg.style")
    parse("param x = " + "- " * 60 + "1", "neg.style")  # within the limit


def test_cython_and_pure_lark_parsers_agree():
    """lark-cython runs the parse loop in C; the pure-lark fallback must give the same
    AST and the same errors."""
    pytest.importorskip("lark_cython")
    import sys
    from pathlib import Path

    from stylekit.dsl.parser import build_parser
    sys.path.insert(0, str(Path(__file__).parents[2] / "benchmarks"))
    from style_parse import make_style

    fast, pure = build_parser(use_cython=True), build_parser(use_cython=False)
    texts = [p.read_text() for p in sorted(Path(GRAMMAR).parent.parent.glob("styles/*.style"))]
    texts.append(make_style())
    for text in texts:
        a, b = parse(text, "s.style", fast), parse(text, "s.style", pure)
        assert a == b and repr(a) == repr(b)
        assert [lay.loc for lay in a.layers] == [lay.loc for lay in b.layers]
    for _, snippet in CASES + [("", "layer a { stroke width 1px @ }")]:
        msgs = []
        for p in (fast, pure):
            with pytest.raises(StyleSyntaxError) as e:
                parse(snippet, "e.style", p)
            msgs.append(str(e.value))
        assert msgs[0] == msgs[1]


@pytest.mark.parametrize("text, value", [
    ("2 ^ 3 ^ 2", 512.0), ("-2 ^ 2", -4.0), ("2 ^ -1", 0.5), ("1 - 2 - 3", -4.0),
    ("8 / 4 / 2", 1.0), ("1 + 2 * 3 ^ 2", 19.0), ("(1 + 2) * 3", 9.0), ("- - 3", 3.0),
    ("if 1 < 2 then 10 else 20 + 1", 10.0), ("if 1 > 2 then 10 else 20 + 1", 21.0),
    ("not 1 < 2 or 3 > 2", 1.0), ("not (1 < 2 or 3 > 2)", 0.0), ("1 < 2 and not 2 < 1", 1.0),
    ("1 + 2 < 2 * 2", 1.0), ("- 1 < 0", 1.0),
])
def test_operators_group_by_precedence(text, value):
    """The flat operator run is grouped by precedence in the AST builder: the values
    are what the language page's precedence list says."""
    import numpy as np

    from stylekit.dsl.evaluate import Env, evaluate
    expr = parse(f"param p = {text}", "p.style").params[0].default
    assert float(np.asarray(evaluate(expr, Env()), float)) == value


@pytest.mark.parametrize("text, message, at", [
    ("0.2 < u < 0.8", "comparisons do not chain", "< 0.8"),
    ("u < not v", "'not' cannot stand here", "not"),
    ("u in 3", "'in' needs a set of names", "3"),
    ("kind in {silhouette} + 1", "'in' needs a set of names", "silhouette"),
])
def test_operator_misuse_is_located(text, message, at):
    head = "layer a { select "
    with pytest.raises(StyleSyntaxError, match=message) as e:
        parse(f"{head}{text} }}\n", "op.style")
    assert (e.value.loc.line, e.value.loc.col) == (1, len(head) + text.index(at) + 1)
