"""An oblique torus: its inner silhouette is partly hidden by the near side of the tube,
and every visibility algorithm draws it exactly where an independent, analytic ray test
says it is seen."""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
import trimesh
from helpers import make_scene, svg_paths

from stylekit.pipeline import render_frame
from stylekit.model.style import Choice, default_style
from stylekit.dsl.check import check_style

R, RT = 1.0, 0.35  # ring radius and tube radius
EYE = np.array([0.0, -3.0, 1.2])


def _analytic_silhouette(n_u=4000):
    """Points of the smooth torus's silhouette seen from EYE, with the branch: True on
    the inner one (the tube's side facing the hole).  On the torus
    p = ((R + r cos v) cos u, (R + r cos v) sin u, r sin v) with normal
    (cos v cos u, cos v sin u, sin v), n.(eye - p) = 0 reads
    cos v (A - R) + ez sin v = r with A = ex cos u + ey sin u."""
    u = np.linspace(0, 2 * np.pi, n_u, endpoint=False)
    a = EYE[0] * np.cos(u) + EYE[1] * np.sin(u) - R
    k = np.hypot(a, EYE[2])
    phi = np.arctan2(EYE[2], a)
    pts, inner = [], []
    for sign in (1.0, -1.0):
        v = phi + sign * np.arccos(np.clip(RT / k, -1, 1))
        ring = R + RT * np.cos(v)
        pts.append(np.stack([ring * np.cos(u), ring * np.sin(u), RT * np.sin(v)], axis=1))
        inner.append(np.cos(v) < 0)
    return np.vstack(pts), np.concatenate(inner)


def _hidden(points, eps=1e-6):
    """(M,) bool: does the ray from EYE to each point meet the analytic torus before it?
    The torus is (|q|^2 + R^2 - r^2)^2 = 4 R^2 (qx^2 + qy^2); on q = eye + t (p - eye)
    that is a quartic in t, solved per ray."""
    out = np.zeros(len(points), bool)
    for i, p in enumerate(points):
        d = p - EYE
        dd, ed, ee = d @ d, EYE @ d, EYE @ EYE
        c = ee + R * R - RT * RT
        # (dd t^2 + 2 ed t + c)^2 - 4 R^2 ((ex + t dx)^2 + (ey + t dy)^2)
        quart = np.polymul([dd, 2 * ed, c], [dd, 2 * ed, c])
        quart = np.polysub(quart, 4 * R * R * np.array(
            [d[0] ** 2 + d[1] ** 2, 2 * (EYE[0] * d[0] + EYE[1] * d[1]),
             EYE[0] ** 2 + EYE[1] ** 2]))
        t = np.roots(quart)
        t = t[np.abs(t.imag) < 1e-9].real
        out[i] = np.any((t > eps) & (t < 1 - 1e-4))
    return out


@pytest.mark.parametrize("vis", ["ray", "voting", "exact"])
def test_oblique_torus_inner_silhouette_is_hidden_where_the_analytic_test_says(manager, vis):
    mesh = trimesh.creation.torus(R, RT, 256, 128)
    scene = make_scene([("t", mesh)], EYE, (0, 0, 0), fov=40, size=(800, 600))
    st = default_style()
    st = check_style(replace(st, pipeline=dict(st.pipeline, visibility=(Choice(vis),))),
                     manager.registry)
    drawn = [p for kind, p, _ in svg_paths(render_frame(scene, st, manager).text)
             if kind == "silhouette"]
    seg_a = np.vstack([p[:-1] for p in drawn])
    seg_b = np.vstack([p[1:] for p in drawn])

    pts, inner = _analytic_silhouette()
    seen = ~_hidden(pts)
    screen, _ = scene.camera.project(pts)
    # distance from each analytic point to the drawing
    ab = seg_b - seg_a
    near = np.empty(len(pts))
    for i in range(0, len(pts), 500):
        q = screen[i:i + 500, None, :] - seg_a[None]
        t = np.clip(np.einsum("ijk,jk->ij", q, ab) / np.maximum(
            np.einsum("jk,jk->j", ab, ab), 1e-12), 0, 1)
        near[i:i + 500] = np.linalg.norm(q - t[..., None] * ab[None], axis=2).min(axis=1)
    # The mesh's silhouette runs along its edges, which zigzag up to ~1.6 px about the
    # smooth one here (facets are ~8 px long on screen): 2 px tolerance, and 4 px left
    # out around each change of analytic visibility, where that shifts the change.
    from scipy.spatial import cKDTree
    n_u = len(pts) // 2
    flips = []
    for branch in (slice(0, n_u), slice(n_u, 2 * n_u)):
        s, sc = seen[branch], screen[branch]
        flips.extend(sc[np.flatnonzero(s != np.roll(s, 1))])
    clear = cKDTree(np.array(flips)).query(screen)[0] > 4.0
    assert np.all(near[seen & clear] < 2.0)  # recall: every seen point is drawn
    # precision: every drawn point lies on a seen part of the silhouette (near a cusp
    # or behind a junction a hidden part may run along a seen one: that is fine)
    dense = np.vstack([np.linspace(a, b, 9) for a, b in zip(seg_a, seg_b)])
    dense = dense[cKDTree(np.array(flips)).query(dense)[0] > 4.0]
    assert cKDTree(screen[seen]).query(dense)[0].max() < 2.0
    # the inner silhouette is partly hidden, far from anything seen, and not drawn there
    far_hidden = inner & ~seen & (cKDTree(screen[seen]).query(screen)[0] > 4.0)
    assert far_hidden.sum() > 100 and (inner & seen & clear).sum() > 100
    assert np.all(near[far_hidden] > 2.0)
