"""dispatch.run_stage: a stage that needs another stage's work on its own input (the
regions: contour generators and ``exact`` visibility on their boundary curves) goes
through that stage's hook, so wrappers and replacements see it, with the dispatcher's
contract checks; a generator the line stages already ran is not run again."""
from __future__ import annotations

import pytest
from helpers import DATA

import stylekit.api as api
from stylekit import hookimpl
from stylekit.api import build_scene
from stylekit.dispatch import asked_by, run_stage
from stylekit.errors import PluginError
from stylekit.manager import load_manager
from stylekit.model.style import Choice
from stylekit.pipeline import FrameContext, render_frame
from stylekit.plugins.observers import Dumper, Profiler
from stylekit.registry import Algorithm

LIGHT = (-1.0, 1.0, 1.0)


@pytest.fixture(scope="module")
def cow():
    return build_scene([str(DATA / "cow.obj")], lights=[LIGHT], size=(320, 240))[0]


class _Spy:
    """A visibility wrapper that records who asked for each run."""

    def __init__(self):
        self.seen = []

    @hookimpl(wrapper=True)
    def stylekit_run_visibility(self, ctx, curves, choices):
        self.seen.append((asked_by(), tuple(c.name for c in choices)))
        return (yield)


def test_the_regions_run_visibility_through_its_hook(cow):
    spy = _Spy()
    mgr = load_manager(autoload=False, extra_objects=[spy])
    st = api.resolve_style("clipart-toon", mgr.registry)
    render_frame(cow, st, mgr)
    assert (None, tuple(c.name for c in st.choices("visibility"))) in spy.seen
    assert ("regions", ("exact",)) in spy.seen


def test_observers_label_the_nested_runs(cow):
    mgr = load_manager(autoload=False)
    prof, dump = Profiler(), Dumper()
    mgr.pm.register(prof)
    mgr.pm.register(dump)
    render_frame(cow, api.resolve_style("clipart-toon", mgr.registry), mgr)
    stages = [row[0] for row in prof.rows]
    assert "regions/visibility" in stages and "regions/contours" in stages
    assert stages.index("regions/visibility") < stages.index("regions")
    assert [e["stage"] for e in dump.stages if "/" not in e["stage"]] == \
        ["contours", "visibility", "cleanup", "chaining", "orientation", "trimming",
         "regions", "stylize", "emit"]
    table = prof.table()
    total = float(table.splitlines()[-1].split()[-1])
    top = sum(r[2] for r in prof.rows if "/" not in r[0])
    assert total == pytest.approx(top, abs=1e-3)  # nested time is not counted twice


def test_a_generator_the_line_stages_ran_is_not_run_again(cow):
    runs = []
    mgr = load_manager(autoload=False)
    silhouette = mgr.registry.get("contours", "silhouette")  # this manager's own record
    original = silhouette.fn

    def counted(ctx, data, **params):
        runs.append(ctx.scene)
        return original(ctx, data, **params)
    object.__setattr__(silhouette, "fn", counted)
    try:
        st = api.resolve_style("clipart-toon", mgr.registry)
        assert "silhouette" in [c.name for c in st.choices("contours")]
        res = render_frame(cow, st, mgr)
    finally:
        object.__setattr__(silhouette, "fn", original)
    assert len(runs) == 1  # the regions' boundaries took the line stage's silhouettes
    assert res.regions is not None and len(res.regions)


def test_run_stage_checks_the_contract_and_works_without_a_plugin_manager(cow):
    def sloppy(ctx, _data):
        out = ctx.registry.get("contours", "silhouette").fn(ctx, None)
        out.attrs["speed"] = out.attrs["t"]  # never declared
        return out

    class P:
        @hookimpl
        def stylekit_register_algorithms(self):
            return [Algorithm("contours", "sloppy", sloppy)]
    mgr = load_manager(autoload=False, extra_objects=[P()])
    st = api.resolve_style(None, mgr.registry)
    ctx = FrameContext(cow, st, mgr.registry)  # by hand: no hook relay
    out = run_stage(ctx, "contours", None, Choice("silhouette"))
    assert out.n_curves and {"screen", "depth", "node"} <= set(out.attrs)
    with pytest.raises(PluginError, match="undeclared attribute.*speed"):
        run_stage(ctx, "contours", None, Choice("sloppy"))
    ctx = FrameContext(cow, st, mgr.registry, hook=mgr.pm.hook)
    with pytest.raises(PluginError, match="undeclared attribute.*speed"):
        run_stage(ctx, "contours", None, Choice("sloppy"))
    vis = run_stage(ctx, "visibility", out, Choice("exact", mgr.registry.get(
        "visibility", "exact").resolve({}, "test")))
    assert "visibility" in vis.attrs
