"""Hidden lines: quantitative invisibility per piece, drawn in their own dashed layer."""
from __future__ import annotations

import numpy as np
import trimesh
from helpers import make_scene, svg_paths

from stylekit.dsl.load import load_style_text
from stylekit.pipeline import render_frame

HIDDEN = '''
style "hidden-lines"
pipeline { visibility: ray(hidden = on) }
layer visible { select qi == 0 stroke width 1.5px }
layer hidden { select qi > 0 stroke color #888 width 1px dash 4px }
'''


def test_cube_hidden_edges_have_qi_1_and_are_dashed(manager):
    scene = make_scene([("c", trimesh.creation.box())], (2.6, -3.4, 2.2), (0, 0, 0))
    res = render_frame(scene, load_style_text(HIDDEN, manager.registry, "h.style"), manager)
    qi = res.curves.attrs["qi"]
    lengths = res.curves.screen_lengths()
    per_curve = qi[res.curves.offsets[:-1]]
    assert set(per_curve.tolist()) == {0, 1}
    # 9 visible edges and 3 hidden ones, drawn in full
    paths = svg_paths(res.text)
    assert 'stroke-dasharray="4 4"' in res.text
    assert res.text.count('id="layer-hidden"') == 1
    hidden_len = lengths[per_curve == 1].sum()
    visible_len = lengths[per_curve == 0].sum()
    assert hidden_len > 0.25 * visible_len and len(paths) >= 4


def test_qi_counts_every_surface_in_front(manager):
    # a small box behind a wall: the wall's two faces are in front of every edge of the
    # box, and the box's own front faces in front of its back edges
    back = trimesh.creation.box(extents=(0.4, 0.4, 0.4))
    back.apply_translation((0, 3, 0))
    wall = trimesh.creation.box(extents=(3, 0.1, 3))
    scene = make_scene([("wall", wall), ("back", back)], (0, -6, 0.5), (0, 0, 0))
    res = render_frame(scene, load_style_text(HIDDEN, manager.registry, "h.style"), manager)
    c = res.curves
    mesh = c.curve_attrs["mesh"]
    qi = c.attrs["qi"][c.offsets[:-1]]
    assert set(qi[mesh == 1].tolist()) == {2, 3}
    assert np.all(qi[mesh == 0] <= 1)


def test_default_ray_still_keeps_only_visible_pieces(manager):
    scene = make_scene([("c", trimesh.creation.box())], (2.6, -3.4, 2.2), (0, 0, 0))
    from stylekit.model.style import default_style
    from stylekit.dsl.check import check_style
    res = render_frame(scene, check_style(default_style(), manager.registry), manager)
    assert np.all(res.curves.attrs["qi"] == 0)
