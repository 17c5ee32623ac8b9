"""``.style`` text -> :class:`~stylekit.dsl.ast.StyleFile`, with readable syntax errors.

The grammar (``style.lark`` beside this file, also ``grammar/style.lark`` in the repo) is
built once per process with ``parser="lalr"``; the AST is built by the parser itself
(lark's inline ``transformer=``, no intermediate tree), with locations taken from tokens.
An expression is one flat run of operands and operators in the grammar; the builder
groups it by precedence (:data:`INFIX`, :data:`PREFIX`), which saves the parser a chain
of ten unit reductions per operand.
When lark-cython is installed (a declared dependency) it runs the LALR loop in C; pure
lark gives the same AST, only slower.  A syntax error is a
:class:`~stylekit.errors.StyleSyntaxError` whose label comes from
:data:`SYNTAX_EXAMPLES` (matched by parser state), else from the tokens lark expected.
"""
from __future__ import annotations

import contextlib
import functools
import gc
import operator
import re
import threading
from pathlib import Path

from lark import Lark, Token, Transformer
from lark.exceptions import UnexpectedCharacters, UnexpectedEOF, UnexpectedInput
from lark.grammar import Rule
from lark.parse_tree_builder import (ChildFilterLALR, ChildFilterLALR_NoPlaceholders,
                                     ExpandSingleChild)

try:  # the C LALR loop; optional at import so a broken wheel only costs speed
    import lark_cython
except ImportError:  # pragma: no cover - lark_cython is a declared dependency
    lark_cython = None

from stylekit.errors import StyleSyntaxError
from stylekit.hints import did_you_mean
from stylekit.dsl import ast as A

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
    ("stroke needs at least one property: color, width, opacity, cap, join, dash or "
     "dashoffset",
     ["layer a { stroke }", "layer a { stroke 2px }"]),
    ("expression is incomplete", ["layer a { stroke width 2px * }", "layer a { select u < }",
                                  "layer a { stroke width (1px + 2px }"]),
    ("two values without an operator between them", ["layer a { stroke width 2px 3px }"]),
    ("algorithm arguments are name = value", ["pipeline { contours: crease(40deg) }"]),
    ("unexpected text at the top level: expected style, description, extends, use, seed, "
     "param, pipeline, layer or regions", ["stroke width 1px", "layers ink { }"]),
    ("strings need double quotes", ["style 'ink'", "style ink"]),
]


#: Binding power of each infix operator token and of its right operand (tighter binds
#: higher; a right operand bound one lower than its operator makes it right-associative).
COMPARISON = 4
INFIX = {"OR": (1, 1), "AND": (2, 2), "COMP": (COMPARISON, COMPARISON),
         "IN": (COMPARISON, COMPARISON), "ADD": (5, 5), "MUL": (6, 6), "POW": (8, 7)}
#: Prefix operators: the binding power of their operand.  ``not`` takes a comparison
#: (``not a < b`` is ``not (a < b)``), unary minus only a power (``-a^2`` is ``-(a^2)``).
#: A prefix cannot stand where a tighter operand is expected (``a < not b``).
PREFIX = {"NOT": 3, "NEG": 7}

#: Token classes the parser may hand out (lark's, and lark-cython's, which is no str).
TOKEN_TYPES = (Token,) + ((lark_cython.Token,) if lark_cython is not None else ())
_LOCK = threading.Lock()  # the inline transformer holds the current file name


@functools.lru_cache(maxsize=1)
def get_parser() -> Lark:
    """The LALR parser with the AST builder inline, built once."""
    return build_parser(use_cython=lark_cython is not None)


@functools.lru_cache(maxsize=1)
def error_parser() -> Lark:
    """The pure-lark parser that explains syntax errors (built on the first error)."""
    return build_parser(use_cython=False) if lark_cython is not None else get_parser()


def build_parser(use_cython: bool) -> Lark:
    """A new LALR parser with the AST builder inline; ``use_cython`` picks lark-cython's
    parse loop (same grammar, same AST; tests check that the two agree)."""
    plugins = {"_plugins": lark_cython.plugins} if use_cython else {}
    # lark >= 1: [optional] gives None
    parser = Lark(GRAMMAR.read_text(), parser="lalr", transformer=_BUILDER, **plugins)
    _tune(parser)
    return parser


class _FastRule(Rule):
    """A grammar rule compared by identity, in C.  The parse loop checks every reduction
    with ``rule != end_state`` and looks rules up in its callback table; lark's Rule does
    both in Python, a quarter of the parse time.  Within one built parser every rule is
    one object, so identity is equality."""

    __slots__ = ()
    __eq__ = object.__eq__
    __ne__ = object.__ne__
    __hash__ = object.__hash__


def _tune(parser: Lark) -> bool:
    """Speed up the built parser's inner loop without changing what it accepts: rules
    become :class:`_FastRule`, rule names plain ``str`` (the goto table is keyed by str;
    lark's Token is a str subclass whose ``__eq__`` is Python), and each rule's chain of
    lark wrappers becomes one function (:func:`_fuse`).  About 40 % of the parse time
    (the 20 ms target of ``benchmarks/style_parse.py``).

    This reads lark internals (the LALR parse table, the callbacks dict, the
    parse-tree-builder wrapper classes), so lark is pinned to one version in
    pyproject.toml and ``tests/dsl/test_lark_internals.py`` fails when an upgrade changes
    them.  If they are not what this expects, nothing is touched (the parser stays
    correct, only slower).

    :returns: whether the parser was fully tuned (rules retyped and every callback
        fused)."""
    inner = getattr(getattr(parser, "parser", None), "parser", None)
    table = getattr(inner, "_parse_table", None) or getattr(inner, "parse_table", None)
    callbacks = getattr(getattr(inner, "parser_conf", None), "callbacks", None)
    if not isinstance(getattr(table, "states", None), dict) or not isinstance(callbacks, dict):
        return False
    rules = {id(a[1]): a[1] for acts in table.states.values() for a in acts.values()
             if isinstance(a[1], Rule)}
    if not all(type(r) is Rule for r in rules.values()) or \
            not all(isinstance(k, (Rule, str)) for k in callbacks):
        return False
    fused = {rule: _fuse(cb) for rule, cb in callbacks.items()}
    entries = list(callbacks.items())
    all_fused = all(f is not None for f in fused.values())
    if all_fused:
        entries = list(fused.items())
    for r in rules.values():
        r.origin.name = str(r.origin.name)
        r.__class__ = _FastRule
    callbacks.clear()  # re-key: the hash changed; the inner parser holds this same dict
    callbacks.update(entries)
    return all_fused


class _Run(list):
    """The children of an inlined helper rule (lark's ``x*`` and ``x+`` expansions): a
    list, which a fused parent splices in directly, that also answers ``.children`` like
    the Tree lark would have built."""

    __slots__ = ()

    @property
    def children(self):
        return self


def _fuse(callback):
    """One function doing what lark's wrappers around a rule's callback do (drop filtered
    tokens, splice in helper rules, add ``None`` for missing ``[optional]`` parts, return a
    lone child of a ``?rule``, then call the builder method), or None when the wrappers
    are not the known ones.  Four Python calls per reduction become two."""
    f, include, tail, expand1 = callback, None, 0, False
    if type(f) is ChildFilterLALR:
        include, tail, f = tuple(f.to_include), f.append_none, f.node_builder
    elif type(f) is ChildFilterLALR_NoPlaceholders:
        include, f = tuple((i, x, 0) for i, x in f.to_include), f.node_builder
    if type(f) is ExpandSingleChild:
        expand1, f = True, f.node_builder
    if isinstance(f, functools.partial) and getattr(f.func, "__name__", "") == "default_callback":
        if not str(f.args[0]).startswith("_"):
            return callback if expand1 and include is None else None  # a ?rule: one child
        target = _Run
    elif getattr(f, "__self__", None) is _BUILDER and hasattr(f.__func__, "raw"):
        target = functools.partial(f.__func__.raw, _BUILDER)
    else:
        return None
    if include is None:
        picks = None
    elif not include and tail == 0:
        picks = lambda ch: ()  # noqa: E731
    elif tail == 0 and not any(x or n for _, x, n in include):
        picks = operator.itemgetter(*[i for i, _, _ in include])
        if len(include) == 1:
            single = picks
            picks = lambda ch: (single(ch),)  # noqa: E731
    else:
        picks = functools.partial(_filter, include, tail)

    if target is _Run:
        return _Run if picks is None else lambda ch: _Run(picks(ch))
    if expand1:
        def call(ch):
            kids = ch if picks is None else picks(ch)
            return kids[0] if len(kids) == 1 else target(*kids)
        return call
    return (lambda ch: target(*ch)) if picks is None else lambda ch: target(*picks(ch))


def _filter(include, tail, children):
    out = []
    for i, expand, nones in include:
        if nones:
            out += [None] * nones
        if expand:
            out += children[i]
        else:
            out.append(children[i])
    if tail:
        out += [None] * tail
    return out


_new_tuple = tuple.__new__  # builds a Loc in C; the named tuple's __new__ is Python


def _loc(file, tok) -> A.Loc:
    return _new_tuple(A.Loc, (file, tok.line, tok.column, tok.end_line, tok.end_column))


def _span(file, *items) -> A.Loc:
    """The source span from the first to the last located item (tokens or nodes).

    Locations come from tokens rather than lark's ``propagate_positions``: that halves
    parse time, and the parser is the cost of checking a style."""
    first = last = None
    for it in items:
        loc = _item_loc(file, it)
        if loc is not None:
            first = loc
            break
    for it in reversed(items):
        loc = _item_loc(file, it)
        if loc is not None:
            last = loc
            break
    if first is None:
        return A.Loc(file, 1, 1, 1, 1)
    return A.Loc(file, first.line, first.col, last.end_line, last.end_col)


def _item_loc(file, it):
    if isinstance(it, A.Node):
        return it.loc
    if isinstance(it, TOKEN_TYPES):
        return A.Loc(file, it.line, it.column, it.end_line, it.end_column)
    if isinstance(it, tuple) and len(it) == 2 and isinstance(it[1], A.Node):
        return it[1].loc
    return None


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


def _inline(cls):
    """Give every rule method its children as arguments, once at class creation: lark's
    ``v_args(inline=True)`` builds a wrapper on every call, a third of the parse time.
    The unwrapped method stays reachable as ``.raw`` for :func:`_fuse`."""
    for name, fn in list(vars(cls).items()):
        if callable(fn) and not name.startswith("_") and not name.isupper():  # L, J, D: helpers
            wrapped = (lambda f: lambda self, children: f(self, *children))(fn)
            wrapped.raw = fn
            setattr(cls, name, wrapped)
    return cls


@_inline
class _ToAst(Transformer):
    """Rule methods named after the grammar's rules and aliases."""

    def __init__(self, file):
        super().__init__()
        self.file = file
        self.depth = {}  # id(expression node) -> nesting depth, for MAX_EXPR_DEPTH

    def L(self, *items):
        return _span(self.file, *items)

    def J(self, a, b) -> A.Loc:
        """From the start of ``a`` to the end of ``b`` (nodes or tokens): the hot path."""
        if isinstance(a, A.Node):
            a = a.loc
            line, col = a[1], a[2]
        else:
            line, col = a.line, a.column
        if isinstance(b, A.Node):
            b = b.loc
            end_line, end_col = b[3], b[4]
        else:
            end_line, end_col = b.end_line, b.end_column
        return _new_tuple(A.Loc, (self.file, line, col, end_line, end_col))

    def D(self, node, *kids):
        """Record ``node``'s expression depth; refuse nesting past MAX_EXPR_DEPTH here,
        since the checker and evaluator recurse over expressions."""
        get = self.depth.get
        d = 0
        for k in kids:
            dk = get(id(k), 0)
            if dk > d:
                d = dk
        return self._at_depth(node, d + 1)

    def _at_depth(self, node, d):
        if d > MAX_EXPR_DEPTH:
            raise StyleSyntaxError(f"expression nests deeper than {MAX_EXPR_DEPTH} levels",
                                   node.loc)
        self.depth[id(node)] = d
        return node

    # expressions
    def number(self, num, unit=None):
        v, u = float(num.value), unit.value if unit is not None else ""
        if u == "%":
            v, u = v / 100.0, ""
        return A.Num(_loc(self.file, num) if unit is None else self.J(num, unit), v, u)

    def color(self, tok):
        rgba = parse_color(tok.value)
        if rgba is None:
            raise StyleSyntaxError(f"bad colour '{tok.value}' (use #rgb, #rgba, #rrggbb or "
                                   f"#rrggbbaa)", _loc(self.file, tok))
        return A.Color(self.L(tok), rgba)

    def string(self, tok):
        return A.Str(self.L(tok), _unquote(tok.value))

    def true(self, tok):
        return A.Bool(self.L(tok), True)

    def false(self, tok):
        return A.Bool(self.L(tok), False)

    def name(self, tok):
        return A.Name(_loc(self.file, tok), tok.value)

    def call(self, fn, *args):
        args = tuple(a for a in args if a is not None)
        return self.D(A.Call(self.J(fn, args[-1] if args else fn), fn.value, args,
                             _loc(self.file, fn)), *args)

    def set(self, *items):
        items = [i for i in items if i is not None]
        return A.TagSet(self.L(*items), tuple(i.value for i in items),
                        tuple(_loc(self.file, i) for i in items))

    def paren(self, e):
        # parentheses add a level, so "((((x))))" is held to the same limit
        return self._at_depth(e, self.depth.get(id(e), 0) + 1)

    def expr(self, *items):
        """A flat run of operands and operator tokens -> one expression tree, grouped by
        :data:`INFIX` and :data:`PREFIX` (precedence climbing)."""
        pos = [0]

        def operand(min_bp, level):
            if level > MAX_EXPR_DEPTH:  # before Python's own recursion limit
                raise StyleSyntaxError(f"expression nests deeper than {MAX_EXPR_DEPTH} "
                                       f"levels", _item_loc(self.file, items[pos[0]]))
            it = items[pos[0]]
            pos[0] += 1
            if isinstance(it, A.Node):
                return it
            bp = PREFIX[it.type]
            if bp < min_bp:  # e.g. "a < not b": the grammar of old did not allow it
                raise StyleSyntaxError(f"'{it}' cannot stand here; put the expression after "
                                       f"it in parentheses", _loc(self.file, it))
            x = climb(bp, level + 1)
            return self.D(A.Unary(x.loc, it.value, x), x)

        def climb(min_bp, level):
            left = operand(min_bp, level)
            while pos[0] < len(items):
                op = items[pos[0]]
                bp, right_bp = INFIX[op.type]
                if bp <= min_bp:
                    break
                pos[0] += 1
                right = climb(right_bp, level + 1)
                if op.type == "IN" and not isinstance(right, A.TagSet):
                    raise StyleSyntaxError("'in' needs a set of names in braces, e.g. "
                                           "kind in {silhouette, crease}", right.loc)
                left = self.D(A.Binary(self.J(left, right), op.value, left, right),
                              left, right)
                if bp == COMPARISON and pos[0] < len(items) and \
                        INFIX[items[pos[0]].type][0] == COMPARISON:
                    raise StyleSyntaxError("comparisons do not chain; join them with 'and'",
                                           _loc(self.file, items[pos[0]]))
            return left

        return climb(0, 0)

    def cond(self, test, then, other):
        return self.D(A.Cond(self.L(test, other), test, then, other), test, then, other)

    # statements
    def arg(self, name, value):
        return A.Arg(self.J(name, value), name.value, value)

    # name-led statements are located at their name: that is what an error points at
    def algo_call(self, name, *args):
        return A.AlgoCall(_loc(self.file, name), name.value,
                          tuple(a for a in args if a is not None))

    def stage_decl(self, stage, *algos):
        return A.StageDecl(_loc(self.file, stage), stage.value, algos)

    def param_decl(self, name, default, _range=None, lo=None, _to=None, hi=None):
        return A.ParamDecl(self.L(name, default), name.value, default, lo, hi)

    def prop(self, name, value, *more):
        return A.Prop(self.J(name, more[-1] if more else value), name.value, value, more)

    def select_stmt(self, e):
        return ("select", e)

    def stroke_stmt(self, *props):
        return A.StrokeOp(self.L(*props), props)

    def ribbon_stmt(self, side, *props):
        return A.RibbonOp(self.L(side, *props), side.value, props)

    def offset_stmt(self, e):
        return A.OffsetOp(self.L(e), e)

    def repeat_stmt(self, e):
        return A.RepeatOp(self.L(e), e)

    def geom_stmt(self, name, value=None):
        return A.GeomOp(self.L(name, value) if value is not None else _loc(self.file, name),
                        name.value, value)

    def layer_block(self, name, *stmts):
        select = None
        ops = []
        for s in stmts:
            if isinstance(s, tuple):
                if select is not None:
                    raise StyleSyntaxError(f"layer '{name.value}' has two select statements; join "
                                           f"them with 'and'", s[1].loc)
                select = s[1]
            else:
                ops.append(s)
        return A.LayerDecl(self.L(name), name.value, select, tuple(ops))

    def pattern(self, call):
        return ("pattern", call)

    def fill_stmt(self, cls, color, *items):
        pattern, props = None, []
        for it in items:
            if isinstance(it, tuple):
                pattern = it[1]
            else:
                props.append(it)
        return A.FillDecl(self.L(cls), cls.value, color, pattern, tuple(props))

    def bands_stmt(self, *values):
        return ("bands", values)

    def specular_stmt(self, value):
        return ("specular", value)

    def setting_stmt(self, name, value):
        return ("setting", (name.value, value))

    def regions_block(self, *stmts):
        for key in ("bands", "specular", "setting"):
            given = [s for s in stmts if isinstance(s, tuple) and s[0] == key]
            names = [g[1][0] for g in given] if key == "setting" else [key] * len(given)
            for name in set(names):
                if names.count(name) > 1:
                    again = [g for g, n in zip(given, names) if n == name][1]
                    node = again[1][1] if key == "setting" else (
                        again[1][0] if key == "bands" else again[1])
                    raise StyleSyntaxError(f"a regions block gives '{name}' once", node.loc)
        bands = tuple(v for s in stmts if isinstance(s, tuple) and s[0] == "bands"
                      for v in s[1])
        fills = tuple(s for s in stmts if isinstance(s, A.FillDecl))
        spec = [s[1] for s in stmts if isinstance(s, tuple) and s[0] == "specular"]
        settings = tuple(s[1] for s in stmts if isinstance(s, tuple) and s[0] == "setting")
        return A.RegionsDecl(self.L(*bands, *fills, *spec, *(v for _, v in settings)), bands,
                             fills, spec[-1] if spec else None, settings)

    def pipeline_block(self, *stages):
        return ("pipeline", stages)

    def style_decl(self, s):
        return ("style", A.Str(_loc(self.file, s), _unquote(s.value)))

    def desc_decl(self, s):
        return ("description", A.Str(_loc(self.file, s), _unquote(s.value)))

    def extends_decl(self, s):
        return ("extends", A.Str(_loc(self.file, s), _unquote(s.value)))

    def use_decl(self, s):
        return ("use", A.Str(_loc(self.file, s), _unquote(s.value)))

    def seed_decl(self, n):
        return ("seed", A.Num(_loc(self.file, n), float(n.value), ""))

    def rule_decl(self, name, expr):
        return A.RuleDecl(self.J(name, expr), name.value, expr)

    def drop_decl(self, name):
        return A.DropDecl(_loc(self.file, name), name.value)

    def light_from(self, words):
        return A.LightDecl(_loc(self.file, words), "camera", words.value)

    def light_world(self, x, y, z):
        return A.LightDecl(self.L(x, y, z), "world", "", (x, y, z))

    def start(self, *items):
        kw = {"extends": [], "uses": [], "params": [], "stages": [], "layers": [],
              "lights": [], "rules": [], "drops": []}
        seen = {}
        for it in items:
            if isinstance(it, A.ParamDecl):
                kw["params"].append(it)
            elif isinstance(it, A.LayerDecl):
                kw["layers"].append(it)
            elif isinstance(it, A.LightDecl):
                kw["lights"].append(it)
            elif isinstance(it, A.RuleDecl):
                kw["rules"].append(it)
            elif isinstance(it, A.DropDecl):
                kw["drops"].append(it)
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
        for k in ("extends", "uses", "params", "stages", "layers", "lights", "rules", "drops"):
            kw[k] = tuple(kw[k])
        return A.StyleFile(A.Loc(self.file, 1, 1, 1, 1), **kw)


_BUILDER = _ToAst("<style>")


@contextlib.contextmanager
def gc_paused():
    """Pause the cycle collector while a style is parsed and checked.  The AST and the
    checker's tables are acyclic, so it has nothing to find, and its passes over the
    growing object count were 10-20 % of the time.  Nests; restores the previous state."""
    was_on = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was_on:
            gc.enable()


def parse(text: str, file: str = "<style>", parser: Lark | None = None) -> A.StyleFile:
    """Parse style text into the AST; raise StyleSyntaxError with a location on error.

    :param parser: a parser from :func:`build_parser` (default: the shared one)."""
    if len(text.encode("utf-8", errors="replace")) > MAX_FILE_BYTES:
        raise StyleSyntaxError(f"style file is larger than {MAX_FILE_BYTES // 1024} KiB",
                               A.Loc(file, 1, 1, 1, 1))
    parser = parser or get_parser()
    with _LOCK, gc_paused():  # one builder, so one parse at a time
        _BUILDER.file, _BUILDER.depth = file, {}
        try:
            return parser.parse(text)
        except UnexpectedInput as err:
            raise _syntax_error(_precise(err, parser, text), text, file) from None
        finally:
            _BUILDER.depth = {}


def _precise(err: UnexpectedInput, parser: Lark, text: str) -> UnexpectedInput:
    """lark-cython's errors lack the parser-state "accepts" set: ask pure lark (same
    grammar, same tables) for the precise error."""
    if parser is error_parser():
        return err
    try:
        error_parser().parse(text)
    except UnexpectedInput as precise:
        return precise
    return err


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
                error_parser().parse(snippet)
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
    at_end = isinstance(e, UnexpectedEOF) or getattr(e, "token", None) is not None and \
        getattr(e.token, "type", "") == "$END"
    tok = None
    if at_end:
        lines = text.splitlines() or [""]
        line, col = len(lines), len(lines[-1]) + 1
        found = "end of file"
        pos = len(text)
    elif isinstance(e, UnexpectedCharacters):
        found = f"character {text[e.pos_in_stream]!r}"
        pos = e.pos_in_stream
        if text[pos] == '"':  # a string that does not end on its line
            return StyleSyntaxError("unterminated string: it needs a closing '\"' on the "
                                    "same line", A.Loc(file, line, col, line, col + 1))
    else:
        tok = e.token
        width = max(1, len(str(tok)))
        found = f"'{tok}'"
        pos = getattr(tok, "start_pos", None)
        pos = len(text) if pos is None else pos
    expected = sorted(getattr(e, "accepts", None) or getattr(e, "expected", None) or [])
    opened = _unclosed(text, pos)
    closing = at_end or str(tok) in (")", "}")
    if opened and closing and (opened[-1][0] == "(" or at_end):
        # the real mistake is the bracket left open, not where the parser noticed it
        ch, oline, ocol = opened[-1]
        if ch == "(":  # at the '(': the parser only notices at the next '}' or the end
            detail = f"unclosed '(': no ')' before {found} at line {line}, column {col}"
            return StyleSyntaxError(f"{label}: {detail}" if label else detail,
                                    A.Loc(file, oline, ocol, oline, ocol + 1))
        # a block is reported where the file ends (where the '}' is missing), naming the '{'
        detail = f"the '{{' at line {oline}, column {ocol} is never closed (unexpected end " \
            f"of file)"
        return StyleSyntaxError(f"{label}: {detail}" if label else f"unclosed block: {detail}",
                                A.Loc(file, line, col, line, col + 1))
    if opened and opened[-1][0] == "{" and str(tok) in TOP_LEVEL:
        # a block left open before the next top-level statement: name its '{'
        _, oline, ocol = opened[-1]
        detail = f"the '{{' at line {oline}, column {ocol} is not closed before {found}"
        return StyleSyntaxError(f"{label}: {detail}" if label else f"unclosed block: {detail}",
                                A.Loc(file, line, col, line, col + width))
    if label and label.startswith("stroke needs at least one property") and str(tok) == ":":
        # `stroke: width 1px ...` has properties: the colon is the mistake
        return StyleSyntaxError("no ':' after stroke: its properties follow it directly "
                                "(stroke width 1px color #000000)",
                                A.Loc(file, line, col, line, col + width))
    shown = [_terminal_repr(t) for t in expected][:12]
    detail = f"unexpected {found}" + (f"; expected {', '.join(shown)}" if shown else "")
    msg = f"{label}: {detail}" if label else detail
    hint = _did_you_mean(str(tok), expected) if getattr(tok, "type", "") in ("NAME", "TAG") \
        else None
    if label == "two values without an operator between them" and _after_dash(text, pos):
        hint = "dash lengths are separated by commas: dash 4px, 2px"
    return StyleSyntaxError(msg, A.Loc(file, line, col, line, col + width), hint)


def _after_dash(text: str, pos: int) -> bool:
    """Whether the value at offset ``pos`` follows a ``dash`` property on its line (the
    last property word before it)."""
    start = text.rfind("\n", 0, pos) + 1
    words = re.findall(r"[A-Za-z_]+", text[start:pos])
    props = [w for w in words if w in _SPELLINGS["PROP"]]
    return bool(props) and props[-1] == "dash"


#: what a keyword-like terminal may be spelled as, for did-you-mean hints
_SPELLINGS = {"PROP": ("color", "width", "opacity", "cap", "join", "dash", "dashoffset"),
              "SIDE": ("inside", "outside", "both"), "RANGE": ("range",), "TO": ("to",)}


def _did_you_mean(word: str, expected) -> str | None:
    """``did you mean 'color'?`` for a misspelt keyword or property, from what the parser
    would have accepted there (a property where a statement starts: 'stroke color')."""
    options = {}
    for t in expected:
        if t in _SPELLINGS:
            options.update({w: w for w in _SPELLINGS[t]})
        elif t.isalpha() and t.isupper() and t not in _TERMINALS and t not in (
                "OR", "AND", "NOT", "IN"):
            options[t.lower()] = t.lower()
    if "STROKE" in expected and "PROP" not in expected:
        options.update({w: f"stroke {w}" for w in _SPELLINGS["PROP"]})
    return did_you_mean(word, options, sep="", spelled=options) or None


def _unclosed(text: str, upto: int) -> list:
    """The brackets ``(`` and ``{`` still open at offset ``upto``, innermost last, as
    (char, line, column); strings and comments are skipped as the lexer skips them."""
    stack, line, col, i = [], 1, 1, 0
    n = min(upto, len(text))
    while i < n:
        c = text[i]
        if c == "/" and text.startswith("//", i):
            j = text.find("\n", i)
            j = n if j < 0 else j
            col += j - i
            i = j
            continue
        if c == '"':
            j = i + 1
            while j < n and text[j] not in '"\n':
                j += 2 if text[j] == "\\" else 1
            j = min(j + 1, n) if j < n and text[j] == '"' else j
            col += j - i
            i = j
            continue
        if c in "({":
            stack.append((c, line, col))
        elif c in ")}":
            if stack and stack[-1][0] == ("(" if c == ")" else "{"):
                stack.pop()
            else:
                return []  # mismatched already: the parser's own message is better
        if c == "\n":
            line, col = line + 1, 1
        else:
            col += 1
        i += 1
    return stack


#: the words that start a top-level statement (a '{' still open before one is unclosed)
TOP_LEVEL = ("style", "description", "extends", "use", "seed", "param", "pipeline", "layer",
             "regions")

_TERMINALS = {"GEOM": "smooth/polygonize/stretch/chord",
              "LBRACE": "'{'", "RBRACE": "'}'", "LPAR": "'('", "RPAR": "')'", "COLON": "':'",
              "COMMA": "','", "EQUAL": "'='", "NAME": "a name", "TAG": "a name",
              "NUMBER": "a number", "STRING": "a \"string\"", "COLOR": "a #colour",
              "PROP": "a property (color, width, opacity, cap, join, dash, dashoffset)",
              "SIDE": "inside/outside/both", "UNIT": "a unit", "COMP": "a comparison",
              "ADD": "'+'/'-'", "MUL": "'*'/'/'", "NEG": "'-'", "POW": "'^'",
              "$END": "the end of the file"}


def _terminal_repr(name: str) -> str:
    if name in _TERMINALS:
        return _TERMINALS[name]
    return f"'{name.lower()}'"
