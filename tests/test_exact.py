"""Exact visibility: one test per piece after mutual splitting; pieces meet exactly."""
from __future__ import annotations

import numpy as np
import trimesh
from helpers import densify, make_scene, pipeline_style, seg_dist

from stylekit.pipeline import render_frame


def _segments(curves, on=None):
    """Both ends (screen px) of every segment of ``curves`` (of those with both points
    ``on``, when given), a closed curve's closing segment too."""
    s = curves.attrs["screen"]
    cid = curves.curve_of_point()
    a = np.flatnonzero(cid[1:] == cid[:-1])
    b = a + 1
    loops = np.flatnonzero(curves.curve_attrs["closed"])
    a, b = np.r_[a, curves.offsets[loops + 1] - 1], np.r_[b, curves.offsets[loops]]
    if on is not None:
        a, b = a[on[a] & on[b]], b[on[a] & on[b]]
    return s[a], s[b]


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
    # where the drawn lines leave the top edge (visibility changed there; on the outline
    # chain the line turns onto the post's side at that point)
    a0, a1 = _segments(c)
    along = (seg_dist(a0, a, b) < 1e-6) & (seg_dist(a1, a, b) < 1e-6)
    ends = np.r_[a0[along], a1[along]]
    ends = ends[np.unique(np.round(ends, 6), axis=0, return_index=True)[1]]
    inner = ends[np.abs(ends[:, 0] - cam.width / 2) < 60]
    # the post's outline segments, as drawn
    on_post = scene.face_mesh[c.attrs["face"]] == 1
    a, b = _segments(c, on_post)
    d = np.min([seg_dist(inner, x, y) for x, y in zip(a, b)], axis=0)
    assert len(inner) == 2 and d.max() < 1e-6
