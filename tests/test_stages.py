"""One test per stage hook, plus the contract every algorithm must keep on odd scenes."""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
import trimesh
from helpers import make_scene, render, svg_paths

from stylekit import hookimpl
from stylekit.model.curves import KINDS, Curves, kind_bit
from stylekit.manager import load_manager
from stylekit.pipeline import FrameContext, render_frame
from stylekit.model.style import Choice, Layer, Stroke, default_style
from stylekit.dsl.check import check_style


def _ctx(scene, manager):
    return FrameContext(scene, check_style(default_style(), manager.registry), manager.registry)


def _cube(manager):
    scene = make_scene([("cube", trimesh.creation.box())], (2.6, -3.4, 2.2), (0, 0, 0))
    return scene, _ctx(scene, manager)


def test_hook_contours_adds_back_references_and_merges_shared_edges(manager):
    scene, ctx = _cube(manager)
    c = manager.pm.hook.stylekit_run_contours(ctx=ctx, choices=ctx.style.choices("contours"))
    assert c.n_curves == 12  # 6 outline edges are silhouettes and creases: kept once
    for name in ("screen", "depth", "face", "face2", "edge", "t", "vertex", "bary"):
        assert len(c.attrs[name]) == c.n_points, name
    both = kind_bit("silhouette") | kind_bit("crease")
    assert np.sum(c.curve_attrs["nature"] == both) == 6
    assert np.sum(c.curve_attrs["nature"] == kind_bit("crease")) == 6
    # the back-references are right: t = 0/1 at the edge's vertices, bary one-hot in face
    v = scene.vertices[c.attrs["vertex"]]
    assert np.allclose(v, c.points)
    corners = scene.vertices[scene.faces[c.attrs["face"]]]
    assert np.allclose(np.einsum("nk,nkj->nj", c.attrs["bary"], corners), c.points)
    s, z = scene.camera.project(c.points)
    assert np.allclose(s, c.attrs["screen"]) and np.all(z > 0)


def test_hook_visibility_keeps_visible_pieces_with_probability(manager):
    scene, ctx = _cube(manager)
    hook = manager.pm.hook
    c = hook.stylekit_run_contours(ctx=ctx, choices=ctx.style.choices("contours"))
    v = hook.stylekit_run_visibility(ctx=ctx, curves=c, choices=ctx.style.choices("visibility"))
    assert v.n_curves == 9 and np.all(v.attrs["visibility"] == 1.0)
    assert np.all(v.sizes() == 2)
    # with no visibility algorithm selected the stage passes its input through
    assert hook.stylekit_run_visibility(ctx=ctx, curves=c, choices=()) is c


def _segments(points_2d, kinds=None, vertex=None):
    """Two-point curves in the z = 0 plane; screen = x, y."""
    a = np.array([p for p, _ in points_2d], float)
    b = np.array([q for _, q in points_2d], float)
    n = len(a)
    z = np.zeros((n, 1))
    kinds = kinds or ["silhouette"] * n
    va = vertex[0] if vertex else np.full(n, -1)
    vb = vertex[1] if vertex else np.full(n, -1)
    c = Curves.from_segments(np.hstack([a, z]), np.hstack([b, z]),
                             {"screen": a, "vertex": va}, {"screen": b, "vertex": vb},
                             {"kind": np.array([KINDS.index(k) for k in kinds], np.int8),
                              "nature": np.array([kind_bit(k) for k in kinds], np.int32)})
    return c


def test_hook_chaining_joins_loops_junctions_and_splits_sharp_angles(manager):
    scene, ctx = _cube(manager)
    hook = manager.pm.hook
    chain = (Choice("chain", {"split_angle": 100.0}),)
    # a closed square made of four shuffled, differently oriented pieces: one closed stroke,
    # but its corners are 90 degrees (< 100): split into four open strokes
    sq = [((0, 0), (10, 0)), ((10, 10), (10, 0)), ((10, 10), (0, 10)), ((0, 0), (0, 10))]
    out = hook.stylekit_run_chaining(ctx=ctx, curves=_segments(sq), choices=chain)
    assert out.n_curves == 4 and not out.curve_attrs["closed"].any()
    out = hook.stylekit_run_chaining(ctx=ctx, curves=_segments(sq),
                                     choices=(Choice("chain", {"split_angle": 0.0}),))
    assert out.n_curves == 1 and out.curve_attrs["closed"][0] and out.n_points == 4
    # an octagon has 135 degree corners: stays one closed stroke
    ang = np.radians(np.arange(8) * 45.0)
    ring = np.stack([np.cos(ang), np.sin(ang)], 1) * 10
    octo = [(tuple(ring[i]), tuple(ring[(i + 1) % 8])) for i in range(8)]
    out = hook.stylekit_run_chaining(ctx=ctx, curves=_segments(octo), choices=chain)
    assert out.n_curves == 1 and out.curve_attrs["closed"][0]
    # a Y junction: three strokes meeting at a degree-3 node, the stem continuing into
    # one arm (135 degrees, straighter than the arms' 90); a chain of 3 collinear pieces
    y = [((0, 0), (0, 5)), ((0, 5), (-4, 9)), ((4, 9), (0, 5)),
         ((20, 0), (21, 0)), ((22, 0), (21, 0)), ((22, 0), (23, 0))]
    out = hook.stylekit_run_chaining(ctx=ctx, curves=_segments(y), choices=chain)
    assert sorted(out.sizes().tolist()) == [2, 3, 4]
    # same point, different kinds: not joined
    two = _segments([((0, 0), (1, 0)), ((1, 0), (2, 0))], kinds=["silhouette", "border"])
    out = hook.stylekit_run_chaining(ctx=ctx, curves=two, choices=chain)
    assert out.n_curves == 2


def test_hook_cleanup_can_be_replaced_by_a_plugin(manager):
    # A plugin may implement a stage hook itself; its non-None result beats the dispatcher.
    class DropShort:
        @hookimpl
        def stylekit_run_cleanup(self, ctx, curves, choices):
            lengths = curves.screen_lengths()
            return curves.select_curves(lengths > np.median(lengths))
    mgr = load_manager(extra_objects=[DropShort()])
    scene, _ = _cube(manager)
    # segments drawn, a closed path's closing one too (the outline is one closed path)
    full = sum(len(p) - 1 + c for _, p, c in svg_paths(render(scene, manager)))
    kept = sum(len(p) - 1 + c for _, p, c in svg_paths(render(scene, mgr)))
    assert (full, kept) == (9, 4)


@pytest.mark.parametrize("stage", ["orientation", "trimming"])
def test_hook_passes_through_stages_without_algorithms(manager, stage):
    # stylekit_run_orientation / stylekit_run_trimming have no built-in algorithm yet: a
    # style that selects none gets its curves through unchanged.
    scene, ctx = _cube(manager)
    c = Curves.empty()
    assert getattr(manager.pm.hook, f"stylekit_run_{stage}")(ctx=ctx, curves=c, choices=()) is c


def test_hook_regions_is_none_without_a_regions_algorithm(manager):
    scene, ctx = _cube(manager)
    assert manager.pm.hook.stylekit_run_regions(ctx=ctx, curves=Curves.empty(), choices=()) \
        is None


def test_hook_stylize_selects_by_nature_and_length(manager):
    scene, _ = _cube(manager)
    st = default_style()
    creases = replace(st, layers=(Layer("creases", ("crease",), Stroke("#ff0000", 2.0)),))
    paths = svg_paths(render(scene, manager, creases))
    # every visible cube edge is a crease, the outline ones too; tagged by the layer's kind
    assert sum(len(p) - 1 + c for _, p, c in paths) >= 9 and \
        {k for k, _, _ in paths} == {"crease"}
    sil = replace(st, layers=(Layer("outline", ("silhouette",)),
                              Layer("inner", ("crease",), Stroke("#888888", 1.0), 1e4)))
    text = render(scene, manager, sil)
    assert 'id="layer-outline"' in text and 'id="layer-inner"' in text
    assert {k for k, _, _ in svg_paths(text)} == {"silhouette"}  # min_length drops "inner"


def test_hook_emit_writes_fixed_precision_paths():
    from stylekit.io.svg import path_data
    assert path_data(np.array([[0.12345, 1.0], [2.0, 3.9999]]), False, 3) == \
        "M0.123,1.000 L2.000,4.000"


def _odd_scenes():
    tri = trimesh.Trimesh([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]])
    sphere = trimesh.creation.icosphere(subdivisions=3)
    return {
        "single triangle": make_scene([("t", tri)], (0.3, 0.3, 3), (0.3, 0.3, 0), up=(0, 1, 0)),
        "off screen": make_scene([("s", sphere)], (0, -5, 0), (50, 0, 0), fov=20),
        "camera inside": make_scene([("s", sphere)], (0, 0, 0), (1, 0, 0)),
        "behind camera": make_scene([("s", sphere)], (0, -5, 0), (0, -10, 0)),
        "edge-on triangle": make_scene([("t", tri)], (0.3, -3, 0), (0.3, 0, 0), up=(0, 0, 1)),
    }


@pytest.mark.parametrize("name", list(_odd_scenes()))
def test_every_algorithm_survives_odd_scenes_deterministically(manager, name):
    scene = _odd_scenes()[name]
    st = check_style(default_style(), manager.registry)
    a = render_frame(scene, st, manager)
    b = render_frame(_odd_scenes()[name], st, manager)
    assert a.text == b.text and a.text.startswith("<?xml")
    if name in ("off screen", "behind camera", "camera inside"):
        assert "<path" not in a.text


def test_a_frame_leaves_no_reference_cycles_and_the_collector_as_it_was(manager):
    # render_frame pauses the cyclic collector (its scans cost 12 % of a ribbon frame);
    # that is only sound while a frame leaves nothing in cycles for it to find
    import gc

    import trimesh

    from helpers import make_scene
    from stylekit.dsl.load import load_style
    from stylekit.pipeline import render_frame
    style = load_style("inside-outside", manager.registry)
    scene = make_scene([("b", trimesh.creation.icosphere(subdivisions=3))], (3, -4, 2),
                       (0, 0, 0))
    gc.collect()
    assert gc.isenabled()
    render_frame(scene, style, manager)
    assert gc.isenabled()
    assert gc.collect() == 0
    gc.disable()
    try:
        render_frame(scene, style, manager)
        assert not gc.isenabled()  # a caller's choice is kept
    finally:
        gc.enable()
