"""``.style`` text -> :class:`~stylekit.dsl.ast.StyleFile`, with readable syntax errors.

The grammar (``style.lark`` beside this file, also ``grammar/style.lark`` in the repo) is
built once per process with ``parser="lalr"`` and positions kept.  A syntax error is a
:class:`~stylekit.errors.StyleSyntaxError` whose label comes from
:data:`SYNTAX_EXAMPLES` (lark's ``match_examples``), else from the tokens lark expected.
"""
from __future__ import annotations

import functools
import re
from pathlib import Path

from lark import Lark, Token, Transformer, v_args
from lark.exceptions import UnexpectedCharacters, UnexpectedEOF, UnexpectedInput, VisitError

from ..errors import StyleSyntaxError
from . import ast as A

GRAMMAR = Path(__file__).with_name("style.lark")
#: Hostile-input limits (a style is small text; these stop pathological files early).
MAX_FILE_BYTES = 256 * 1024
MAX_EXPR_DEPTH = 64

#: (label, snippets that produce it).  Each snippet is tested to give its label
#: (tests/dsl/test_errors.py), so a missing comma here cannot merge two examples.
SYNTAX_EXAMPLES = [
    ("missing '{' after a layer name", ["layer ink stroke width 1px }", "layer ink select"]),
    ("unclosed block: missing '}'", ["layer ink { stroke width 1px", "pipeline { contours: ray",
                                     "regions { bands 0.5"]),
    ("stage needs ':' before its algorithms", ["pipeline { contours silhouette }"]),
    ("parameter needs '=' and a value", ["param width 3px", "param width ="]),
    ("a layer statement must start with select, stroke, ribbon or offset",
     ["layer ink { width 2px }", "layer ink { colour #000 }",
      "layer a { stroke width 1px colour #000 }"]),
    ("ribbon needs a side: inside, outside or both", ["layer a { ribbon width 2px }"]),
    ("stroke needs at least one property: color, width, opacity, cap, join or dash",
     ["layer a { stroke }", "layer a { stroke 2px }"]),
    ("expression is incomplete", ["layer a { stroke width 2px * }", "layer a { select u < }",
                                  "layer a { stroke width (1px + 2px }"]),
    ("two values without an operator between them", ["layer a { stroke width 2px 3px }"]),
    ("algorithm arguments are name = value", ["pipeline { contours: crease(40deg) }"]),
    ("unexpected text at the top level: expected style, description, extends, use, seed, "
     "param, pipeline, layer or regions", ["stroke width 1px", "layers ink { }"]),
    ("strings need double quotes", ["style 'ink'", "style ink"]),
]


@functools.lru_cache(maxsize=1)
def get_parser() -> Lark:
    """The LALR parser, built once."""
    return Lark(GRAMMAR.read_text(), parser="lalr")  # lark >= 1: [optional] gives None


def _loc(file, tok) -> A.Loc:
    return A.Loc(file, tok.line, tok.column, tok.end_line, tok.end_column)


def _span(file, *items) -> A.Loc:
    """The source span from the first to the last located item (tokens or nodes).

    Locations come from tokens rather than lark's ``propagate_positions``: that halves
    parse time, and the parser is the cost of checking a style."""
    locs = []
    for it in items:
        if isinstance(it, Token):
            locs.append(_loc(file, it))
        elif isinstance(it, A.Node) and it.loc is not None:
            locs.append(it.loc)
        elif isinstance(it, tuple) and len(it) == 2 and isinstance(it[1], A.Node):
            locs.append(it[1].loc)
    if not locs:
        return A.Loc(file, 1, 1, 1, 1)
    a, b = locs[0], locs[-1]
    return A.Loc(file, a.line, a.col, b.end_line, b.end_col)


_ESCAPES = {"n": "\n", "t": "\t", '"': '"', "\\": "\\"}


def _unquote(tok: str) -> str:
    """A STRING token's text: \\n, \\t, \\" and \\\\ are escapes; any other backslash stays."""
    return re.sub(r'\\(.)', lambda m: _ESCAPES.get(m.group(1), m.group(0)), tok[1:-1])


def parse_color(text: str):
    """``#rgb``, ``#rgba``, ``#rrggbb`` or ``#rrggbbaa`` -> (r, g, b, a) in 0..1, or None."""
    h = text[1:]
    if len(h) in (3, 4):
        h = "".join(c * 2 for c in h)
    if len(h) not in (6, 8):
        return None
    try:
        vals = [int(h[i:i + 2], 16) / 255.0 for i in range(0, len(h), 2)]
    except ValueError:
        return None
    return tuple(vals + [1.0] * (4 - len(vals)))


@v_args(inline=True)
class _ToAst(Transformer):
    """Rule methods named after the grammar's rules and aliases."""

    def __init__(self, file):
        super().__init__()
        self.file = file

    def L(self, *items):
        return _span(self.file, *items)

    # expressions
    def number(self, num, unit=None):
        v, u = float(num), str(unit) if unit is not None else ""
        if u == "%":
            v, u = v / 100.0, ""
        return A.Num(self.L(num, unit), v, u)

    def color(self, tok):
        rgba = parse_color(str(tok))
        if rgba is None:
            raise StyleSyntaxError(f"bad colour '{tok}' (use #rgb, #rgba, #rrggbb or "
                                   f"#rrggbbaa)", _loc(self.file, tok))
        return A.Color(self.L(tok), rgba)

    def string(self, tok):
        return A.Str(self.L(tok), _unquote(str(tok)))

    def true(self, tok):
        return A.Bool(self.L(tok), True)

    def false(self, tok):
        return A.Bool(self.L(tok), False)

    def name(self, tok):
        return A.Name(self.L(tok), str(tok))

    def call(self, fn, *args):
        return A.Call(self.L(fn, *args), str(fn), tuple(a for a in args if a is not None),
                      _loc(self.file, fn))

    def set(self, *items):
        items = [i for i in items if i is not None]
        return A.TagSet(self.L(*items), tuple(str(i) for i in items),
                        tuple(_loc(self.file, i) for i in items))

    def neg(self, x):
        return A.Unary(self.L(x), "-", x)

    def not_(self, x):
        return A.Unary(self.L(x), "not", x)

    def binary(self, a, op, b):
        return A.Binary(self.L(a, b), str(op), a, b)

    def pow(self, a, b):
        return A.Binary(self.L(a, b), "^", a, b)

    def compare(self, a, op, b):
        return A.Binary(self.L(a, b), str(op), a, b)

    def member(self, a, s):
        return A.Binary(self.L(a, s), "in", a, s)

    def and_(self, a, b):
        return A.Binary(self.L(a, b), "and", a, b)

    def or_(self, a, b):
        return A.Binary(self.L(a, b), "or", a, b)

    def cond(self, test, then, other):
        return A.Cond(self.L(test, other), test, then, other)

    # statements
    def arg(self, name, value):
        return A.Arg(self.L(name, value), str(name), value)

    # name-led statements are located at their name: that is what an error points at
    def algo_call(self, name, *args):
        return A.AlgoCall(_loc(self.file, name), str(name),
                          tuple(a for a in args if a is not None))

    def stage_decl(self, stage, *algos):
        return A.StageDecl(_loc(self.file, stage), str(stage), algos)

    def param_decl(self, name, default, _range=None, lo=None, _to=None, hi=None):
        return A.ParamDecl(self.L(name, default), str(name), default, lo, hi)

    def prop(self, name, value):
        return A.Prop(self.L(name, value), str(name), value)

    def select_stmt(self, e):
        return ("select", e)

    def stroke_stmt(self, *props):
        return A.StrokeOp(self.L(*props), props)

    def ribbon_stmt(self, side, *props):
        return A.RibbonOp(self.L(side, *props), str(side), props)

    def offset_stmt(self, e):
        return A.OffsetOp(self.L(e), e)

    def layer_block(self, name, *stmts):
        select = None
        ops = []
        for s in stmts:
            if isinstance(s, tuple):
                if select is not None:
                    raise StyleSyntaxError(f"layer '{name}' has two select statements; join "
                                           f"them with 'and'", s[1].loc)
                select = s[1]
            else:
                ops.append(s)
        return A.LayerDecl(self.L(name), str(name), select, tuple(ops))

    def pattern(self, call):
        return ("pattern", call)

    def fill_stmt(self, cls, color, *items):
        pattern, props = None, []
        for it in items:
            if isinstance(it, tuple):
                pattern = it[1]
            else:
                props.append(it)
        return A.FillDecl(self.L(cls), str(cls), color, pattern, tuple(props))

    def bands_stmt(self, *values):
        return ("bands", values)

    def regions_block(self, *stmts):
        bands = tuple(v for s in stmts if isinstance(s, tuple) for v in s[1])
        fills = tuple(s for s in stmts if isinstance(s, A.FillDecl))
        return A.RegionsDecl(self.L(*bands, *fills), bands, fills)

    def pipeline_block(self, *stages):
        return ("pipeline", stages)

    def style_decl(self, s):
        return ("style", A.Str(_loc(self.file, s), _unquote(str(s))))

    def desc_decl(self, s):
        return ("description", A.Str(_loc(self.file, s), _unquote(str(s))))

    def extends_decl(self, s):
        return ("extends", A.Str(_loc(self.file, s), _unquote(str(s))))

    def use_decl(self, s):
        return ("use", A.Str(_loc(self.file, s), _unquote(str(s))))

    def seed_decl(self, n):
        return ("seed", A.Num(_loc(self.file, n), float(n), ""))

    def start(self, *items):
        kw = {"extends": [], "uses": [], "params": [], "stages": [], "layers": []}
        seen = {}
        for it in items:
            if isinstance(it, A.ParamDecl):
                kw["params"].append(it)
            elif isinstance(it, A.LayerDecl):
                kw["layers"].append(it)
            elif isinstance(it, A.RegionsDecl):
                if "regions" in seen:
                    raise StyleSyntaxError("a style has one regions block", it.loc)
                kw["regions"] = seen["regions"] = it
            else:
                key, val = it
                if key == "pipeline":
                    kw["stages"].extend(val)
                elif key in ("extends", "use"):
                    kw["extends" if key == "extends" else "uses"].append(val)
                else:
                    if key in seen:
                        raise StyleSyntaxError(f"'{key}' is given twice", val.loc)
                    kw["name" if key == "style" else key] = seen[key] = val
        for k in ("extends", "uses", "params", "stages", "layers"):
            kw[k] = tuple(kw[k])
        return A.StyleFile(A.Loc(self.file, 1, 1, 1, 1), **kw)


def _depth_ok(tree, limit) -> bool:
    stack = [(tree, 0)]
    while stack:
        node, d = stack.pop()
        if d > limit:
            return False
        for c in getattr(node, "children", ()):
            stack.append((c, d + 1))
    return True


def _check_nesting(text: str, file: str) -> None:
    """Refuse parentheses nested deeper than MAX_EXPR_DEPTH (before lark recurses)."""
    depth, line, col, in_str = 0, 1, 0, False
    i, n = 0, len(text)
    while i < n:
        ch = text[i]
        col += 1
        if ch == "\n":
            line, col = line + 1, 0
        elif in_str:
            if ch == "\\":
                i += 1
            elif ch == '"':
                in_str = False
        elif ch == '"':
            in_str = True
        elif ch == "/" and text.startswith("//", i):
            j = text.find("\n", i)
            i = n if j < 0 else j
            continue
        elif ch == "(":
            depth += 1
            if depth > MAX_EXPR_DEPTH:
                raise StyleSyntaxError(f"expression nests deeper than {MAX_EXPR_DEPTH} levels",
                                       A.Loc(file, line, col, line, col + 1))
        elif ch == ")":
            depth = max(0, depth - 1)
        i += 1


def parse(text: str, file: str = "<style>") -> A.StyleFile:
    """Parse style text into the AST; raise StyleSyntaxError with a location on error."""
    if len(text.encode("utf-8", errors="replace")) > MAX_FILE_BYTES:
        raise StyleSyntaxError(f"style file is larger than {MAX_FILE_BYTES // 1024} KiB",
                               A.Loc(file, 1, 1, 1, 1))
    _check_nesting(text, file)
    parser = get_parser()
    try:
        tree = parser.parse(text)
    except UnexpectedInput as e:
        raise _syntax_error(e, text, file) from None
    if not _depth_ok(tree, MAX_EXPR_DEPTH * 2 + 16):
        raise StyleSyntaxError(f"expression nests deeper than {MAX_EXPR_DEPTH} levels",
                               A.Loc(file, 1, 1, 1, 1))
    try:
        return _ToAst(file).transform(tree)
    except VisitError as e:  # never show "Error trying to process rule"
        if isinstance(e.orig_exc, StyleSyntaxError):
            raise e.orig_exc from None
        raise


def _signature(e: UnexpectedInput):
    """(parser state, token type) of an error.  Unlike lark's ``match_examples`` this
    ignores the depth of the parser stack, so a snippet's label also matches the same
    mistake after other statements."""
    state = getattr(getattr(e, "state", None), "position", None)
    tok = getattr(getattr(e, "token", None), "type", None)
    return state, (tok if tok is not None else type(e).__name__)


@functools.lru_cache(maxsize=1)
def _example_signatures() -> tuple:
    out = []
    for label, snippets in SYNTAX_EXAMPLES:
        for snippet in snippets:
            try:
                get_parser().parse(snippet)
            except UnexpectedInput as ex:
                out.append((_signature(ex), label))
    return tuple(out)


def match_label(e: UnexpectedInput) -> str | None:
    """The SYNTAX_EXAMPLES label of the example that failed the same way, or None."""
    sig = _signature(e)
    exact = [label for s, label in _example_signatures() if s == sig]
    if exact:
        return exact[0]
    same_state = [label for s, label in _example_signatures() if s[0] == sig[0]]
    return same_state[0] if same_state else None


def _syntax_error(e: UnexpectedInput, text: str, file: str) -> StyleSyntaxError:
    label = match_label(e)
    line = getattr(e, "line", None) or 1
    col = getattr(e, "column", None) or 1
    width = 1
    if isinstance(e, UnexpectedEOF) or getattr(e, "token", None) is not None and \
            getattr(e.token, "type", "") == "$END":
        lines = text.splitlines() or [""]
        line, col = len(lines), len(lines[-1]) + 1
        found = "the end of the file"
    elif isinstance(e, UnexpectedCharacters):
        found = f"character {text[e.pos_in_stream]!r}"
    else:
        tok = e.token
        width = max(1, len(str(tok)))
        found = f"'{tok}'"
    expected = sorted(getattr(e, "accepts", None) or getattr(e, "expected", None) or [])
    shown = [_terminal_repr(t) for t in expected][:12]
    detail = f"unexpected {found}" + (f"; expected {', '.join(shown)}" if shown else "")
    msg = f"{label}: {detail}" if label else detail
    return StyleSyntaxError(msg, A.Loc(file, line, col, line, col + width))


_TERMINALS = {"LBRACE": "'{'", "RBRACE": "'}'", "LPAR": "'('", "RPAR": "')'", "COLON": "':'",
              "COMMA": "','", "EQUAL": "'='", "NAME": "a name", "TAG": "a name",
              "NUMBER": "a number", "STRING": "a \"string\"", "COLOR": "a #colour",
              "PROP": "a property (color, width, opacity, cap, join, dash)",
              "SIDE": "inside/outside/both", "UNIT": "a unit", "COMP": "a comparison",
              "ADD": "'+'/'-'", "MUL": "'*'/'/'", "MINUS": "'-'", "CIRCUMFLEX": "'^'",
              "$END": "the end of the file"}


def _terminal_repr(name: str) -> str:
    if name in _TERMINALS:
        return _TERMINALS[name]
    return f"'{name.lower()}'"
