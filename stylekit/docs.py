"""Generated reference text for the README (kept in sync by tests/test_docs.py).

``python -m stylekit.docs`` prints the algorithm reference; the README holds it between
``<!-- algorithms:start -->`` and ``<!-- algorithms:end -->``.
"""
from __future__ import annotations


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
            lo = "" if p.min is None else f"{p.min:g}"
            hi = "" if p.max is None else f"{p.max:g}"
            rng = f"{lo}..{hi}" if (lo or hi) else (", ".join(p.choices) if p.choices else "")
            lines.append(f"| | | `{p.name}` | {p.type} | {p.default_text()} | {rng} | {p.doc} |")
    return "\n".join(lines)


def language_tables() -> str:
    """Markdown: the style language's attributes, functions, stroke properties and curve
    kinds, one example each."""
    from .curves import KINDS
    from .dsl.names import ATTRIBUTES, EXAMPLES, FUNCTIONS, KIND_DOCS, PROPS, type_name

    def ex(name):
        return f"`{EXAMPLES[name]}`"
    lines = ["| attribute | value | meaning | example |", "|---|---|---|---|"]
    for name, (t, doc) in ATTRIBUTES.items():
        lines.append(f"| `{name}` | {type_name(t) if t[0] != 'kind' else 'kinds'} | {doc} | "
                     f"{ex(name)} |")
    lines += ["", "| function | arguments | meaning | example |", "|---|---|---|---|"]
    for name, (lo, hi, doc) in FUNCTIONS.items():
        n = str(lo) if lo == hi else f"{lo}–{hi}"
        lines.append(f"| `{name}` | {n} | {doc} | {ex(name)} |")
    lines += ["", "| property | takes | example |", "|---|---|---|"]
    for name, t in PROPS.items():
        takes = ", ".join(t[1]) if t[0] == "enum" else type_name(t)
        lines.append(f"| `{name}` | {takes} | {ex(name)} |")
    lines += ["", "| kind | what | example |", "|---|---|---|"]
    for name in KINDS:
        lines.append(f"| `{name}` | {KIND_DOCS[name]} | {ex(name)} |")
    return "\n".join(lines)


def statement_table() -> str:
    """Markdown: every statement of the style language with an example."""
    from .dsl.names import STATEMENTS
    lines = ["| statement | meaning | example |", "|---|---|---|"]
    for syntax, meaning, example in STATEMENTS:
        shown = " / ".join(f"`{part.strip()}`" for part in syntax.split(" / "))
        shown = shown.replace("|", "\\|")
        indent = "&nbsp;&nbsp;" if syntax.startswith("  ") else ""
        lines.append(f"| {indent}{shown} | {meaning} | `{example}` |")
    return "\n".join(lines)


def attribute_table() -> str:
    """Markdown: every declared curve attribute (:mod:`stylekit.attributes`)."""
    from .attributes import ATTRIBUTES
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


def main(argv=None) -> None:
    import argparse
    from pathlib import Path

    from .manager import load_manager
    ap = argparse.ArgumentParser(prog="python -m stylekit.docs")
    ap.add_argument("--write", metavar="README.md", help="update the file's algorithm table")
    a = ap.parse_args(argv)
    table = algorithm_table(load_manager(autoload=False).registry)
    if a.write:
        p = Path(a.write)
        text = replace_block(p.read_text(), "algorithms", table)
        text = replace_block(text, "attributes", attribute_table())
        p.write_text(replace_block(replace_block(text, "language", language_tables()),
                                   "statements", statement_table()))
    else:
        print(table)


if __name__ == "__main__":
    main()
