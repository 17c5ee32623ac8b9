"""The package's layers and its import graph, read from the source: the architecture page's
module map is generated from here, and a test checks every import against the layers.

A module may import only from its own layer or a lower one, and no import cycle may
exist, imports inside functions included (they hide a cycle, they do not break it).
"""
from __future__ import annotations

import ast
import fnmatch
import re
from dataclasses import dataclass
from pathlib import Path

#: The layers, lowest first: (name, what it holds, module patterns relative to
#: ``stylekit``; ``""`` is the package itself, ``x.*`` every module under ``x``).
LAYERS = (
    ("base", "the package root (hookimpl, lazy public names), errors, limits, threads, the "
             "stage order, name hints, heap settings",
     ("", "errors", "constants", "parallel", "stages", "hints", "heap")),
    ("primitives", "numpy geometry that knows no curves: mesh topology and normals, points "
                   "on the surface, ray casting, 2D polylines, curvature, Bezier fitting, "
                   "the binary MRF solver, packed sorts and exact row grouping",
     ("geometry", "geometry.topology", "geometry.surface", "geometry.raycast",
      "geometry.embreeshared",
      "geometry.polyline", "geometry.curvature", "geometry.bezier", "geometry.binary_mrf",
      "geometry.sorting")),
    ("model", "the data model: scene, camera, curves and their attribute schema, kinds, "
              "regions, drawing, style", ("model", "model.*")),
    ("geometry", "curve geometry shared by stages: chains, 2D segments, curves along edges, "
                 "level sets, cast shadows", ("geometry.*",)),
    ("io", "mesh readers, the SVG writer, atomic outputs", ("io", "io.*")),
    ("registry", "algorithm and parameter descriptors, the hook specifications, fill "
                 "patterns", ("registry", "hookspecs", "patterns")),
    ("dsl", "the style language: grammar, parser, checker, evaluator, names",
     ("dsl", "dsl.*")),
    ("core", "the dispatcher, plugin loading, the frame pipeline, the plugin authors' module",
     ("dispatch", "manager", "pipeline", "plugin")),
    ("plugins", "the built-in algorithms, one folder per stage, and the built-in styles",
     ("plugins", "plugins.*", "styles")),
    ("output", "output formats, the pen-plotter pass, the demo scene",
     ("formats", "plotter", "demo")),
    ("library", "the public library: scene building, render, jobs, batch, animation, the "
                "live editor, the contract suite",
     ("build", "api", "jobs", "executors", "batching", "animation", "animation.*", "live",
      "live.*", "testing")),
    ("interface", "the command line and the generated docs",
     ("cli", "cli.*", "docs", "listing", "modulemap", "__main__")),
)


@dataclass(frozen=True)
class Import:
    """One import of a package module by another."""

    source: str  #: importing module, e.g. ``stylekit.cli``
    target: str  #: imported module
    line: int  #: line number in the source file
    inner: bool  #: inside a function (or another block), not at module level
    private: tuple  #: ``_names`` taken from the target by ``from target import``


def package_root() -> Path:
    """The folder of the ``stylekit`` package."""
    return Path(__file__).resolve().parent


def modules(root: Path | None = None) -> dict:
    """``{dotted name: path}`` of every module of the package under ``root``."""
    root = Path(root or package_root())
    out = {}
    for f in sorted(root.rglob("*.py")):
        parts = (root.name,) + f.relative_to(root).with_suffix("").parts
        name = ".".join(parts)
        out[name[:-len(".__init__")] if name.endswith(".__init__") else name] = f
    return out


def imports(root: Path | None = None) -> list:
    """Every :class:`Import` among the package's modules (relative imports resolved)."""
    mods = modules(root)
    out = []
    for name, path in mods.items():
        tree = ast.parse(path.read_text(encoding="utf-8"))
        pkg = name if path.name == "__init__.py" else name.rpartition(".")[0]
        top = {id(n) for n in tree.body}
        for node in ast.walk(tree):
            for target, private in _targets(node, pkg, mods):
                if target != name and not name.startswith(target + "."):
                    out.append(Import(name, target, node.lineno, id(node) not in top,
                                      private))
    return out


def _targets(node, pkg: str, mods: dict):
    """(module, private names) pairs an import node takes from the package."""
    if isinstance(node, ast.Import):
        return [(a.name, ()) for a in node.names if a.name in mods]
    if not isinstance(node, ast.ImportFrom):
        return []
    base = node.module or ""
    if node.level:
        parts = pkg.split(".")[:len(pkg.split(".")) - node.level + 1]
        base = ".".join(parts + ([base] if base else []))
    found = [(f"{base}.{a.name}", ()) for a in node.names if f"{base}.{a.name}" in mods]
    names = tuple(a.name for a in node.names if f"{base}.{a.name}" not in mods)
    if base in mods and names:
        found.append((base, tuple(n for n in names if n.startswith("_")
                                  and not n.startswith("__"))))
    return found


def layer_of(module: str) -> int:
    """The index in :data:`LAYERS` of a dotted module name (``stylekit.x.y``).

    :raises KeyError: no layer holds it (a new module must be given one).
    """
    rel = module.partition(".")[2] if "." in module else ""
    for i, (_, _, patterns) in enumerate(LAYERS):
        if any(fnmatch.fnmatchcase(rel, p) for p in patterns):
            return i
    raise KeyError(f"{module} is in no layer of stylekit.modulemap.LAYERS")


def cycles(found: list) -> list:
    """Sorted lists of modules that import each other in a cycle (Tarjan's strongly
    connected components of more than one module)."""
    graph: dict = {}
    for imp in found:
        graph.setdefault(imp.source, set()).add(imp.target)
        graph.setdefault(imp.target, set())
    index, low, stack, on, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))
    for v in sorted(graph):
        if v not in index:
            visit(v)
    return sorted(out)


def upward(found: list) -> list:
    """The imports that reach a higher layer than their module's own."""
    return [imp for imp in found if layer_of(imp.target) > layer_of(imp.source)]


def _summary(path: Path) -> str:
    doc = ast.get_docstring(ast.parse(path.read_text(encoding="utf-8"))) or ""
    first = " ".join(doc.split("\n\n")[0].split())
    first = re.sub(r":[a-z]+:`~?([^`<]*?)(?: <[^`]*>)?`", r"`\1`", first)  # roles -> code
    return first.replace("``", "`").replace("|", "\\|")


def layer_table() -> str:
    """Markdown: the layers, lowest first, with what each holds."""
    lines = ["| layer | holds | modules |", "|---|---|---|"]
    for i, (name, what, patterns) in enumerate(LAYERS):
        shown = ", ".join(f"`{p or 'stylekit'}`" for p in patterns)
        lines.append(f"| {i} {name} | {what} | {shown} |")
    return "\n".join(lines)


def module_table(root: Path | None = None) -> str:
    """Markdown: every module of the package, by layer, with its docstring's first
    paragraph."""
    mods = modules(root)
    lines = ["| layer | module | what it is |", "|---|---|---|"]
    for name in sorted(mods, key=lambda m: (layer_of(m), m)):
        lines.append(f"| {LAYERS[layer_of(name)][0]} | `{name}` | {_summary(mods[name])} |")
    return "\n".join(lines)
