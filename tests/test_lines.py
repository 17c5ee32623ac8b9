"""Line drawings with known answers: spheres, cubes, occlusion, borders."""
from __future__ import annotations

import math

import numpy as np
import trimesh
from helpers import densify, make_scene, render, seg_dist, svg_paths


def test_sphere_silhouette_is_the_projected_circle(manager):
    # A unit sphere on the optical axis: its silhouette is a circle of radius F tan(asin(r/d)).
    sphere = trimesh.creation.icosphere(subdivisions=6, radius=1.0)
    d, fov, w, h = 4.0, 40.0, 640, 480
    scene = make_scene([("sphere", sphere)], (0, -d, 0), (0, 0, 0), fov=fov, size=(w, h))
    paths = svg_paths(render(scene, manager))
    assert paths and all(k == "silhouette" for k, _, _ in paths)
    pts = np.concatenate([densify(p) for _, p, _ in paths])
    F = (h / 2) / math.tan(math.radians(fov / 2))
    radius = F * math.tan(math.asin(1.0 / d))
    r = np.linalg.norm(pts - (w / 2, h / 2), axis=1)
    assert np.abs(r - radius).max() < 0.5
    # and the circle is complete: every direction around the centre has a drawn point
    ang = np.degrees(np.arctan2(pts[:, 1] - h / 2, pts[:, 0] - w / 2))
    assert len(np.unique(np.floor(ang))) == 360


def test_off_axis_sphere_silhouette_is_tangent(manager):
    # Off the optical axis the outline is an ellipse; every drawn point's ray must graze the
    # sphere: its distance to the centre is the radius (converted to pixels at that depth).
    sphere = trimesh.creation.icosphere(subdivisions=6, radius=0.8)
    sphere.apply_translation((1.2, 0.5, 0.4))
    scene = make_scene([("s", sphere)], (0.3, -5, 1.5), (0, 0, 0), fov=45, size=(800, 600))
    cam = scene.camera
    pts = np.concatenate([densify(p) for _, p, _ in svg_paths(render(scene, manager))])
    dirs = (cam.forward + np.outer((pts[:, 0] - 400) / cam.focal, cam.right)
            + np.outer((300 - pts[:, 1]) / cam.focal, cam.true_up))
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    c = np.array([1.2, 0.5, 0.4]) - cam.eye_array
    along = dirs @ c
    dist = np.linalg.norm(c - along[:, None] * dirs, axis=1)
    depth = along * (dirs @ cam.forward)
    err_px = np.abs(dist - 0.8) * cam.focal / depth
    assert err_px.max() < 0.5


def _cube_scene():
    box = trimesh.creation.box(extents=(1, 1, 1))
    return make_scene([("cube", box)], (2.6, -3.4, 2.2), (0, 0, 0), fov=35, size=(640, 480))


def test_cube_draws_exactly_its_visible_edges(manager):
    scene = _cube_scene()
    cam = scene.camera
    corners = np.array([[x, y, z] for x in (-.5, .5) for y in (-.5, .5) for z in (-.5, .5)])
    screen, _ = cam.project(corners)
    eye = cam.eye_array
    # The three faces seen from this eye are +x, -y, +z; an edge is visible when one of its
    # two faces is, so the 3 edges around the hidden corner (-x, +y, -z) are hidden.
    hidden_corner = np.array([-.5, .5, -.5])
    edges = [(i, j) for i in range(8) for j in range(i + 1, 8)
             if np.sum(corners[i] != corners[j]) == 1]
    visible = [e for e in edges if not any(np.allclose(corners[k], hidden_corner) for k in e)]
    hidden = [e for e in edges if e not in visible]
    assert len(visible) == 9 and len(hidden) == 3 and eye[0] > 0 > eye[1]
    paths = svg_paths(render(scene, manager))
    drawn = np.concatenate([densify(p) for _, p, _ in paths])
    # every drawn point lies on a visible edge
    d_vis = np.min([seg_dist(drawn, screen[i], screen[j]) for i, j in visible], axis=0)
    assert d_vis.max() < 0.5
    # every visible edge is drawn end to end, corners included
    for i, j in visible:
        probe = densify(np.stack([screen[i], screen[j]]), 1.0)
        # a closed path's closing segment (Z) is drawn too
        rings = [np.vstack([p, p[:1]]) if closed else p for _, p, closed in paths]
        dmin = np.min([seg_dist(probe, p[k], p[k + 1]) for p in rings
                       for k in range(len(p) - 1)], axis=0)
        assert dmin.max() < 0.5, (i, j)
    for i, j in hidden:  # hidden edges are absent: their middle is far from any line
        mid = densify(np.stack([screen[i], screen[j]]), 1.0)[3:-3]
        near_vis = np.min([seg_dist(mid, screen[a], screen[b]) for a, b in visible], axis=0)
        mid = mid[near_vis > 3]
        dmin = np.min([seg_dist(mid, p[k], p[k + 1]) for _, p, _ in paths
                       for k in range(len(p) - 1)], axis=0)
        assert dmin.min() > 2.0
    kinds = {k for k, _, _ in paths}
    assert kinds <= {"silhouette", "crease"} and "crease" in kinds


def test_hidden_object_is_not_drawn(manager):
    front = trimesh.creation.box(extents=(2, 0.2, 2))
    back = trimesh.creation.box(extents=(0.5, 0.5, 0.5))
    back.apply_translation((0, 2.0, 0))
    scene = make_scene([("wall", front), ("hidden", back)], (0, -6, 0.3), (0, 0, 0))
    only_wall = make_scene([("wall", front)], (0, -6, 0.3), (0, 0, 0))
    # the same drawing as the wall alone, every item the wall's (a scene of several
    # objects tags each item with its object: data-object="wall")
    with_hidden = render(scene, manager)
    assert svg_paths(with_hidden) and 'data-object="hidden"' not in with_hidden
    assert with_hidden.replace(' data-object="wall"', "") == render(only_wall, manager)


def test_partly_hidden_edge_stops_at_the_occluder(manager):
    # A tall thin post in front of a wide box hides the middle of its top edge; the two
    # visible pieces end within 0.25 px of the post's outline, which is its front vertical
    # edges (y = -1.65), whose projection does not depend on the height.
    wall = trimesh.creation.box(extents=(3, 0.5, 1))
    post = trimesh.creation.box(extents=(0.3, 0.3, 3))
    post.apply_translation((0, -1.5, 0))
    scene = make_scene([("wall", wall), ("post", post)], (0, -6, 0.0), (0, 0, 0))
    cam = scene.camera
    top = np.array([[-1.5, -0.25, 0.5], [1.5, -0.25, 0.5]])
    (a, b), _ = cam.project(top)
    sides, _ = cam.project(np.array([[-0.15, -1.65, 0.5], [0.15, -1.65, 0.5]]))
    pts = np.concatenate([p for _, p, _ in svg_paths(render(scene, manager))])
    on_top = pts[seg_dist(pts, a, b) < 0.05]
    inner = on_top[np.abs(on_top[:, 0] - cam.width / 2) < 40]
    assert len(inner) == 2
    xs = sorted(inner[:, 0])
    assert abs(xs[0] - sides[0, 0]) < 0.25 and abs(xs[1] - sides[1, 0]) < 0.25


def test_open_tube_rims_are_borders(manager):
    tube = trimesh.creation.cylinder(radius=0.5, height=1.5, sections=64)
    tube.update_faces(np.abs(tube.face_normals[:, 2]) < 0.99)
    tube.remove_unreferenced_vertices()
    scene = make_scene([("tube", tube)], (2.5, -3.0, 2.5), (0, 0, 0))
    paths = svg_paths(render(scene, manager))
    kinds = [k for k, _, _ in paths]
    assert "border" in kinds and "silhouette" in kinds
    # the top rim is fully visible and chains into one closed loop
    loops = [p for k, p, closed in paths if k == "border" and closed]
    assert len(loops) == 1 and len(loops[0]) == 64


def test_same_input_gives_identical_svg(manager):
    a = render(_cube_scene(), manager)
    b = render(_cube_scene(), manager)
    assert a == b


def test_svg_layers_and_tags(manager):
    text = render(_cube_scene(), manager)
    assert '<g ' in text and 'id="layer-ink"' in text
    assert 'inkscape:groupmode="layer"' in text and 'inkscape:label="ink"' in text
    assert text.count("<path") == text.count("data-kind=")
    assert "stroke-width=\"1\"" in text and "/tmp" not in text and "20" + "26" not in text
