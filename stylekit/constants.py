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


#: Largest coordinate magnitude of a mesh, world units.  Areas are world^2 and their
#: squared lengths world^4 (face normals, the degenerate-face test), which must stay well
#: inside float64's 1.8e308; 1e64^4 = 1e256 leaves room for the products around them.
MAX_COORDINATE = 1e64
#: Smallest size of a scene (the longest side of its bounding box), world units: below
#: it the same world^4 products underflow float64's 2.2e-308 and every face looks
#: degenerate.
MIN_EXTENT = 1e-64
#: Farthest a camera may be from the scene's centre, in scene radii: the ray caster works
#: in float32 (at most 3.4e38) in units of the scene's size, and from further than this
#: the whole scene is far below a pixel anyway.
MAX_VIEW_DISTANCE = 1e30
