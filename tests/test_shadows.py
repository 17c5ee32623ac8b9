"""Cast-shadow contours: a box's shadow on the ground is its light outline projected."""
from __future__ import annotations

import numpy as np
import trimesh
from conftest import make_scene

from stylekit.pipeline import FrameContext
from stylekit.style import default_style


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
