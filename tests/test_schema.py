"""The attribute schema, the algorithms' contract with it, carried connectivity, stage
outputs on the frame context, and the ``projected`` orientation."""
from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import trimesh
from helpers import make_scene, render, svg_paths

from stylekit import hookimpl
from stylekit.model.attributes import ATTRIBUTES, Attribute, declared, lookup, use_attributes
from stylekit.model.curves import KINDS, Curves, kind_bit
from stylekit.docs import attribute_table, replace_block
from stylekit.errors import PluginError
from stylekit.geometry.chains import join
from stylekit.manager import load_manager
from stylekit.pipeline import render_frame
from stylekit.registry import STAGES, Algorithm
from stylekit.model.style import Choice, default_style
from stylekit.dsl.check import check_style

PAGE = (Path(__file__).resolve().parents[1] / "docs" / "attributes.md").read_text()


def test_attribute_table_is_in_sync():
    assert replace_block(PAGE, "attributes", attribute_table()) == PAGE, \
        "run: python -m stylekit.docs --write docs"


def _sphere_scene():
    return make_scene([("ball", trimesh.creation.icosphere(subdivisions=4, radius=1.0))],
                      (0, -6, 0), (0, 0, 0), fov=30, size=(400, 400))


def test_every_attribute_the_built_ins_write_is_declared(manager):
    from stylekit.demo import demo_lights, demo_meshes
    from stylekit.model.scene import Scene
    scene = _sphere_scene()
    scene = Scene(demo_meshes(), scene.camera, demo_lights())
    style = check_style(replace(default_style(), pipeline={
        **default_style().pipeline,
        "contours": tuple(Choice(n) for n in manager.registry.stage("contours")),
        "cleanup": (Choice("pixar"),)}), manager.registry)
    res = render_frame(scene, style, manager)
    names = declared()
    for stage in ("contours", "visibility", "cleanup", "chaining", "orientation"):
        c = res.stages[stage]
        for name, v in {**c.attrs, **c.curve_attrs}.items():
            assert name in names, (stage, name)
            a = names[name]
            assert v.shape[1:] == a.shape, (name, v.shape)
            assert np.dtype(v.dtype).kind == np.dtype(a.dtype).kind, (name, v.dtype)


def test_every_algorithm_declares_only_schema_attributes(manager):
    for algo in manager.registry.all():
        for name in tuple(algo.adds) + tuple(algo.reads):
            assert name in declared(), (algo.name, name)


def _plugin(fn, adds, attributes=(), stage="chaining", name="tagger"):
    class P:
        @hookimpl
        def stylekit_register_algorithms(self):
            return [Algorithm(stage, name, fn, (), "test", adds, attributes=attributes)]
    return P()


def _style_with(manager, stage, name):
    st = default_style()
    return check_style(replace(st, pipeline={**st.pipeline, stage: (Choice(name),)}),
                       manager.registry)


def test_contract_check_fails_an_undeclared_attribute():
    def tag(ctx, curves):
        out = Curves(curves.points, curves.offsets, dict(curves.attrs), dict(curves.curve_attrs))
        out.attrs["speed"] = np.zeros(curves.n_points)  # never declared in adds
        return out
    mgr = load_manager(extra_objects=[_plugin(tag, ())])
    with pytest.raises(PluginError, match=r"chaining algorithm 'tagger' .* wrote undeclared "
                                          r"attribute\(s\) speed"):
        render(_sphere_scene(), mgr, _style_with(mgr, "chaining", "tagger"))


def test_contract_check_fails_a_declared_attribute_that_is_missing():
    def tag(ctx, curves):
        return curves
    mgr = load_manager(extra_objects=[_plugin(tag, ("normal",))])
    with pytest.raises(PluginError, match="declares normal in adds but did not write it"):
        render(_sphere_scene(), mgr, _style_with(mgr, "chaining", "tagger"))


def test_an_undeclared_attribute_name_is_refused_at_registration():
    with pytest.raises(PluginError, match="undeclared attribute.* wobble"):
        load_manager(extra_objects=[_plugin(lambda ctx, c: c, ("wobble",))])


def test_a_plugin_declares_its_own_attribute_and_resampling_follows_it(manager):
    wobble = Attribute("wobble", "point", (), "f8", "px", "owner", "first", "test")

    def tag(ctx, curves):
        out = Curves(curves.points, curves.offsets, dict(curves.attrs), dict(curves.curve_attrs))
        out.attrs["wobble"] = np.arange(curves.n_points, dtype=float)
        return out
    mgr = load_manager(extra_objects=[_plugin(tag, ("wobble",), (wobble,))])
    scene = _sphere_scene()
    res = render_frame(scene, _style_with(mgr, "chaining", "tagger"), mgr)
    c = res.stages["chaining"]
    assert "wobble" in c.attrs
    with use_attributes(mgr.registry.attributes):  # as in a stage of that render
        assert lookup("wobble") == wobble
        dense = c.resample(0.5, scene)
    # "owner": every new point copies its segment's end point
    src = np.flatnonzero(~dense.attrs["inserted"])
    assert set(np.unique(dense.attrs["wobble"])) == set(c.attrs["wobble"])
    assert len(src) == c.n_points


def test_a_plugin_attribute_belongs_to_its_registry_only():
    """Plugin attributes are per registry, like plugin kinds: declared in the registry
    that loaded the plugin, not in another one, nor outside a render, nor after the
    registry goes back to a snapshot taken before the plugin."""
    wobble = Attribute("wobble", "point", (), "f8", "px", "owner", "first", "test")

    def tag(ctx, curves):
        return curves
    with_it = load_manager(extra_objects=[_plugin(tag, (), (wobble,))])
    without = load_manager()
    assert with_it.registry.attributes["wobble"] == wobble
    assert "wobble" not in without.registry.attributes
    assert "wobble" not in declared() and "wobble" not in declared(without.registry.attributes)
    assert declared(with_it.registry.attributes)["wobble"] == wobble
    with use_attributes(with_it.registry.attributes):
        assert declared()["wobble"] == wobble
        with use_attributes(without.registry.attributes):
            assert lookup("wobble").doc == ""  # undeclared there: treated by its dtype
    # the same attribute declared differently in another registry is no clash
    other = Attribute("wobble", "point", (), "i8", "count", "owner", "first", "other")
    load_manager(extra_objects=[_plugin(tag, (), (other,))])
    reg = without.registry
    saved = reg.snapshot()
    reg.add(Algorithm("chaining", "tagger2", tag, attributes=(wobble,), adds=("wobble",)),
            "test")
    assert reg.attributes["wobble"] == wobble
    reg.restore(saved)
    assert "wobble" not in reg.attributes
    # a registration that fails leaves no attribute behind
    with pytest.raises(PluginError):
        reg.add(Algorithm("chaining", "chain", tag, attributes=(wobble,)), "test")
    assert "wobble" not in reg.attributes


def test_a_missing_read_is_named(manager):
    def needs_normal(ctx, curves):
        return curves
    class P:
        @hookimpl
        def stylekit_register_algorithms(self):
            return [Algorithm("trimming", "needy", needs_normal, (), "test", (),
                              reads=("normal",))]
    mgr = load_manager(extra_objects=[P()])
    st = default_style()
    style = check_style(replace(st, pipeline={**st.pipeline, "orientation": (),
                                              "trimming": (Choice("needy"),)}), mgr.registry)
    with pytest.raises(PluginError, match="trimming algorithm 'needy' .* reads normal, which "
                                          "no earlier stage wrote"):
        render(_sphere_scene(), mgr, style)


def test_resample_follows_the_declared_rules(manager):
    scene = _sphere_scene()
    res = render_frame(scene, check_style(default_style(), manager.registry), manager)
    c = res.stages["chaining"]
    c.attrs["visibility"] = np.linspace(0, 1, c.n_points)
    dense = c.resample(0.5, scene)
    new = dense.attrs["inserted"]
    assert new.any() and (~new).sum() == c.n_points
    # linear: between its neighbours' values; projected: from the new position
    v = dense.attrs["visibility"]
    assert np.all((v >= 0) & (v <= 1))
    s, z = scene.camera.project(dense.points)
    assert np.array_equal(s, dense.attrs["screen"]) and np.array_equal(z, dense.attrs["depth"])
    # end: only curve ends are nodes; surface: new points are no vertices
    assert np.all(dense.attrs["node"][new] == -1) and np.all(dense.attrs["vertex"][new] == -1)
    # the original points are untouched
    keep = np.flatnonzero(~new)
    for name in ("face", "bary", "vertex", "node"):
        assert np.array_equal(dense.attrs[name][keep], c.attrs[name], equal_nan=True), name


def test_concat_fills_missing_attributes_from_the_schema():
    a = Curves(np.zeros((2, 3)), np.array([0, 2]), {"face": np.array([3, 4]),
                                                     "visibility": np.array([1.0, 1.0])})
    b = Curves(np.ones((2, 3)), np.array([0, 2]), {})
    c = Curves.concat([a, b])
    assert c.attrs["face"].tolist() == [3, 4, -1, -1]
    assert np.isnan(c.attrs["visibility"][2:]).all()
    assert ATTRIBUTES["face"].fill == -1 and ATTRIBUTES["inserted"].fill is False


def _pieces(ends, nodes=None, kind="shadow-boundary"):
    a = np.array([p for p, _ in ends], float)
    b = np.array([q for _, q in ends], float)
    n = len(a)
    attrs_a = {"screen": a[:, :2], "vertex": np.full(n, -1)}
    attrs_b = {"screen": b[:, :2], "vertex": np.full(n, -1)}
    if nodes is not None:
        attrs_a["node"], attrs_b["node"] = nodes
    return Curves.from_segments(a, b, attrs_a, attrs_b, {
        "kind": np.full(n, KINDS.index(kind), np.int8),
        "nature": np.full(n, kind_bit(kind), np.int32)})


def test_carried_nodes_chain_pieces_whose_end_points_differ_by_an_ulp():
    """Two pieces that meet at one level-set point; a later stage recomputed one end as
    a + 1 * (b - a), one ulp off.  Without nodes the chain breaks; the carried node joins
    them (what changed 11 of the built-in outputs: more joined strokes, same drawing)."""
    p = np.array([0.1, 0.7, 0.3])
    q = p + np.array([0.3, 0.0, 0.0])
    q_ulp = np.nextafter(q, np.inf)
    ends = [(p, q), (q_ulp, q + np.array([0.0, 0.4, 0.0]))]
    assert join(_pieces(ends)).n_curves == 2
    nodes = (np.array([10, 11]), np.array([11, 12]))
    joined = join(_pieces(ends, nodes))
    assert joined.n_curves == 1 and joined.n_points == 3


def test_every_stage_output_is_kept_on_the_frame(manager):
    scene = _sphere_scene()
    seen = {}

    class Peek:
        @hookimpl(wrapper=True)
        def stylekit_run_cleanup(self, ctx, curves, choices):
            seen["visibility"] = ctx.stages["visibility"]
            return (yield)
    mgr = load_manager(extra_objects=[Peek()])
    res = render_frame(scene, check_style(default_style(), mgr.registry), mgr)
    assert list(res.stages) == [s for s in STAGES]
    assert seen["visibility"] is res.stages["visibility"]
    assert res.stages["emit"] == res.text and res.stages["chaining"] is not None


def test_projected_normals_point_away_from_a_sphere(manager):
    scene = _sphere_scene()
    res = render_frame(scene, check_style(default_style(), manager.registry), manager)
    c = res.stages["orientation"]
    s, n = c.attrs["screen"], c.attrs["normal"]
    assert np.allclose(np.linalg.norm(n, axis=1), 1.0)
    out = np.einsum("ij,ij->i", n, s - np.array([200.0, 200.0]))
    assert np.all(out > 0) and np.all(c.attrs["normal_probability"] == 1.0)


def test_an_offset_along_the_normal_moves_a_silhouette_outwards(manager):
    from stylekit.dsl.load import load_style_text
    scene = _sphere_scene()

    def radius(offset):
        style = load_style_text("layer a { stroke color black width 1px\n"
                                f"  offset along normal by {offset}px }}", manager.registry)
        pts = np.concatenate([p for _, p, _ in svg_paths(render(scene, manager, style))])
        return np.linalg.norm(pts - 200.0, axis=1)
    r0, r3 = radius(0), radius(3)
    assert abs(np.median(r3) - np.median(r0) - 3.0) < 0.05
    assert r3.min() > r0.max()  # every point moved out


def test_a_generator_that_needs_a_light_says_so_on_its_algorithm():
    """``Algorithm(needs_light=True)``, not a list of built-in names, is what makes the
    pipeline refuse a frame without a light before any work."""
    from stylekit.errors import MissingLight

    def lamp(ctx, _data):
        raise AssertionError("never run without a light")
    class P:
        @hookimpl
        def stylekit_register_algorithms(self):
            return [Algorithm("contours", "lamp", lamp, needs_light=True)]
    mgr = load_manager(extra_objects=[P()])
    assert mgr.registry.get("contours", "lamp").needs_light
    assert {a.name for a in mgr.registry.stage("contours").values() if a.needs_light} == \
        {"lamp", "isophote", "shadow_boundary", "cast_shadow"}
    st = default_style()
    st = check_style(replace(st, pipeline={**st.pipeline, "contours": (Choice("lamp"),)}),
                     mgr.registry)
    with pytest.raises(MissingLight, match="contours 'lamp' needs a light"):
        render_frame(_sphere_scene(), st, mgr)
