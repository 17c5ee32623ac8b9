"""Surface-intersection contours: analytic circle of two spheres, self-intersections."""
from __future__ import annotations

import numpy as np
import trimesh
from helpers import densify, make_scene, pipeline_style, seg_dist

from stylekit.pipeline import FrameContext, render_frame


def _two_spheres():
    a = trimesh.creation.icosphere(subdivisions=6)
    b = trimesh.creation.icosphere(subdivisions=6)
    a.apply_translation((-0.5, 0, 0))
    b.apply_translation((0.5, 0, 0))
    return make_scene([("a", a), ("b", b)], (2.0, -4.0, 1.5), (0, 0, 0), fov=40)


def test_two_spheres_meet_on_the_analytic_circle(manager):
    scene = _two_spheres()
    res = render_frame(scene, pipeline_style(manager, contours="intersection"), manager)
    c = res.curves
    assert c.n_curves >= 1 and set(c.kinds()) == {"intersection"}
    # every point knows both faces, one on each sphere
    fm = scene.face_mesh
    assert np.all(fm[c.attrs["face"]] != fm[c.attrs["face2"]])
    # the drawn points lie on the projected circle x = 0, y^2 + z^2 = 0.75 (within 0.5 px)
    ang = np.linspace(0, 2 * np.pi, 4001)
    circle = np.stack([np.zeros_like(ang), np.sqrt(0.75) * np.cos(ang),
                       np.sqrt(0.75) * np.sin(ang)], axis=1)
    ring, _ = scene.camera.project(circle)
    pts = np.concatenate([densify(c.attrs["screen"][a:b]) for a, b in
                          zip(c.offsets[:-1], c.offsets[1:])])
    d = np.min([seg_dist(pts, ring[i], ring[i + 1]) for i in range(len(ring) - 1)], axis=0)
    assert d.max() < 0.5
    # the front half of the circle is visible: at least 40 % of its projected length drawn
    drawn = c.screen_lengths().sum()
    full = np.linalg.norm(np.diff(ring, axis=0), axis=1).sum()
    assert 0.4 * full < drawn < 0.6 * full


def test_self_intersection_within_one_mesh(manager):
    # one mesh made of two crossing boxes: its self-intersection is found
    a = trimesh.creation.box(extents=(2, 0.5, 0.5))
    b = trimesh.creation.box(extents=(0.5, 0.5, 2))
    b.apply_translation((0.3, 0.1, 0.2))
    one = trimesh.util.concatenate([a, b])
    scene = make_scene([("cross", one)], (3, -4, 2.5), (0, 0, 0))
    res = render_frame(scene, pipeline_style(manager, contours="intersection"), manager)
    assert res.curves.n_curves >= 1 and set(res.curves.kinds()) == {"intersection"}
    assert np.all(scene.face_mesh[res.curves.attrs["face"]] == 0)


def test_no_intersections_on_a_clean_mesh(manager):
    scene = make_scene([("s", trimesh.creation.icosphere(subdivisions=3))], (0, -4, 0),
                       (0, 0, 0))
    ctx = FrameContext(scene, pipeline_style(manager, contours="intersection"), manager.registry)
    c = manager.registry.get("contours", "intersection").fn(ctx, None)
    assert c.n_curves == 0


def test_material_boundaries(manager, tmp_path):
    from stylekit.io.meshes import load_mesh
    p = tmp_path / "m.obj"
    # a 2x1 grid of quads: left one red, right one blue; the middle edge is the boundary
    p.write_text("v 0 0 0\nv 1 0 0\nv 2 0 0\nv 0 1 0\nv 1 1 0\nv 2 1 0\n"
                 "usemtl red\nf 1 2 5 4\nusemtl blue\nf 2 3 6 5\n")
    from stylekit.model.camera import Camera
    from stylekit.model.scene import Scene
    scene = Scene(load_mesh(p).meshes, Camera((1, 0.5, 3), (1, 0.5, 0), (0, 1, 0), 40, 400, 300))
    ctx = FrameContext(scene, pipeline_style(manager, contours="material"), manager.registry)
    c = manager.registry.get("contours", "material").fn(ctx, None)
    assert c.n_curves == 1
    assert sorted(map(tuple, c.points.round(6).tolist())) == [(1, 0, 0), (1, 1, 0)]
