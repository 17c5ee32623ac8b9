"""Clean-up steps, each on a constructed case, and the whole stage on a real model."""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import trimesh
from helpers import DATA, make_scene

from stylekit.model.curves import KINDS, Curves, kind_bit
from stylekit.io.meshes import load_mesh
from stylekit.pipeline import FrameContext
from stylekit.plugins.cleanup.pixar import (delete_small_loops, drop_short_edges, merge_near,
                                      remove_switchbacks)
from stylekit.model.scene import Scene
from stylekit.model.style import Choice, default_style
from stylekit.dsl.check import check_style

SCENE = make_scene([("b", trimesh.creation.box())], (0, 0, 10), (0, 0, 0), up=(0, 1, 0),
                   fov=40, size=(640, 480))
CAM = SCENE.camera


def polylines(lines, closed=None):
    """Curves from screen-space polylines at depth 10 (world points unprojected)."""
    pts, offs = [], [0]
    for line in lines:
        s = np.asarray(line, float)
        z = np.full(len(s), 10.0)
        x = (s[:, 0] - CAM.width / 2) / CAM.focal * z
        y = (CAM.height / 2 - s[:, 1]) / CAM.focal * z
        pts.append(CAM.eye_array + np.outer(x, CAM.right) + np.outer(y, CAM.true_up) +
                   np.outer(z, CAM.forward))
        offs.append(offs[-1] + len(s))
    p = np.concatenate(pts)
    n = len(lines)
    c = Curves(p, np.array(offs), {"vertex": np.full(len(p), -1)},
               {"kind": np.zeros(n, np.int8), "nature": np.full(n, kind_bit(KINDS[0]), np.int32),
                "closed": np.array(closed or [False] * n)})
    c.attrs["screen"], c.attrs["depth"] = CAM.project(p)
    return c


def test_merge_near_curves():
    c = polylines([[(100, 100), (200, 100)], [(120, 100.1), (180, 100.1), (180, 150)]])
    out = merge_near(c, 0.15, 0.15, CAM)
    s = out.attrs["screen"]
    assert np.allclose(s[2], (150, 100), atol=1e-6) and np.allclose(s[3], (150, 100), atol=1e-6)
    assert np.allclose(s[4], (180, 150), atol=1e-6)  # far from the other curve: unmoved
    far = polylines([[(100, 100), (200, 100)], [(120, 101), (180, 101)]])
    assert np.allclose(merge_near(far, 0.15, 0.15, CAM).attrs["screen"], far.attrs["screen"])


def test_switchbacks_are_removed():
    # apex in the middle: 10 degrees between the segments
    mid = polylines([[(0, -50), (0, 0), (100, 0), (0, 17.6), (0, 60)]])
    out = remove_switchbacks(mid, 30.0)
    s = out.attrs["screen"].round(6)
    assert out.n_points == 4 and not np.any(np.all(s == (100, 0), axis=1))
    # a sharp turn whose first segment is the curve's end: that end segment goes
    end = polylines([[(10, 1.7), (0, 0), (100, 0), (200, 0)]])
    out = remove_switchbacks(end, 30.0)
    assert np.allclose(out.attrs["screen"][0], (0, 0), atol=1e-6) and out.n_points == 3


def test_small_loops_are_deleted_except_near_straight_ones():
    small = [(10, 10), (40, 10), (40, 40), (10, 40)]            # 900 px^2 < 0.4 % of 640x480
    big = [(100, 100), (200, 100), (200, 200), (100, 200)]
    thin = [(300, 300), (500, 300), (500, 302), (300, 302)]     # 400 px^2 but 200 px long
    out = delete_small_loops(polylines([small, big, thin], [True, True, True]), 0.004, 640, 480)
    assert out.n_curves == 2
    assert np.allclose(out.attrs["screen"][0], (100, 100), atol=1e-6)


def test_no_edge_shorter_than_2px_remains():
    line = [(x, 0.0) for x in np.arange(0, 10.01, 0.5)]
    tiny = [(50, 50), (50.5, 50.5)]
    out = drop_short_edges(polylines([line, tiny]), 2.0)
    assert out.n_curves == 1
    s = out.attrs["screen"]
    assert np.linalg.norm(np.diff(s, axis=0), axis=1).min() >= 2.0 - 1e-9
    assert np.allclose(s[0], (0, 0), atol=1e-6) and np.allclose(s[-1], (10, 0), atol=1e-6)


def test_hook_cleanup_pixar_on_a_real_model(manager):
    scene = Scene(load_mesh(DATA / "elephant.off").meshes, None)
    from stylekit.model.camera import Camera
    scene.camera = Camera((0.979634, 1.22454, -1.95927), (0, 0, 0), (1, 0, 0), 35, 1024, 768)
    st = default_style()
    st = check_style(replace(st, pipeline=dict(st.pipeline, cleanup=(Choice("pixar"),))),
                     manager.registry)
    ctx = FrameContext(scene, st, manager.registry)
    h = manager.pm.hook
    c = h.stylekit_run_contours(ctx=ctx, choices=st.choices("contours"))
    v = h.stylekit_run_visibility(ctx=ctx, curves=c, choices=st.choices("visibility"))
    out = h.stylekit_run_cleanup(ctx=ctx, curves=v, choices=st.choices("cleanup"))
    s = out.attrs["screen"]
    cid = out.curve_of_point()
    inside = cid[1:] == cid[:-1]
    assert np.linalg.norm(np.diff(s, axis=0), axis=1)[inside].min() >= 2.0 - 1e-9
    assert out.screen_lengths().min() >= 2.0
    closed = out.curve_attrs["closed"]
    assert not closed.any() or delete_small_loops(out, 0.004, 1024, 768).n_curves == out.n_curves


def test_no_line_is_drawn_there_and_back_on_the_cow():
    """A 4 px loop of two crease pieces between the same two points: clean-up's resampling
    and short-edge dropping brought each to one segment and the re-chaining joined them
    into one stroke that went there and back, drawn as two reversed copies of a 2.4 px
    segment once split at its 0-degree turn.  Every stroke segment is drawn once."""
    import stylekit
    from helpers import svg_paths
    svg = stylekit.render(DATA / "cow.obj", style="inside-outside", size=(320, 240)).svg
    seen = set()
    for kind, pts, _ in svg_paths(svg):
        if kind.startswith("ribbon"):
            continue
        for p, q in zip(np.round(pts[:-1], 2).tolist(), np.round(pts[1:], 2).tolist()):
            key = tuple(sorted((tuple(p), tuple(q))))
            assert key not in seen, (kind, key)
            seen.add(key)
