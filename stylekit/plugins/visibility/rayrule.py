"""The ray rule shared by every built-in visibility algorithm (``ray``, ``voting``,
``exact``): which points the camera sees, quantitative invisibility, the depth-step test
for silhouettes, and pieces cut from segments.  A library for the algorithms of this
stage, not an algorithm itself.

A point p is visible when no surface lies on the eye-to-p ray more than ``tolerance``
pixel footprints (depth(p) / F world units) in front of p, or when the only surface there
is one of p's own faces: the same rule as the oracle's reference.
"""
from __future__ import annotations

import numpy as np

from stylekit.constants import TOL
from stylekit.model.attributes import interpolate
from stylekit.model.curves import Curves
from stylekit.geometry.chains import position_nodes
from stylekit.geometry.raycast import caster
from stylekit.geometry.topology import face_normals
from stylekit.registry import Param

#: Samples per segment are capped (a segment that crosses the whole image at 0.5 px
#: spacing needs ~4000) so a degenerate projection cannot exhaust memory.
MAX_SAMPLES_PER_SEGMENT = 8192


def drawable(ctx, points, margin, projected=None):
    """(M,) bool: in front of the near plane and within ``margin`` px of the image;
    also returns the points' depth (M,).  ``projected``: their (screen, depth) if known."""
    cam = ctx.scene.camera
    screen, depth = cam.project(points) if projected is None else projected
    radius = ctx.scene.bounding_sphere()[1]
    near = ctx.tol.near_fraction * (radius if radius > 0 else 1.0)  # relative: any scale
    ok = (depth > near) & np.all(np.isfinite(screen), axis=1)
    ok &= (screen[:, 0] > -margin) & (screen[:, 0] < cam.width + margin)
    ok &= (screen[:, 1] > -margin) & (screen[:, 1] < cam.height + margin)
    return ok, depth


def visible_points(ctx, points, own0, own1, tolerance, margin, near=None, rings=0,
                   projected=None):
    """(M,) bool: are the world points visible (see the module docstring)?

    :param near: (M,) bool, optional: for these points a surface within ``rings`` face
        rings of ``own0`` does not hide them.
    :param projected: the points' (screen (M, 2) px, depth (M,)) if already known."""
    cam = ctx.scene.camera
    ok, _ = drawable(ctx, points, margin, projected)
    vis = np.zeros(len(points), bool)
    every = bool(ok.all())  # the usual case: no copies of millions of samples
    idx = np.arange(len(points)) if every else np.flatnonzero(ok)
    if len(idx):
        def sub(a):
            return a if every else a[idx]
        # Hits beyond 1 - tolerance/F along the ray are within the tolerance of the point.
        face, _ = caster(ctx.scene).first_hit(cam.eye_array, sub(points),
                                              tmax=1.0 - tolerance / cam.focal)
        seen = (face < 0) | (face == sub(own0)) | (face == sub(own1))
        if near is not None and rings > 0 and near.any():
            ask = np.flatnonzero(~seen & sub(near))
            if len(ask):
                from stylekit.geometry.topology import within_rings
                seen[ask] = within_rings(ctx.scene, own0[idx[ask]], face[ask], rings)
        vis[idx] = seen
    return vis


def occluder_count(ctx, points, own0, own1, tolerance, margin, max_qi):
    """(M,) int quantitative invisibility: surfaces between the eye and each point (more
    than ``tolerance`` pixel footprints in front of it, not its own faces), up to
    ``max_qi``; -1 for points behind the near plane or outside the margin."""
    cam = ctx.scene.camera
    ok, depth = drawable(ctx, points, margin)
    qi = np.where(ok, 0, -1)
    rc = caster(ctx.scene)
    active = np.flatnonzero(ok)
    # relative to the scene's centre, so that the step past a hit keeps its digits when
    # the scene is far from the world origin
    points = rc.local(points)
    origins = np.broadcast_to(rc.local(cam.eye_array), (len(points), 3)).copy()
    for _ in range(max_qi):
        if len(active) == 0:
            break
        # remaining depth to the point, as a fraction of this ray; stop a footprint short
        span = np.linalg.norm(points[active] - origins[active], axis=1)
        stop = 1.0 - tolerance * depth[active] / cam.focal / np.maximum(span, 1e-300)
        face, t = rc.first_hit_local(origins[active], points[active], tmax=1.0)
        blocked = (face >= 0) & (t < stop) & (face != own0[active]) & (face != own1[active])
        hit = active[blocked]
        qi[hit] += 1
        # continue just beyond the hit surface
        tb = t[blocked]
        o, p = origins[hit], points[hit]
        origins[hit] = o + (tb + 1e-6)[:, None] * (p - o)
        active = hit
    return qi


def _probe(ctx, screen):
    """Camera rays through (M, 2) screen points: hit face (-1: none), depth, direction."""
    cam = ctx.scene.camera
    f, r, u, F = cam.forward, cam.right, cam.true_up, cam.focal
    d = (f + np.outer((screen[:, 0] - cam.width / 2) / F, r)
         + np.outer((cam.height / 2 - screen[:, 1]) / F, u))  # d . f == 1: t is the depth
    eye = cam.eye_array
    # Aim at a point about as far away as the scene, not at eye + d: d is ~1 world unit,
    # and eye + d keeps no digit of it when the eye is at 1e12 (or is all rounding when
    # the scene is 1e-12 wide).  A power of two, so t is rescaled exactly.
    center, radius = ctx.scene.bounding_sphere()
    reach = float(np.linalg.norm(eye - center)) + radius
    reach = float(2.0 ** np.round(np.log2(reach))) if np.isfinite(reach) and reach > 0 else 1.0
    hit, t = caster(ctx.scene).first_hit(eye, eye + reach * d, tmax=1e30)
    return hit, np.where(hit >= 0, t * reach, np.inf), d


def depth_step(ctx, points, normal, probe, gap):
    """(M,) bool: is there a depth step of more than ``gap`` pixel footprints across these
    silhouette points?

    Two rays are cast through the screen points ``probe`` px to either side (``normal``
    (M, 2) is the curve's screen normal).  As in the oracle's depth-discontinuity rule,
    with A the nearer hit and B the farther one, the step counts when B is background, or
    when A and B share no vertex and both the depth difference and the plane-extrapolation
    errors (each face's plane met by the other ray) exceed the threshold.  Where the
    surface behind is the same sheet folding away (a contour ending at a cusp), nothing
    steps.  A face seen edge-on gives no usable plane, so its error is not used.
    """
    scene, cam = ctx.scene, ctx.scene.camera
    screen, z = cam.project(points)
    h1, z1, d1 = _probe(ctx, screen + probe * normal)
    h2, z2, d2 = _probe(ctx, screen - probe * normal)
    swap = z2 < z1
    ha, za, da = np.where(swap, h2, h1), np.where(swap, z2, z1), np.where(swap[:, None], d2, d1)
    hb, zb, db = np.where(swap, h1, h2), np.where(swap, z1, z2), np.where(swap[:, None], d1, d2)
    step = (hb < 0) & (ha >= 0)
    both = np.flatnonzero((ha >= 0) & (hb >= 0))
    if len(both):
        n = face_normals(scene)
        eye = cam.eye_array
        tau = gap * z[both] / cam.focal
        fa, fb = ha[both], hb[both]
        na, nb = n[fa], n[fb]
        va, vb = scene.vertices[scene.faces[fa, 0]], scene.vertices[scene.faces[fb, 0]]
        dA, dB = da[both], db[both]

        def plane_error(n_p, v_p, d_ray, z_ray):
            # |depth of the ray's hit - depth where the ray meets the plane (n_p, v_p)|
            den = np.einsum("ij,ij->i", n_p, d_ray)
            grazing = np.abs(den) < 0.05 * np.linalg.norm(d_ray, axis=1)
            with np.errstate(divide="ignore", invalid="ignore"):
                zp = np.einsum("ij,ij->i", n_p, v_p - eye) / den
            return np.where(grazing | ~np.isfinite(zp), np.inf, np.abs(z_ray - zp))

        e = np.minimum(plane_error(na, va, dB, zb[both]), plane_error(nb, vb, dA, za[both]))
        touching = (scene.faces[fa][:, :, None] == scene.faces[fb][:, None, :]).any(axis=(1, 2))
        step[both] = (np.abs(zb[both] - za[both]) > tau) & (e > tau) & ~touching
    return step


def pieces_along(ctx, curves, a, b, curve_idx, t0, t1) -> Curves:
    """Two-point curves along segments a -> b (point indices) between the fractions t0 and
    t1 (M,), with ``visibility`` 1 and every other attribute interpolated by its declared
    rule (:func:`stylekit.model.attributes.interpolate`: back-references located on the mesh).
    Cut points inside a segment become curve-graph nodes of their own (from their
    position), shared by the pieces of one segment that meet there."""
    ends = []
    for tt in (t0, t1):
        pts, attrs = interpolate(curves, a, b, tt, ctx.scene)
        attrs["visibility"] = np.ones(len(a))
        ends.append((pts, attrs))
    if "node" in curves.attrs:  # a cut inside a segment is a node of its own
        for (pts, attrs), tt in zip(ends, (t0, t1)):
            inner = (tt > 0) & (tt < 1)
            attrs["node"][inner] = position_nodes(pts[inner])
    return Curves.from_segments(ends[0][0], ends[1][0], ends[0][1], ends[1][1],
                                {k: v[curve_idx] for k, v in curves.curve_attrs.items()})


#: Parameters every visibility algorithm built on the ray rule shares (ray, voting, exact).
RAY_RULE_PARAMS = (
    Param("tolerance", "float", TOL.visibility_depth_px, "px", 0.0, 100.0,
          "occluders closer than this many pixel footprints in front of a point "
          "do not hide it"),
    Param("margin", "float", 16.0, "px", 0.0, None,
          "curves further than this outside the image are dropped"),
    Param("gap", "float", TOL.visibility_depth_px, "px", 0.0, 100.0,
          "a visible silhouette is drawn only where the surface behind it is more "
          "than this many pixel footprints further away (0: always)"),
    Param("probe", "float", 0.02, "px", 0.005, 10.0,
          "how far to either side of a silhouette the depth step is probed"),
)


