"""The package's shape: layers, no import cycles, no private reach-ins, stage plugins that
hold algorithms only, and an architecture page that matches the tree."""
from __future__ import annotations

from pathlib import Path

import pytest

from stylekit import modulemap as mm

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def found():
    return mm.imports()


def _show(imps) -> list:
    return [f"{i.source}:{i.line} -> {i.target}" for i in imps]


def test_the_reader_sees_imports_inside_functions_and_finds_their_cycles(tmp_path):
    pkg = tmp_path / "stylekit"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "sub" / "__init__.py").write_text("")
    (pkg / "errors.py").write_text("def f():\n    from stylekit.sub import a\n")
    (pkg / "sub" / "a.py").write_text("from ..errors import _x\n")
    got = mm.imports(pkg)
    assert {(i.source, i.target, i.inner, i.private) for i in got} == {
        ("stylekit.errors", "stylekit.sub.a", True, ()),
        ("stylekit.sub.a", "stylekit.errors", False, ("_x",))}
    assert mm.cycles(got) == [["stylekit.errors", "stylekit.sub.a"]]


def test_every_module_has_a_layer():
    for name in mm.modules():
        mm.layer_of(name)  # raises KeyError naming the module


def test_no_import_cycle(found):
    assert mm.cycles(found) == []


def test_no_module_imports_from_a_higher_layer(found):
    up = mm.upward(found)
    assert not up, "\n".join(f"{s} ({mm.LAYERS[mm.layer_of(i.source)][0]} imports "
                             f"{mm.LAYERS[mm.layer_of(i.target)][0]})"
                             for s, i in zip(_show(up), up))


def test_no_private_name_is_imported_from_another_module(found):
    private = [i for i in found if i.private]
    assert not private, _show(private)


def test_a_stage_plugin_imports_no_other_stage(found):
    def stage(m):
        parts = m.split(".")
        return parts[2] if len(parts) > 3 and parts[1] == "plugins" else None
    cross = [i for i in found if stage(i.source) and stage(i.target)
             and stage(i.source) != stage(i.target)]
    assert not cross, _show(cross)


def test_architecture_page_lists_every_module_and_layer():
    page = (ROOT / "docs" / "architecture.md").read_text()
    assert mm.layer_table() in page and mm.module_table() in page, \
        "run python -m stylekit.docs --write docs"
    for name in mm.modules():
        assert f"`{name}`" in page
