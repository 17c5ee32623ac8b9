"""Which screen points the object covers: the camera ray through each misses the scene or
hits it.  The outline chains (is the background beside this segment?) and the ribbons'
gap filling (is this hole on the object?) ask the same question of the same rays.
"""
from __future__ import annotations

import numpy as np

from stylekit.geometry.raycast import caster
from stylekit.model.camera import pixel_targets


def covered(ctx, screen: np.ndarray) -> np.ndarray:
    """(M,) bool: the camera ray through each screen point (M, 2) px hits the scene (of
    ``ctx``: a render's context)."""
    cam = ctx.scene.camera
    ok = np.all(np.isfinite(screen), axis=1)
    out = np.zeros(len(screen), bool)
    if ok.any():
        face, _ = caster(ctx.scene).first_hit(cam.eye, pixel_targets(cam, screen[ok], 1.0),
                                              tmax=np.inf)
        out[ok] = face >= 0
    return out
