"""The checker: AST -> checked :class:`stylekit.model.style.Style`, every error at its location;
and :func:`check_style`, which resolves any Style (from a file or built in code) against a
registry.

It resolves ``extends``/``use`` (relative to the file, then the built-in styles), checks
algorithm and parameter names against the registry and their values against each
:class:`~stylekit.registry.Param`, types and units of every expression, attribute and
function names, and applies ``--set`` overrides.

Kind names in ``kind in {...}`` are checked against the registry's kinds once each
layer is built (:func:`check_kinds`, by the loader, so they are reported with the other
layers' errors, and by :func:`check_style`): a plugin's kind is a valid
name exactly while that plugin is loaded.
"""
from __future__ import annotations

import re
from dataclasses import dataclass, field, replace
from pathlib import Path

from stylekit.errors import StyleError
from stylekit.model.curves import BUILTIN_TABLE
from stylekit.model.style import Choice, Style
from stylekit.stages import MULTI_STAGES, STAGES
from stylekit.hints import did_you_mean
from stylekit.dsl import ast as A
from stylekit.dsl.names import ATTRIBUTES, COLOR_NAMES, FUNCTIONS, NUM, type_name

MAX_INCLUDE_DEPTH = 16
MAX_LAYERS = 256
BUILTIN_STYLES = Path(__file__).resolve().parents[1] / "styles"
REGION_CLASSES = ("lit", "shaded", "shadow", "specular", "background")


@dataclass(frozen=True)
class LayerProgram:
    """A checked layer: the select predicate and per-operation property expressions."""

    select: object = None
    stroke: dict = field(default_factory=dict)  # prop name -> AST
    ribbons: tuple = ()  # (side, {prop: AST}, Loc of the ribbon statement)
    offset: object = None
    loc: object = None
    repeat: int = 1  # passes drawn, each with its own noise seed (`pass` is 0, 1, ...)
    geometry: tuple = ()  # (modifier name, px) in the layer's order


class Checker:
    """Type-checks expressions against attributes, functions and declared params."""

    def __init__(self, params: dict):
        self.params = params  # name -> (type, value)
        #: the type the expression being checked must have (a property's), or None: an
        #: unknown name is not offered a colour name where a number is wanted
        self.expecting = None

    def err(self, msg, node, hint=None):
        return StyleError(msg, getattr(node, "loc", node), hint)

    def type_of(self, n, allow_attrs=True):
        if isinstance(n, A.Num):
            return (NUM, n.unit)
        if isinstance(n, A.Color):
            return ("color", "")
        if isinstance(n, A.Bool):
            return ("bool", "")
        if isinstance(n, A.Str):
            return ("str", "")
        if isinstance(n, A.TagSet):
            return ("tags", "")
        if isinstance(n, A.Name):
            if n.id in self.params:
                return self.params[n.id][0]
            if allow_attrs and n.id in ATTRIBUTES:
                return ATTRIBUTES[n.id][0]
            if n.id in COLOR_NAMES:
                return ("color", "")
            colours = self.expecting is None or self.expecting[0] == "color"
            names = list(self.params) + (list(ATTRIBUTES) if allow_attrs else []) + \
                (list(COLOR_NAMES) if colours else [])
            what = "name" if allow_attrs else "name (only params and constants here)"
            raise self.err(f"unknown {what} '{n.id}'", n, did_you_mean(n.id, names, sep=""))
        if isinstance(n, A.Unary):
            t = self.type_of(n.operand, allow_attrs)
            if n.op == "not":
                self.expect(t, ("bool", ""), n.operand, "'not' takes")
                return t
            if t[0] != NUM:
                raise self.err(f"'-' takes a number, not {type_name(t)}", n.operand)
            return t
        if isinstance(n, A.Binary):
            return self._binary(n, allow_attrs)
        if isinstance(n, A.Cond):
            self.expect(self.type_of(n.test, allow_attrs), ("bool", ""), n.test, "'if' needs")
            a, b = self.type_of(n.then, allow_attrs), self.type_of(n.other, allow_attrs)
            if a != b:
                raise self.err(f"'then' gives {type_name(a)} but 'else' gives {type_name(b)}",
                               n.other)
            return a
        if isinstance(n, A.Call):
            return self._call(n, allow_attrs)
        raise self.err("unsupported expression", n)

    def expect(self, got, want, node, what):
        if got != want:
            raise self.err(f"{what} {type_name(want)}, got {type_name(got)}", node)

    def _binary(self, n, allow_attrs):
        op = n.op
        if op == "in":
            lt = self.type_of(n.left, allow_attrs)
            if lt[0] != "kind":
                raise self.err("'in {...}' tests the curve's kind: write `kind in {...}`",
                               n.left)
            # the tags are checked against the registry's kinds by check_kinds
            return ("bool", "")
        a, b = self.type_of(n.left, allow_attrs), self.type_of(n.right, allow_attrs)
        if op in ("and", "or"):
            self.expect(a, ("bool", ""), n.left, f"'{op}' needs")
            self.expect(b, ("bool", ""), n.right, f"'{op}' needs")
            return a
        if op in ("==", "!=") and a == b == ("str", ""):  # object == "name"
            return ("bool", "")
        if a[0] != NUM or b[0] != NUM:
            bad = n.left if a[0] != NUM else n.right
            raise self.err(f"'{op}' works on numbers, not {type_name(a if a[0] != NUM else b)}",
                           bad)
        ua, ub = a[1], b[1]
        if op in ("+", "-", "<", "<=", ">", ">=", "==", "!="):
            if ua != ub:
                raise self.err(f"'{op}' needs the same unit on both sides: {ua or 'none'} "
                               f"and {ub or 'none'}", n)
            return ("bool", "") if op not in ("+", "-") else a
        if op == "*":
            if ua and ub:
                raise self.err(f"cannot multiply {ua} by {ub}", n)
            return (NUM, ua or ub)
        if op == "/":
            if ub and ub != ua:
                raise self.err(f"cannot divide {ua or 'a plain number'} by {ub}", n)
            return (NUM, "" if ub else ua)
        if op == "^":
            if ua or ub:
                raise self.err("'^' takes plain numbers", n)
            return a
        raise self.err(f"unknown operator '{op}'", n)

    def _call(self, n, allow_attrs):
        if n.fn not in FUNCTIONS:
            raise StyleError(f"unknown function '{n.fn}'", n.fn_loc,
                             did_you_mean(n.fn, FUNCTIONS, sep=""))
        lo, hi, doc = FUNCTIONS[n.fn]
        if not lo <= len(n.args) <= hi:
            raise self.err(f"{n.fn}() takes {lo}{'' if lo == hi else f' to {hi}'} arguments, "
                           f"got {len(n.args)}", n, doc)
        ts = [self.type_of(a, allow_attrs) for a in n.args]
        for a, t in zip(n.args, ts):
            if n.fn != "mix" and t[0] != NUM:
                raise self.err(f"{n.fn}() takes numbers, not {type_name(t)}", a)
        f = n.fn
        if f in ("sin", "cos"):
            if ts[0][1] not in ("", "deg"):
                raise self.err(f"{f}() takes deg or a plain number (radians), not {ts[0][1]}",
                               n.args[0])
            return (NUM, "")
        if f in ("taper", "pow", "sqrt"):
            for a, t in zip(n.args, ts):
                if t[1]:
                    raise self.err(f"{f}() takes plain numbers, not {t[1]}", a)
            return (NUM, "")
        if f in ("abs",):
            return ts[0]
        if f in ("min", "max", "clamp"):
            for a, t in zip(n.args[1:], ts[1:]):
                if t != ts[0]:
                    raise self.err(f"{f}() needs one unit: {ts[0][1] or 'none'} and "
                                   f"{t[1] or 'none'}", a)
            return ts[0]
        if f == "smoothstep":
            if not ts[0] == ts[1] == ts[2]:
                raise self.err("smoothstep() needs one unit for all three arguments", n)
            return (NUM, "")
        if f == "mix":
            if ts[0] != ts[1] or ts[0][0] not in (NUM, "color"):
                raise self.err(f"mix() blends two numbers of one unit or two colours, got "
                               f"{type_name(ts[0])} and {type_name(ts[1])}", n.args[1])
            if ts[2] != (NUM, ""):
                raise self.err(f"mix()'s t is a plain number, got {type_name(ts[2])}",
                               n.args[2])
            return ts[0]
        if f == "noise":
            return (NUM, "")
        if f in ("rgb", "hsl"):
            for i, (a, t) in enumerate(zip(n.args, ts)):
                ok = t[1] == ("deg" if f == "hsl" and i == 0 else "")
                if f == "hsl" and i == 0 and t[1] == "":
                    ok = True  # a plain hue counts as degrees
                if not ok:
                    raise self.err(f"{f}() argument {i + 1} cannot be in {t[1]}", a)
            return ("color", "")
        raise self.err(f"unknown function '{f}'", n)


# -- whole files -----------------------------------------------------------------------

def kind_tags(*nodes) -> list:
    """``(tag, Loc)`` of every kind named in a ``kind in {...}`` test inside the given AST
    nodes (expressions, or tuples and dicts of them, as a :class:`LayerProgram` holds),
    in source order."""
    out, stack = [], list(reversed(nodes))
    while stack:
        n = stack.pop()
        if isinstance(n, A.TagSet):
            out += zip(n.items, n.item_locs)
        elif isinstance(n, (tuple, list)):
            stack += reversed(n)
        elif isinstance(n, dict):
            stack += reversed(list(n.values()))
        elif isinstance(n, A.Binary):
            stack += [n.right, n.left]
        elif isinstance(n, A.Unary):
            stack.append(n.operand)
        elif isinstance(n, A.Cond):
            stack += [n.other, n.then, n.test]
        elif isinstance(n, A.Call):
            stack += reversed(n.args)
    return out


def check_kinds(program: LayerProgram, kinds, broken=()) -> None:
    """Every kind ``program`` names must be one of ``kinds`` (a registry's
    :class:`~stylekit.model.kinds.KindTable`): StyleError at the first unknown one, with the
    nearest name, and the broken plugins (``broken``: their lines) that may provide it."""
    for tag, loc in kind_tags(program.select, program.stroke, program.ribbons,
                              program.offset):
        if tag not in kinds:
            hint = did_you_mean(tag, kinds, sep="")
            if not hint and broken:
                hint = (f"it may come from a plugin that failed to load: {'; '.join(broken)}"
                        f" (see `stylekit plugins --debug`)")
            raise StyleError(f"unknown kind '{tag}'", loc, hint)


def resolve_include(name: str, base: Path) -> Path | None:
    """A style named by extends/use: relative to the including file, then built-in."""
    cands = [name] if name.endswith(".style") else [name, name + ".style"]
    for folder in (base, BUILTIN_STYLES):
        for c in cands:
            p = (folder / c).resolve()
            if p.is_file():
                return p
    return None


def merge(files: list) -> dict:
    """Merge StyleFiles, base first: later files override params, stages, same-named layers,
    regions, lights, name, description and seed, and drop inherited layers."""
    out = {"name": None, "description": None, "seed": None, "params": {}, "stages": {},
           "layers": {}, "regions": None, "lights": (), "rules": {}}
    for f, only_mixins in files:
        for p in f.params:
            out["params"][p.name] = p
        for r in f.rules:  # shared rules travel like params, mixins included
            out["rules"][r.name] = r
        _drop_layers(f, out["layers"])
        seen = set()
        for lay in f.layers:
            if lay.name in seen:
                raise StyleError(f"layer '{lay.name}' is defined twice in this file", lay.loc,
                                 "a layer of the same name in an extending file replaces it")
            seen.add(lay.name)
            out["layers"][lay.name] = lay
        if only_mixins:
            continue
        for s in f.stages:
            out["stages"][s.stage] = s
        for k in ("name", "description", "seed", "regions"):
            if getattr(f, k) is not None:
                out[k] = getattr(f, k)
        if f.lights:  # a file's lights replace those it extends
            out["lights"] = f.lights
    return out


def _drop_layers(f, layers: dict) -> None:
    """Remove the layers file ``f`` drops (``drop layer NAME``) from the ``layers`` it
    inherits (name -> LayerDecl, in order); dropping a layer it does not inherit, or one
    it also defines, is an error."""
    mine = {lay.name for lay in f.layers}
    for d in f.drops:
        if d.name in mine:
            raise StyleError(f"layer '{d.name}' is dropped and defined in this file", d.loc,
                             "a layer of the same name replaces the inherited one: the "
                             "drop is not needed")
        if d.name not in layers:
            raise StyleError(f"drop layer '{d.name}': no inherited layer of that name", d.loc,
                             did_you_mean(d.name, layers, sep="")
                             or f"inherited layers: {', '.join(layers) or 'none'}")
        del layers[d.name]


# -- whole styles ----------------------------------------------------------------------

#: independent errors (one per layer or regions block) reported for one style at most
MAX_ERRORS = 20
#: a constant stroke colour: ``#rgb``, ``#rrggbb`` or ``#rrggbbaa``
_COLOR = re.compile(r"^#(?:[0-9a-fA-F]{3}|[0-9a-fA-F]{6}|[0-9a-fA-F]{8})$")


def check_style(style: Style, registry) -> Style:
    """Resolve and validate ``style`` against ``registry``; return the checked copy.

    Every stage's choices are resolved (unknown names get a "did you mean" hint,
    parameters are type- and range-checked, defaults filled in); layers are checked by
    name, kinds (a plugin's kind is a name only while the plugin is loaded in this
    registry) and constant stroke paint.  A layer from a ``.style`` file was checked at
    its source location already: only its kinds are checked here, each layer's first
    unknown kind reported together (up to :data:`MAX_ERRORS`), as the loader reports
    each layer's first error.
    """
    where = f"style '{style.name}'"
    resolved = {stage: _resolve_stage(where, stage, choices, registry)
                for stage, choices in style.pipeline.items()}
    for stage in ("stylize", "emit"):
        if not resolved.get(stage):
            raise StyleError(f"{where}: no {stage} algorithm selected")
    kinds = getattr(registry, "kinds", BUILTIN_TABLE)
    broken = tuple(getattr(registry, "broken", ()))
    names, kind_errors = set(), []
    for layer in style.layers:
        if layer.name in names:
            raise StyleError(f"{where}: layer '{layer.name}' is defined twice")
        names.add(layer.name)
        if not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_-]*", layer.name):
            raise StyleError(f"{where}: layer name '{layer.name}' must be an identifier")
        if layer.program is not None:
            try:
                check_kinds(layer.program, kinds, broken)
            except StyleError as e:
                kind_errors.append(e)
            continue
        _check_plain_layer(f"{where}, layer '{layer.name}'", layer, kinds, broken)
    if kind_errors:
        first = kind_errors[0]
        first.also = tuple(kind_errors[1:MAX_ERRORS])
        raise first
    return replace(style, pipeline=resolved)


def _resolve_stage(where: str, stage: str, choices, registry) -> tuple:
    """One stage's choices with their parameters resolved by their algorithms."""
    if stage not in STAGES:
        raise StyleError(f"{where}: unknown stage '{stage}'" + did_you_mean(stage, STAGES))
    choices = tuple(choices)
    if len(choices) > 1 and stage not in MULTI_STAGES:
        raise StyleError(f"{where}: stage '{stage}' takes one algorithm, got "
                         f"{', '.join(c.name for c in choices)}")
    out = []
    for c in choices:
        algo = registry.get(stage, c.name, where)
        out.append(Choice(c.name, algo.resolve(dict(c.params), f"{where}, {stage} "
                                                                f"'{c.name}'"), c.loc))
    return tuple(out)


def _check_plain_layer(where: str, layer, kinds, broken) -> None:
    """A layer built in code (``Layer(kinds, stroke)``): its kinds and constant paint
    (width in px, opacity 0..1)."""
    for k in layer.kinds:
        if k not in kinds:
            close = did_you_mean(k, kinds)
            raise StyleError(f"{where}: unknown kind '{k}'" + close
                             + (f"; it may come from a plugin that failed to load: "
                                f"{'; '.join(broken)}" if broken and not close else ""))
    s = layer.stroke
    if not _COLOR.match(s.color):
        raise StyleError(f"{where}: bad colour {s.color!r}")
    if not (s.width > 0 and s.width < 1e4):
        raise StyleError(f"{where}: stroke width must be in (0, 10000) px, got {s.width}")
    if not 0 <= s.opacity <= 1:
        raise StyleError(f"{where}: opacity must be in [0, 1]")
    if s.linecap not in ("butt", "round", "square"):
        raise StyleError(f"{where}: bad linecap {s.linecap!r}")
    if s.linejoin not in ("miter", "round", "bevel"):
        raise StyleError(f"{where}: bad linejoin {s.linejoin!r}")
