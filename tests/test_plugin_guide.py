"""docs/plugin-guide.md stays true (its generated hook reference, its examples), and the
`stylekit plugins` listing it describes (stylekit.listing)."""
from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

from stylekit import hookimpl
from stylekit.docs import replace_block
from stylekit.errors import PluginError, UsageError
from stylekit.listing import hook_reference, plugins_json, plugins_text, quantity, range_text
from stylekit.manager import BrokenPlugin, load_manager
from stylekit.registry import STAGES, Algorithm, Param

ROOT = Path(__file__).resolve().parents[1]
GUIDE_PATH = ROOT / "docs" / "plugin-guide.md"
GUIDE = GUIDE_PATH.read_text()


def test_hook_reference_is_in_sync():
    assert replace_block(GUIDE, "hooks", hook_reference()) == GUIDE, \
        "run: python -m stylekit.docs --write docs"


def test_hook_reference_covers_every_hook_and_argument():
    from stylekit import hookspecs
    ref = hook_reference()
    for stage in STAGES:
        fn = getattr(hookspecs, f"stylekit_run_{stage}")
        args = ", ".join(fn.__code__.co_varnames[:fn.__code__.co_argcount])
        assert f"### `stylekit_run_{stage}({args})`" in ref
        assert f"(`stylekit plugins {stage}`)" in ref
    assert "`border`, `cast_shadow`, `crease`" in ref and ":class:" not in ref


def test_the_guide_shows_the_example_test_file_verbatim():
    test_file = (ROOT / "examples" / "plugin-example" / "tests" / "test_example.py").read_text()
    assert f"```python\n{test_file}```" in GUIDE


def test_the_guides_one_file_plugin_works_and_lists_as_it_says(tmp_path):
    code = re.search(r"```python\n# myplugin.py\n(.*?)```", GUIDE, re.S).group(1)
    assert set(re.findall(r"^(?:from|import) (stylekit\S*)", code, re.M)) == {"stylekit.plugin"}
    (tmp_path / "myplugin.py").write_text(code)
    mgr = load_manager(plugins=[str(tmp_path / "myplugin.py")])
    text = plugins_text(mgr, "contours")
    claimed = re.search(r"with its parameter: `([^`]+)`", GUIDE.replace("\n", " ")).group(1)
    assert claimed in " ".join(text.split())


def test_every_unit_the_builtins_use_is_documented(manager):
    units = {p.unit for a in manager.registry.all() for p in a.params}
    for unit in units - {""}:
        assert f"`{unit}`" in GUIDE, unit


def test_python_dash_m_stylekit_runs_the_command():
    r = subprocess.run([sys.executable, "-m", "stylekit", "--version"], capture_output=True,
                       text=True, timeout=60)
    assert r.returncode == 0 and r.stdout.strip().startswith("stylekit ")
    r = subprocess.run([sys.executable, "-m", "stylekit"], capture_output=True, text=True,
                       timeout=60)
    assert r.returncode == 2 and "missing COMMAND" in r.stderr


# -- the listing ---------------------------------------------------------------------------

def _open_ranges(ctx, _data, **_):
    return None


class _Extra:
    """A plugin with open and one-sided ranges, every type, and a stage wrapper."""

    __name__ = "extra"

    @hookimpl
    def stylekit_register_algorithms(self):
        return [Algorithm("contours", "open_ranges", _open_ranges, (
            Param("at_least", "float", 0.5, "px", 0.0, None, "one-sided below"),
            Param("at_most", "int", 9, "count", None, 10, "one-sided above"),
            Param("free", "float", 2.0, "world", doc="no range"),
            Param("share", "float", 0.25, "fraction", 0.0, 1.0, "a fraction"),
            Param("flag", "bool", True, doc="a switch"),
            Param("label", "str", "x", doc="a string"),
            Param("mode", "choice", "fast", doc="how", choices=("fast", "exact")),
        ), "An algorithm with every kind of parameter, for the listing test.")]

    @hookimpl(wrapper=True)
    def stylekit_run_visibility(self, curves):
        return (yield)


class _WrapperOnly:
    __name__ = "wrapper_only"

    @hookimpl(wrapper=True)
    def stylekit_run_emit(self, drawing):
        return (yield)


@pytest.fixture(scope="module")
def listed():
    return load_manager(autoload=False, extra_objects=[_Extra(), _WrapperOnly()])


def test_parameters_read_as_a_user_writes_them(listed):
    text = plugins_text(listed, "contours")
    # a parameter's wrapped lines continue indented by 10 columns
    lines = [" ".join(line.split()) for line in text.replace("\n" + " " * 10, " ").splitlines()]
    for want in ("at_least = 0.5 px (float, \N{GREATER-THAN OR EQUAL TO} 0 px): one-sided below",
                 "at_most = 9 (int, \N{LESS-THAN OR EQUAL TO} 10): one-sided above",
                 "free = 2 world (float): no range",
                 "share = 0.25 (float, 0..1): a fraction",
                 "flag = on (on/off): a switch",
                 "label = x (str): a string",
                 "mode = fast (one of fast, exact): how",
                 "angle = 134 deg (float, 0..180 deg): an edge is a crease when its dihedral "
                 "angle is below this (180 = flat)",
                 "which = both (one of both, convex, concave): convex, concave or both creases"):
        assert want in lines, want
    assert "[0, ]" not in text and "9count" not in text
    # no unit glued to a number anywhere, whatever the algorithm
    assert not re.search(r"\d(px|deg|world|count)\b", plugins_text(listed))


def test_quantity_and_range_text():
    assert quantity(0.5, "px") == "0.5 px" and quantity(134.0, "deg") == "134 deg"
    assert quantity(9, "count") == "9" and quantity(False, "") == "off"
    assert range_text(Param("a", "float", 1.0, "px", None, 10.0)) == \
        "\N{LESS-THAN OR EQUAL TO} 10 px"
    assert range_text(Param("a", "choice", "x", choices=("x", "y"))) == "one of x, y"


def test_wrapper_only_and_broken_plugins_are_listed(listed):
    mgr = load_manager(autoload=False, extra_objects=[_Extra(), _WrapperOnly()])
    mgr.broken.append(BrokenPlugin("bad", "badplug==2.0", PluginError("unknown hook 'x'")))
    mgr.broken.append(BrokenPlugin("gone", "goneplug==1.0", ImportError("needs libfoo")))
    text = plugins_text(mgr)
    rows = {line.split()[0]: " ".join(line.split()) for line in
            text.split("\nplugins:\n", 1)[1].splitlines()}
    assert rows["extra"] == "extra local object contours/open_ranges; wraps visibility"
    assert rows["wrapper_only"] == "wrapper_only local object wraps emit"
    assert "\N{DAGGER} bad (badplug==2.0): unknown hook 'x'" in text
    assert "\N{DAGGER} gone (goneplug==1.0): ImportError: needs libfoo" in text
    assert "Traceback" not in text
    assert "ImportError: needs libfoo" in plugins_text(mgr, debug=True).split("gone")[-1]
    # one stage: only the plugins acting there
    assert "wrapper_only" in plugins_text(mgr, "emit")
    assert "wrapper_only" not in plugins_text(mgr, "contours")
    assert "(built-in only; entry points not loaded)" in plugins_text(load_manager(
        autoload=False))


def test_unknown_stage_is_a_usage_error(listed):
    with pytest.raises(UsageError, match="unknown stage 'visiblity'; did you mean "
                                         "'visibility'"):
        plugins_text(listed, "visiblity")
    with pytest.raises(UsageError):
        plugins_json(listed, "nope")


def test_json_document(listed):
    doc = plugins_json(listed)
    assert list(doc["stages"]) == list(STAGES)
    algo = {a["name"]: a for a in doc["stages"]["contours"]}["open_ranges"]
    assert algo["source"] == "local object (extra)" and algo["plugin"] == "extra"
    p = {q["name"]: q for q in algo["params"]}
    assert p["at_least"]["min"] == 0.0 and p["at_least"]["max"] is None
    assert p["at_least"]["range_text"] == "\N{GREATER-THAN OR EQUAL TO} 0 px"
    assert p["mode"]["choices"] == ["fast", "exact"] and p["at_most"]["default_text"] == "9"
    plugins = {q["name"]: q for q in doc["plugins"]}
    assert plugins["wrapper_only"] == {"name": "wrapper_only", "source": "local object",
                                       "hooks": ["stylekit_run_emit"],
                                       "wrappers": ["stylekit_run_emit"], "algorithms": []}
    assert plugins["stylekit.dispatch"]["source"] == "built-in"
    assert doc["broken"] == [] and doc["broken_plugins"] == []
    assert [q["name"] for q in plugins_json(listed, "emit")["plugins"]
            if q["source"] != "built-in"] == ["wrapper_only"]
