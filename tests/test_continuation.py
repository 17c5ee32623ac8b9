"""Where chains continue (chaining.continuation): free ends within ``snap`` px join, and a
junction of three pieces or more is passed straight through by its straightest pair."""
from __future__ import annotations

import numpy as np
import trimesh
from helpers import make_scene, render, svg_paths
from test_stages import _ctx, _segments

from stylekit.model.style import Choice


def _chain(manager, pieces, kinds=None, vertex=None, **params):
    scene = make_scene([("c", trimesh.creation.box())], (2.6, -3.4, 2.2), (0, 0, 0))
    ctx = _ctx(scene, manager)
    params.setdefault("split_angle", 0.0)
    return manager.pm.hook.stylekit_run_chaining(
        ctx=ctx, curves=_segments(pieces, kinds, vertex), choices=(Choice("chain", params),))


def test_a_gap_under_the_snap_tolerance_is_joined(manager):
    # a line cut by a hidden run of 0.6 px (visibility noise) is one stroke again
    cut = [((0, 0), (20, 0)), ((20.6, 0), (40, 0))]
    assert _chain(manager, cut).n_curves == 1
    assert _chain(manager, cut, snap=0.0).n_curves == 2  # 0: never
    assert _chain(manager, cut, snap=0.5).n_curves == 2  # the tolerance is px
    assert _chain(manager, [((0, 0), (20, 0)), ((21.8, 0), (40, 0))]).n_curves == 1
    # a real gap stays: 3 px
    assert _chain(manager, [((0, 0), (20, 0)), ((23, 0), (40, 0))]).n_curves == 2
    # and kinds are not mixed
    assert _chain(manager, cut, kinds=["silhouette", "crease"]).n_curves == 2


def test_two_pieces_from_one_vertex_are_not_snapped_into_a_loop(manager):
    """A visible piece and its neighbour leave one mesh vertex in a narrow V, their free
    ends 1.8 px apart: snapping them made a loop of two pieces, the first end moved onto
    the second, so one segment was drawn twice, there and back (the cow's shadow-edges and
    turntable frames).  The V stays a V: each segment drawn once."""
    v = [((20, 20), (21.3, 14.1)), ((20, 20), (19.5, 14.3))]
    for split in (0.0, 100.0):
        out = _chain(manager, v, vertex=(np.array([7, 7]), np.array([1, 2])), snap=2.0,
                     split_angle=split)
        assert not out.curve_attrs["closed"].any()
        s = out.attrs["screen"]
        segs = sorted(tuple(sorted((tuple(s[k]), tuple(s[k + 1]))))
                      for c in range(out.n_curves)
                      for k in range(out.offsets[c], out.offsets[c + 1] - 1))
        assert len(segs) == 2 and segs[0] != segs[1], segs
    # a near-parallel copy, both its ends within the snap of the piece's: snapped at both
    # ends it became the piece itself, drawn twice (pig: 2.5 px of silhouette)
    copy = [((20, 20), (20.1, 22.5)), ((20.2, 20.1), (20.0, 22.3))]
    out = _chain(manager, copy, snap=0.5)
    s = out.attrs["screen"]
    pts = {tuple(p) for p in s.tolist()}
    assert len(pts) == 3 and not out.curve_attrs["closed"].any(), s.tolist()


def test_a_junction_is_passed_straight_through(manager):
    # four pieces meeting at one mesh vertex (an X): two straight strokes, not four
    x = [((0, 0), (10, 0)), ((10, 0), (20, 1)), ((10, -10), (10, 0)), ((10, 0), (9, 10))]
    ends = (np.array([1, 7, 2, 7]), np.array([7, 3, 7, 4]))
    out = _chain(manager, x, vertex=ends)
    assert out.n_curves == 2 and sorted(out.sizes().tolist()) == [3, 3]
    for c in range(2):  # each runs on across the junction, not round a corner
        p = out.attrs["screen"][out.offsets[c]:out.offsets[c + 1]]
        assert np.dot(p[1] - p[0], p[2] - p[1]) > 0
    assert _chain(manager, x, vertex=ends, junction_angle=180.0).n_curves == 4  # 180: none
    # a T: the bar continues (180 degrees, before the stem's 90), the stem ends
    t = [((0, 0), (10, 0)), ((10, 0), (20, 0)), ((10, 0), (10, 10))]
    out = _chain(manager, t, vertex=(np.array([1, 7, 7]), np.array([7, 2, 3])))
    assert sorted(out.sizes().tolist()) == [2, 3]


def test_chained_outline_draws_a_sphere_in_one_stroke_and_a_cube_in_three(manager):
    """The default style with chain's own defaults (the outline chained) and no split at
    corners: a line style that wants the outline in one stroke (the default style keeps
    it unchained, see model/style.py)."""
    from dataclasses import replace

    from stylekit.model.style import Choice, default_style
    st = default_style()
    st = replace(st, pipeline=dict(st.pipeline, chaining=(
        Choice("chain", {"split_angle": 0.0, "duplicate": 0.5, "gap": 2.0}),)))
    sphere = make_scene([("s", trimesh.creation.icosphere(4))], (0, -5, 0), (0, 0, 0))
    paths = svg_paths(render(sphere, manager, st))
    assert len(paths) == 1 and paths[0][2]  # the outline, closed
    cube = make_scene([("c", trimesh.creation.box())], (2.6, -3.4, 2.2), (0, 0, 0))
    paths = svg_paths(render(cube, manager, st))
    # the outline, and the three inner edges meeting at the front corner: two of them
    # continue into one stroke there
    assert len(paths) == 3 and sum(closed for _, _, closed in paths) == 1
