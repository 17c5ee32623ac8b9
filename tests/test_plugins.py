"""Plugins: registration, entry points, broken plugins, --plugin, and the hook contract."""
from __future__ import annotations

import inspect
import json
import textwrap
from pathlib import Path

import pytest
from helpers import DATA, installed_manager, make_scene, render, run_cli, write_plugin_dist

from stylekit import hookspecs
from stylekit.errors import PluginError, StyleError
from stylekit.manager import BUILTIN_PLUGINS, load_manager
from stylekit.registry import STAGES, Algorithm, Param
from stylekit.model.style import Choice, default_style
from stylekit.dsl.check import check_style

ROOT = Path(__file__).resolve().parents[1]

GOOD = '''
from stylekit import hookimpl
from stylekit.registry import Algorithm, Param
from stylekit.plugins.contours.edges import border

def only_borders(ctx, data, scale):
    return border(ctx, data)

@hookimpl
def stylekit_register_algorithms():
    return [Algorithm("contours", "only_borders", only_borders,
                      (Param("scale", "float", 1.0, "px", 0.0, 10.0, "unused"),),
                      "Borders again, from a third-party plugin.")]
'''


def test_builtins_register_every_documented_stage(manager):
    names = {(a.stage, a.name) for a in manager.registry.all()}
    assert {("contours", "silhouette"), ("contours", "crease"), ("contours", "border"),
            ("visibility", "ray"), ("chaining", "chain"), ("stylize", "layers"),
            ("emit", "svg")} <= names
    assert all(a.source.startswith("built-in stylekit.") for a in manager.registry.all())
    assert set(manager.sources) == set(BUILTIN_PLUGINS)


def test_entry_point_plugin_is_loaded_and_listed(tmp_path):
    write_plugin_dist(tmp_path, "goodplug", "goodplug_mod", "good", GOOD)
    env = {"PYTHONPATH": str(tmp_path), "STYLEKIT_DISABLE_PLUGIN_AUTOLOAD": ""}
    r = run_cli("plugins", "contours", "--json", env=env)
    assert r.returncode == 0, r.stderr
    algos = {a["name"]: a for a in json.loads(r.stdout)["stages"]["contours"]}
    assert algos["only_borders"]["source"] == "goodplug==1.0 (good)"
    assert algos["only_borders"]["params"][0]["unit"] == "px"


def test_broken_plugin_is_one_warning_and_rendering_goes_on(tmp_path):
    write_plugin_dist(tmp_path, "brokenplug", "brokenplug_mod", "broken",
                      "raise ImportError('needs libfoo 2.0')\n")
    env = {"PYTHONPATH": str(tmp_path), "STYLEKIT_DISABLE_PLUGIN_AUTOLOAD": ""}
    out = tmp_path / "e.svg"
    r = run_cli("render", DATA / "elephant.off", "--up", "1,0,0", "-o", out, env=env)
    assert r.returncode == 0 and out.exists()
    assert r.stderr.strip() == ("stylekit: warning: plugin broken (brokenplug==1.0): "
                                "ImportError: needs libfoo 2.0")
    r = run_cli("plugins", env=env)
    assert "\N{DAGGER} broken (brokenplug==1.0)" in r.stdout
    r = run_cli("plugins", "--debug", env=env)
    assert "Traceback" in r.stderr
    # a style that needs an algorithm the broken plugin may provide says so
    code = textwrap.dedent("""
        from stylekit.manager import load_manager
        mgr = load_manager()
        try:
            mgr.registry.get("contours", "fancy")
        except Exception as e:
            print(e)
    """)
    import subprocess
    import sys
    import os
    e = dict(os.environ, **env)
    r = subprocess.run([sys.executable, "-c", code], env=e, capture_output=True, text=True)
    assert "unknown contours algorithm 'fancy'" in r.stdout
    assert "failed to load: broken (brokenplug==1.0)" in r.stdout


def test_no_plugin_blocks_an_entry_point(tmp_path):
    write_plugin_dist(tmp_path, "brokenplug", "brokenplug_mod", "broken",
                      "raise ImportError('x')\n")
    env = {"PYTHONPATH": str(tmp_path), "STYLEKIT_DISABLE_PLUGIN_AUTOLOAD": ""}
    r = run_cli("plugins", "--no-plugin", "broken", env=env)
    assert r.returncode == 0 and "broken" not in r.stdout + r.stderr


def test_local_plugin_file_adds_an_algorithm_a_style_can_use(tmp_path, manager):
    p = tmp_path / "myplug.py"
    p.write_text(GOOD)
    mgr = load_manager(plugins=[str(p)])
    algo = mgr.registry.get("contours", "only_borders")
    assert algo.source == f"local {p} (stylekit_local_myplug)"
    import trimesh
    tube = trimesh.creation.cylinder(radius=0.5, height=1, sections=16)
    tube.update_faces(abs(tube.face_normals[:, 2]) < 0.99)
    st = default_style()
    pipe = dict(st.pipeline, contours=(Choice("only_borders", {"scale": 2.0}),))
    from dataclasses import replace
    text = render(make_scene([("t", tube)], (2, -3, 2), (0, 0, 0)), mgr, replace(st, pipeline=pipe))
    assert 'data-kind="border"' in text and 'data-kind="silhouette"' not in text
    r = run_cli("plugins", "--plugin", p, "contours")
    assert "only_borders" in r.stdout


def test_plugin_that_cannot_import_is_an_error_when_asked_for(tmp_path, capsys):
    from stylekit.cli import main
    p = tmp_path / "bad.py"
    p.write_text("import does_not_exist\n")
    assert main(["plugins", "--plugin", str(p)]) == 5
    assert "could not import" in capsys.readouterr().err


TYPO = ("from stylekit import hookimpl\n@hookimpl\ndef stylekit_run_contuors(ctx):\n"
        "    pass\n")


def test_misspelled_hook_given_with_plugin_is_an_error(tmp_path):
    # --plugin is loaded strictly: the user asked for exactly this plugin
    p = tmp_path / "typo.py"
    p.write_text(TYPO)
    with pytest.raises(PluginError, match="unknown hook 'stylekit_run_contuors'; did you mean "
                                          "'stylekit_run_contours'"):
        load_manager(plugins=[str(p)])


def test_duplicate_algorithm_names_both_sources(tmp_path):
    p = tmp_path / "dup.py"
    p.write_text(GOOD.replace('"only_borders", only_borders', '"border", only_borders'))
    with pytest.raises(PluginError, match="registered twice: by built-in "
                                          "stylekit.plugins.contours.edges and by local"):
        load_manager(plugins=[str(p)])


# -- fail-soft loading of installed plugins ----------------------------------------------------

WRAPPER = '''
from stylekit import hookimpl
CALLS = []

for _stage in ("contours", "visibility", "cleanup", "chaining", "orientation", "trimming",
               "regions", "stylize", "emit"):
    def _wrap(choices, _stage=_stage):
        CALLS.append(_stage)
        return (yield)
    _wrap.__name__ = f"stylekit_run_{_stage}"
    globals()[_wrap.__name__] = hookimpl(wrapper=True)(_wrap)
del _wrap
'''
#: a plugin registering a free name and a taken one: it must go whole, not halfway
HALF = GOOD.replace('"only_borders", only_borders', '"half_borders", only_borders').replace(
    '"Borders again, from a third-party plugin.")]',
    '"Borders again, from a third-party plugin."),\n'
    '            Algorithm("contours", "border", only_borders, (), "Again.")]')
ARGS = ("from stylekit import hookimpl\n@hookimpl\n"
        "def stylekit_run_emit(ctx, drawing, extra):\n    pass\n")
RAISES = ("from stylekit import hookimpl\n@hookimpl\n"
          "def stylekit_register_algorithms():\n    raise KeyError('x')\n")


def _box():
    import trimesh
    return make_scene([("b", trimesh.creation.box())], (3, -4, 2), (0, 0, 0))


def test_broken_installed_plugins_are_listed_and_the_rest_loads(tmp_path, monkeypatch):
    mgr = installed_manager(tmp_path, monkeypatch,
                            ("typoplug", "typoplug_mod", "typo", TYPO),
                            ("halfplug", "halfplug_mod", "half", HALF),
                            ("argplug", "argplug_mod", "args", ARGS),
                            ("raiseplug", "raiseplug_mod", "raises", RAISES),
                            ("goodplug", "goodplug_mod", "good", GOOD))
    reasons = {b.name: b.line() for b in mgr.broken}
    assert reasons == {
        "args": "args (argplug==1.0): hook 'stylekit_run_emit': hookimpl definition: "
                "stylekit_run_emit(ctx, drawing, extra) Argument(s) {'extra'} are declared in "
                "the hookimpl but can not be found in the hookspec",
        "half": "half (halfplug==1.0): contours algorithm 'border' is registered twice: by "
                "built-in stylekit.plugins.contours.edges and by halfplug==1.0 (half)",
        "raises": "raises (raiseplug==1.0): stylekit_register_algorithms raised KeyError: 'x'",
        "typo": "typo (typoplug==1.0): unknown hook 'stylekit_run_contuors'; did you mean "
                "'stylekit_run_contours'?",
    }
    assert "<module" not in " ".join(reasons.values())
    # the good plugin loaded; the half one registered nothing, not even its free name
    assert mgr.registry.get("contours", "only_borders").source == "goodplug==1.0 (good)"
    assert mgr.registry.get("contours", "border").source.startswith("built-in")
    assert "half_borders" not in mgr.registry.stage("contours")
    for name in ("typo", "half", "args", "raises"):
        assert mgr.pm.get_plugin(name) is None and name not in mgr.sources
    # rendering works; only a style needing a broken plugin's algorithm fails, naming it
    assert 'data-kind="silhouette"' in render(_box(), mgr)
    with pytest.raises(StyleError, match=r"failed to load: .*half \(halfplug==1\.0\)"):
        mgr.registry.get("contours", "fancy")


def test_broken_installed_plugin_does_not_stop_the_commands(tmp_path):
    write_plugin_dist(tmp_path, "typoplug", "typoplug_mod", "typo", TYPO)
    write_plugin_dist(tmp_path, "halfplug", "halfplug_mod", "half", HALF)
    env = {"PYTHONPATH": str(tmp_path), "STYLEKIT_DISABLE_PLUGIN_AUTOLOAD": ""}
    r = run_cli("plugins", env=env)
    assert r.returncode == 0, r.stderr
    assert ("\N{DAGGER} typo (typoplug==1.0): unknown hook 'stylekit_run_contuors'; did you "
            "mean 'stylekit_run_contours'?") in r.stdout
    assert "\N{DAGGER} half (halfplug==1.0): contours algorithm 'border' is registered twice" \
        in r.stdout
    out = tmp_path / "e.svg"
    r = run_cli("render", DATA / "elephant.off", "--up", "1,0,0", "-o", out, env=env)
    assert r.returncode == 0 and out.exists(), r.stderr
    assert r.stderr.count("stylekit: warning: plugin ") == 2
    style = tmp_path / "needs-half.style"
    style.write_text("pipeline {\n  contours: half_borders\n}\n")
    r = run_cli("render", "--demo", "--style", style, "-o", tmp_path / "d.svg", env=env)
    # only the render that needs the broken plugin fails; its warning says why
    assert r.returncode == 4 and "unknown contours algorithm 'half_borders'" in r.stderr
    assert "stylekit: warning: plugin half (halfplug==1.0)" in r.stderr


def test_wrapper_only_plugins_are_in_the_listing_data(tmp_path, monkeypatch):
    mgr = installed_manager(tmp_path, monkeypatch, ("timerplug", "timerplug_mod", "timer", WRAPPER))
    info = {p.name: p for p in mgr.plugins()}
    timer = info["timer"]
    assert timer.source == "timerplug==1.0" and timer.algorithms == ()
    assert timer.wrappers == timer.hooks == tuple(f"stylekit_run_{s}" for s in STAGES)
    assert info["stylekit.plugins.contours.edges"].algorithms == (
        "contours/border", "contours/crease", "contours/material", "contours/silhouette")
    assert info["stylekit.dispatch"].wrappers == ()
    render(_box(), mgr)
    assert mgr.pm.get_plugin("timer").CALLS == list(STAGES)


def test_style_checker_names_the_nearest_algorithm_and_checks_params(manager):
    st = default_style()
    from dataclasses import replace
    bad = replace(st, pipeline=dict(st.pipeline, contours=(Choice("sihlouette"),)))
    with pytest.raises(StyleError, match="unknown contours algorithm 'sihlouette'; did you "
                                         "mean 'silhouette'"):
        check_style(bad, manager.registry)
    bad = replace(st, pipeline=dict(st.pipeline, contours=(Choice("crease", {"angel": 1}),)))
    with pytest.raises(StyleError, match="no parameter 'angel'; did you mean 'angle'"):
        check_style(bad, manager.registry)
    bad = replace(st, pipeline=dict(st.pipeline, contours=(Choice("crease", {"angle": 400}),)))
    with pytest.raises(StyleError, match=r"out of range \[0, 180\]deg"):
        check_style(bad, manager.registry)
    bad = replace(st, pipeline=dict(st.pipeline, visiblity=(Choice("ray"),)))
    with pytest.raises(StyleError, match="did you mean 'visibility'"):
        check_style(bad, manager.registry)
    ok = check_style(st, manager.registry)
    assert ok.choices("contours")[1].params == {"angle": 134.0, "which": "both",
                                                "min_length": 0.004, "sharp": 100.0}


# -- the hook contract (datasette-style meta-tests) --------------------------------------

def _specs():
    return [(n, f) for n, f in inspect.getmembers(hookspecs, inspect.isfunction)
            if n.startswith("stylekit_")]


def test_one_hook_per_stage_in_order():
    names = [n for n, _ in sorted(_specs(), key=lambda x: x[1].__code__.co_firstlineno)]
    assert names == ["stylekit_register_algorithms"] + [f"stylekit_run_{s}" for s in STAGES]


@pytest.mark.parametrize("name,fn", _specs())
def test_every_hook_is_documented(name, fn):
    doc = inspect.getdoc(fn)
    for arg in inspect.signature(fn).parameters:
        assert f":param {arg}:" in doc, (name, arg)
    assert "Call:" in doc and ":returns:" in doc and "versionadded" in doc


def test_every_hook_has_tests():
    text = "".join(p.read_text() for p in Path(__file__).parent.glob("test_*.py"))
    for name, _ in _specs():
        stage = name.replace("stylekit_run_", "")
        assert name in text or f"test_hook_{stage}" in text, name


def test_hook_stylekit_run_each_stage_is_wrapped_by_observers(manager):
    # Every stage hook is called once per frame and observers see its output.
    from stylekit.plugins.observers import Profiler
    prof = Profiler()
    mgr = load_manager(extra_objects=[prof])
    import trimesh
    render(make_scene([("b", trimesh.creation.box())], (3, -4, 2), (0, 0, 0)), mgr)
    assert [r[0] for r in prof.rows] == list(STAGES)


def test_every_algorithm_and_parameter_is_documented(manager):
    readme = (ROOT / "docs" / "algorithms.md").read_text()
    for a in manager.registry.all():
        assert len(a.doc) > 20, a.name
        assert f"`{a.name}`" in readme, a.name
        for p in a.params:
            assert p.doc and p.unit in ("", "px", "deg", "world", "count", "fraction"), p
            assert f"`{p.name}`" in readme, (a.name, p.name)
        for attr in a.adds:
            assert f"`{attr}`" in (ROOT / "docs" / "attributes.md").read_text(), (a.name, attr)


def test_registry_rejects_malformed_registrations():
    from stylekit.registry import Registry
    reg = Registry()
    with pytest.raises(PluginError, match="unknown stage 'contour'"):
        reg.add(Algorithm("contour", "x", print), "test")
    with pytest.raises(PluginError, match="not a stylekit Algorithm"):
        reg.add(("contours", "x"), "test")
    with pytest.raises(PluginError, match="unknown type 'real'"):
        reg.add(Algorithm("contours", "x", print, (Param("a", "real", 1.0),)), "test")


def test_every_module_imports_cleanly():
    import subprocess
    import sys
    mods = [".".join(p.relative_to(ROOT).with_suffix("").parts)
            for p in sorted((ROOT / "stylekit").rglob("*.py")) if p.stem != "__init__"]
    code = "import importlib\n" + "".join(f"importlib.import_module({m!r})\n" for m in mods)
    r = subprocess.run([sys.executable, "-W", "error", "-c", code], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
