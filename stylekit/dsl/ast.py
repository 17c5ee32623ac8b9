"""Frozen AST nodes; every node carries the source location it came from."""
from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import NamedTuple


class Loc(NamedTuple):
    """A source span: file, 1-based line and column of the start, end line and column.

    A named tuple rather than a dataclass: one is made per token, and tuples are built
    several times faster (parse time is the cost of checking a style)."""

    file: str
    line: int
    col: int
    end_line: int
    end_col: int


@dataclass(frozen=True, slots=True)
class Node:
    loc: Loc = field(compare=False, repr=False)


# -- expressions ------------------------------------------------------------------------
@dataclass(frozen=True, slots=True)
class Num(Node):
    value: float = 0.0
    unit: str = ""  # "", "px", "deg", "wu" ("%" is turned into a fraction by the parser)


@dataclass(frozen=True, slots=True)
class Color(Node):
    rgba: tuple = (0.0, 0.0, 0.0, 1.0)  # 0..1 each


@dataclass(frozen=True, slots=True)
class Str(Node):
    value: str = ""


@dataclass(frozen=True, slots=True)
class Bool(Node):
    value: bool = False


@dataclass(frozen=True, slots=True)
class Name(Node):
    id: str = ""


@dataclass(frozen=True, slots=True)
class TagSet(Node):
    items: tuple = ()
    item_locs: tuple = field(default=(), compare=False, repr=False)


@dataclass(frozen=True, slots=True)
class Unary(Node):
    op: str = "-"  # "-" or "not"
    operand: Node = None


@dataclass(frozen=True, slots=True)
class Binary(Node):
    op: str = "+"  # + - * / ^ < <= > >= == != and or in
    left: Node = None
    right: Node = None


@dataclass(frozen=True, slots=True)
class Cond(Node):
    test: Node = None
    then: Node = None
    other: Node = None


@dataclass(frozen=True, slots=True)
class Call(Node):
    fn: str = ""
    args: tuple = ()
    fn_loc: Loc = field(default=None, compare=False, repr=False)


# -- statements -------------------------------------------------------------------------
@dataclass(frozen=True, slots=True)
class Arg(Node):
    name: str = ""
    value: Node = None


@dataclass(frozen=True, slots=True)
class AlgoCall(Node):
    name: str = ""
    args: tuple = ()


@dataclass(frozen=True, slots=True)
class StageDecl(Node):
    stage: str = ""
    algos: tuple = ()


@dataclass(frozen=True, slots=True)
class ParamDecl(Node):
    name: str = ""
    default: Node = None
    lo: Node = None
    hi: Node = None


@dataclass(frozen=True, slots=True)
class Prop(Node):
    name: str = ""
    value: Node = None
    more: tuple = ()  # further comma-separated values (a dash pattern)


@dataclass(frozen=True, slots=True)
class StrokeOp(Node):
    props: tuple = ()


@dataclass(frozen=True, slots=True)
class RibbonOp(Node):
    side: str = "outside"
    props: tuple = ()


@dataclass(frozen=True, slots=True)
class OffsetOp(Node):
    amount: Node = None


@dataclass(frozen=True, slots=True)
class RepeatOp(Node):
    count: Node = None


@dataclass(frozen=True, slots=True)
class GeomOp(Node):
    name: str = ""
    value: Node = None  # None for chord


@dataclass(frozen=True, slots=True)
class LayerDecl(Node):
    name: str = ""
    select: Node = None
    ops: tuple = ()


@dataclass(frozen=True, slots=True)
class FillDecl(Node):
    region_class: str = ""
    color: Node = None
    pattern: AlgoCall = None
    props: tuple = ()


@dataclass(frozen=True, slots=True)
class RegionsDecl(Node):
    bands: tuple = ()
    fills: tuple = ()
    specular: Node = None
    settings: tuple = ()  # (name, expr node) pairs


@dataclass(frozen=True, slots=True)
class RuleDecl(Node):
    name: str = ""
    expr: Node = None


@dataclass(frozen=True, slots=True)
class DropDecl(Node):
    """``drop layer NAME``: an inherited layer left out."""
    name: str = ""


@dataclass(frozen=True, slots=True)
class LightDecl(Node):
    frame: str = ""  # "camera" (words such as upper-left) or "world" (a vector)
    words: str = ""
    vector: tuple = ()  # three expression nodes for a world light


@dataclass(frozen=True, slots=True)
class StyleFile(Node):
    name: Str = None
    description: Str = None
    extends: tuple = ()  # Str nodes
    uses: tuple = ()
    seed: Num = None
    params: tuple = ()
    stages: tuple = ()
    layers: tuple = ()
    regions: RegionsDecl = None
    lights: tuple = ()  # LightDecl nodes
    rules: tuple = ()  # RuleDecl nodes
    drops: tuple = ()  # DropDecl nodes


def expand_rules(node, rules: dict, stack: tuple = ()):
    """``node`` with every name of a rule (``rules``: name -> RuleDecl) replaced by the
    rule's expression, rules inside rules too; a rule that uses itself is an error."""
    from stylekit.errors import StyleError
    if node is None:
        return None
    if isinstance(node, Name) and node.id in rules:
        if node.id in stack:
            raise StyleError(f"rule '{node.id}' uses itself (through "
                             f"{' -> '.join(stack + (node.id,))})", node.loc)
        return expand_rules(rules[node.id].expr, rules, stack + (node.id,))
    if isinstance(node, Unary):
        return replace(node, operand=expand_rules(node.operand, rules, stack))
    if isinstance(node, Binary):
        return replace(node, left=expand_rules(node.left, rules, stack),
                       right=expand_rules(node.right, rules, stack))
    if isinstance(node, Cond):
        return replace(node, test=expand_rules(node.test, rules, stack),
                       then=expand_rules(node.then, rules, stack),
                       other=expand_rules(node.other, rules, stack))
    if isinstance(node, Call):
        return replace(node, args=tuple(expand_rules(a, rules, stack) for a in node.args))
    return node


def names_in(node) -> set:
    """Every identifier an expression reads (attributes and params), for deciding which
    attributes a layer needs before evaluating it."""
    out: set = set()
    stack = [node]
    while stack:
        n = stack.pop()
        if isinstance(n, Name):
            out.add(n.id)
        elif isinstance(n, Unary):
            stack.append(n.operand)
        elif isinstance(n, Binary):
            stack += [n.left, n.right]
        elif isinstance(n, Cond):
            stack += [n.test, n.then, n.other]
        elif isinstance(n, Call):
            stack += list(n.args)
    return out
