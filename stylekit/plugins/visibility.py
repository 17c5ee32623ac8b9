"""Visibility (stage 2): keep the parts of the candidate curves that the camera sees.

``ray`` samples every curve segment densely in screen space (``spacing`` px), casts one
Embree ray from the eye to each sample, and keeps the visible runs.  Where visibility
changes between two samples, the change point is found by bisection along the segment
(``refine`` halvings), so a line ends within ``spacing / 2**refine`` px of where the
occluder's silhouette crosses it.  Every output piece is a two-point curve; chaining joins
them again.

A sample p is visible when no surface lies on the eye-to-p ray more than ``tolerance``
pixel footprints (depth(p) / F world units) in front of p, or when the only surface there
is one of p's own faces: the same rule as the oracle's reference.
"""
from __future__ import annotations

import numpy as np

from stylekit import hookimpl
from stylekit.curves import Curves, kind_bit
from stylekit.raycast import caster
from stylekit.topology import face_normals
from stylekit.registry import Algorithm, Param

#: Samples per segment are capped (a segment that crosses the whole image at 0.5 px
#: spacing needs ~4000) so a degenerate projection cannot exhaust memory.
MAX_SAMPLES_PER_SEGMENT = 8192


def _test(ctx, points, own0, own1, tolerance, margin):
    """(M,) bool: are the world points visible (see the module docstring)?"""
    cam = ctx.scene.camera
    screen, depth = cam.project(points)
    near = ctx.tol.near_fraction * max(ctx.scene.bounding_sphere()[1], 1e-12)
    ok = (depth > near) & np.all(np.isfinite(screen), axis=1)
    ok &= (screen[:, 0] > -margin) & (screen[:, 0] < cam.width + margin)
    ok &= (screen[:, 1] > -margin) & (screen[:, 1] < cam.height + margin)
    vis = np.zeros(len(points), bool)
    idx = np.flatnonzero(ok)
    if len(idx):
        # Hits beyond 1 - tolerance/F along the ray are within the tolerance of the point.
        face, _ = caster(ctx.scene).first_hit(cam.eye_array, points[idx],
                                              tmax=1.0 - tolerance / cam.focal)
        vis[idx] = (face < 0) | (face == own0[idx]) | (face == own1[idx])
    return vis


def _depth_gap(ctx, points, front, away, probe, gap):
    """(M,) bool: does the surface step back by more than ``gap`` pixel footprints just
    beyond these silhouette points?

    A ray is cast through the screen point ``probe`` px beyond each point (direction
    ``away`` (M, 2), away from the front face).  As in the oracle's depth-discontinuity
    rule, the step counts when the surface hit shares no vertex with the front face and the
    depth difference and both plane-extrapolation errors (each surface's plane met by the
    other ray) exceed the threshold: where the surface behind is the same sheet folding
    away (the end of a contour at a cusp), nothing steps.
    """
    cam = ctx.scene.camera
    scene = ctx.scene
    screen, z = cam.project(points)
    q = screen + probe * away
    f, r, u, F = cam.forward, cam.right, cam.true_up, cam.focal
    dq = f + np.outer((q[:, 0] - cam.width / 2) / F, r) + np.outer((cam.height / 2 - q[:, 1]) / F, u)
    eye = cam.eye_array
    hit, t = caster(scene).first_hit(eye, eye + dq, tmax=1e30)
    step = hit < 0
    h = np.flatnonzero(~step)
    if len(h):
        n = face_normals(scene)
        tau = gap * z[h] / F
        zb = t[h]  # depth of the probe hit (d . f == 1)
        nb, vb = n[hit[h]], scene.vertices[scene.faces[hit[h], 0]]
        na, va = n[front[h]], scene.vertices[scene.faces[front[h], 0]]
        da = points[h] - eye
        with np.errstate(divide="ignore", invalid="ignore"):
            za_on_b = z[h] * np.einsum("ij,ij->i", nb, vb - eye) / np.einsum("ij,ij->i", nb, da)
            zb_on_a = np.einsum("ij,ij->i", na, va - eye) / np.einsum("ij,ij->i", na, dq[h])
        e = np.minimum(np.abs(z[h] - za_on_b), np.abs(zb - zb_on_a))
        e = np.where(np.isfinite(e), e, np.inf)
        # A face that shares a vertex with the front face is the same sheet turning away.
        fb, fa = scene.faces[hit[h]], scene.faces[front[h]]
        touching = (fb[:, :, None] == fa[:, None, :]).any(axis=(1, 2))
        step[h] = (np.abs(zb - z[h]) > tau) & (e > tau) & ~touching
    return step


def ray(ctx, curves: Curves, spacing: float, refine: int, tolerance: float,
        margin: float, gap: float, probe: float, min_piece: float) -> Curves:
    """One ray per sample, bisection at visibility changes (see the module docstring)."""
    if curves.n_points == 0:
        return curves
    P = curves.points
    S = curves.attrs["screen"]
    cid = curves.curve_of_point()
    a = np.flatnonzero(cid[1:] == cid[:-1])  # segment a -> a + 1
    b = a + 1
    length = np.linalg.norm(S[b] - S[a], axis=1)
    length = np.where(np.isfinite(length), length, MAX_SAMPLES_PER_SEGMENT * spacing)
    n = np.clip(np.ceil(length / spacing), 1, MAX_SAMPLES_PER_SEGMENT).astype(np.int64)
    seg = np.repeat(np.arange(len(a)), n)
    first = np.r_[0, np.cumsum(n)[:-1]]
    k = np.arange(len(seg)) - np.repeat(first, n)
    t = (k + 0.5) / n[seg]
    face = curves.attrs.get("face", np.full(curves.n_points, -1))
    face2 = curves.attrs.get("face2", np.full(curves.n_points, -1))
    own0, own1 = face[a], face2[a]

    # Pure silhouette segments (not also a crease or border) must also be a depth step;
    # ``away`` points off the front face.
    nature = curves.curve_attrs.get("nature", np.zeros(curves.n_curves, np.int32))
    is_sil = (nature[cid[a]] == kind_bit("silhouette")) if gap > 0 else np.zeros(len(a), bool)
    away = np.zeros((len(a), 2))
    if is_sil.any():
        scene = ctx.scene
        tangent = S[b] - S[a]
        normal = np.stack([-tangent[:, 1], tangent[:, 0]], axis=1)
        normal /= np.maximum(np.linalg.norm(normal, axis=1, keepdims=True), 1e-300)
        centre, _ = scene.camera.project(scene.vertices[scene.faces[np.maximum(own0, 0)]]
                                         .mean(axis=1))
        flip = np.einsum("ij,ij->i", normal, centre - S[a]) > 0
        away = np.where(flip[:, None], -normal, normal)

    def test(segs, ts):
        pts = P[a[segs]] + ts[:, None] * (P[b[segs]] - P[a[segs]])
        vis = _test(ctx, pts, own0[segs], own1[segs], tolerance, margin)
        sil = np.flatnonzero(vis & is_sil[segs])
        if len(sil):
            vis[sil] = _depth_gap(ctx, pts[sil], own0[segs[sil]], away[segs[sil]], probe, gap)
        return vis

    vis = test(seg, t)
    # Transitions between sample i and i + 1 of the same segment: bisect along t.
    same = seg[1:] == seg[:-1]
    tr = np.flatnonzero(same & (vis[1:] != vis[:-1]))
    lo, hi = t[tr].copy(), t[tr + 1].copy()
    lo_vis = vis[tr]
    for _ in range(refine):
        mid = 0.5 * (lo + hi)
        mv = test(seg[tr], mid)
        move_lo = mv == lo_vis
        lo = np.where(move_lo, mid, lo)
        hi = np.where(move_lo, hi, mid)
    t_change = np.zeros(len(seg))
    t_change[tr] = 0.5 * (lo + hi)

    # Visible runs of samples -> pieces [start_t, end_t] of their segment.
    seg_first = np.r_[True, ~same]
    seg_last = np.r_[~same, True]
    prev_vis = np.r_[False, vis[:-1]]
    next_vis = np.r_[vis[1:], False]
    run_start = np.flatnonzero(vis & (seg_first | ~prev_vis))
    run_end = np.flatnonzero(vis & (seg_last | ~next_vis))
    t0 = np.where(seg_first[run_start], 0.0, t_change[np.maximum(run_start - 1, 0)])
    t1 = np.where(seg_last[run_end], 1.0, t_change[run_end])
    s = seg[run_start]
    # A sliver that ends at a visibility change is the depth tolerance showing, not a
    # line: a hidden edge stays "visible" for a fraction of a pixel next to a visible corner.
    partial = (t0 > 0.0) | (t1 < 1.0)
    keep = ~partial | ((t1 - t0) * length[s] >= min_piece)
    s, t0, t1 = s[keep], t0[keep], t1[keep]
    return _pieces(ctx, curves, a[s], b[s], cid[a[s]], t0, t1)


def _pieces(ctx, curves, a, b, curve_idx, t0, t1) -> Curves:
    """Two-point curves along segments a -> b between parameters t0 and t1."""
    P = curves.points
    ends = []
    for tt in (t0, t1):
        attrs = {}
        for name, v in curves.attrs.items():
            if name in ("screen", "depth"):
                continue
            if name == "vertex":
                at_a, at_b = tt == 0.0, tt == 1.0
                attrs[name] = np.where(at_a, v[a], np.where(at_b, v[b], -1))
            elif np.issubdtype(v.dtype, np.floating):
                w = tt.reshape((-1,) + (1,) * (v.ndim - 1))
                attrs[name] = v[a] + w * (v[b] - v[a])
            else:
                attrs[name] = v[a]
        attrs["visibility"] = np.ones(len(a))
        ends.append(attrs)
    pa = P[a] + t0[:, None] * (P[b] - P[a])
    pb = P[a] + t1[:, None] * (P[b] - P[a])
    out = Curves.from_segments(pa, pb, ends[0], ends[1],
                               {k: v[curve_idx] for k, v in curves.curve_attrs.items()})
    screen, depth = ctx.scene.camera.project(out.points)
    out.attrs["screen"], out.attrs["depth"] = screen, depth
    return out


@hookimpl
def stylekit_register_algorithms():
    return [
        Algorithm("visibility", "ray", ray, (
            Param("spacing", "float", 0.5, "px", 0.05, 64.0,
                  "screen distance between ray samples along a curve"),
            Param("refine", "int", 6, "count", 0, 20,
                  "bisection steps that locate a visibility change between two samples"),
            Param("tolerance", "float", 1.0, "px", 0.0, 100.0,
                  "occluders closer than this many pixel footprints in front of a point "
                  "do not hide it"),
            Param("margin", "float", 16.0, "px", 0.0, 1e6,
                  "curves further than this outside the image are dropped"),
            Param("gap", "float", 1.0, "px", 0.0, 100.0,
                  "a visible silhouette is drawn only where the surface behind it is more "
                  "than this many pixel footprints further away (0: always)"),
            Param("probe", "float", 0.05, "px", 0.01, 10.0,
                  "how far beyond the silhouette the surface behind is probed"),
            Param("min_piece", "float", 0.5, "px", 0.0, 100.0,
                  "visible pieces that end at a visibility change and are shorter than "
                  "this are dropped"),
        ), "One Embree ray per sample (the baseline); visibility changes located by "
           "bisection to a few hundredths of a pixel.", ("visibility",)),
    ]
