"""Tolerances shared by several stages, in one documented place."""
from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Tolerances:
    """Numeric thresholds; each default says why it is what it is."""

    #: Faces whose area is below this fraction of the squared bounding-box diagonal are
    #: degenerate: their normal is noise, so they would create false silhouettes.
    degenerate_area: float = 1e-14
    #: Occluders closer than this many pixel footprints (depth / focal length) in front of a
    #: curve point do not hide it, and a silhouette is a depth step only when the surfaces
    #: either side differ by more: the same rule as the oracle's ``vis_tau``/``depth_tau``,
    #: and a pixel is the finest thing a drawing can show.
    visibility_depth_px: float = 1.0
    #: Near plane as a fraction of the distance to the scene: points in front of it are not
    #: drawn (their projection is unstable).
    near_fraction: float = 1e-4


TOL = Tolerances()
