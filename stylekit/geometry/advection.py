"""Curves of an earlier frame carried into the current one by the mesh motion.

A curve point lies on a face at barycentric coordinates (its ``face`` and ``bary``
back-references), so its world position in another frame of the same topology is those
coordinates applied to the face's vertices there, projected with that frame's camera
(ribbons paper section 3.2).  Orientation (the previous frame's normal sides) and
chaining (the previous frame's chain identities) both start from here.
"""
from __future__ import annotations

import numpy as np

from stylekit.geometry.raycast import caster
from stylekit.model.curves import Curves

#: Carried points hidden by more than this fraction of the scene's bounding radius are
#: dropped (see :func:`advect`).
HIDDEN = 0.01


def advect(curves: Curves, scene, hidden: float | None = HIDDEN) -> tuple[np.ndarray, np.ndarray]:
    """Where ``curves`` (from an earlier frame) lie in ``scene``'s frame.

    Each point's new world position is its ``bary`` applied to the current vertices of
    its ``face``; it is projected with ``scene.camera``.

    :param hidden: a carried point behind a surface by more than this fraction of the
        scene's bounding radius (one camera ray) is dropped: it would match the curves
        of whatever now hides it.  None keeps hidden points.
    :returns: ``screen`` (N, 2) px and ``ok`` (N,) bool: the point has a face of this
        mesh, lies in front of the camera and is not hidden (elsewhere ``screen`` is
        NaN).
    """
    n = curves.n_points
    screen = np.full((n, 2), np.nan)
    face = curves.attrs.get("face")
    bary = curves.attrs.get("bary")
    ok = np.zeros(n, bool)
    if n == 0 or face is None or bary is None:
        return screen, ok
    ok = (face >= 0) & (face < len(scene.faces)) & np.all(np.isfinite(bary), axis=1)
    idx = np.flatnonzero(ok)
    world = np.einsum("nk,nkj->nj", bary[idx], scene.vertices[scene.faces[face[idx]]])
    s, z = scene.camera.project(world)
    keep = (z > 0) & np.all(np.isfinite(s), axis=1)
    if hidden is not None and keep.any():
        cam = scene.camera
        hit, t = caster(scene).first_hit(cam.eye, world[keep], tmax=np.inf)
        # t is 1 at the point itself; a hit nearer by more than the gap hides it
        gap = hidden * scene.bounding_sphere()[1]
        behind = (hit >= 0) & (t * z[keep] < z[keep] - gap)
        keep[np.flatnonzero(keep)[behind]] = False
    screen[idx[keep]] = s[keep]
    ok[idx[~keep]] = False
    return screen, ok
