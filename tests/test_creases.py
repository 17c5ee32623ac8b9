"""Crease significance (issue 21): the built-in crease draws real creases, not scan noise.

``crease`` joins its sharp edges into chains and keeps a chain when it is at least
``min_length`` (a fraction of the bounding-box diagonal) long or, if shorter, when its mean
dihedral angle is below ``sharp`` degrees; ``min_length = 0`` is the old rule (every edge
below ``angle``).
"""
from __future__ import annotations

import numpy as np
import pytest
import trimesh
from helpers import CUBE_EYE, make_scene, render, svg_paths

from stylekit.geometry.topology import edge_chains
from stylekit.testing import run_algorithm


def creases(manager, scene, **params) -> int:
    """The number of crease edges (two-point curves) ``crease`` finds on ``scene``."""
    return len(run_algorithm(manager.registry.get("contours", "crease"), scene, params,
                             manager=manager))


def noisy_sphere(jitter=0.2, seed=3, subdivisions=6):
    """An icosphere (radius 1; 6 subdivisions: 81920 faces, edges 0.019 long) whose
    vertices are moved by seeded uniform noise of up to ``jitter`` times the mean edge
    length along each axis: a bumpy scan of a ball."""
    s = trimesh.creation.icosphere(subdivisions=subdivisions)
    rng = np.random.default_rng(seed)
    step = jitter * float(s.edges_unique_length.mean())
    s.vertices = s.vertices + rng.uniform(-step, step, s.vertices.shape)
    return s


def roof(length: float, width: float = 1.0, dihedral: float = 130.0, n: int = 8):
    """A folded sheet: two flat strips ``width`` wide meeting along the x axis at the
    given dihedral angle (degrees), ``length`` long, in ``n`` segments along the fold.
    Its crease is one chain of ``n`` edges, ``length`` world units long."""
    half = np.radians(dihedral) / 2
    y, z = width * np.sin(half), -width * np.cos(half)
    xs = np.linspace(0.0, length, n + 1)
    rows = [np.column_stack([xs, np.full_like(xs, yy), np.full_like(xs, zz)])
            for yy, zz in ((-y, z), (0.0, 0.0), (y, z))]
    V = np.concatenate(rows)
    faces = []
    for r in range(2):
        for i in range(n):
            a, b = r * (n + 1) + i, (r + 1) * (n + 1) + i
            faces += [(a, a + 1, b + 1), (a, b + 1, b)]
    return trimesh.Trimesh(V, np.array(faces), process=False)


def test_a_noisy_scan_of_a_ball_loses_its_noise_creases(manager):
    # 7 subdivisions: 327680 faces, edges 0.27 % of the diagonal (a scan's resolution)
    scene = make_scene([("ball", noisy_sphere(subdivisions=7))], (0, -4, 1), (0, 0, 0))
    old = creases(manager, scene, min_length=0.0)
    assert old > 1000  # the noise is there: the old rule finds a thousand sharp edges
    # the default (min_length 0.004, chosen to keep the oracle's creases on organic
    # models) drops most of them; a stricter size drops them all
    assert creases(manager, scene) < 0.2 * old
    assert creases(manager, scene, min_length=0.02) == 0


def test_a_cube_draws_its_twelve_edges(manager):
    scene = make_scene([("c", trimesh.creation.box())], CUBE_EYE, (0, 0, 0))
    assert creases(manager, scene) == 12 == creases(manager, scene, min_length=0.0)
    assert "crease" in {k for k, _, _ in svg_paths(render(scene, manager))}


def test_a_long_shallow_crease_is_kept_and_a_short_one_dropped_at_the_threshold(manager):
    sheet = roof(4.0, dihedral=130.0)  # shallow: mean dihedral above any `sharp` below 130
    scene = make_scene([("roof", sheet)], (2, -6, 3), (2, 0, 0))
    diag = float(np.linalg.norm(np.ptp(sheet.vertices, axis=0)))
    share = 4.0 / diag  # the chain's length as a fraction of the diagonal
    assert creases(manager, scene) == 8  # the default keeps the whole fold
    assert creases(manager, scene, min_length=share * 0.999) == 8
    assert creases(manager, scene, min_length=share * 1.001) == 0
    # a short but sharp fold is kept by `sharp` (mean dihedral 130 < 135)
    assert creases(manager, scene, min_length=share * 1.001, sharp=135.0) == 8


def test_a_small_sharp_detail_keeps_its_edges(manager):
    big = trimesh.creation.box(extents=(10, 10, 10))
    tiny = trimesh.creation.box(extents=(0.02, 0.02, 0.02))
    tiny.apply_translation((5.01, 0, 0))  # a small block on one face
    scene = make_scene([("big", big), ("tiny", tiny)], (30, -40, 25), (0, 0, 0))
    # the tiny block's 12 edges are 0.24 long, 1.4 % of the diagonal: short, but 90 deg
    assert creases(manager, scene) == 24
    assert creases(manager, scene, sharp=0.0) == 12


@pytest.mark.parametrize("jitter", [0.15, 0.2])
def test_min_length_0_keeps_every_edge_sharper_than_the_angle(manager, jitter):
    ball = noisy_sphere(jitter)
    scene = make_scene([("ball", ball)], (0, -4, 1), (0, 0, 0))
    # trimesh's angle between face normals: above 46 deg is a dihedral below 134 deg
    want = int((ball.face_adjacency_angles > np.radians(180.0 - 134.0)).sum())
    assert want > 0 and creases(manager, scene, min_length=0.0) == want


def test_edge_chains_join_through_junctions():
    V = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0], [1, 1, 0], [5, 0, 0], [5, 2, 0.0]])
    chain, length, size = edge_chains(V, np.array([[0, 1], [1, 2], [1, 3], [4, 5]]))
    assert chain[0] == chain[1] == chain[2] != chain[3]
    assert np.allclose(length[chain[[0, 3]]], [3.0, 2.0])
    # a tangle's size is its bounding box's diagonal, a straight chain's its length
    assert np.allclose(size[chain[[0, 3]]], [np.sqrt(5.0), 2.0])
    chain, length, size = edge_chains(V, np.zeros((0, 2), int))
    assert len(chain) == 0 and len(length) == 0
