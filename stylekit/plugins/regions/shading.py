"""Shading class of image points by ray casting (vector-art paper, 3.2).

The class of a point seen at screen position (x, y) comes from the surface the primary
ray hits there: its normal n (the barycentric blend of vertex normals -- split at sharp
edges with ``crease`` -- or the face normal with ``smooth`` off), turned towards the eye
on back faces, against the light l:

=========== ======================================================================
shaded      n . l <= 0 (self-shaded)
shadow      a ray towards the light is blocked (tested only where the face itself
            faces the light: a face turned away is self-shaded or a lit sliver)
specular    n . h >= k, with the style's ``specular k`` (h: half vector)
lit-N       lit band N = the number of band thresholds below n . l (0 darkest);
            ``lit`` when the style gives no bands
background  the ray misses
=========== ======================================================================

These are the rules of ``../shared/oracle`` (``reference.py --light``), so the regions
are scored against an independent ground truth.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from stylekit.geometry.raycast import caster
from stylekit.geometry.topology import (corner_normals, face_normals, point_barycentric,
                                        vertex_normals)
from stylekit.plugins.regions.boundaries import half_vector


@dataclass(frozen=True)
class Lighting:
    """What the classes depend on: ``light`` (3,) unit towards the light, ``bands``
    ascending n . l thresholds, ``smooth`` normals, ``cast_shadows``, ``specular`` (the
    n . h threshold, or None) and ``crease`` (with smooth normals: the dihedral angle,
    degrees, below which an edge splits the normals; None: never split)."""

    light: np.ndarray
    bands: tuple
    smooth: bool = True
    cast_shadows: bool = True
    specular: float | None = None
    crease: float | None = None

    def corner_normals(self, scene) -> np.ndarray:
        """(F, 3, 3) the normals at each face corner the classes use (smooth only)."""
        if self.crease is None:
            return vertex_normals(scene)[scene.faces]
        return corner_normals(scene, self.crease)


def primary_rays(camera, points: np.ndarray) -> np.ndarray:
    """(N, 3) world directions of the camera rays through screen points (N, 2) px,
    scaled so that d . forward = 1 (the ray parameter is the view depth)."""
    F = camera.focal
    x = (points[:, 0] - camera.width / 2.0) / F
    y = (camera.height / 2.0 - points[:, 1]) / F
    return camera.forward + x[:, None] * camera.right + y[:, None] * camera.true_up


def shade(ctx, points: np.ndarray, lighting: Lighting) -> dict:
    """Classify screen points (N, 2) px.

    :returns: ``cls`` (N,) class names, ``face`` (N,) hit face (-1: background),
        ``depth`` (N,) view depth in world units (inf on background), ``ndotl`` (N,).
    """
    scene, cam = ctx.scene, ctx.scene.camera
    n = len(points)
    out = {"cls": np.full(n, "background", dtype=object), "face": np.full(n, -1, np.int64),
           "depth": np.full(n, np.inf), "ndotl": np.full(n, np.nan)}
    if n == 0 or len(scene.faces) == 0:
        return out
    centre, radius = scene.bounding_sphere()
    radius = radius if radius > 0 else 1.0
    eye = cam.eye_array.astype(float)
    far = float(np.linalg.norm(eye - centre) + 2.0 * radius)
    d = primary_rays(cam, points)
    rc = caster(scene)
    face, t = rc.first_hit(eye, eye + d, tmax=far)
    hit = np.flatnonzero(face >= 0)
    if len(hit) == 0:
        return out
    f = face[hit]
    # relative to the caster's origin: hit points keep their digits far from the world origin
    p_local = rc.local(eye) + t[hit, None] * d[hit]
    ng = face_normals(scene)[f]
    sgn = np.where(np.einsum("ij,ij->i", ng, d[hit]) < 0, 1.0, -1.0)  # two-sided
    ng = ng * sgn[:, None]
    L = lighting.light
    if lighting.smooth:
        bary = point_barycentric(rc.local(scene.vertices), scene.faces, f, p_local)
        ns = np.einsum("ij,ijk->ik", bary, lighting.corner_normals(scene)[f])
        ns /= np.maximum(np.linalg.norm(ns, axis=1), 1e-300)[:, None]
        ns *= sgn[:, None]
    else:
        ns = ng
    ndl = ns @ L
    cls = np.full(len(hit), "shaded", dtype=object)
    lit = ndl > 0
    if lighting.bands:
        band = np.searchsorted(np.asarray(lighting.bands, float), ndl, side="left")
        cls[lit] = np.char.add("lit-", band[lit].astype(str)).astype(object)
    else:
        cls[lit] = "lit"
    if lighting.specular is not None:
        spec = lit & (ns @ half_vector(scene, L) >= lighting.specular)
        cls[spec] = "specular"
    if lighting.cast_shadows:
        test = np.flatnonzero(lit & (ng @ L > 0))
        if len(test):
            o = p_local[test] + 1e-5 * radius * ng[test]
            blocked, _ = rc.first_hit_local(o, o + 4.0 * radius * L, tmax=1.0)
            cls[test[blocked >= 0]] = "shadow"
    out["cls"][hit] = cls
    out["face"][hit] = f
    out["depth"][hit] = t[hit]
    out["ndotl"][hit] = ndl
    return out
