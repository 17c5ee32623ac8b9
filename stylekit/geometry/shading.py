"""Lambertian shading at surface points: the light the regions and the curves share.

The regions stage classifies image points by n . l (:mod:`stylekit.plugins.regions.shading`);
curves read the same quantity at their own points (the style language's ``ndotl``), with
the same light and the same creased normals, so "lines thicker where darker" agrees with
the shaded regions drawn under them.
"""
from __future__ import annotations

import numpy as np

from stylekit.geometry.topology import corner_normals, face_normals

#: dihedral angle, degrees, below which an edge splits the normals (the regions' default)
CREASE_ANGLE = 134.0


def scene_light(scene) -> np.ndarray:
    """(3,) unit direction towards the light: the scene's first light, or else a light
    from the viewer's upper left and in front (camera-relative, so every view is lit)."""
    if scene.lights:
        d = np.asarray(scene.lights[0].direction, float)
    else:
        cam = scene.camera
        d = -cam.right + cam.true_up - cam.forward
    return d / np.linalg.norm(d)


def surface_ndotl(scene, face: np.ndarray, bary: np.ndarray, points: np.ndarray,
                  crease_angle: float = CREASE_ANGLE) -> np.ndarray:
    """(N,) n . l in -1..1 at surface points: ``face`` (N,) global faces, ``bary`` (N, 3)
    their barycentric coordinates, ``points`` (N, 3) world positions (for the side the
    eye sees).  n is the blend of the corner normals split at edges sharper than
    ``crease_angle`` degrees, turned towards the eye (two-sided, as the regions' rays);
    l is :func:`scene_light`.  NaN where ``face`` is -1."""
    out = np.full(len(face), np.nan)
    ok = np.flatnonzero(face >= 0)
    if len(ok) == 0 or len(scene.faces) == 0:
        return out
    f = face[ok]
    b = np.nan_to_num(bary[ok], nan=1.0 / 3.0)
    n = np.einsum("ij,ijk->ik", b, corner_normals(scene, crease_angle)[f])
    n /= np.maximum(np.linalg.norm(n, axis=1), 1e-300)[:, None]
    to_eye = scene.camera.eye_array - points[ok]
    # the side the eye sees: a back face's normal is turned round, as the regions' rays do
    n *= np.where(np.einsum("ij,ij->i", face_normals(scene)[f], to_eye) >= 0, 1.0, -1.0)[:, None]
    out[ok] = n @ scene_light(scene)
    return out
