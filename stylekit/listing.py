"""What ``stylekit plugins`` shows, and the plugin guide's generated hook reference.

:func:`plugins_text` and :func:`plugins_json` list every stage's algorithms with their
source and parameters (defaults with units, ranges, choices), the curve kinds plugins
add, the third-party plugins (wrapper-only ones included) and the broken ones;
:func:`hook_reference` is the Markdown block of ``docs/plugin-guide.md`` between
``<!-- hooks:start -->`` and ``<!-- hooks:end -->``, generated from the hookspec
docstrings and the registry (``python -m stylekit.docs --write docs``; a test fails when
the file is out of date).
"""
from __future__ import annotations

import inspect
import re

from stylekit.errors import UsageError
from stylekit.hints import did_you_mean
from stylekit.registry import MULTI_STAGES, STAGES

#: How the dispatcher calls a stage's algorithm, and what the algorithm returns.
ALGORITHM_CALLS = {
    "contours": ("fn(ctx, None, **params)", "Curves"),
    "visibility": ("fn(ctx, curves, **params)", "Curves"),
    "cleanup": ("fn(ctx, curves, **params)", "Curves"),
    "chaining": ("fn(ctx, curves, **params)", "Curves"),
    "orientation": ("fn(ctx, curves, **params)", "Curves"),
    "trimming": ("fn(ctx, curves, **params)", "Curves"),
    "regions": ("fn(ctx, curves, **params)", "a regions object, or None"),
    "stylize": ("fn(ctx, curves, regions=regions, **params)", "Drawing"),
    "emit": ("fn(ctx, drawing, **params)", "str"),
}


def _number(v) -> str:
    return f"{v:g}" if isinstance(v, float) else str(v)


def _unit(unit: str) -> str:
    """`` UNIT`` after a number, or "" for counts, fractions and plain numbers."""
    return f" {unit}" if unit not in ("", "count", "fraction") else ""


def quantity(value, unit: str) -> str:
    """A parameter value as listings write it: ``0.5 px``, ``134 deg``, ``9`` (a count has
    no unit), ``on``/``off`` for booleans."""
    if isinstance(value, bool):
        return "on" if value else "off"
    if isinstance(value, (int, float)):
        return _number(value) + _unit(unit)
    return str(value)


def range_text(p) -> str:
    """A parameter's allowed values: ``0..180 deg``, ``≥ 0 px``, ``≤ 10``, ``one of a, b``,
    ``on/off``, or "" when anything goes."""
    if p.type == "bool":
        return "on/off"
    if p.type == "choice":
        return "one of " + ", ".join(map(str, p.choices))
    if p.min is not None and p.max is not None:
        return f"{_number(p.min)}..{_number(p.max)}{_unit(p.unit)}"
    if p.min is not None:
        return f"\N{GREATER-THAN OR EQUAL TO} {_number(p.min)}{_unit(p.unit)}"
    if p.max is not None:
        return f"\N{LESS-THAN OR EQUAL TO} {_number(p.max)}{_unit(p.unit)}"
    return ""


def _wrap(text: str, first: str, rest: str) -> list:
    """``text`` in lines of at most 92 columns (a terminal's width, with room to spare)."""
    import textwrap
    return textwrap.wrap(text, 92, initial_indent=first, subsequent_indent=rest,
                         break_on_hyphens=False) or [first.rstrip()]


def _stages(stage):
    if stage is None:
        return list(STAGES)
    if stage not in STAGES:
        raise UsageError(f"unknown stage '{stage}'" + (did_you_mean(stage, STAGES) or
                                                       f" (stages: {', '.join(STAGES)})"))
    return [stage]


def _acts_in(info, stage) -> bool:
    """Whether a plugin has an algorithm or a hook in ``stage`` (None: any)."""
    return stage is None or any(a.startswith(f"{stage}/") for a in info.algorithms) \
        or f"stylekit_run_{stage}" in info.hooks


def _third_party(manager, stage):
    """Plugins that are not built-in (for one stage: those acting there)."""
    return [i for i in manager.plugins() if i.source != "built-in" and _acts_in(i, stage)]


def _hook_stage(hook: str) -> str:
    return hook.replace("stylekit_run_", "").replace("stylekit_", "")


def plugins_text(manager, stage: str | None = None, debug: bool = False) -> str:
    """The ``stylekit plugins`` listing.

    :param manager: a :class:`~stylekit.manager.Manager`.
    :param stage: only this stage (and the plugins acting there).
    :param debug: each broken plugin's traceback under its line.
    :raises UsageError: an unknown stage.
    """
    from stylekit.dispatch import GENERATOR_ATTRS
    from stylekit.manager import plugin_of
    lines = []
    for s in _stages(stage):
        lines.append(f"{s}:" + ("  (a style may select several)" if s in MULTI_STAGES else ""))
        algos = manager.registry.stage(s)
        if not algos:
            lines.append("  (none yet)")
        for name in sorted(algos):
            a = algos[name]
            lines.append(f"  {name:<18} {a.source}")
            lines += _wrap(a.doc, "      ", "      ")
            # a generator's back-references are the standard ones: only its own are news
            adds = [n for n in a.adds if s != "contours" or n not in GENERATOR_ATTRS]
            rw = "; ".join(part for part in (
                f"adds {', '.join(adds)}" if adds else "",
                f"reads {', '.join(a.reads)}" if a.reads else "") if part)
            if rw:
                lines.append(f"      ({rw})")
            for p in a.params:
                allowed = range_text(p)
                what = p.type if p.type in ("float", "int", "str") else ""
                detail = ", ".join(x for x in (what, allowed) if x)
                lines += _wrap(f"{p.name} = {quantity(p.default, p.unit)} ({detail}): {p.doc}",
                               "      ", "          ")
    added = [k for k in manager.registry.kinds.plugin_kinds.values()
             if stage is None or any(_acts_in(i, stage) for i in manager.plugins()
                                     if i.name == plugin_of(k.source))]
    if added:  # the built-in kinds are the language reference's; only news here
        lines.append("kinds:  (added by plugins; styles select them with `kind in {...}`)")
        for k in added:
            lines.append(f"  {k.name:<18} {k.source}")
            lines += _wrap(k.doc, "      ", "      ")
    others = _third_party(manager, stage)
    lines.append("plugins:")
    if not others:
        lines.append("  (built-in only" + ("" if manager.autoload else
                                          "; entry points not loaded") + ")")
    for info in others:
        what = []
        if info.algorithms:
            what.append(", ".join(info.algorithms))
        if info.kinds:
            what.append("kinds " + ", ".join(k.name for k in info.kinds))
        if info.wrappers:
            stages = [_hook_stage(h) for h in info.wrappers]
            what.append("wraps " + ("every stage" if set(stages) >= set(STAGES)
                                    else ", ".join(stages)))
        direct = [h for h in info.hooks if h not in info.wrappers
                  and h != "stylekit_register_algorithms"]
        if direct:
            what.append("implements " + ", ".join(_hook_stage(h) for h in direct))
        lines.append(f"  {info.name:<18} {info.source:<24} {'; '.join(what) or '(no hooks)'}")
    for b in manager.broken:
        lines.append(f"\N{DAGGER} {b.line()}")
        if debug:
            import traceback
            tb = "".join(traceback.format_exception(b.error)).rstrip()
            lines += ["    " + row for row in tb.splitlines()]
    return "\n".join(lines) + "\n"


def plugins_json(manager, stage: str | None = None) -> dict:
    """The ``stylekit plugins --json`` document: ``stages`` (stage -> algorithms, each with
    ``name``, ``source``, ``plugin``, ``doc``, ``adds``, ``reads``, ``params``: every
    :meth:`~stylekit.registry.Param.describe` field plus ``default_text`` and
    ``range_text`` as the text listing writes them), ``kinds`` (every curve kind, in index
    order: ``name``, ``index`` -- bit ``index`` of ``nature`` --, ``source``: "built-in"
    or the plugin's, ``doc``), ``plugins`` (every loaded plugin, or those acting in
    ``stage``: ``name``, ``source``, ``hooks``, ``wrappers``, ``algorithms``, and
    ``kinds``: the names of the kinds it adds, for a plugin that adds any), ``broken`` (one
    line each) and ``broken_plugins`` (``name``, ``distribution``, ``reason``).

    :raises UsageError: an unknown stage.
    """
    from stylekit.manager import plugin_of
    stages = _stages(stage)
    doc = {"stages": {}}
    for s in stages:
        doc["stages"][s] = [
            {"name": a.name, "source": a.source, "plugin": plugin_of(a.source), "doc": a.doc,
             "adds": list(a.adds), "reads": list(a.reads),
             "params": [dict(p.describe(), default_text=quantity(p.default, p.unit),
                             range_text=range_text(p)) for p in a.params]}
            for a in (manager.registry.stage(s)[n] for n in sorted(manager.registry.stage(s)))]
    table = manager.registry.kinds
    doc["kinds"] = [{"name": n, "index": i,
                     "source": table.plugin_kinds[n].source if n in table.plugin_kinds
                     else "built-in", "doc": table.doc(n)} for i, n in enumerate(table)]
    infos = [i for i in manager.plugins() if _acts_in(i, stage)]
    doc["plugins"] = [{"name": i.name, "source": i.source, "hooks": list(i.hooks),
                       "wrappers": list(i.wrappers), "algorithms": list(i.algorithms),
                       **({"kinds": [k.name for k in i.kinds]} if i.kinds else {})}
                      for i in infos]
    doc["broken"] = [b.line() for b in manager.broken]
    doc["broken_plugins"] = [{"name": b.name, "distribution": b.dist, "reason": b.reason}
                             for b in manager.broken]
    return doc


# -- the hook reference (docs/plugin-guide.md) ---------------------------------------------

def _markdown(text: str) -> str:
    """reStructuredText roles and literals of a docstring as Markdown code spans; a name
    :mod:`stylekit.plugin` exports is written as plugin authors import it (``Curves``,
    not ``stylekit.model.curves.Curves``)."""
    from stylekit import plugin
    public = set(plugin.__all__)

    def role(m):
        target = m.group(2)
        last = target.split(".")[-1]
        return f"`{last if m.group(1) or last in public else target}`"
    text = re.sub(r":(?:class|func|meth|mod|data|attr|exc):`(~?)([^`]+)`", role, text)
    return re.sub(r"``([^`]+)``", r"`\1`", text)


def _sections(doc: str) -> dict:
    """A hookspec docstring split into ``summary`` (paragraphs), ``params`` (name ->
    text), ``returns``, ``call`` and ``since``; continuation lines joined."""
    out = {"summary": [[]], "params": {}, "returns": "", "call": "", "since": ""}
    field = None  # the field a continuation line belongs to: ("params", name) or (key,)
    for raw in doc.splitlines():
        line = raw.strip()
        m = re.match(r":param (\w+):\s*(.*)", line)
        v = re.match(r"\.\. versionadded:: (\S+)", line)
        if m:
            field = ("params", m.group(1))
            out["params"][m.group(1)] = m.group(2)
        elif line.startswith(":returns:") or line.startswith("Call:"):
            key, _, rest = line.partition(":returns:") if line.startswith(":returns:") \
                else line.partition("Call:")
            field = ("returns",) if line.startswith(":returns:") else ("call",)
            out[field[0]] = rest.strip()
        elif v:
            out["since"], field = v.group(1), None
        elif not line:
            if field is None and out["summary"][-1]:
                out["summary"].append([])
        elif field is None:
            out["summary"][-1].append(line)
        elif field[0] == "params":
            out["params"][field[1]] += " " + line
        else:
            out[field[0]] += " " + line
    out["summary"] = "\n\n".join(" ".join(p) for p in out["summary"] if p)
    return out


def _hookspecs() -> list:
    from stylekit import hookspecs
    specs = [(n, f) for n, f in vars(hookspecs).items()
             if n.startswith("stylekit_") and inspect.isfunction(f)]
    return sorted(specs, key=lambda x: x[1].__code__.co_firstlineno)


def hook_reference(registry=None) -> str:
    """Markdown reference of every hook (from :mod:`stylekit.hookspecs`' docstrings) and
    of each stage's algorithm call with its built-in algorithms (from the registry).

    :param registry: a :class:`~stylekit.registry.Registry`; default: the built-ins only
        (no entry points), so the text does not depend on what is installed.
    """
    if registry is None:
        from stylekit.manager import load_manager
        registry = load_manager(autoload=False).registry
    lines = ["A hook implementation, wrapper or not, takes any subset of its hook's arguments, "
             "by name.  Every stage hook is `firstresult`: the first non-None result wins, "
             "and the core dispatcher runs last (`trylast`).", ""]
    for name, fn in _hookspecs():
        args = ", ".join(inspect.signature(fn).parameters)
        stage = name.replace("stylekit_run_", "") if name.startswith("stylekit_run_") else None
        title = f"### `{name}({args})`"
        if stage is not None:
            title += f" — stage {STAGES.index(stage) + 1}, {stage}"
        doc = _sections(inspect.getdoc(fn) or "")
        lines += [title, "", _markdown(doc["summary"]), ""]
        if doc["params"]:
            lines += ["| argument | meaning |", "|---|---|"]
            lines += [f"| `{k}` | {_markdown(v)} |" for k, v in doc["params"].items()]
            lines.append("")
        if doc["returns"]:
            lines += [f"**Returns** {_markdown(doc['returns'])}", ""]
        if doc["call"]:
            lines += [f"**Called** {_markdown(doc['call'])}"
                      + (f" Since {doc['since']}." if doc["since"] else ""), ""]
        if stage is not None:
            call, returns = ALGORITHM_CALLS[stage]
            names = sorted(registry.stage(stage))
            many = ("the style may select several, all run and their curves are joined"
                    if stage == "contours" else
                    "the style may select several, applied one after the other in its order"
                    if stage in MULTI_STAGES else "the style selects at most one")
            lines += [f"**Algorithms** for this stage are called `{call}` and return "
                      f"{returns}; {many}.  Built-in: "
                      + (", ".join(f"`{n}`" for n in names) if names else "none yet")
                      + f" (`stylekit plugins {stage}`).", ""]
    return "\n".join(lines).rstrip() + "\n"
