"""Cast-shadow contours: a box's shadow on the ground is its light outline projected."""
from __future__ import annotations

import numpy as np
import trimesh
from helpers import make_scene

from stylekit.geometry.topology import face_normals
from stylekit.pipeline import FrameContext
from stylekit.model.style import default_style


def test_box_shadow_on_the_ground(manager):
    box = trimesh.creation.box(extents=(1, 1, 1))
    box.apply_translation((0, 0, 0.5))
    s = 6.0
    ground = trimesh.Trimesh([[-s, -s, 0], [s, -s, 0], [s, s, 0], [-s, s, 0]],
                             [[0, 1, 2], [0, 2, 3]])
    light = np.array([0.5, 0.3, 1.0])
    scene = make_scene([("ground", ground), ("box", box)], (4, -6, 5), (0, 0, 0.5),
                       lights=[tuple(light)])
    ctx = FrameContext(scene, default_style(), manager.registry)
    algo = manager.registry.get("contours", "cast_shadow")
    c = algo.fn(ctx, None, **algo.resolve({}, "t"))
    assert c.n_curves > 50 and set(c.kinds()) == {"cast-shadow"}
    q = c.points
    assert np.abs(q[:, 2]).max() < 1e-6  # on the ground
    assert np.all(scene.face_mesh[c.attrs["face"]] == 0)
    # walking back towards the light from each point reaches the box's outline as the
    # light sees it: the top edges (z = 1) or the vertical edges (|x| = |y| = 0.5)
    L = light / np.linalg.norm(light)
    top = q + (1.0 / L[2]) * L
    on_top_edge = (np.abs(np.abs(top[:, :2]) - 0.5).min(axis=1) < 1e-6) & \
        (np.abs(top[:, :2]).max(axis=1) <= 0.5 + 1e-6)
    # vertical edges: the ray passes through (±0.5, ±0.5) at some height in [0, 1]
    hits_vertical = np.zeros(len(q), bool)
    for cx in (-0.5, 0.5):
        for cy in (-0.5, 0.5):
            tx = (cx - q[:, 0]) / L[0]
            y = q[:, 1] + tx * L[1]
            z = tx * L[2]
            hits_vertical |= (np.abs(y - cy) < 1e-6) & (z >= -1e-9) & (z <= 1 + 1e-9)
    assert np.all(on_top_edge | hits_vertical)


def test_the_rim_of_an_open_bowl_casts_its_shadow_inside(manager):
    # the lower half of a unit sphere, open at z = 0, lit from 30 degrees off the axis:
    # its border (the rim) throws the shadow onto the inner wall; nothing else does
    sphere = trimesh.creation.icosphere(subdivisions=4, radius=1.0)
    bowl = trimesh.intersections.slice_mesh_plane(sphere, (0, 0, -1), (0, 0, 0))
    light = np.array([np.sin(np.pi / 6), 0.0, np.cos(np.pi / 6)])
    scene = make_scene([("bowl", bowl)], (0, -1, 5), (0, 0, -0.5), lights=[tuple(light)])
    ctx = FrameContext(scene, default_style(), manager.registry)
    algo = manager.registry.get("contours", "cast_shadow")
    c = algo.fn(ctx, None, **algo.resolve({}, "t"))
    assert c.n_curves > 20 and set(c.kinds()) == {"cast-shadow"}
    q = c.points
    assert q[:, 2].max() < 1e-9  # on the bowl, below the rim
    # walking back towards the light from each point reaches the rim, the bowl's border:
    # seen along the light (projected on a plane across it), each point is on the rim
    u = np.cross(light, (0.0, 1.0, 0.0))
    u /= np.linalg.norm(u)
    w = np.cross(light, u)
    border = bowl.edges_sorted[trimesh.grouping.group_rows(bowl.edges_sorted, require_count=1)]
    A, B, P = (x @ np.stack([u, w], 1) for x in (bowl.vertices[border[:, 0]],
                                                  bowl.vertices[border[:, 1]], q))
    AB = B - A
    t = np.clip(np.einsum("pej,ej->pe", P[:, None] - A, AB) / (AB * AB).sum(1), 0, 1)
    gap = np.linalg.norm(P[:, None] - (A + t[..., None] * AB), axis=2).min(axis=1)
    assert gap.max() < 1e-6
    # on the sphere the rim point at angle a lands at (cos a / 2, sin a, -cos a sqrt(3)/2):
    # the shadow line runs on the lit side's wall (x >= 0), from -90 to +90 degrees
    assert q[:, 0].min() > -0.01
    ang = np.degrees(np.arctan2(q[:, 1], q[:, 0]))
    assert ang.min() < -80 and ang.max() > 80


def test_a_shadow_inside_an_open_tube_is_not_drawn_on_its_outside(manager):
    # lit from behind and above, the rim throws its shadow onto the inside of the front
    # wall; the eye sees that wall's outside, which the light does not reach (in shade
    # anyway): no cast-shadow contour there, only where the eye sees the lit side
    cyl = trimesh.creation.cylinder(radius=0.5, height=2.0, sections=64)
    walls = np.abs(cyl.face_normals[:, 2]) < 0.5
    tube = trimesh.Trimesh(cyl.vertices, cyl.faces[walls])
    tube.apply_translation((0, 0, 1))
    light = np.array([-0.4, 1.0, 1.2])
    scene = make_scene([("tube", tube)], (1.5, -5, 4), (0, 0, 1), lights=[tuple(light)])
    ctx = FrameContext(scene, default_style(), manager.registry)
    algo = manager.registry.get("contours", "cast_shadow")
    c = algo.fn(ctx, None, **algo.resolve({}, "t"))
    n = face_normals(scene)[c.attrs["face"]]
    lit_side = n @ (light / np.linalg.norm(light)) > 0
    seen_side = scene.camera.facing(c.points, n) > 0
    assert c.n_curves > 10
    assert np.all(lit_side == seen_side)
    # the shadow is there, on the inside of the back wall seen through the opening
    assert np.any(~seen_side)
