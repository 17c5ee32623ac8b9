"""Short sequences made longer: ``inbetween`` frames on a spline through the keys, and
``loop`` (the last key runs on into the first, velocities wrap)."""
from __future__ import annotations

import numpy as np
import pytest
import trimesh

from stylekit.animation import animate
from stylekit.animation.retime import retime
from stylekit.animation.sequence import MeshSequence
from stylekit.errors import UsageError
from stylekit.model.camera import Camera
from stylekit.model.scene import Mesh

SIZE = (96, 96)


def _circle_keys(n=12, radius=2.0):
    """A small sphere at ``n`` points of a circle (one topology): a cycle."""
    ball = trimesh.creation.icosphere(subdivisions=1, radius=0.5)
    out = []
    for k in range(n):
        a = 2 * np.pi * k / n
        out.append(Mesh("ball", np.asarray(ball.vertices) + [radius * np.cos(a),
                                                              radius * np.sin(a), 0.0],
                        np.asarray(ball.faces)))
    return out


def _seq(keys):
    return MeshSequence([keys[0]], [k.vertices for k in keys], [f"k{i}" for i in range(len(keys))])


def test_inbetweens_pass_through_every_key_and_move_smoothly():
    keys = _circle_keys()
    out = retime(_seq(keys), inbetween=3)
    assert len(out.positions) == 4 * 11 + 1
    for k in range(12):  # every key is a frame, unchanged
        assert np.array_equal(out.positions[4 * k], keys[k].vertices)
    centres = np.array([p.mean(axis=0) for p in out.positions])
    step = np.linalg.norm(np.diff(centres, axis=0), axis=1)
    # on a spline the centre moves by similar steps, none of them jumps; a key is no
    # corner: round the circle (30 degrees a key, 7.5 degrees a frame) the direction
    # turns by under 12 degrees from one frame to the next (a polygon through the keys
    # turns by 30 at each key and 0 between)
    inner = step[4:-4]  # the end spans ease in and out (their outer keys are clamped)
    assert inner.max() < 1.1 * inner.min() and step.min() > 0.5 * inner.mean()
    d = np.diff(centres, axis=0)
    cos = np.einsum("ij,ij->i", d[1:], d[:-1]) / (step[1:] * step[:-1])
    assert cos.min() > np.cos(np.radians(12))


def test_a_loop_closes_the_cycle_and_wraps_the_spline():
    keys = _circle_keys()
    out = retime(_seq(keys), inbetween=3, loop=True)
    assert len(out.positions) == 12 * 4  # the last key runs on into the first
    centres = np.array([p.mean(axis=0) for p in out.positions])
    # round the circle: every frame 2 pi / 48 on from the last, the seam included
    ang = np.unwrap(np.arctan2(centres[:, 1], centres[:, 0]))
    steps = np.diff(np.r_[ang, ang[0] + 2 * np.pi])
    assert np.allclose(steps, 2 * np.pi / 48, rtol=0.05)


def test_a_looped_animation_has_velocity_at_the_seam(tmp_path):
    keys = _circle_keys()
    cam = Camera((0, 0, 9.0), (0, 0, 0), (0, 1, 0), 40.0, *SIZE)
    speeds = {}
    for loop in (False, True):
        records = []
        animate([[k] for k in keys], tmp_path / f"l{loop}", camera=cam, loop=loop,
                inbetween=1, on_frame=lambda i, s, r, rec=records: rec.append(r))
        speeds[loop] = [float(np.median(r.curves.attrs["speed"])) for r in records]
    assert len(speeds[False]) == 23 and len(speeds[True]) == 24
    # round a loop every frame moves alike, the seam too (the first frame's velocity
    # comes from the last and the second)
    s = np.array(speeds[True])
    assert s.min() > 0.95 * s.max()


def test_bad_inbetween_and_a_single_frame_are_usage_errors(tmp_path):
    keys = _circle_keys(2)
    with pytest.raises(UsageError):
        retime(_seq(keys), inbetween=-1)
    with pytest.raises(UsageError):
        retime(_seq(keys), inbetween=100)
    with pytest.raises(UsageError):
        animate(keys[0], tmp_path / "one", loop=True, frames=4)
