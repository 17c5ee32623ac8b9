"""Line masks: painted regions (OBJ mask groups, vertex-colour red) disable curves."""
from __future__ import annotations

import numpy as np
import trimesh

from stylekit.model.camera import Camera
from stylekit.dsl.load import load_style_text
from stylekit.io.meshes import load_mesh
from stylekit.pipeline import render_frame
from stylekit.model.scene import Scene

MASKED = 'layer ink { select mask < 0.5 stroke width 1.5px }'
ALL = 'layer ink { stroke width 1.5px }'
CAM = Camera((2.6, -3.4, 2.2), (0, 0, 0), (0, 0, 1), 35, 640, 480)


def _cube_obj(tmp_path, top_group: bool, colour: bool):
    box = trimesh.creation.box()
    v, f = np.asarray(box.vertices), np.asarray(box.faces)
    top = np.all(v[f][:, :, 2] > 0.49, axis=1)
    lines = []
    for x in v:
        red = " 1 0 0" if colour and x[2] > 0.49 else (" 0 0 0" if colour else "")
        lines.append(f"v {x[0]} {x[1]} {x[2]}{red}")
    lines.append("g body")
    lines += [f"f {a + 1} {b + 1} {c + 1}" for (a, b, c), t in zip(f, top) if not t]
    lines.append("g mask_top" if top_group else "g lid")
    lines += [f"f {a + 1} {b + 1} {c + 1}" for (a, b, c), t in zip(f, top) if t]
    p = tmp_path / "cube.obj"
    p.write_text("\n".join(lines) + "\n")
    return Scene(load_mesh(p).meshes, CAM)


def _top_edges_drawn(manager, scene, text):
    res = render_frame(scene, load_style_text(text, manager.registry, "m.style"), manager)
    pts = []
    for path in res.drawing.layers[0].items:
        pts.append(path.points)
    pts = np.concatenate(pts) if pts else np.zeros((0, 2))
    top, _ = CAM.project(np.array([[x, y, 0.5] for x in (-.5, .5) for y in (-.5, .5)]))
    near_top = [np.min(np.linalg.norm(pts - t, axis=1)) < 0.5 for t in top]
    return sum(near_top), len(res.drawing.layers[0].items)


def test_mask_group_removes_the_curves_of_its_faces(manager, tmp_path):
    scene = _cube_obj(tmp_path, top_group=True, colour=False)
    assert scene.meshes[0].face_mask is not None and scene.meshes[0].face_mask.sum() == 2
    full = _top_edges_drawn(manager, scene, ALL)
    masked = _top_edges_drawn(manager, scene, MASKED)
    assert full[0] == 4 and masked[0] < full[0]


def test_vertex_colour_red_paints_a_mask(manager, tmp_path):
    scene = _cube_obj(tmp_path, top_group=False, colour=True)
    assert scene.meshes[0].vertex_mask is not None
    assert np.allclose(np.sort(np.unique(scene.meshes[0].vertex_mask)), [0, 1])
    full = _top_edges_drawn(manager, scene, ALL)
    masked = _top_edges_drawn(manager, scene, MASKED)
    assert full[0] == 4 and masked[0] < full[0]


def test_no_mask_means_zero(manager, tmp_path):
    scene = _cube_obj(tmp_path, top_group=False, colour=False)
    assert _top_edges_drawn(manager, scene, ALL) == _top_edges_drawn(manager, scene, MASKED)
