"""Level-set contours: smooth silhouettes, isophotes, the adjusted shadow boundary."""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
import trimesh
from helpers import make_scene

from stylekit.errors import StyleError
from stylekit.pipeline import FrameContext, render_frame
from stylekit.model.style import Choice, default_style
from stylekit.dsl.check import check_style
from stylekit.geometry.topology import face_normals


def _run(manager, scene, name, **params):
    ctx = FrameContext(scene, default_style(), manager.registry)
    algo = manager.registry.get("contours", name)
    return algo.fn(ctx, None, **algo.resolve(params, "test"))


def test_shadow_boundary_of_a_side_lit_sphere_is_the_terminator(manager):
    sphere = trimesh.creation.icosphere(subdivisions=5)
    scene = make_scene([("s", sphere)], (0, -4, 0), (0, 0, 0), lights=[(1, 0, 0)])
    c = _run(manager, scene, "shadow_boundary")
    x = c.points[:, 0]
    # on the terminator x = 0, moved at most one face towards the light (adjusted normals)
    assert c.n_curves > 100 and x.min() > -1e-9 and x.max() < 0.06
    assert np.allclose(np.linalg.norm(c.points, axis=1), 1.0, atol=2e-3)


def test_shadow_boundary_encloses_the_jagged_shadow_on_a_coarse_sphere(manager):
    # Eisemann Fig. 6: every boundary point lies on a face that faces the light, so all
    # faces turned away from it (the real, jagged self-shadow) are on the dark side.
    sphere = trimesh.creation.icosphere(subdivisions=1)
    light = np.array([0.8, 0.3, 0.5])
    scene = make_scene([("s", sphere)], (0, -4, 0), (0, 0, 0), lights=[tuple(light)])
    c = _run(manager, scene, "shadow_boundary")
    nl = face_normals(scene)[c.attrs["face"]] @ (light / np.linalg.norm(light))
    assert c.n_curves > 5 and np.all(nl >= -1e-12)


def test_creased_shadow_boundary_of_a_box_is_its_terminator_edges(manager):
    # a unit box lit from above and the front: the top and front faces are lit, the
    # others turned away; its self-shadow boundary is the edges between the two sets
    box = trimesh.creation.box()
    light = np.array([0.2, -0.6, 1.0])
    scene = make_scene([("b", box)], (3, -4, 2.5), (0, 0, 0), lights=[tuple(light)])
    c = _run(manager, scene, "shadow_boundary")
    p = c.points
    on_edge = np.sum(np.isclose(np.abs(p), 0.5, atol=1e-9), axis=1) >= 2
    assert c.n_curves > 0 and np.all(on_edge)
    fn = face_normals(scene) @ (light / np.linalg.norm(light))
    f, f2 = c.attrs["face"], c.attrs["face2"]
    assert np.all((fn[f] > 0) != (fn[f2] > 0))  # every point is between lit and unlit
    # the paper's adjustment over all the faces round a vertex loops across the lit top
    s = _run(manager, scene, "shadow_boundary", normals="smooth").points
    assert np.any(np.sum(np.isclose(np.abs(s), 0.5, atol=1e-9), axis=1) < 2)


def test_isophote_follows_the_shading_value(manager):
    sphere = trimesh.creation.icosphere(subdivisions=5)
    scene = make_scene([("s", sphere)], (0, -4, 1), (0, 0, 0), lights=[(0, 0, 1)])
    c = _run(manager, scene, "isophote", value=0.5)
    assert c.n_curves > 100 and np.abs(c.points[:, 2] - 0.5).max() < 0.01


def test_creased_isophotes_do_not_sweep_across_a_box(manager):
    # each face of a box shades flat once its normals split at the 90-degree edges: no
    # isophote crosses a face; blended normals draw curves over the faces
    box = trimesh.creation.box()
    scene = make_scene([("b", box)], (3, -4, 2.5), (0, 0, 0), lights=[(-0.3, -0.5, 1.0)])
    assert _run(manager, scene, "isophote", value=0.6).n_curves == 0
    assert _run(manager, scene, "isophote", value=0.6, normals="smooth").n_curves > 0
    # a sphere has no sharp edge: the same curves either way
    sphere = trimesh.creation.icosphere(subdivisions=4)
    scene = make_scene([("s", sphere)], (0, -4, 1), (0, 0, 0), lights=[(0, 0, 1)])
    a = _run(manager, scene, "isophote", value=0.5)
    b = _run(manager, scene, "isophote", value=0.5, normals="smooth")
    assert a.n_curves > 50 and np.array_equal(a.points, b.points)


def test_smooth_silhouette_of_a_sphere_is_the_circle(manager):
    sphere = trimesh.creation.icosphere(subdivisions=5)
    d, fov, w, h = 4.0, 40.0, 640, 480
    scene = make_scene([("s", sphere)], (0, -d, 0), (0, 0, 0), fov=fov, size=(w, h))
    st = default_style()
    st = check_style(replace(st, pipeline=dict(st.pipeline, contours=(
        Choice("smooth_silhouette"),))), manager.registry)
    res = render_frame(scene, st, manager)
    s = res.curves.attrs["screen"]
    F = (h / 2) / math.tan(math.radians(fov / 2))
    r = np.linalg.norm(s - (w / 2, h / 2), axis=1)
    assert len(s) > 100 and np.abs(r - F * math.tan(math.asin(1 / d))).max() < 0.5


def test_lit_contours_need_a_light(manager):
    scene = make_scene([("s", trimesh.creation.icosphere(subdivisions=2))], (0, -4, 0),
                       (0, 0, 0))
    with pytest.raises(StyleError, match="needs a light"):
        _run(manager, scene, "isophote")


@pytest.mark.parametrize("estimator", ["rusinkiewicz", "pymeshlab"])
def test_suggestive_contours(manager, estimator):
    from stylekit.plugins.contours.suggestive import principal_curvatures
    sphere = make_scene([("s", trimesh.creation.icosphere(subdivisions=4))], (0, -3, 2.2),
                        (0, 0, 0))
    # radial curvature > 0 everywhere
    assert _run(manager, sphere, "suggestive", curvature=estimator).n_curves == 0
    torus = make_scene([("t", trimesh.creation.torus(1, 0.35, 96, 48))], (0, -3, 1.2),
                       (0, 0, 0))
    k1, k2, d1, _ = principal_curvatures(torus, estimator=estimator)
    # the principal pair is matched: the tube's circle direction carries 1 / 0.35
    assert np.median(k1) == pytest.approx(1 / 0.35, rel=0.02)
    c = _run(manager, torus, "suggestive", curvature=estimator)
    assert c.n_curves > 50 and set(c.kinds()) == {"suggestive"}
    # on front-facing faces only
    n = face_normals(torus)[c.attrs["face"]]
    assert np.all(np.einsum("ij,ij->i", n, torus.camera.eye_array - c.points) > 0)


def test_the_default_curvature_estimator_is_rusinkiewicz(manager):
    algo = manager.registry.get("contours", "suggestive")
    assert algo.resolve({}, "test")["curvature"] == "rusinkiewicz"
    assert algo.prepare is None  # nothing must run alone before the contour threads


@pytest.mark.parametrize("radius", [0.01, 2.5, 300.0])
def test_rusinkiewicz_curvature_of_a_sphere(radius):
    """k1 = k2 = 1/r (1/world unit, so it scales with the model); with Max's normal
    weights an inscribed sphere is exact up to rounding.  The directions are unit,
    orthogonal and tangent."""
    from stylekit.geometry.curvature import max_weighted_normals, principal_curvatures
    s = trimesh.creation.icosphere(subdivisions=3, radius=radius)
    V, F = np.asarray(s.vertices), np.asarray(s.faces)
    n = max_weighted_normals(V, F)
    k1, k2, d1, d2 = principal_curvatures(V, F, n)
    np.testing.assert_allclose(k1 * radius, 1.0, rtol=1e-9)
    np.testing.assert_allclose(k2 * radius, 1.0, rtol=1e-9)
    assert np.all(k1 >= k2)
    for d in (d1, d2):
        np.testing.assert_allclose(np.linalg.norm(d, axis=1), 1.0, atol=1e-12)
        assert np.abs(np.einsum("ij,ij->i", d, n)).max() < 1e-12
    assert np.abs(np.einsum("ij,ij->i", d1, d2)).max() < 1e-12
    # inward-wound faces (and so inward normals) flip the sign
    k1i, k2i, _, _ = principal_curvatures(V, F[:, ::-1], -n)
    np.testing.assert_allclose(np.r_[k1i, k2i] * radius, -1.0, rtol=1e-9)


def test_rusinkiewicz_curvature_of_a_torus():
    """Torus R = 1, r = 0.35 at tube angle theta (cos theta = (rho - R) / r): k1 = 1/r
    around the tube, k2 = cos theta / (R + r cos theta) along it; d1 around the tube."""
    from stylekit.geometry.curvature import max_weighted_normals, principal_curvatures
    R, r = 1.0, 0.35
    t = trimesh.creation.torus(R, r, 96, 48)
    V, F = np.asarray(t.vertices), np.asarray(t.faces)
    k1, k2, d1, _ = principal_curvatures(V, F, max_weighted_normals(V, F))
    cos = (np.hypot(V[:, 0], V[:, 1]) - R) / r
    assert np.abs(k1 * r - 1).max() < 0.01
    assert np.abs(k2 - cos / (R + r * cos)).max() * r < 0.01
    along = np.stack([-V[:, 1], V[:, 0], np.zeros(len(V))], 1)  # the big circle's tangent
    along /= np.linalg.norm(along, axis=1, keepdims=True)
    assert np.abs(np.einsum("ij,ij->i", d1, along)).max() < 0.01


def test_rusinkiewicz_curvature_skips_degenerate_faces_and_unused_vertices():
    """A zero-area face adds nothing (no NaN, no warning); a vertex no face uses, or
    only degenerate ones, has no estimate (NaN)."""
    import warnings

    from stylekit.geometry.curvature import max_weighted_normals, principal_curvatures
    s = trimesh.creation.icosphere(subdivisions=2)
    V = np.vstack([s.vertices, [[5.0, 5.0, 5.0]], s.vertices[:1]])  # unused; a duplicate
    lone, dup = len(V) - 2, len(V) - 1
    F = np.vstack([s.faces, [[0, dup, 1]], [[0, 1, 1]]])  # a sliver to a copy of 0; a dup
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        n = max_weighted_normals(V, F)
        k1, k2, d1, d2 = principal_curvatures(V, F, n)
    ok = np.ones(len(V), bool)
    ok[[lone, dup]] = False
    assert np.isnan(k1[~ok]).all() and np.isfinite(k1[ok]).all()
    np.testing.assert_allclose(np.r_[k1[ok], k2[ok]], 1.0, rtol=1e-9)


def test_suggestive_with_unreferenced_vertices(manager):
    # pymeshlab drops unused vertices; the results must still map to ours
    t = trimesh.creation.torus(1, 0.35, 48, 24)
    v = np.vstack([t.vertices, [[9.0, 9.0, 9.0]]])
    mesh = trimesh.Trimesh(v, t.faces, process=False)
    scene = make_scene([("t", mesh)], (0, -3, 1.2), (0, 0, 0))
    for estimator in ("rusinkiewicz", "pymeshlab"):
        assert _run(manager, scene, "suggestive", curvature=estimator).n_curves > 10


@pytest.mark.parametrize("estimator", ["rusinkiewicz", "pymeshlab"])
def test_curvature_on_part_of_the_mesh_is_exact_there(estimator):
    """Estimating only around the wanted vertices (suggestive contours want the front
    half) gives bit-identical values on them, so the lines do not depend on the view's
    cut."""
    from helpers import DATA

    from stylekit.io.meshes import load_mesh
    from stylekit.plugins.contours.suggestive import principal_curvatures
    from stylekit.model.scene import Scene
    m = load_mesh(DATA / "elephant.off").meshes[0]
    scene = Scene([m], None)
    whole = principal_curvatures(scene, estimator=estimator)
    rng = np.random.default_rng(3)
    wanted = np.zeros(len(m.vertices), bool)
    wanted[m.faces[rng.random(len(m.faces)) < 0.3]] = True  # scattered patches
    part = principal_curvatures(scene, wanted, estimator)
    for a, b in zip(whole, part):
        np.testing.assert_array_equal(a[wanted], b[wanted])
        assert np.isnan(b[~wanted]).all()


def test_the_two_estimators_agree_on_a_smooth_model():
    """On a clean model the estimators measure the same surface: the larger and the
    smaller principal curvature agree to a few percent of the curvature scale."""
    from stylekit.plugins.contours.suggestive import principal_curvatures
    torus = make_scene([("t", trimesh.creation.torus(1, 0.35, 96, 48))], (0, -3, 1.2),
                       (0, 0, 0))
    a = principal_curvatures(torus, estimator="rusinkiewicz")
    b = principal_curvatures(torus, estimator="pymeshlab")
    hi, lo = np.maximum(b[0], b[1]), np.minimum(b[0], b[1])
    assert np.abs(a[0] - hi).max() * 0.35 < 0.03 and np.abs(a[1] - lo).max() * 0.35 < 0.03


def _smooth_circle(manager, vis):
    from helpers import svg_paths
    sphere = make_scene([("s", trimesh.creation.icosphere(subdivisions=4))], (0, -5, 0),
                        (0, 0, 0), size=(400, 400))
    st = default_style()
    # the pieces visibility leaves, not linked into an outline chain
    st = check_style(replace(st, pipeline=dict(st.pipeline, contours=(
        Choice("smooth_silhouette"),), visibility=(Choice(vis),), chaining=(
        Choice("chain", {"outline": False}),))), manager.registry)
    paths = svg_paths(render_frame(sphere, st, manager).text)
    pts = np.vstack([p for _, p, _ in paths])
    radius = np.linalg.norm(pts - [200, 200], axis=1)
    drawn = sum(np.linalg.norm(np.diff(p, axis=0), axis=1).sum() for _, p, _ in paths)
    return paths, drawn / (2 * math.pi * radius.mean()), radius.std()


def test_smooth_silhouette_is_drawn_and_voting_keeps_it_whole(manager):
    """The smooth silhouette lies on the front surface just inside the outline, so it is
    not held to the depth-step test of face-normal silhouettes (it used to be dropped).
    Near the outline the mesh itself covers parts of it from a single ray (Hertzmann and
    Zorin's problem); voting's samples around the curve keep it whole -- the ribbons
    paper's claim of fewer, longer pieces (Fig. 3 e/f)."""
    ray_paths, ray_frac, _ = _smooth_circle(manager, "ray")
    vote_paths, vote_frac, vote_std = _smooth_circle(manager, "voting")
    assert vote_frac > 0.97 and len(vote_paths) <= 2 and vote_std < 0.5
    assert 0.6 < ray_frac < vote_frac and len(ray_paths) > 3 * len(vote_paths)


def _coarse_sphere_outline(manager, vis, blocker=False):
    from helpers import svg_paths
    meshes = [("s", trimesh.creation.icosphere(subdivisions=2))]
    if blocker:  # a plate in front of the sphere's left half
        plate = trimesh.creation.box((1.4, 0.05, 3.0))
        plate.apply_translation((-0.8, -1.6, 0))
        meshes.append(("plate", plate))
    scene = make_scene(meshes, (0, -5, 0), (0, 0, 0), size=(400, 400))
    st = default_style()
    # the pieces visibility leaves, not linked into an outline chain
    st = check_style(replace(st, pipeline=dict(st.pipeline, contours=(
        Choice("smooth_silhouette"),), visibility=(Choice(*vis),), chaining=(
        Choice("chain", {"outline": False}),))), manager.registry)
    res = render_frame(scene, st, manager)
    paths = [p for p in svg_paths(res.text)]
    return scene, paths


def test_voting_does_not_let_a_coarse_mesh_hide_its_own_smooth_silhouette(manager):
    """On a coarse mesh the smooth silhouette runs over faces that the next facet in
    front covers; voting counts samples hidden only by faces within ``smooth_rings``
    rings of the curve's own face as seen (the facets, not an occluder), so the outline
    is one piece.  A real occluder still hides it."""
    _, plain = _coarse_sphere_outline(manager, ("voting", {"smooth_rings": 0}))
    _, rings = _coarse_sphere_outline(manager, ("voting", {}))
    assert len(plain) > 4 * len(rings) and len(rings) <= 2
    scene, hidden = _coarse_sphere_outline(manager, ("voting", {}), blocker=True)
    pts = np.vstack([p for _, p, _ in hidden])
    plate_x = scene.camera.project(np.array([[-0.1, -1.6, 0.0]]))[0][0, 0]
    assert len(pts) and pts[:, 0].min() > plate_x - 1.0  # nothing drawn behind the plate


def test_parts_without_interior_vertices_are_not_given_to_pymeshlab():
    from stylekit.plugins.contours.suggestive import _with_interior_vertices

    def grid(nx, ny, first=0):
        i, j = np.meshgrid(np.arange(nx - 1), np.arange(ny - 1), indexing="ij")
        a = (i * ny + j).ravel() + first
        return np.r_[np.stack([a, a + ny, a + ny + 1], 1), np.stack([a, a + ny + 1, a + 1], 1)]
    strip, sheet = grid(10, 2), grid(5, 5, first=20)  # two vertices wide: all border
    kept = _with_interior_vertices(np.r_[strip, sheet])
    assert {tuple(f) for f in kept} == {tuple(f) for f in sheet}


@pytest.mark.parametrize("estimator", ["rusinkiewicz", "pymeshlab"])
def test_suggestive_contours_on_a_scene_with_an_open_tube(tmp_path, estimator):
    """The demo scene's tube is open and one face tall; pymeshlab's fit used to abort
    the whole process on it (double free).  Run in a subprocess, so a crash fails the
    test instead of the test run."""
    from helpers import run_cli
    style = tmp_path / "s.style"
    style.write_text(f'style "s" pipeline {{ contours: silhouette, '
                     f'suggestive(curvature = {estimator}) }} layer a {{ stroke width 1px }}')
    out = tmp_path / "o.svg"
    res = run_cli("render", "--demo", "--style", str(style), "-o", str(out), "-q")
    assert res.returncode == 0, res.stderr
    assert 'data-kind="suggestive"' in out.read_text()


def test_island_filter_solves_every_edge_that_can_hold_an_island():
    # the arc bound only skips edges whose normalised blend cannot reach the level twice:
    # on random unit normals (far wider apart than a mesh's) it finds what solving all finds
    from stylekit.geometry.levelsets import _island_roots, _island_roots_where_possible
    rng = np.random.default_rng(7)
    na = rng.normal(size=(20000, 3))
    nb = na + rng.normal(scale=0.6, size=(20000, 3))
    na /= np.linalg.norm(na, axis=1, keepdims=True)
    nb /= np.linalg.norm(nb, axis=1, keepdims=True)
    nb[:50] = 0.0  # degenerate normals are always solved
    d = np.array([0.4, -0.6, 1.0]) / np.linalg.norm([0.4, -0.6, 1.0])
    for value in (0.5, 0.95, -0.3):
        ok, lo, hi = _island_roots(na, nb, d, value)
        ok2, lo2, hi2 = _island_roots_where_possible(na, nb, d, value)
        assert ok.sum() > 0
        assert np.array_equal(ok, ok2)
        assert np.array_equal(lo[ok], lo2[ok]) and np.array_equal(hi[ok], hi2[ok])
