"""Back-references stay true through every stage: a point with ``face >= 0`` lies on that
face at ``bary``, on ``face2``, on ``edge`` at ``t``, at ``vertex`` (DESIGN.md).

Checked after each stage for every built-in algorithm of every stage alone, for every
built-in style that renders, on real meshes, and on random small scenes (hypothesis).
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
import trimesh
from helpers import DATA, pipeline_style
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from stylekit.model.camera import frame_sphere
from stylekit.model.curves import Curves
from stylekit.dsl.load import builtin_styles, load_style
from stylekit.geometry.surface import back_reference_errors
from stylekit.io.meshes import load_mesh
from stylekit.pipeline import render_frame
from stylekit.model.scene import Light, Mesh, Scene
from stylekit.model.style import Choice

LIGHT = (-0.45, -0.6, 1.0)
#: every contour generator (suggestive included), as one style's contours stage
ALL_CONTOURS = ("silhouette", "smooth_silhouette", "crease", "border", "material",
                "intersection", "isophote", "shadow_boundary", "cast_shadow", "suggestive")


def _scene(meshes, up=(0.0, 0.0, 1.0), direction=(1.0, -1.6, 0.8), size=(480, 360)):
    c, r = Scene(meshes, None).bounding_sphere()
    cam = frame_sphere(c, r, up=up, size=size, direction=direction)
    return Scene(meshes, cam, [Light(LIGHT)])


def _demo():
    from stylekit.demo import demo_meshes
    return _scene(demo_meshes())


def _file(path, up):
    return _scene(load_mesh(path).meshes, up=up)


SCENES = {
    "demo": _demo,
    "cow": lambda: _file(DATA / "cow.obj", (0.0, 1.0, 0.0)),
    "fandisk": lambda: _file(DATA / "fandisk.off", (0.0, 0.0, 1.0)),
}


def _assert_true_everywhere(result, scene, label):
    checked = 0
    for stage, out in result.stages.items():
        if not isinstance(out, Curves) or out.n_points == 0:
            continue
        for rule, bad in back_reference_errors(out, scene).items():
            assert not bad.any(), (f"{label}: after {stage}, {int(bad.sum())} of "
                                   f"{out.n_points} points are not on their {rule}")
        checked += out.n_points
    return checked


def _cases(manager):
    """(label, stages) for every built-in algorithm of every curve stage, each alone in
    an otherwise default pipeline (visibility and later stages fed every contour kind)."""
    reg = manager.registry
    out = [(f"contours:{name}", {"contours": (name,)}) for name in reg.stage("contours")]
    every = {"contours": ALL_CONTOURS}
    for name in reg.stage("visibility"):
        out.append((f"visibility:{name}", {**every, "visibility": (name,)}))
    out.append(("visibility:ray(hidden)",
                {**every, "visibility": (Choice("ray", {"hidden": True}),)}))
    for stage in ("cleanup", "chaining", "orientation"):
        for name in reg.stage(stage):
            out.append((f"{stage}:{name}", {**every, "visibility": ("voting",), stage: (name,)}))
    return out


@pytest.mark.parametrize("scene_name", sorted(SCENES))
def test_every_algorithm_keeps_back_references(manager, scene_name):
    scene = SCENES[scene_name]()
    for label, stages in _cases(manager):
        style = pipeline_style(manager, **stages)
        checked = _assert_true_everywhere(render_frame(scene, style, manager), scene,
                                          f"{scene_name} {label}")
        # every scene has silhouettes: each case but a missing kind checks points
        assert checked > 0 or label.split(":")[1] in ("border", "material", "intersection"), \
            label


def test_builtin_styles_keep_back_references(manager):
    scene = SCENES["demo"]()
    rendered = 0
    for name in builtin_styles():
        style = load_style(name, manager.registry)
        try:
            result = render_frame(scene, style, manager)
        except Exception as e:  # a style waiting for a stage (ribbons): nothing to check
            assert "trimming stage" in str(e), (name, e)
            continue
        assert _assert_true_everywhere(result, scene, f"demo {name}") > 1000, name
        rendered += 1
    assert rendered >= 8


MODELS = {"fandisk.off": (0, 0, 1), "elephant.off": (1, 0, 0), "cow.obj": (0, 1, 0),
          "knot2.off": (0, 1, 0), "bones.off": (0, 0, 1), "pig.stl": (0, 0, 1),
          "elephant-with-holes.off": (1, 0, 0), "man.off": (0, 0, 1),
          "bunny00.off": (0, 1, 0), "face000.ply": (0, 1, 0)}


@pytest.mark.parametrize("model", sorted(MODELS))
def test_shared_models_keep_back_references(manager, shared, model):
    """Every shared model, every contour kind through voting and clean-up (the issue's
    measurement: 38 % of the points were off their face after visibility, 71 % after
    clean-up), and with ray and hidden lines."""
    scene = _file(shared / "models" / model, MODELS[model])
    cases = [{"contours": ALL_CONTOURS, "visibility": ("voting",), "cleanup": ("pixar",)},
             {"contours": ALL_CONTOURS,
              "visibility": (Choice("ray", {"hidden": True}),)}]
    if model not in ("face000.ply", "bunny00.off", "man.off"):  # the big ones: above only
        cases.append({"contours": ALL_CONTOURS, "visibility": ("exact",),
                      "cleanup": ("pixar",)})
    for stages in cases:
        style = pipeline_style(manager, **stages)
        assert _assert_true_everywhere(render_frame(scene, style, manager),
                                       scene, f"{model} {stages['visibility']}") > 1000


PRIMITIVES = {
    "box": lambda: trimesh.creation.box(extents=(1.0, 0.7, 0.5)),
    "sphere": lambda: trimesh.creation.icosphere(subdivisions=2, radius=0.6),
    "capsule": lambda: trimesh.creation.capsule(height=0.8, radius=0.3, count=(12, 12)),
    "torus": lambda: trimesh.creation.torus(0.5, 0.15, major_sections=24, minor_sections=10),
    "tube": lambda: _open_tube(),
}


def _open_tube():
    t = trimesh.creation.cylinder(radius=0.3, height=0.9, sections=20)
    t.update_faces(np.abs(t.face_normals[:, 2]) < 0.99)
    t.remove_unreferenced_vertices()
    return t


@st.composite
def random_scenes(draw):
    n = draw(st.integers(1, 3))
    meshes = []
    for i in range(n):
        kind = draw(st.sampled_from(sorted(PRIMITIVES)))
        m = PRIMITIVES[kind]()
        angles = draw(st.tuples(*[st.floats(0, 2 * np.pi)] * 3))
        m.apply_transform(trimesh.transformations.euler_matrix(*angles))
        m.apply_translation(draw(st.tuples(*[st.floats(-0.6, 0.6)] * 3)))
        meshes.append(Mesh(f"{kind}{i}", np.asarray(m.vertices), np.asarray(m.faces)))
    direction = draw(st.tuples(*[st.floats(-1, 1)] * 3).filter(
        lambda d: np.linalg.norm(d) > 0.3 and abs(d[2]) < 0.95 * np.linalg.norm(d)))
    return _scene(meshes, direction=direction)


@settings(max_examples=12, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(scene=random_scenes(), algo=st.sampled_from(["ray", "voting", "exact", "hidden"]),
       cleanup=st.booleans())
def test_random_scenes_keep_back_references(manager, scene, algo, cleanup):
    vis = Choice("ray", {"hidden": True}) if algo == "hidden" else algo
    stages = {"contours": ALL_CONTOURS, "visibility": (vis,),
              "cleanup": ("pixar",) if cleanup else ()}
    _assert_true_everywhere(render_frame(scene, pipeline_style(manager, **stages), manager),
                            scene, f"random {algo} cleanup={cleanup}")


def test_checker_finds_wrong_back_references(manager):
    """The invariant test can fail: a point moved off its face is reported."""
    scene = SCENES["fandisk"]()
    res = render_frame(scene, pipeline_style(manager), manager)
    c = res.stages["visibility"]
    assert not any(v.any() for v in back_reference_errors(c, scene).values())
    moved = Curves(c.points + np.array([0.0, 0.0, 1e-3]), c.offsets, c.attrs, c.curve_attrs)
    err = back_reference_errors(moved, scene)
    assert err["face"].mean() > 0.99 and err["vertex"][c.attrs["vertex"] >= 0].all()


def test_interpolated_points_between_faces_are_relocated(manager):
    """A chained level-set curve crosses faces; points inserted between two of its points
    lie on the later point's face (the segment's own), with barycentrics there."""
    scene = SCENES["demo"]()
    style = pipeline_style(manager, contours=("smooth_silhouette",), visibility=("voting",))
    res = render_frame(scene, style, manager)
    vis = res.stages["visibility"]
    assert vis.n_points > 500
    assert (vis.attrs["face"] >= 0).mean() > 0.99  # nearly every sample keeps a face
    assert not back_reference_errors(vis, scene)["face"].any()


@pytest.mark.parametrize("scale, offset", [(1e-9, 0.0), (1e9, 0.0), (1.0, 1e12)])
def test_far_and_tiny_scenes_keep_back_references(manager, scale, offset):
    """Far from the origin positions are known to ~1e-4 only: the invariant's tolerance
    follows (32 ulps of the largest coordinate), and new points still find their faces."""
    from stylekit.demo import demo_meshes
    meshes = [replace(m, vertices=m.vertices * scale + offset) for m in demo_meshes()]
    scene = _scene(meshes)
    style = pipeline_style(manager, contours=ALL_CONTOURS[:-1], visibility=("voting",),
                           cleanup=("pixar",))
    res = render_frame(scene, style, manager)
    assert _assert_true_everywhere(res, scene, f"scale {scale} offset {offset}") > 1000
    vis = res.stages["visibility"]
    assert (vis.attrs["face"] >= 0).mean() > 0.99
