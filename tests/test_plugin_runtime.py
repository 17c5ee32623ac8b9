"""A plugin's return value is checked where the dispatcher receives it (issue 22): a
malformed one is a PluginError naming the plugin's distribution, version, algorithm and
stage (exit 5 on the CLI), never an internal error blamed on the next built-in stage."""
from __future__ import annotations

from dataclasses import replace

import numpy as np

import pytest
import trimesh
from helpers import installed_manager, make_scene, render, run_cli, write_plugin_dist

from stylekit.errors import ExitCode, PluginError
from stylekit.model.style import Choice, default_style

VISIBILITY = '''
import numpy as np
from stylekit.plugin import Algorithm, Curves, hookimpl

def run(ctx, curves):
    attrs = dict(curves.attrs)
    n = curves.n_points
    attrs["visibility"] = {fault}
    return Curves(curves.points, curves.offsets, attrs, dict(curves.curve_attrs))

@hookimpl
def stylekit_register_algorithms():
    return [Algorithm("visibility", "shaky", run, (), "a visibility plugin under test",
                      ("visibility",))]
'''

FAULTS = {
    "a column, not a vector": ("np.ones((n, 1))", "attrs['visibility'] is"),
    "one row short": ("np.ones(n - 1)", "attrs['visibility'] has first dimension"),
    "integers, not probabilities": ("np.ones(n, np.int64)", "the schema declares (N,) float64"),
}


def _sphere_scene():
    return make_scene([("s", trimesh.creation.icosphere(3))], (0, -5, 1), (0, 0, 0))


def _style():
    st = default_style()
    return replace(st, pipeline=dict(st.pipeline, visibility=(Choice("shaky", {}),)))


@pytest.mark.parametrize("case", sorted(FAULTS))
def test_a_malformed_visibility_is_a_plugin_error_naming_the_plugin(case, tmp_path,
                                                                    monkeypatch):
    fault, message = FAULTS[case]
    module = f"shaky_vis_{sorted(FAULTS).index(case)}"  # a fresh module per case
    mgr = installed_manager(tmp_path, monkeypatch,
                            ("shaky-vis", module, "shaky", VISIBILITY.format(fault=fault)))
    with pytest.raises(PluginError) as err:
        render(_sphere_scene(), mgr, _style())
    text = str(err.value)
    assert "shaky-vis==1.0" in text and "visibility algorithm 'shaky'" in text, text
    assert message in text, text


def test_a_well_formed_plugin_passes_and_renders(tmp_path, monkeypatch):
    mgr = installed_manager(tmp_path, monkeypatch,
                            ("shaky-vis", "shaky_vis_good", "shaky",
                             VISIBILITY.format(fault="np.ones(n)")))
    assert "<path" in render(_sphere_scene(), mgr, _style())


def test_a_plugin_returning_a_list_is_named_not_the_next_stage(tmp_path, monkeypatch):
    source = VISIBILITY.format(fault="np.ones(n)").replace(
        "    return Curves(curves.points", "    return [curves]\n    Curves(curves.points")
    mgr = installed_manager(tmp_path, monkeypatch, ("shaky-vis", "shaky_vis_list", "shaky",
                                                    source))
    with pytest.raises(PluginError, match=r"returned list, not stylekit Curves"):
        render(_sphere_scene(), mgr, _style())


def test_resampling_in_a_plugin_is_not_an_undeclared_attribute(tmp_path, monkeypatch):
    source = VISIBILITY.format(fault="np.ones(n)").replace(
        "    return Curves(curves.points, curves.offsets, attrs, dict(curves.curve_attrs))",
        "    return Curves(curves.points, curves.offsets, attrs,\n"
        "                  dict(curves.curve_attrs)).resample(2.0, ctx.scene)")
    mgr = installed_manager(tmp_path, monkeypatch, ("shaky-vis", "shaky_vis_resample", "shaky",
                                                    source))
    assert "<path" in render(_sphere_scene(), mgr, _style())


def test_the_cli_exits_5_with_one_line_naming_the_plugin(tmp_path):
    write_plugin_dist(tmp_path, "shaky-vis", "shaky_vis", "shaky",
                      VISIBILITY.format(fault="np.ones((n, 1))"))
    style = tmp_path / "shaky.style"
    style.write_text('style "shaky"\npipeline {\n  visibility: shaky\n}\n'
                     'layer ink { stroke width 1px }\n')
    env = {"PYTHONPATH": str(tmp_path), "STYLEKIT_DISABLE_PLUGIN_AUTOLOAD": ""}
    r = run_cli("render", "--demo", "--style", str(style), "-o", str(tmp_path / "o.svg"),
                env=env)
    assert r.returncode == ExitCode.PLUGIN_ERROR, r.stderr
    lines = r.stderr.strip().splitlines()
    assert "shaky-vis==1.0" in lines[-1] and "Traceback" not in r.stderr, r.stderr
    assert not (tmp_path / "o.svg").exists()


def test_the_api_takes_an_imported_plugin_module(tmp_path, monkeypatch):
    """``stylekit.render(plugins=[module])``, as its docstring says (was a TypeError)."""
    import importlib

    import stylekit
    (tmp_path / "api_vis.py").write_text(VISIBILITY.format(fault="np.ones(n)"))
    monkeypatch.syspath_prepend(str(tmp_path))
    module = importlib.import_module("api_vis")
    style = tmp_path / "api.style"
    style.write_text('style "api"\npipeline {\n  visibility: shaky\n}\n'
                     'layer ink { stroke width 1px }\n')
    res = stylekit.render([trimesh.creation.icosphere(3)], style=str(style), plugins=[module])
    assert "<path" in res.svg


def test_naming_an_installed_plugin_with_plugin_is_the_quickest_check(tmp_path):
    """``--plugin NAME`` for a plugin the entry points loaded already lists it (was a
    3.7 KB pluggy dump: the module registered twice)."""
    write_plugin_dist(tmp_path, "shaky-vis", "shaky_vis_cli", "shaky",
                      VISIBILITY.format(fault="np.ones(n)"))
    env = {"PYTHONPATH": str(tmp_path), "STYLEKIT_DISABLE_PLUGIN_AUTOLOAD": ""}
    r = run_cli("plugins", "--plugin", "shaky_vis_cli", "visibility", env=env)
    assert r.returncode == 0, r.stderr
    assert "shaky" in r.stdout and len(r.stderr) < 200, r.stderr


def test_run_algorithm_takes_values_written_as_in_a_style():
    """``run_algorithm(params={"spacing": "4px"})``: units checked as a style's (was
    refused: a string is no number)."""
    from stylekit.manager import load_manager
    from stylekit.errors import StyleError
    from stylekit.testing import run_algorithm
    mgr = load_manager()
    algo = mgr.registry.get("trimming", "medial_axis")
    a = run_algorithm(algo, "box", params={"spacing": "0.2px"}, manager=mgr)
    b = run_algorithm(algo, "box", params={"spacing": 0.2}, manager=mgr)
    assert np.array_equal(a.attrs["ribbon_outside"], b.attrs["ribbon_outside"])
    with pytest.raises(StyleError, match="takes a number in px, got a number in deg"):
        run_algorithm(algo, "box", params={"spacing": "4deg"}, manager=mgr)
