"""Generated pages of the docs site (kept in sync by tests/test_docs.py).

``python -m stylekit.docs --write docs`` regenerates every generated block of ``docs/``: a
page holds one between ``<!-- NAME:start -->`` and ``<!-- NAME:end -->`` (see
:data:`BLOCKS`); the prose around it is written by hand.  Without ``--write`` it prints
the algorithm reference.
"""
from __future__ import annotations

from stylekit.modulemap import layer_table, module_table
from stylekit.patterns import PATTERNS


def algorithm_table(registry) -> str:
    """Markdown: one row per algorithm parameter, grouped by stage and algorithm."""
    lines = ["| stage | algorithm | parameter | type | default | range | meaning |",
             "|---|---|---|---|---|---|---|"]
    for a in registry.all():
        first = f"| {a.stage} | `{a.name}` "
        if not a.params:
            lines.append(f"{first}| — | | | | {a.doc} |")
            continue
        lines.append(f"{first}| | | | | {a.doc} |")
        for p in a.params:
            lines.append(f"| | | `{p.name}` | {p.type} | {p.default_text()} | {_range(p)} | "
                         f"{p.doc} |")
    return "\n".join(lines)


def _range(p) -> str:
    """A parameter's range as the reference tables show it: ``lo..hi`` or its choices."""
    lo = "" if p.min is None else f"{p.min:g}"
    hi = "" if p.max is None else f"{p.max:g}"
    return f"{lo}..{hi}" if (lo or hi) else (", ".join(p.choices) if p.choices else "")


def language_tables() -> str:
    """Markdown: the style language's attributes, functions, stroke properties and curve
    kinds, one example each."""
    from stylekit.model.curves import KINDS
    from stylekit.dsl.names import (ATTRIBUTES, EXAMPLES, FUNCTIONS, KIND_DOCS, PROPS,
                                    RIBBON_EXAMPLES, RIBBON_PROPS, type_name)

    def ex(name):
        return f"`{EXAMPLES[name]}`"
    lines = ["### Attributes", "", "| attribute | value | meaning | example |", "|---|---|---|---|"]
    for name, (t, doc) in ATTRIBUTES.items():
        lines.append(f"| `{name}` | {type_name(t) if t[0] != 'kind' else 'kinds'} | {doc} | "
                     f"{ex(name)} |")
    lines += ["", "### Functions", "", "| function | arguments | meaning | example |",
              "|---|---|---|---|"]
    for name, (lo, hi, doc) in FUNCTIONS.items():
        n = str(lo) if lo == hi else f"{lo}–{hi}"
        lines.append(f"| `{name}` | {n} | {doc} | {ex(name)} |")
    lines += ["", "### Stroke properties", "", "| property | takes | example |", "|---|---|---|"]
    for name, t in PROPS.items():
        takes = ", ".join(t[1]) if t[0] == "enum" else type_name(t)
        lines.append(f"| `{name}` | {takes} | {ex(name)} |")
    lines += ["", "### Ribbon properties", "", "| property | takes | example |",
              "|---|---|---|"]
    for name, t in RIBBON_PROPS.items():
        takes = ", ".join(t[1]) + " (default: first)" if t[0] == "enum" else type_name(t)
        lines.append(f"| `{name}` | {takes} | `{RIBBON_EXAMPLES[name]}` |")
    lines += ["", "### Curve kinds", "", "| kind | what | example |", "|---|---|---|"]
    for name in KINDS:
        lines.append(f"| `{name}` | {KIND_DOCS[name]} | {ex(name)} |")
    lines += ["", "### Fill patterns", "",
              "A regions block's `fill CLASS ... pattern NAME(PARAM = VALUE, ...)`; each "
              "parameter is checked against its type, unit and range where the style is "
              "loaded.", "", "| pattern | parameter | type | default | range | meaning |",
              "|---|---|---|---|---|---|"]
    for name, (params, doc) in PATTERNS.items():
        lines.append(f"| `{name}` | | | | | {doc} |")
        for p in params:
            lines.append(f"| | `{p.name}` | {p.type} | {p.default_text() or '—'} | "
                         f"{_range(p)} | {p.doc} |")
    return "\n".join(lines)


def statement_table() -> str:
    """Markdown: every statement of the style language with an example."""
    from stylekit.dsl.names import STATEMENTS
    lines = ["| statement | meaning | example |", "|---|---|---|"]
    for syntax, meaning, example in STATEMENTS:
        shown = " / ".join(f"`{part.strip()}`" for part in syntax.split(" / "))
        shown = shown.replace("|", "\\|")
        indent = "&nbsp;&nbsp;" if syntax.startswith("  ") else ""
        lines.append(f"| {indent}{shown} | {meaning} | `{example}` |")
    return "\n".join(lines)


def attribute_table() -> str:
    """Markdown: every declared curve attribute (:mod:`stylekit.model.attributes`)."""
    from stylekit.model.attributes import ATTRIBUTES
    lines = ["| attribute | per | shape, type | unit | along a curve | where curves join | "
             "meaning |", "|---|---|---|---|---|---|---|"]
    names = {"f8": "float", "i8": "int", "i4": "int32", "i1": "int8", "?": "bool"}
    for a in ATTRIBUTES.values():
        interp = a.interpolate or "—"
        lines.append(f"| `{a.name}` | {a.per} | {a.shape_text()} {names[a.dtype]} | "
                     f"{a.unit or '—'} | {interp} | {a.join} | {a.doc} |")
    return "\n".join(lines)


def replace_block(text: str, name: str, body: str) -> str:
    """``text`` with the lines between ``<!-- NAME:start -->`` and ``<!-- NAME:end -->``
    replaced by ``body``."""
    start, end = f"<!-- {name}:start -->", f"<!-- {name}:end -->"
    a, b = text.index(start) + len(start), text.index(end)
    return text[:a] + "\n" + body.strip() + "\n" + text[b:]


def cli_reference(parser=None) -> str:
    """Markdown: every ``stylekit`` command with its usage and a table of its arguments,
    read from the argument parser itself (:func:`stylekit.cli.build_parser`)."""
    import argparse

    from stylekit.cli import build_parser
    parser = parser or build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    helps = {c.dest: c.help for c in sub._choices_actions}
    out = []
    for name, p in sub.choices.items():
        p.prog = f"stylekit {name}"
        usage = " ".join(p.format_usage().split())[len("usage: "):]
        summary = helps.get(name) or ""
        out += [f"### `stylekit {name}`", "", summary[:1].upper() + summary[1:] + ".", ""]
        if p.description:
            out += [p.description, ""]
        out += ["```", _wrap_usage(usage), "```", "",
                "| argument | value | default | meaning |", "|---|---|---|---|"]
        acts = [a for a in p._actions if not isinstance(a, argparse._HelpAction)]
        for act in sorted(acts, key=lambda a: bool(a.option_strings)):  # positionals first
            if act.option_strings:
                flags, value = ", ".join(f"`{s}`" for s in act.option_strings), _value_text(act)
            else:
                flags, value = _value_text(act), ""
            doc = (act.help or "").replace("|", "\\|")
            shown = act.default not in (None, False, [], argparse.SUPPRESS) and \
                not act.required and "default" not in doc
            default = f"`{_fmt_default(act.default)}`" if shown else ""
            if act.required and act.option_strings:
                doc = (doc + " (required)").strip()
            out.append(f"| {flags} | {value} | {default} | {doc} |")
        out.append("")
    return "\n".join(out)


def _value_text(act) -> str:
    if act.nargs == 0:
        return ""
    if act.choices:
        return " \\| ".join(f"`{c}`" for c in act.choices)
    m = act.metavar or act.dest.upper()
    if act.nargs in ("*", "+"):
        return f"`{m} ...`"
    return f"`{m}`"


def _fmt_default(v) -> str:
    if isinstance(v, tuple):
        return "x".join(str(x) for x in v)
    return str(v)


def _wrap_usage(usage: str, width: int = 88) -> str:
    """The usage line broken before options so it fits the page."""
    lines, cur = [], ""
    for tok in usage.replace(" [", "\0[").split("\0"):
        if cur and len(cur) + len(tok) + 1 > width:
            lines.append(cur)
            cur = "    " + tok
        else:
            cur = f"{cur} {tok}" if cur else tok
    return "\n".join(lines + [cur])


def gallery() -> str:
    """Markdown: every built-in style, grouped into line, ribbon and region styles, with
    its description, its thumbnail (made by ``docs/make_images.py``) and its ``.style``
    source, included from the package at build time so it cannot go stale."""
    from stylekit.dsl.load import builtin_styles, load_style
    from stylekit.manager import load_manager
    registry = load_manager(autoload=False).registry
    groups = {"Line styles": [], "Ribbon styles": [], "Region styles": []}
    for name, path in builtin_styles().items():
        s = load_style(str(path), registry)
        group = ("Region styles" if s.regions is not None else
                 "Ribbon styles" if s.choices("trimming") else "Line styles")
        groups[group].append((name, s.description))
    out = []
    for group, styles in groups.items():
        out += [f"## {group}", ""]
        for name, description in styles:
            out += [f"### `{name}`", "", (description or "").rstrip(".") + ".", "",
                    f"![{name}](styles/{name}.png)", "",
                    f"```{{literalinclude}} ../stylekit/styles/{name}.style",
                    ":language: text", "```", ""]
    return "\n".join(out)


#: Generated blocks: page under ``docs/`` -> block name -> function writing it.
BLOCKS = {
    "cli.md": {"cli": cli_reference},
    "algorithms.md": {"algorithms": None},
    "attributes.md": {"attributes": attribute_table},
    "language.md": {"statements": statement_table, "language": language_tables},
    "gallery.md": {"gallery": gallery},
    "architecture.md": {"layers": layer_table, "modules": module_table},
}


def generated_pages(root) -> dict:
    """``{path: text}`` of every page under ``root`` (the ``docs`` folder) with its
    generated blocks brought up to date; the plugin guide's hook reference included."""
    from pathlib import Path

    from stylekit.listing import hook_reference
    from stylekit.manager import load_manager
    registry = load_manager(autoload=False).registry
    root = Path(root)
    pages = {}
    for page, blocks in BLOCKS.items():
        text = (root / page).read_text()
        for name, fn in blocks.items():
            body = algorithm_table(registry) if fn is None else fn()
            text = replace_block(text, name, body)
        pages[root / page] = text
    guide = root / "plugin-guide.md"
    pages[guide] = replace_block(guide.read_text(), "hooks", hook_reference())
    return pages


def main(argv=None) -> None:
    """``python -m stylekit.docs [--write DOCS]``: print the algorithm reference, or bring
    every generated block of the docs folder up to date."""
    import argparse

    from stylekit.manager import load_manager
    ap = argparse.ArgumentParser(prog="python -m stylekit.docs")
    ap.add_argument("--write", metavar="DOCS", help="update the generated pages of this folder")
    a = ap.parse_args(argv)
    if a.write:
        for path, text in generated_pages(a.write).items():
            if path.read_text() != text:
                path.write_text(text)
                print(f"updated {path}")
    else:
        print(algorithm_table(load_manager(autoload=False).registry))


if __name__ == "__main__":
    main()
