"""Voting visibility: probabilities, and parity with the ray test on unambiguous points."""
from __future__ import annotations

import numpy as np
import trimesh
from helpers import DATA, densify, make_scene, pipeline_style, seg_dist, svg_paths

from stylekit.io.meshes import load_mesh
from stylekit.pipeline import FrameContext, render_frame
from stylekit.model.scene import Scene
from stylekit.model.style import Choice


def test_hook_visibility_voting_draws_the_cube_like_the_ray_test(manager):
    scene = make_scene([("c", trimesh.creation.box())], (2.6, -3.4, 2.2), (0, 0, 0))
    ray = svg_paths(render_frame(scene, pipeline_style(manager, visibility="ray"), manager).text)
    vote = svg_paths(render_frame(scene, pipeline_style(manager, visibility="voting"),
                                  manager).text)
    def segments(paths):
        out = []
        for _, p, closed in paths:
            q = np.vstack([p, p[:1]]) if closed else p
            out += [(q[i], q[i + 1]) for i in range(len(q) - 1)]
        return out

    for x, y in ((ray, vote), (vote, ray)):  # each drawing lies on the other, within 0.5 px
        pts = np.concatenate([densify(np.vstack([a, b])) for a, b in segments(x)])
        d = np.min([seg_dist(pts, a, b) for a, b in segments(y)], axis=0)
        assert d.max() < 0.5


def test_voting_and_ray_agree_on_unambiguous_points(manager):
    # Parity: with the cylinders shrunk to the curve itself (radius 0) every vote is the
    # ray test of that point, so on points more than 3 px from any visibility change (and
    # not kept only by their section's mean) both algorithms say the same.  With the
    # default 0.3 px radius voting also keeps grazing points a ray calls hidden: that is
    # the point of voting, not a disagreement on an unambiguous point.
    mesh = load_mesh(DATA / "elephant.off").meshes
    from stylekit.model.camera import Camera
    cam = Camera((0.979634, 1.22454, -1.95927), (0, 0, 0), (1, 0, 0), 35, 1024, 768)
    scene = Scene(mesh, cam)
    hook = manager.pm.hook
    ctx = FrameContext(scene, pipeline_style(manager, visibility="ray"), manager.registry)
    cand = hook.stylekit_run_contours(ctx=ctx, choices=ctx.style.choices("contours"))
    ray = hook.stylekit_run_visibility(ctx=ctx, curves=cand, choices=(
        Choice("ray", manager.registry.get("visibility", "ray").resolve({}, "t")),))
    vote = hook.stylekit_run_visibility(ctx=ctx, curves=cand, choices=(
        Choice("voting", manager.registry.get("visibility", "voting").resolve(
            {"radius": 0.0}, "t")),))
    v = vote.attrs["visibility"]
    assert np.all((v >= 0) & (v <= 1)) and np.mean(v > 0.8) > 0.99
    rs, vs = ray.attrs["screen"], vote.attrs["screen"]
    # ends of ray pieces inside a mesh edge are where visibility changes
    t = ray.attrs["t"]
    ends = rs[(t > 0) & (t < 1)]
    from scipy.spatial import cKDTree
    far = cKDTree(ends).query(vs)[0]
    # voted points: each lies on a ray-visible piece (within 0.5 px) unless it is near an end
    pieces = [(rs[i], rs[i + 1]) for i in range(0, len(rs), 2)]
    tree = cKDTree((rs[0::2] + rs[1::2]) / 2)
    ok = 0
    total = 0
    # unambiguous: every sample visible (probability 1), and 3 px from any change
    for p, dist_end, prob in zip(vs, far, v):
        if dist_end < 3 or prob < 1.0:
            continue
        total += 1
        cand_idx = tree.query_ball_point(p, 8)
        if any(seg_dist(p[None], *pieces[k])[0] < 0.5 for k in cand_idx):
            ok += 1
    assert total > 1000 and ok / total > 0.995


def test_crossings_match_shapely_on_random_curves():
    """The vectorised segment test marks the same crossings as shapely's predicate,
    touching points and zero-length segments included."""
    import shapely

    from stylekit.model.curves import Curves
    from stylekit.plugins.visibility.voting import _crossings
    rng = np.random.default_rng(1)
    for trial in range(6):
        sizes = rng.integers(2, 30, 40)
        pts = np.cumsum(rng.normal(0, 3, (sizes.sum(), 2)), axis=0) % 100
        if trial % 2:
            pts = np.round(pts)  # shared points, collinear runs, repeated points
        c = Curves(np.c_[pts, np.zeros(len(pts))], np.r_[0, np.cumsum(sizes)],
                   {"screen": pts}, {})
        cid = c.curve_of_point()
        a = np.flatnonzero(cid[1:] == cid[:-1])
        segs = shapely.linestrings(np.stack([pts[a], pts[a + 1]], axis=1))
        i, j = shapely.STRtree(segs).query(segs, predicate="intersects")
        near = (cid[a[i]] == cid[a[j]]) & (np.abs(a[i] - a[j]) <= 1)
        want = np.zeros(len(pts), bool)
        want[np.unique(a[i[~near & (i != j)]]) + 1] = True
        assert want.sum() > 100
        np.testing.assert_array_equal(_crossings(c), want)


def test_within_rings_matches_a_breadth_first_search():
    from stylekit.geometry.topology import within_rings
    mesh = trimesh.creation.icosphere(subdivisions=2)
    scene = make_scene([("s", mesh)], (0, -5, 0), (0, 0, 0))
    F = scene.faces
    rng = np.random.default_rng(1)
    f = rng.integers(0, len(F), 400)
    h = rng.integers(0, len(F), 400)
    h[:200] = (f[:200] + rng.integers(0, 4, 200)) % len(F)  # some near pairs too
    touch = (F[:, None, :, None] == F[None, :, None, :]).any(axis=(2, 3))  # share a vertex
    ring = np.eye(len(F), dtype=bool)
    for k in range(1, 4):
        ring = ring | (ring.astype(int) @ touch.astype(int) > 0)
        np.testing.assert_array_equal(within_rings(scene, f, h, k), ring[f, h])


def _sphere_behind_plate(plate=True):
    """A sphere with a thin plate in front of its right part: its outline is seen on the
    left, hidden on the right, and changes visibility where the plate's edge crosses it.
    The sphere's faces come first."""
    meshes = [("s", trimesh.creation.icosphere(subdivisions=3))]
    if plate:
        p = trimesh.creation.box((2.0, 0.1, 3.0))
        p.apply_translation((1.3, -1.8, 0.0))
        meshes.append(("p", p))
    return make_scene(meshes, (0.3, -6.0, 1.0), (0, 0, 0))


def _vote(manager, scene, monkeypatch, **params):
    """Voting's visible curves on the scene, and the rays cast (every ``first_hit``: the
    votes and the depth-step probes)."""
    from stylekit.geometry.raycast import RayCaster
    rays = [0]
    first_hit = RayCaster.first_hit

    def counting(self, origin, targets, tmax=1.0):
        rays[0] += len(targets)
        return first_hit(self, origin, targets, tmax)
    monkeypatch.setattr(RayCaster, "first_hit", counting)
    ctx = FrameContext(scene, pipeline_style(manager, visibility="voting"), manager.registry)
    cand = manager.pm.hook.stylekit_run_contours(ctx=ctx, choices=ctx.style.choices("contours"))
    out = manager.pm.hook.stylekit_run_visibility(ctx=ctx, curves=cand, choices=(
        Choice("voting", manager.registry.get("visibility", "voting").resolve(params, "t")),))
    return out, rays[0]


def test_voting_early_stop_keeps_the_same_points_with_fewer_rays(manager, monkeypatch):
    from stylekit.plugins.visibility.voting import EARLY
    scene = _sphere_behind_plate()
    full, rays_full = _vote(manager, scene, monkeypatch, early=0)
    early, rays_early = _vote(manager, scene, monkeypatch)
    again, rays_again = _vote(manager, scene, monkeypatch)
    v = full.attrs["visibility"]
    # the plate hides about 40 % of the sphere's outline (points on the sphere's faces)
    n_faces = len(_sphere_behind_plate(plate=False).faces)
    alone, _ = _vote(manager, _sphere_behind_plate(plate=False), monkeypatch, early=0)
    seen = np.sum(full.attrs["face"] < n_faces)
    assert 0.3 * alone.n_points < seen < 0.8 * alone.n_points
    for out in (early, again):  # the same output, to the bit, and deterministic
        np.testing.assert_array_equal(out.offsets, full.offsets)
        np.testing.assert_array_equal(out.points, full.points)
        np.testing.assert_array_equal(out.attrs["visibility"], v)
    assert rays_again == rays_early
    # fewer rays, yet more than the first round alone: split votes were completed
    assert rays_early < 0.6 * rays_full
    assert rays_early > EARLY / 20 * rays_full


def test_voting_early_stop_at_or_beyond_samples_is_full_voting(manager, monkeypatch):
    scene = _sphere_behind_plate()
    full, rays_full = _vote(manager, scene, monkeypatch, samples=8, early=0)
    for early in (8, 12):
        same, rays_same = _vote(manager, scene, monkeypatch, samples=8, early=early)
        np.testing.assert_array_equal(same.points, full.points)
        assert rays_same == rays_full


def test_voting_pattern_prefixes_cover_both_cylinders_and_the_disk():
    from stylekit.plugins.visibility.voting import _pattern
    for n in (*range(4, 257, 9), 20):
        pat = _pattern(n)
        k = np.arange(n)
        golden = (np.sqrt(5) - 1) / 2
        r, th = np.sqrt((k + 0.5) / n), k * 2.399963229728653
        spiral = np.c_[np.where(k % 2 == 0, 1, -1) * ((k * golden) % 1.0) * 0.5,
                       r * np.cos(th), r * np.sin(th)]
        # the golden-angle spiral, reordered only: full votes are what they were
        np.testing.assert_array_equal(np.unique(pat, axis=0), np.unique(spiral, axis=0))
        np.testing.assert_array_equal(pat, _pattern(n))
        side = pat[:, 0] >= 0  # which half-edge (sample 0 sits at along = +0)
        assert np.all(side[1:] != side[:-1])
        # the first four lie well on both sides of the curve on screen (u) and in depth (v)
        head = pat[:4]
        assert min(-head[:, 1].min(), head[:, 1].max(), -head[:, 2].min(),
                   head[:, 2].max()) > 0.3, n
