"""stylekit.testing: every built-in algorithm passes the contract suite, and the suite
catches what it claims to (a plugin that breaks each rule is reported, by rule)."""
from __future__ import annotations

import numpy as np
import pytest

from stylekit.model.curves import Curves
from stylekit.manager import load_manager
from stylekit.plugin import Algorithm, Param, edge_curves, edges, hookimpl
from stylekit.testing import (DEGENERATE_SCENES, SCENES, SIZE, Problem, check_algorithm,
                              check_curves, check_plugin, check_render_job, contract_tests,
                              make_scene, manager_for, run_algorithm)

MANAGER = load_manager(autoload=False)
BUILTINS = MANAGER.registry.all()

#: Known faults of built-in algorithms the suite finds: (algorithm, scene, check) -> why.
#: Each entry is a bug to fix in that algorithm, then to remove here.
#: (algorithm, scene, check) -> why a built-in may fail that check (none today)
KNOWN: dict = {}


@pytest.mark.parametrize("algo", BUILTINS, ids=[f"{a.stage}-{a.name}" for a in BUILTINS])
def test_builtin_algorithm_passes_the_contract(algo):
    problems = [p for p in check_algorithm(algo, MANAGER)
                if (p.algorithm, p.scene, p.check) not in KNOWN]
    assert not problems, "\n".join(map(str, problems))


def test_every_stage_with_algorithms_is_covered():
    assert {a.stage for a in BUILTINS} == {"contours", "visibility", "cleanup", "chaining",
                                           "orientation", "trimming", "regions", "stylize",
                                           "emit"}
    assert set(DEGENERATE_SCENES) < set(SCENES)


@pytest.mark.parametrize("name", SCENES)
def test_scenes_are_small_and_fresh(name):
    a, b = make_scene(name), make_scene(name)
    assert a is not b and a.camera.size == SIZE and len(a.faces) <= 2000
    assert bool(a.lights) == (name == "lit")


# -- the suite catches each broken rule ------------------------------------------------------

def _some_edges(ctx, kind="crease"):
    et = edges(ctx.scene)
    return edge_curves(ctx.scene, np.arange(min(6, len(et.vertices))), kind)


def _undeclared(ctx, _data):
    out = _some_edges(ctx)
    out.attrs["scratch"] = np.zeros(out.n_points)
    return out


def _wrong_dtype(ctx, _data):
    out = _some_edges(ctx)
    out.attrs["face"] = out.attrs["face"].astype(np.int32)
    return out


def _crash_on_one_triangle(ctx, _data):
    if len(ctx.scene.faces) == 1:
        raise IndexError("no second face")
    return _some_edges(ctx)


def _off_surface(ctx, _data):
    out = _some_edges(ctx)
    out.points[:] += 0.01
    return out


def _random(ctx, curves):
    return curves.select_curves(np.random.default_rng().random(curves.n_curves) < 0.5)


def _in_place(ctx, curves):
    curves.curve_attrs["kind"][:] = curves.curve_attrs["kind"]  # same values: allowed
    curves.attrs["visibility"] *= 0.5
    return curves


def _not_curves(ctx, curves):
    return [curves]


def _drops_a_declared_add(ctx, curves):
    return curves


BROKEN = [
    (Algorithm("contours", "t_undeclared", _undeclared, doc="x"), "box", "contract"),
    (Algorithm("contours", "t_dtype", _wrong_dtype, doc="x"), "box", "dtype"),
    (Algorithm("contours", "t_crash", _crash_on_one_triangle, doc="x"), "triangle", "crash"),
    (Algorithm("contours", "t_off", _off_surface, doc="x"), "box", "back-references"),
    (Algorithm("cleanup", "t_random", _random, doc="x"), "sphere", "determinism"),
    (Algorithm("cleanup", "t_in_place", _in_place, doc="x"), "box", "input"),
    (Algorithm("chaining", "t_type", _not_curves, doc="x"), "box", "type"),
    (Algorithm("orientation", "t_adds", _drops_a_declared_add, adds=("normal",), doc="x"),
     "box", "contract"),
]


@pytest.mark.parametrize("algo,scene,check", BROKEN, ids=[b[0].name for b in BROKEN])
def test_a_broken_algorithm_is_reported_by_rule(algo, scene, check):
    problems = check_algorithm(algo, scenes=(scene,))
    assert problems and all(isinstance(p, Problem) for p in problems)
    assert check in {p.check for p in problems}, problems
    p = next(p for p in problems if p.check == check)
    assert p.algorithm == f"{algo.stage}/{algo.name}" and p.scene == scene
    assert str(p).startswith(f"{algo.stage}/{algo.name} on {scene} [{check}]: ")


def test_check_curves_names_shape_and_schema_faults():
    scene = make_scene("box")
    good = run_algorithm(MANAGER.registry.get("contours", "crease"), scene, manager=MANAGER)
    assert good.n_curves and check_curves(good, scene) == []
    bad = Curves(good.points, good.offsets, dict(good.attrs, t=good.attrs["t"][:-1]),
                 dict(good.curve_attrs, kind=np.full(good.n_curves, 99, np.int8)))
    found = check_curves(bad, scene)
    assert any(c == "shape" and "attrs['t'] has first dimension" in m for c, m in found)
    assert any(c == "shape" and "kind outside KINDS" in m for c, m in found)
    assert check_curves([], scene) == [("type", "expected Curves, got list")]


def test_a_plugin_that_misspells_a_hook_is_one_load_problem():
    class Typo:
        __name__ = "typo"

        @hookimpl
        def stylekit_run_contuors(self, ctx):
            pass
    problems = check_plugin(Typo())
    assert [p.check for p in problems] == ["load"]
    assert "did you mean 'stylekit_run_contours'" in problems[0].message


def test_a_name_taken_by_a_builtin_is_a_load_problem():
    problems = check_algorithm(Algorithm("contours", "border", _undeclared, doc="x"))
    assert [p.check for p in problems] == ["load"] and "registered twice" in problems[0].message


def _n_edges(ctx, _data, n):
    return edge_curves(ctx.scene, np.arange(min(n, len(edges(ctx.scene).vertices))), "crease")


def _from_main(ctx, _data):
    return _some_edges(ctx)


_from_main.__module__ = "__main__"  # as a function of a script: no worker can import it


def test_bad_params_are_reported_before_any_scene():
    algo = Algorithm("contours", "t_params", _n_edges, (Param("n", "int", 1, "count", 0, 5,
                                                             "x"),), "x")
    problems = check_algorithm(algo, params={"n": 9})
    assert [p.check for p in problems] == ["params"] and "out of range" in problems[0].message
    assert check_algorithm(algo, params={"n": 3}, scenes=("box",)) == []


def test_contract_tests_is_a_parametrised_pytest_test():
    test = contract_tests(MANAGER.registry.get("contours", "border"), manager=MANAGER,
                          scenes=("tube", "triangle"))
    (mark,) = [m for m in test.pytestmark if m.name == "parametrize"]
    assert [s for _, s in mark.args[1]] == ["tube", "triangle"]
    assert mark.kwargs["ids"] == ["contours-border-tube", "contours-border-triangle"]
    for algo, scene in mark.args[1]:
        test(algo, scene)  # passes: no exception
    failing = contract_tests(Algorithm("contours", "border", _undeclared, doc="x"))
    with pytest.raises(pytest.fail.Exception, match="registered twice"):
        failing()


def test_a_render_job_renders_the_same_in_a_spawned_worker():
    # a built-in needs no plugin in the worker; a script's function cannot be found there
    assert check_render_job(MANAGER.registry.get("contours", "crease"), MANAGER) == []
    local = Algorithm("contours", "t_local", _from_main, doc="x")
    mgr = manager_for(local)
    problems = check_render_job(mgr.registry.get("contours", "t_local"), mgr)
    assert [p.check for p in problems] == ["render-job"]
