"""Subdivision surfaces (``--subdivide``): Catmull–Clark on polygons, Loop on triangles.

The limit surface is computed here independently of stylekit's refinement where it can
be: the cube's face-centre limit point in closed form, and the limit positions of a fine
refinement by the Catmull–Clark limit stencil (which stylekit does not use).
"""
from __future__ import annotations

import numpy as np
import pytest
import shots
import trimesh
from helpers import DATA, run_cli
from scipy.spatial import ConvexHull

from stylekit.geometry.subdivision import catmull_clark, loop, polygons_of_fans, triangulate
from stylekit.io.meshes import load_mesh

#: the Catmull–Clark limit of a cube with corners at +-1: its face centres lie at 68/81
#: (the level-1 face point, a regular vertex, under the bicubic B-spline stencil)
CUBE_LIMIT = 68.0 / 81.0


def _cube(levels: int, **kw):
    p, q = shots.box_polys((2.0, 2.0, 2.0))
    return catmull_clark(p, [4] * 6, np.ravel(q), levels, **kw)


def _limit_points(points, quads) -> np.ndarray:
    """The Catmull–Clark limit position of every vertex of a closed all-quad mesh:
    (n^2 v + 4 sum(edge neighbours) + sum(diagonal neighbours)) / (n (n + 5))."""
    q = np.asarray(quads)
    nv = len(points)
    edges = np.unique(np.sort(np.concatenate([q[:, [0, 1]], q[:, [1, 2]], q[:, [2, 3]],
                                              q[:, [3, 0]]]), axis=1), axis=0)
    n = np.bincount(edges.ravel(), minlength=nv).astype(float)
    e_sum = np.zeros((nv, 3))
    np.add.at(e_sum, edges[:, 0], points[edges[:, 1]])
    np.add.at(e_sum, edges[:, 1], points[edges[:, 0]])
    d_sum = np.zeros((nv, 3))
    for k in range(4):
        np.add.at(d_sum, q[:, k], points[q[:, (k + 2) % 4]])
    return (n[:, None] ** 2 * points + 4 * e_sum + d_sum) / (n * (n + 5))[:, None]


def _hull_area(points2d) -> float:
    return float(ConvexHull(points2d).volume)


def test_cube_refined_four_levels_is_within_one_percent_of_its_limit():
    import stylekit
    from helpers import svg_paths
    from stylekit.model.camera import Camera
    from stylekit.model.scene import Mesh
    r4 = _cube(4)
    # the extent against the closed-form face-centre limit
    assert abs(r4.points.max() - CUBE_LIMIT) / CUBE_LIMIT < 0.01
    fine = _cube(6)
    limit = _limit_points(fine.points, fine.faces)
    assert abs(limit.max() - CUBE_LIMIT) < 1e-9  # the stencil agrees with the closed form
    cam = Camera((3.1, -4.2, 2.6), (0, 0, 0), (0, 0, 1), 35.0, 800, 600)
    tris, _ = triangulate(np.full(len(r4.faces), 4), r4.faces.ravel())
    res = stylekit.render(Mesh("cube", r4.points, tris), camera=cam)
    drawn = np.concatenate([p for kind, p, _ in svg_paths(res.svg)
                            if kind in ("silhouette", "outline")])
    limit_area = _hull_area(cam.project(limit)[0])
    drawn_area = _hull_area(drawn)
    print("silhouette area drawn", drawn_area, "limit", limit_area)
    assert abs(drawn_area - limit_area) / limit_area < 0.01, (drawn_area, limit_area)
    # a single level is far from it: the measure tells them apart
    r1 = _cube(1)
    assert abs(_hull_area(cam.project(r1.points)[0]) - limit_area) / limit_area > 0.05


def test_quads_stay_quads_and_faces_keep_their_parent():
    r = _cube(3)
    assert r.faces.shape == (6 * 4 ** 3, 4)
    assert np.bincount(r.face_parent).tolist() == [64] * 6
    # every child face lies on its parent's side of the cube
    p, q = shots.box_polys((2.0, 2.0, 2.0))
    normals = [np.cross(p[f[1]] - p[f[0]], p[f[2]] - p[f[0]]) for f in q]
    centres = r.points[r.faces].mean(axis=1)
    side = np.asarray(normals)[r.face_parent]
    assert np.all(np.einsum("ij,ij->i", centres, side) > 0)


def test_infinitely_sharp_creases_and_corners_keep_a_cube():
    p, q = shots.box_polys((2.0, 2.0, 2.0))
    edges = {tuple(sorted((f[k], f[(k + 1) % 4]))) for f in q for k in range(4)}
    r = _cube(3, creases=np.array(sorted(edges)))
    # all edges sharp: every vertex stays on the cube's surface, its corners in place
    assert np.allclose(np.abs(r.points).max(axis=1), 1.0)
    assert np.allclose(r.points[:8], p)
    # corners alone pin the cube's corners, the rest rounds
    rc = _cube(3, corners=np.arange(8))
    assert np.allclose(rc.points[:8], p) and np.abs(rc.points).max(axis=1).min() < 0.95


def test_loop_matches_trimesh_on_closed_meshes():
    for mesh in (trimesh.creation.icosahedron(), trimesh.creation.box(),
                 trimesh.creation.torus(1.0, 0.3, 16, 8)):
        ours = loop(mesh.vertices, mesh.faces, 2)
        v, f = trimesh.remesh.subdivide_loop(mesh.vertices, mesh.faces, iterations=2)
        a = np.unique(np.round(ours.points, 9), axis=0)
        b = np.unique(np.round(v, 9), axis=0)
        assert a.shape == b.shape and np.abs(a - b).max() < 1e-8
        assert len(ours.faces) == len(f)
        ref = trimesh.Trimesh(ours.points, ours.faces)
        assert ref.is_winding_consistent and abs(ref.volume - trimesh.Trimesh(v, f).volume) < 1e-9


def test_fans_go_back_to_their_polygons():
    p, polys = shots.prism_polys(7)
    counts = [len(x) for x in polys]
    tris, src = triangulate(counts, [i for x in polys for i in x])
    c2, idx, first = polygons_of_fans(tris, src)
    assert c2.tolist() == counts and idx.tolist() == [i for x in polys for i in x]
    assert np.array_equal(src[first], np.arange(len(polys)))


def test_obj_quads_refined_by_catmull_clark_with_masks_and_materials(tmp_path):
    plain = load_mesh(DATA / "quad_cage.obj").meshes
    refined = load_mesh(DATA / "quad_cage.obj", subdivide=2).meshes
    assert [m.name for m in refined] == [m.name for m in plain]
    # a box of 6 quads -> 6 * 16 quads -> 192 triangles; a hexagonal prism: 2 hexagons
    # (6 quads each at level 1) and 6 quads (4 each) -> 36 quads, then 36 * 4
    assert [len(m.faces) for m in refined] == [6 * 16 * 2, 36 * 4 * 2]
    for m in refined:
        tm = trimesh.Trimesh(m.vertices, m.faces, process=False)
        assert tm.is_watertight and tm.is_winding_consistent and tm.volume > 0
    # carried attributes: an OBJ with a mask group and vertex colours
    src = tmp_path / "masked.obj"
    p, q = shots.box_polys()
    src.write_text("\n".join([f"v {x:g} {y:g} {z:g} {1.0 if i == 0 else 0.0} 0 0"
                              for i, (x, y, z) in enumerate(p)]
                             + ["usemtl a"] + ["f " + " ".join(str(i + 1) for i in f)
                                               for f in q[:3]]
                             + ["g mask_top", "usemtl b"]
                             + ["f " + " ".join(str(i + 1) for i in f) for f in q[3:]]) + "\n")
    m, = load_mesh(src, subdivide=1).meshes
    assert m.materials == ("default", "a", "b")
    assert np.bincount(m.face_material).tolist() == [0, 24, 24]
    assert np.array_equal(m.face_mask, m.face_material == 2)
    assert m.vertex_mask[0] == 1.0 and 0 < m.vertex_mask.max() <= 1 and \
        np.count_nonzero(m.vertex_mask) == 1 + 3 + 3  # the vertex, its 3 edges, 3 faces


def test_refined_meshes_keep_back_references(manager):
    from test_backrefs import ALL_CONTOURS, _assert_true_everywhere, _scene
    from helpers import pipeline_style
    from stylekit.pipeline import render_frame
    scene = _scene(load_mesh(DATA / "quad_cage.obj", subdivide=2).meshes)
    style = pipeline_style(manager, contours=ALL_CONTOURS, visibility="voting")
    assert _assert_true_everywhere(render_frame(scene, style, manager), scene,
                                   "quad cage refined") > 500


def test_subdivide_flag_and_bad_levels(tmp_path):
    out = tmp_path / "o.svg"
    r = run_cli("render", DATA / "quad_cage.obj", "--subdivide", "2", "-o", out)
    assert r.returncode == 0, r.stderr
    assert out.exists()
    r = run_cli("render", DATA / "quad_cage.obj", "--subdivide", "-1", "-o", tmp_path / "b.svg")
    assert r.returncode != 0 and len(r.stderr.strip().splitlines()) == 1
    assert "subdivide" in r.stderr


@pytest.mark.parametrize("scheme,faces", [("catmullClark", 6 * 16 * 2), ("loop", 12 * 16),
                                          ("none", 12), ("bilinear", 12)])
def test_usd_prims_use_their_own_scheme(tmp_path, scheme, faces):
    pytest.importorskip("pxr", reason="usd-core (the usd extra) is not installed")
    from pxr import Usd, UsdGeom
    path = tmp_path / "s.usda"
    stage = Usd.Stage.CreateNew(str(path))
    p, q = shots.box_polys()
    if scheme == "loop":  # Loop is for triangles
        q = [t for f in q for t in ([f[0], f[1], f[2]], [f[0], f[2], f[3]])]
    m = UsdGeom.Mesh.Define(stage, "/M")
    m.CreatePointsAttr([tuple(map(float, x)) for x in p])
    m.CreateFaceVertexCountsAttr([len(f) for f in q])
    m.CreateFaceVertexIndicesAttr([i for f in q for i in f])
    m.CreateSubdivisionSchemeAttr(scheme)
    stage.GetRootLayer().Save()
    mesh, = load_mesh(path, subdivide=2).meshes
    assert len(mesh.faces) == faces


def test_usd_crease_tags_keep_edges_sharp(tmp_path):
    pytest.importorskip("pxr", reason="usd-core (the usd extra) is not installed")
    from pxr import Usd, UsdGeom
    path = tmp_path / "c.usda"
    stage = Usd.Stage.CreateNew(str(path))
    p, q = shots.box_polys((2.0, 2.0, 2.0))
    m = UsdGeom.Mesh.Define(stage, "/M")
    m.CreatePointsAttr([tuple(map(float, x)) for x in p])
    m.CreateFaceVertexCountsAttr([4] * 6)
    m.CreateFaceVertexIndicesAttr([i for f in q for i in f])
    top = q[5]  # the z = +1 face: its four edges as one closed crease, infinitely sharp
    m.CreateCreaseIndicesAttr(list(top) + [top[0]])
    m.CreateCreaseLengthsAttr([5])
    m.CreateCreaseSharpnessesAttr([10.0])
    stage.GetRootLayer().Save()
    mesh, = load_mesh(path, subdivide=3).meshes
    # the crease rule uses crease neighbours only, so the loop stays in z = 1, and the
    # face inside it stays flat: its 9 x 9 points at level 3 (the smooth cube's top
    # reaches 0.84 at most)
    flat = np.isclose(mesh.vertices[:, 2], 1.0)
    assert np.count_nonzero(flat) == (2 ** 3 + 1) ** 2

    # and the edges along it stay sharp: faces on either side meet at a wide angle
    tm = trimesh.Trimesh(mesh.vertices, mesh.faces, process=False)
    e = tm.face_adjacency_edges
    angle = np.degrees(tm.face_adjacency_angles)
    along = flat[e[:, 0]] & flat[e[:, 1]] & (angle > 1e-6)  # the loop (4 x 8 edges) and
    # the outer triangles' diagonals with both ends on it: the loop's edges stay sharp
    assert np.count_nonzero(angle[along] > 30) >= 32
