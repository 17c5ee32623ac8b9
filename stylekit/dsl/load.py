"""Load a ``.style`` file (or a built-in style by name) into a checked Style."""
from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np

from stylekit.model.curves import BUILTIN_TABLE
from stylekit.errors import StyleError
from stylekit.hints import did_you_mean
from stylekit.io.strokeshapes import stroke_shape
from stylekit.patterns import PATTERNS
from stylekit.registry import MULTI_STAGES, STAGES
from stylekit.model.style import (Choice, Layer, RegionFill, RegionStyle, Style, Stroke,
                                  default_style, light_words)
from stylekit.dsl import ast as A
from stylekit.dsl.check import (BUILTIN_STYLES, MAX_ERRORS, MAX_INCLUDE_DEPTH, MAX_LAYERS,
                                REGION_CLASSES, Checker, LayerProgram, check_kinds, check_style,
                                merge, resolve_include)
from stylekit.dsl.evaluate import Env, evaluate
from stylekit.dsl.env import NORMAL_MESSAGE, RIBBON_MESSAGE
from stylekit.dsl.names import (ATTRIBUTES, NUM, PARAM_UNITS, PROPS, REGION_ATTRS, REGION_NAMES,
                                RIBBON_ONLY, RIBBON_PROPS, type_name)
from stylekit.dsl.parser import MAX_FILE_BYTES, gc_paused, parse


#: most passes a layer's `repeat` may draw
MAX_REPEAT = 16


def builtin_styles() -> dict:
    """name -> path of every built-in style."""
    return {p.stem: p for p in sorted(BUILTIN_STYLES.glob("*.style"))}


def find_style(spec: str) -> Path:
    """A style given as a path or a built-in name."""
    p = Path(spec)
    if p.is_file():
        return p
    if spec in builtin_styles():
        return builtin_styles()[spec]
    hint = did_you_mean(spec, builtin_styles())
    raise StyleError(f"{spec}: no such style file or built-in style"
                     + (hint or f" (built-in: {', '.join(builtin_styles())})"))


def load_style_text(text: str, registry, file: str = "<style>",
                    overrides: dict | None = None) -> Style:
    """Like :func:`load_style` for text that is not in a file (includes resolve against
    the current folder and the built-in styles)."""
    sources = {file: text}
    try:
        with gc_paused():
            return _load(file, registry, overrides or {}, sources)
    except StyleError as e:
        e.with_source(sources)
        raise


def _read(path: Path) -> str:
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise StyleError(f"{path}: cannot read: {exc.strerror or exc}") from exc
    if len(data) > MAX_FILE_BYTES:
        raise StyleError(f"{path}: style file is larger than {MAX_FILE_BYTES // 1024} KiB")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise StyleError(f"{path}: not UTF-8 text (byte {exc.start})") from exc


def collect_includes(path: Path, sources: dict, stack: tuple, mixin: bool, out: list):
    """Parse ``path`` and its includes depth first (base before child).

    :param sources: file name -> text, read into as files are parsed (text already in
        it is used instead of the file); the style hash of ``stylekit batch`` reads it.
    :param stack: the files including this one (include cycles and depth are errors).
    :param mixin: this file is reached through ``use`` (only its params, rules and
        layers count).
    :param out: ``(StyleFile, mixin)`` pairs appended in load order.
    """
    if len(stack) > MAX_INCLUDE_DEPTH:
        raise StyleError(f"{path}: includes nest deeper than {MAX_INCLUDE_DEPTH}")
    key = str(path)
    text = sources[key] if key in sources else _read(path)
    sources[key] = text
    tree = parse(text, key)
    for inc, is_mixin in [(s, False) for s in tree.extends] + [(s, True) for s in tree.uses]:
        base = Path(key).parent if Path(key).parent.is_dir() else Path.cwd()
        target = resolve_include(inc.value, base)
        if target is None:
            raise StyleError(f"cannot find style '{inc.value}' (looked beside {Path(key).name} "
                             f"and in the built-in styles)", inc.loc)
        if str(target) in stack + (key,):
            chain = " -> ".join(Path(s).name for s in stack + (key, str(target)))
            raise StyleError(f"include cycle: {chain}", inc.loc)
        collect_includes(target, sources, stack + (key,), mixin or is_mixin, out)
    out.append((tree, mixin))


def load_style(spec: str, registry, overrides: dict | None = None) -> Style:
    """Load, check and resolve a style.

    :param spec: a ``.style`` path or a built-in style name.
    :param overrides: ``--set`` values: param name -> value text (e.g. ``"2.5px"``).
    :raises StyleError: with file, line, column, the source line and a caret.
    """
    sources: dict = {}
    try:
        with gc_paused():
            return _load(find_style(spec), registry, overrides or {}, sources)
    except StyleError as e:
        e.with_source(sources)
        raise


def _load(path, registry, overrides, sources) -> Style:
    files: list = []
    start = path if str(path) in sources else Path(path).resolve()
    collect_includes(start, sources, (), False, files)
    m = merge(files)
    params: dict = {}  # name -> (type, value, ParamDecl), filled in declaration order
    checker = Checker(params)  # a param's value may use the params declared before it
    _declare_params(m, checker, params)
    _override_params(params, overrides, m, registry, checker)
    env = Env(params={k: v[1] for k, v in params.items()})
    _check_param_ranges(params, overrides, env)
    checker.params = {k: (v[0], v[1]) for k, v in params.items()}
    pipeline = _pipeline(m, overrides, registry, checker, env)
    # layers and the regions block are checked independently: report each one's first
    # error (up to MAX_ERRORS), as a compiler does, rather than stop at the first layer
    layers, errors = _layers(m, params, checker, registry)
    regions = None
    if m["regions"] is not None:
        try:
            regions = _check_regions(m["regions"], checker, env)
        except StyleError as e:
            errors.append(e)
        if "regions" not in pipeline:  # a regions block needs the stage: its implied one
            implied = [n for n, a in registry.stage("regions").items() if a.implied]
            if implied:
                pipeline["regions"] = (Choice(implied[0]),)
    if errors:
        first = errors[0]
        first.also = tuple(errors[1:MAX_ERRORS])
        raise first
    lights = tuple(_light(d, checker, env) for d in m["lights"])
    name = m["name"].value if m["name"] is not None else Path(str(path)).stem
    seed = int(m["seed"].value) if m["seed"] is not None else 0
    style = Style(name, m["description"].value if m["description"] else "", pipeline,
                  tuple(layers), seed, params={k: v[1] for k, v in params.items()},
                  source=str(path), regions=regions, lights=lights)
    return check_style(style, registry)  # fills the defaults of stages the file leaves out


def _declare_params(m, checker: Checker, params: dict) -> None:
    """Type and evaluate the merged style's params into ``params`` (the dict ``checker``
    reads), in order; a range's bounds must have the value's type."""
    for name, p in m["params"].items():
        t = checker.type_of(p.default, allow_attrs=False)
        value = evaluate(p.default, Env(params={k: v[1] for k, v in params.items()}))
        if p.lo is not None:
            for bound in (p.lo, p.hi):
                bt = checker.type_of(bound, allow_attrs=False)
                if bt != t:
                    raise StyleError(f"range of '{name}' is {type_name(bt)} but the value is "
                                     f"{type_name(t)}", bound.loc)
        params[name] = (t, value, p)


def _override_params(params: dict, overrides: dict, m, registry, checker: Checker) -> None:
    """Apply ``--set NAME=VALUE`` to the style's params (same type and unit); names with
    a dot are algorithm parameters, applied to the pipeline later."""
    for name, text in overrides.items():
        if "." in name:
            continue  # an algorithm parameter: applied once the pipeline is resolved
        if name not in params:
            raise StyleError(f"--set {name}={text}: the style has no parameter '{name}'"
                             + (did_you_mean(name, params) or
                                f" (parameters: {', '.join(params) or 'none'})")
                             + _algorithm_param_hint(name, m, registry))
        try:
            node = parse(f"param x = {text}", "--set").params[0].default
            t = checker.type_of(node, allow_attrs=False)
        except StyleError as e:
            # the location would point into the one-line "--set" text: say it in words
            raise StyleError(f"--set {name}={text}: not a value: {e.message}") from None
        if t != params[name][0]:
            raise StyleError(f"--set {name}={text}: '{name}' takes {type_name(params[name][0])}"
                             f", got {type_name(t)}")
        params[name] = (t, evaluate(node, Env(params={k: v[1] for k, v in params.items()})),
                        params[name][2])


def _check_param_ranges(params: dict, overrides: dict, env: Env) -> None:
    """Every numeric param within its declared range (bounds evaluated in ``env``)."""
    for name, (t, value, p) in params.items():
        if p.lo is not None and t[0] == NUM:
            lo, hi = evaluate(p.lo, env), evaluate(p.hi, env)
            if not lo <= value <= hi:
                def shown(v, unit=t[1]):
                    return f"{np.degrees(v) if unit == 'deg' else v:g}{unit}"
                where = f"--set {name}={overrides[name]}: " if name in overrides else ""
                raise StyleError(f"{where}parameter '{name}' = {shown(value)} is outside its "
                                 f"range {shown(lo)} to {shown(hi)}",
                                 p.default.loc if name not in overrides else None)


def _pipeline(m, overrides: dict, registry, checker: Checker, env: Env) -> dict:
    """stage -> Choices: the default style's, replaced stage by stage by the file's,
    then ``--set STAGE.PARAM=VALUE`` applied."""
    pipeline = dict(default_style().pipeline)
    for stage_name, decl in m["stages"].items():
        if stage_name not in STAGES:
            raise StyleError(f"unknown stage '{stage_name}'", decl.loc,
                             did_you_mean(stage_name, STAGES, sep=""))
        if len(decl.algos) > 1 and stage_name not in MULTI_STAGES:
            raise StyleError(f"stage '{stage_name}' takes one algorithm", decl.algos[1].loc)
        choices = []
        for call in decl.algos:
            choices.append(_choice(stage_name, call, registry, checker, env))
        pipeline[stage_name] = tuple(choices)
    for name, text in overrides.items():
        if "." in name:
            _override_algorithm(pipeline, name, text, registry, checker, env)
    return pipeline


def _layers(m, params: dict, checker: Checker, registry) -> tuple[list, list]:
    """``(layers, errors)``: the checked layers, and the first error of each layer that
    has one (its kinds checked against the registry's too, so an unknown kind and
    another layer's error are in one report).  The shared rules are checked first."""
    if len(m["layers"]) > MAX_LAYERS:
        extra = list(m["layers"].values())[MAX_LAYERS]
        raise StyleError(f"more than {MAX_LAYERS} layers", extra.loc)
    errors, layers = [], []
    rules = m["rules"]
    for name, r in rules.items():
        if name in params or name in ATTRIBUTES:
            raise StyleError(f"rule '{name}' has the name of a "
                             f"{'parameter' if name in params else 'curve attribute'}",
                             r.loc, "rename the rule")
        checker.type_of(A.expand_rules(r.expr, rules))  # its own errors, at the rule
    kinds = getattr(registry, "kinds", BUILTIN_TABLE)
    for lay in m["layers"].values():
        try:
            layer = _layer(_expand_layer(lay, rules), checker)
            if layer.program is not None:
                check_kinds(layer.program, kinds, tuple(getattr(registry, "broken", ())))
            layers.append(layer)
        except StyleError as e:
            errors.append(e)
    return layers, errors


def _choice(stage, call: A.AlgoCall, registry, checker, env) -> Choice:
    try:
        algo = registry.get(stage, call.name)
    except StyleError as e:
        names = registry.stage(stage)
        broken = (f"; it may come from a plugin that failed to load: "
                  f"{'; '.join(registry.broken)}" if registry.broken else "")
        raise StyleError(f"unknown {stage} algorithm '{call.name}'{broken}", call.loc,
                         (did_you_mean(call.name, names, sep="")
                          or f"known: {', '.join(sorted(names))}")
                         + f" (see `stylekit plugins {stage}`)") from e
    decl = {p.name: p for p in algo.params}
    given = {}
    for arg in call.args:
        p = decl.get(arg.name)
        if p is None:
            raise StyleError(f"{stage} algorithm '{call.name}' has no parameter '{arg.name}'",
                             arg.loc, did_you_mean(arg.name, decl, sep="") or
                             f"parameters: {', '.join(decl) or 'none'}")
        given[arg.name] = _arg_value(p, arg, checker, env)
    try:
        return Choice(call.name, algo.resolve(given, f"{stage} '{call.name}'"), call.loc)
    except StyleError as e:
        bad = next((a for a in call.args if f"'{a.name}'" in e.message), call)
        raise StyleError(e.message.split(": ", 1)[-1], bad.loc) from None


def _chosen(m, registry) -> list:
    """(stage, algorithm) of every algorithm the merged style will run, known ones only."""
    pipeline = {stage: [c.name for c in choices]
                for stage, choices in default_style().pipeline.items()}
    pipeline.update({stage: [c.name for c in decl.algos] for stage, decl in m["stages"].items()
                     if stage in STAGES})
    out = []
    for stage, names in pipeline.items():
        for n in names:
            algo = registry.stage(stage).get(n)
            if algo is not None:
                out.append((stage, algo))
    return out


def _algorithm_param_hint(name: str, m, registry) -> str:
    """``; for an algorithm's parameter: --set STAGE.NAME=...`` when a chosen algorithm
    has a parameter ``name`` (a user who meant the algorithm's, not the style's)."""
    hits = [stage for stage, algo in _chosen(m, registry)
            if any(p.name == name for p in algo.params)]
    return f"; an algorithm's parameter is --set {hits[0]}.{name}=..." if hits else ""


def _override_algorithm(pipeline: dict, key: str, text: str, registry, checker, env) -> None:
    """Apply ``--set STAGE.PARAM=VALUE`` (or ``STAGE.ALGORITHM.PARAM``) to the algorithm
    the style chose for that stage: the value is parsed, type-checked and range-checked
    like an argument written in the style; STAGE.PARAM must name a parameter exactly one
    of the stage's chosen algorithms has."""
    where = f"--set {key}={text}"
    parts = key.split(".")
    if len(parts) not in (2, 3) or not all(parts):
        raise StyleError(f"{where}: an algorithm parameter is STAGE.PARAM or "
                         f"STAGE.ALGORITHM.PARAM (e.g. visibility.tolerance=2px)")
    stage, param = parts[0], parts[-1]
    if stage not in STAGES:
        hint = did_you_mean(stage, STAGES)
        raise StyleError(f"{where}: unknown stage '{stage}'"
                         + (hint or f" (stages: {', '.join(STAGES)})"))
    chosen = [(i, c, registry.get(stage, c.name)) for i, c in enumerate(pipeline.get(stage, ()))]
    if not chosen:
        raise StyleError(f"{where}: the style selects no {stage} algorithm")
    uses = ", ".join(c.name for _, c, _ in chosen)
    if len(parts) == 3:
        hits = [x for x in chosen if x[1].name == parts[1]]
        if not hits:
            hint = did_you_mean(parts[1], [c.name for _, c, _ in chosen])
            raise StyleError(f"{where}: the style's {stage} stage does not use '{parts[1]}' "
                             f"(it uses {uses})" + hint)
    else:
        hits = [x for x in chosen if any(p.name == param for p in x[2].params)]
        if not hits:
            names = sorted({p.name for _, _, a in chosen for p in a.params})
            hint = did_you_mean(param, names)
            raise StyleError(f"{where}: no {stage} algorithm the style uses ({uses}) has a "
                             f"parameter '{param}'" + (hint or
                                                        f" (parameters: "
                                                        f"{', '.join(names) or 'none'})"))
    if len(hits) > 1:
        which = ", ".join(f"{stage}.{c.name}.{param}" for _, c, _ in hits)
        raise StyleError(f"{where}: ambiguous, the style's {stage} stage uses "
                         + (f"'{hits[0][1].name}' {len(hits)} times" if len(parts) == 3 else
                            f"several algorithms with '{param}'; give one of {which}"))
    i, choice, algo = hits[0]
    decl = {p.name: p for p in algo.params}
    if param not in decl:
        hint = did_you_mean(param, decl)
        raise StyleError(f"{where}: {stage} algorithm '{algo.name}' has no parameter "
                         f"'{param}'" + (hint or
                                         f" (parameters: {', '.join(decl) or 'none'})"))
    try:
        node = parse(f"param x = {text}", "--set").params[0].default
        value = _arg_value(decl[param], A.Arg(node.loc, param, node), checker, env)
    except StyleError as e:
        # the location would point into the one-line "--set" text: say it in words
        raise StyleError(f"{where}: {e.message}") from None
    params = algo.resolve({**choice.params, param: value}, where)
    stage_choices = list(pipeline[stage])
    stage_choices[i] = Choice(choice.name, params)
    pipeline[stage] = tuple(stage_choices)


def param_value(param, text: str, where: str):
    """``text`` written as a style writes an algorithm argument (``"4px"``, ``"30deg"``,
    ``"on"``, a choice's name) as the value ``param`` (a
    :class:`~stylekit.registry.Param`) takes: parsed, and type-, unit- and range-checked
    as in a .style file (a StyleError naming ``where`` otherwise)."""
    try:
        node = parse(f"param x = {text}", where).params[0].default
        return _arg_value(param, A.Arg(node.loc, param.name, node), Checker({}),
                          Env(params={}))
    except StyleError as e:
        raise StyleError(f"{where}: {e.message}") from None


def _arg_value(p, arg, checker, env):
    node = arg.value
    if p.type == "choice" and isinstance(node, A.Name) and node.id not in checker.params:
        return node.id
    t = checker.type_of(node, allow_attrs=False)
    v = evaluate(node, env)
    if p.type == "bool":
        if t != ("bool", ""):
            raise StyleError(f"'{p.name}' takes on/off, got {type_name(t)}", node.loc)
        return bool(v)
    if p.type in ("float", "int"):
        want = PARAM_UNITS.get(t[1]) if t[0] == NUM else None
        if t[0] != NUM or (want or "") != (p.unit if p.unit in ("px", "deg", "world") else ""):
            unit = {"world": "wu"}.get(p.unit, p.unit)
            need = f"a number in {unit}" if unit not in ("", "count", "fraction") else \
                "a plain number"
            raise StyleError(f"'{p.name}' takes {need}, got {type_name(t)}", node.loc)
        return float(np.degrees(v)) if t[1] == "deg" else float(v)
    if p.type == "str":
        if t != ("str", ""):
            raise StyleError(f"'{p.name}' takes a string, got {type_name(t)}", node.loc)
        return v
    return v


def _expand_layer(lay: A.LayerDecl, rules: dict) -> A.LayerDecl:
    """The layer with every shared rule's name replaced by its expression."""
    if not rules:
        return lay
    from dataclasses import replace

    def ex(node):
        return A.expand_rules(node, rules)

    def props(ps):
        return tuple(replace(p, value=ex(p.value), more=tuple(ex(v) for v in p.more))
                     for p in ps)
    ops = []
    for op in lay.ops:
        if isinstance(op, A.OffsetOp):
            op = replace(op, amount=ex(op.amount))
        elif isinstance(op, (A.StrokeOp, A.RibbonOp)):
            op = replace(op, props=props(op.props))
        elif isinstance(op, A.GeomOp) and op.value is not None:
            op = replace(op, value=ex(op.value))
        ops.append(op)
    return replace(lay, select=ex(lay.select), ops=tuple(ops))


def _layer(lay: A.LayerDecl, checker: Checker) -> Layer:
    """A checked layer: its statements in order as a :class:`LayerProgram`."""
    if lay.select is not None:
        _ribbon_only(lay.select, lay, "select")
        t = checker.type_of(lay.select)
        if t != ("bool", ""):
            raise StyleError(f"select needs a condition (true/false), got {type_name(t)}",
                             lay.select.loc)
    stroke, ribbons, offset, repeat, geometry = {}, [], None, None, []
    for op in lay.ops:
        if isinstance(op, A.GeomOp):
            geometry.append((op.name, _geometry_value(op, checker)))
            continue
        if isinstance(op, A.RepeatOp):
            if repeat is not None:
                raise StyleError("a layer has one repeat statement", op.loc)
            repeat = _repeat_count(op, checker)
            continue
        if isinstance(op, A.OffsetOp):
            _ribbon_only(op.amount, op, "offset")
            t = checker.type_of(op.amount)
            if t != (NUM, "px"):
                raise StyleError(f"offset takes a number in px, got {type_name(t)}",
                                 op.amount.loc)
            offset = op.amount
            if geometry:  # after a geometry statement: applied in its place among them
                geometry.append(("offset", 0.0))
            continue
        props = _op_props(op, checker)
        if isinstance(op, A.StrokeOp):
            if stroke:
                raise StyleError("a layer has one stroke statement", op.loc)
            stroke = _stroke_shape(props, op)
        else:
            ribbons.append((op.side, props, op.loc))
    prog = LayerProgram(lay.select, stroke, tuple(ribbons), offset, lay.loc, repeat or 1,
                        tuple(geometry))
    return Layer(lay.name, kinds=(), stroke=Stroke(), program=prog)


def _params_env(checker: Checker) -> Env:
    """An environment of the style's params alone (what a constant may read)."""
    return Env(params={k: p[1] for k, p in checker.params.items()})


def _geometry_value(op: A.GeomOp, checker: Checker) -> float:
    """A geometry statement's length, px (0 for ``chord``, which takes none)."""
    takes = op.name != "chord"
    if takes != (op.value is not None):
        raise StyleError(f"{op.name} takes a length in px" if takes else
                         "chord takes no value", op.loc)
    if not takes:
        return 0.0
    t = checker.type_of(op.value, allow_attrs=False)
    if t != (NUM, "px"):
        raise StyleError(f"{op.name} takes a number in px, got {type_name(t)}", op.value.loc)
    v = float(evaluate(op.value, _params_env(checker)))
    if op.name != "stretch" and not 0 < v <= 1000:
        raise StyleError(f"{op.name} takes a tolerance in (0, 1000] px, got {v:g}px",
                         op.value.loc)
    return v


def _repeat_count(op: A.RepeatOp, checker: Checker) -> int:
    """A ``repeat`` statement's number of passes, 1 to :data:`MAX_REPEAT`."""
    t = checker.type_of(op.count, allow_attrs=False)
    v = evaluate(op.count, _params_env(checker)) if t == (NUM, "") else None
    if v is None or v != int(v) or not 1 <= v <= MAX_REPEAT:
        raise StyleError(f"repeat takes a whole number of passes, 1 to {MAX_REPEAT}",
                         op.count.loc)
    return int(v)


def _op_props(op, checker: Checker) -> dict:
    """A stroke or ribbon statement's properties: name -> expression (a dash pattern's
    further lengths as ``dash.1``, ``dash.2``, ...), each type-checked."""
    props = {}
    table = PROPS if isinstance(op, A.StrokeOp) else RIBBON_PROPS
    for pr in op.props:
        if pr.name not in table:
            raise StyleError(f"{pr.name} applies to strokes, not ribbons (a ribbon takes "
                             f"{', '.join(RIBBON_PROPS)})", pr.loc)
        want = table[pr.name]
        if pr.name in props:
            raise StyleError(f"'{pr.name}' is given twice", pr.loc)
        if want[0] == "enum":
            if not isinstance(pr.value, A.Name) or pr.value.id not in want[1]:
                got = getattr(pr.value, "id", "this")
                raise StyleError(f"{pr.name} is one of {', '.join(want[1])}, not '{got}'",
                                 pr.value.loc, did_you_mean(str(got), want[1], sep=""))
        else:
            for v in (pr.value, *pr.more):
                _ribbon_only(v, op, pr.name)
                checker.expecting = want
                try:
                    t = checker.type_of(v)
                finally:
                    checker.expecting = None
                if t != want:
                    raise StyleError(f"{pr.name} takes {type_name(want)}, got "
                                     f"{type_name(t)}", v.loc)
        if pr.more and pr.name != "dash":
            raise StyleError(f"{pr.name} takes one value; only dash takes several (a "
                             f"dash pattern: on, off, on, off ... px)", pr.more[0].loc)
        props[pr.name] = pr.value
        # a dash pattern's further lengths, as dash.1, dash.2, ... (each an expression)
        props.update({f"{pr.name}.{k}": v for k, v in enumerate(pr.more, 1)})
    return props


def _stroke_shape(props: dict, op) -> dict:
    """A stroke statement's properties with ``shape "file.svg"`` (a skeletal stroke)
    resolved beside the style and read (a bad file is an error here, at its place);
    ``period`` without ``shape`` is an error."""
    if "shape" not in props:
        if "period" in props:
            raise StyleError("period is the length of one copy of a stroke shape: give "
                             "shape \"file.svg\" too", props["period"].loc)
        return props
    node = props["shape"]
    if not isinstance(node, A.Str):
        raise StyleError("shape takes a file name in quotes: shape \"brush.svg\"", node.loc)
    path = _stroke_shape_file(node.value, node.loc)
    try:
        stroke_shape(path)
    except StyleError as e:
        raise StyleError(e.message, node.loc) from None
    return {**props, "shape": replace(node, value=path)}


def _ribbon_only(node, op, prop: str) -> None:
    """StyleError unless the attributes only a ribbon's paint reads (``v``, across the
    ribbon) are read there: by a ribbon statement's color or opacity."""
    used = A.names_in(node) & RIBBON_ONLY
    if used and (isinstance(op, A.StrokeOp) or prop not in ("color", "opacity")):
        raise StyleError(f"'{sorted(used)[0]}' (across a ribbon) is read only by a ribbon's "
                         f"color and opacity", node.loc)


#: regions block settings -> (unit the value takes, lowest, highest, what it is)
REGION_SETTINGS = {"fit": ("px", 0.0, 100.0, "Bezier fitting tolerance"),
                   "elide": ("", 0.0, 1e8, "smallest region area drawn, px^2"),
                   "grow": ("px", -100.0, 100.0, "region offset (negative shrinks)"),
                   "sloppy": ("px", 0.0, 100.0, "misalignment of neighbouring regions")}


def _light(d: A.LightDecl, checker, env) -> tuple:
    """A light statement as ``(frame, (x, y, z))`` (see :class:`Style`)."""
    if d.frame == "camera":
        try:
            return ("camera", light_words(d.words))
        except ValueError as e:
            raise StyleError(str(e), d.loc) from None
    v = tuple(_plain_number(x, checker, env, "a world light") for x in d.vector)
    if not any(v):
        raise StyleError("a world light needs a non-zero direction", d.loc)
    return ("world", v)


def _plain_number(node, checker, env, what: str, unit: str = "") -> float:
    t = checker.type_of(node, allow_attrs=False)
    if t != (NUM, unit):
        need = f"a number in {unit}" if unit else "a plain number"
        raise StyleError(f"{what} takes {need}, got {type_name(t)}", node.loc)
    return float(evaluate(node, env))


def _check_fill_class(f, bands: list) -> None:
    """A fill's region class must be one the regions make: ``lit-N`` only up to the
    number of band thresholds (it would paint nothing, yet lend its fill)."""
    base, _, band = f.region_class.partition("-")
    if base not in REGION_CLASSES or (band and (base != "lit" or not band.isdigit()
                                                 or str(int(band)) != band)):
        raise StyleError(f"unknown region class '{f.region_class}'", f.loc,
                         did_you_mean(base, REGION_CLASSES, sep=""))
    if band and int(band) > len(bands):  # it would paint nothing, yet lend its fill
        n = len(bands)
        have = f"lit-0 .. lit-{n}" if n else "lit-0 only"
        raise StyleError(f"no region class '{f.region_class}': {n} band threshold"
                         f"{'s make' if n != 1 else ' makes'} {have}", f.loc)


def _check_regions(reg: A.RegionsDecl, checker: Checker, env=None) -> RegionStyle:
    """The checked, evaluated regions block."""
    env = env if env is not None else Env(params={k: v[1] for k, v in checker.params.items()})
    bands = []
    for b in reg.bands:
        t = checker.type_of(b, allow_attrs=False)
        if t != (NUM, ""):
            raise StyleError(f"bands are plain numbers (N.L thresholds), got {type_name(t)}",
                             b.loc)
        v = float(evaluate(b, env))
        if not 0.0 < v < 1.0:
            raise StyleError(f"a band threshold is an N.L value in (0, 1) (N.L <= 0 is "
                             f"shaded), got {v:g}", b.loc)
        if v in bands:
            raise StyleError(f"band threshold {v:g} is given twice", b.loc)
        bands.append(v)
    specular = None
    if reg.specular is not None:
        specular = _plain_number(reg.specular, checker, env, "specular")
        if not 0.0 < specular < 1.0:
            raise StyleError(f"specular is an N.H threshold in (0, 1), got {specular:g}",
                             reg.specular.loc)
    settings = {}
    for name, node in reg.settings:
        unit, lo, hi, what = REGION_SETTINGS[name]
        v = _plain_number(node, checker, env, f"{name} ({what})", unit)
        if not lo <= v <= hi:
            raise StyleError(f"{name} = {v:g}{unit} is outside {lo:g}{unit} to {hi:g}{unit}",
                             node.loc)
        settings[name] = v
    fills = []
    region_checker = Checker({**checker.params, **{k: (t, None) for k, (t, _) in
                                                   REGION_ATTRS.items()}})
    for f in reg.fills:
        _check_fill_class(f, bands)
        color = ""
        if f.color is not None:
            t = checker.type_of(f.color, allow_attrs=False)
            if t != ("color", ""):
                raise StyleError(f"fill takes a colour, got {type_name(t)}", f.color.loc)
            color = _hex_color(evaluate(f.color, env))
        kw = {}
        for prop in f.props:
            if prop.more:
                raise StyleError(f"{prop.name} takes one value", prop.more[0].loc)
            if prop.name not in ("color", "width", "opacity"):
                raise StyleError(f"a fill takes color (its outline), width (of the outline) "
                                 f"or opacity, not {prop.name}", prop.loc)
            want = PROPS[prop.name]
            # width and opacity may depend on the region: its area (px^2) and radius (px)
            per_region = prop.name != "color" and bool(REGION_NAMES & A.names_in(prop.value))
            t = (region_checker if per_region else checker).type_of(prop.value,
                                                                     allow_attrs=False)
            if t != want:
                raise StyleError(f"{prop.name} takes {type_name(want)}, got {type_name(t)}",
                                 prop.value.loc)
            if per_region:
                kw[prop.name] = prop.value  # evaluated per region when drawn
                continue
            v = evaluate(prop.value, env)
            if prop.name == "color":
                kw["stroke"] = _hex_color(v)
            elif prop.name == "width":
                kw["width"] = float(v)
            else:
                if not 0.0 <= float(v) <= 1.0:
                    raise StyleError(f"opacity is 0..1 (or 0%..100%), got {float(v):g}",
                                     prop.value.loc)
                kw["opacity"] = float(v)
        pattern = None
        if f.pattern is not None:
            pattern = _pattern(f.pattern, checker, env)
        fills.append(RegionFill(f.region_class, color, pattern=pattern, **kw))
    return RegionStyle(tuple(sorted(bands)), specular, tuple(fills), settings)


def _pattern(call: A.AlgoCall, checker, env) -> tuple:
    if call.name not in PATTERNS:
        raise StyleError(f"unknown fill pattern '{call.name}'", call.loc,
                         did_you_mean(call.name, PATTERNS, sep="")
                         or f"known: {', '.join(sorted(PATTERNS))}")
    decl = {p.name: p for p in PATTERNS[call.name][0]}
    given = {}
    for arg in call.args:
        p = decl.get(arg.name)
        if p is None:
            raise StyleError(f"pattern '{call.name}' has no parameter '{arg.name}'", arg.loc,
                             did_you_mean(arg.name, decl, sep="")
                             or f"parameters: {', '.join(decl)}")
        v = _arg_value(p, arg, checker, env)
        try:
            given[arg.name] = p.convert(v, f"pattern '{call.name}'")
        except StyleError as e:
            raise StyleError(e.message.split(": ", 1)[-1], arg.loc) from None
    params = {p.name: given.get(p.name, p.default) for p in decl.values()}
    if call.name == "skeletal":
        if not params["path"]:
            raise StyleError("pattern 'skeletal' needs path = \"shape.svg\"", call.loc)
        params["path"] = _stroke_shape_file(params["path"], call.loc)
    return (call.name, params)


def _stroke_shape_file(path: str, loc) -> str:
    """A skeletal stroke's shape file, resolved like an include: beside the style (at
    ``loc``), else among the built-in styles (``shapes/brush.svg`` is theirs)."""
    p = Path(path)
    if not p.is_absolute():
        p = Path(loc.file).resolve().parent / p
        if not p.is_file() and (BUILTIN_STYLES / path).is_file():
            p = BUILTIN_STYLES / path
    if p.suffix.lower() != ".svg" or not p.is_file():
        raise StyleError(f"stroke shape '{path}' is not an .svg file beside the style "
                         f"(or a built-in shape, such as shapes/brush.svg)", loc)
    return str(p)


def _hex_color(rgba) -> str:
    c = np.clip(np.asarray(rgba, float), 0.0, 1.0)
    out = "#" + "".join(f"{int(round(v * 255)):02x}" for v in c[:3])
    return out + (f"{int(round(c[3] * 255)):02x}" if len(c) > 3 and c[3] < 1 else "")


def check_renderable(style: Style, registry) -> list:
    """What ``render`` would refuse in a checked style, found without a scene.

    Raises :class:`StyleError` (positioned in the style) for a layer with ribbons when the
    style's trimming stage is empty (nothing gives them their width limits), and for
    ribbons, ``offset`` or an expression reading ``normal`` when the style's orientation
    stage is empty.  Returns the warnings render would give
    for the style itself: a regions block while no regions algorithm is installed.
    """
    try:
        orientation = bool(style.choices("orientation"))
        trimming = bool(style.choices("trimming"))
        for layer in style.layers:
            prog = layer.program
            if prog is None:
                continue
            if prog.ribbons and not trimming:
                raise StyleError(RIBBON_MESSAGE.format(layer=layer.name), prog.ribbons[0][2])
            if orientation:
                continue
            if prog.ribbons:
                raise StyleError(NORMAL_MESSAGE.format(layer=layer.name, what="a ribbon"),
                                 prog.ribbons[0][2])
            if prog.offset is not None:
                raise StyleError(NORMAL_MESSAGE.format(layer=layer.name, what="offset"),
                                 prog.offset.loc)
            exprs = ([prog.select] if prog.select is not None else []) + \
                list(prog.stroke.values())
            for e in exprs:
                if "normal" in A.names_in(e):
                    raise StyleError(NORMAL_MESSAGE.format(layer=layer.name,
                                                           what="`normal`"), e.loc)
    except StyleError as e:
        if e.loc is not None and e.source is None:
            try:
                e.source = Path(e.loc.file).read_text(encoding="utf-8")
            except (OSError, UnicodeDecodeError):
                pass  # no caret line, the position is still given
        raise
    if style.regions is not None and not registry.stage("regions"):
        return [f"warning: style '{style.name}': its regions block is not drawn: no regions "
                f"algorithm is installed yet"]
    return []


def check_warnings(style: Style, registry) -> list:
    """What ``check`` warns about besides :func:`check_renderable`'s: kinds a layer
    selects that no generator of the pipeline makes (:func:`unmade_kinds`), and a
    generator that needs a light when the style gives none (render then needs
    ``--light``; without one it refuses, exit 2).  Positioned one-line messages."""
    return unmade_kinds(style, registry) + [
        f"{_where(c.loc, style)}warning: contours '{c.name}' needs a light and the style "
        f"gives none: render needs --light X,Y,Z (or `light from upper-left` in the style)"
        for c in style.choices("contours")
        if not style.lights and registry.get("contours", c.name).needs_light]


def _where(loc, style) -> str:
    """``FILE:LINE:COL: `` of a style location, or ``style 'NAME': `` without one."""
    return f"{loc.file}:{loc.line}:{loc.col}: " if loc is not None else \
        f"style '{style.name}': "


def unmade_kinds(style: Style, registry) -> list:
    """One-line warnings for each kind a layer selects that no contour generator of the
    style's pipeline makes (a layer ``select kind in {suggestive}`` while ``contours:``
    has no ``suggestive``: it draws nothing), naming the generators that would.  None
    when a generator of the pipeline does not say what it emits (a plugin's)."""
    from stylekit.dsl.check import kind_tags
    gens = [registry.get("contours", c.name) for c in style.choices("contours")]
    if any(not (g.emits or g.kinds) for g in gens):
        return []
    made = {k for g in gens for k in g.emits} | {k.name for g in gens for k in g.kinds}
    makers: dict = {}
    for name, g in registry.stage("contours").items():
        for k in (*g.emits, *(k.name for k in g.kinds)):
            makers.setdefault(k, []).append(name)
    out, seen = [], set()
    for layer in style.layers:
        prog = layer.program
        if prog is None:
            continue
        for tag, loc in kind_tags(prog.select, prog.stroke, prog.ribbons, prog.offset):
            if tag in made or tag not in makers or (layer.name, tag) in seen:
                continue  # drawn, or no generator's kind (a ribbon side)
            seen.add((layer.name, tag))
            out.append(f"{_where(loc, style)}warning: layer '{layer.name}' selects kind "
                       f"'{tag}', which no contour generator of the pipeline makes: add "
                       f"{' or '.join(makers[tag])} to `contours:`")
    return out
