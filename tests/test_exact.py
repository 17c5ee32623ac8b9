"""Exact visibility: one test per piece after mutual splitting; pieces meet exactly."""
from __future__ import annotations

import numpy as np
import trimesh
from helpers import densify, make_scene, pipeline_style, seg_dist

from stylekit.pipeline import render_frame


def _segments(curves):
    s = curves.attrs["screen"]
    cid = curves.curve_of_point()
    a = np.flatnonzero(cid[1:] == cid[:-1])
    return s[a], s[a + 1]


def _off_by(curves, other):
    """(n,) distance (px) from points every 0.5 px along each curve of ``curves`` to the
    nearest segment of ``other``'s polylines."""
    s = curves.attrs["screen"]
    p = np.concatenate([densify(s[i:j], 0.5) for i, j in zip(curves.offsets[:-1],
                                                             curves.offsets[1:])])
    a, b = _segments(other)
    return np.min([seg_dist(p, x, y) for x, y in zip(a, b)], axis=0)


def test_hook_visibility_exact_matches_ray_on_a_cube(manager):
    scene = make_scene([("c", trimesh.creation.box())], (2.6, -3.4, 2.2), (0, 0, 0))
    r = render_frame(scene, pipeline_style(manager, visibility="ray"), manager).curves
    e = render_frame(scene, pipeline_style(manager, visibility="exact"), manager).curves
    assert r.screen_lengths().sum() > 500  # the cube's outline and visible edges, drawn
    assert np.isclose(r.screen_lengths().sum(), e.screen_lengths().sum(), rtol=1e-6)
    # the same lines, not just as long: every point of each lies on the other's polylines
    assert _off_by(r, e).max() < 1e-6 and _off_by(e, r).max() < 1e-6


def test_a_partly_hidden_edge_ends_exactly_on_the_occluders_outline(manager):
    wall = trimesh.creation.box(extents=(3, 0.5, 1))
    post = trimesh.creation.box(extents=(0.3, 0.3, 3))
    post.apply_translation((0, -1.5, 0))
    scene = make_scene([("wall", wall), ("post", post)], (0.4, -6, 0.3), (0, 0, 0))
    res = render_frame(scene, pipeline_style(manager, visibility="exact"), manager)
    c = res.curves
    cam = scene.camera
    (a, b), _ = cam.project(np.array([[-1.5, -0.25, 0.5], [1.5, -0.25, 0.5]]))
    ends = np.r_[c.offsets[:-1], c.offsets[1:] - 1]
    s = c.attrs["screen"][ends]  # stroke ends: where visibility changed
    on_top = s[seg_dist(s, a, b) < 1e-6]
    inner = on_top[np.abs(on_top[:, 0] - cam.width / 2) < 60]
    # the post's outline segments, as drawn
    post_faces = scene.face_mesh[c.attrs["face"]] == 1
    p0, p1 = _segments(c.select_curves(post_faces[c.offsets[:-1]]))
    d = np.min([seg_dist(inner, x, y) for x, y in zip(p0, p1)], axis=0)
    assert len(inner) == 2 and d.max() < 1e-6
