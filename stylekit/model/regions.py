"""The regions stage's output: a planar map of classified, filled-region polygons.

A :class:`Regions` is what the vector-art paper (Eisemann et al., section 3.2) calls the
planar map after classification: polygons in screen pixels (x right, y down) that do not
overlap and whose union is the model's image-space footprint inside the picture (the
background, holes included, is left out), each with a shading class, a material, a
depth, and the ids of the boundary curves that bound it.  Stylize draws them (fills, patterns,
outlines); ``--dump`` writes them.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import shapely

#: Region classes in drawing order, bottom first: a lit band ``lit-N`` (0 darkest) sits
#: where ``lit`` is; ``specular`` is drawn over the lit bands.
CLASS_ORDER = ("background", "shadow", "shaded", "lit", "specular")


def class_rank(name: str) -> tuple:
    """Stacking key of a region class: (rank in :data:`CLASS_ORDER`, band)."""
    base, _, band = name.partition("-")
    return (CLASS_ORDER.index(base) if base in CLASS_ORDER else len(CLASS_ORDER),
            int(band) if band.isdigit() else 0)


@dataclass
class Regions:
    """R classified regions of one frame.

    :param polygons: (R,) shapely Polygons in px (holes allowed), non-overlapping.
    :param region_class: (R,) class names: ``lit``, ``lit-N``, ``shaded``, ``shadow``,
        or ``specular`` (``background`` only in a third-party algorithm's output).
    :param material: (R,) material name of the surface each region shows.
    :param depth: (R,) camera depth of the region's sample point, world units (inf on
        background).
    :param ndotl: (R,) n . l at the sample point (nan on background).
    :param face: (R,) global face id the sample ray hit (-1 on background).
    :param point: (R, 2) the sample point in px (an interior point far from the boundary).
    :param curves: (R,) int64 arrays: ids (into ``boundaries``) of the curves bounding
        each region.
    :param boundaries: the visible boundary curves the map was built from
        (:class:`stylekit.model.curves.Curves`, with ``screen`` px).
    :param bands: the lit band thresholds of n . l, ascending.
    :param stats: counts and seconds per step (segments, crossings, regions, ...).
    """

    polygons: np.ndarray
    region_class: np.ndarray
    material: np.ndarray
    depth: np.ndarray
    ndotl: np.ndarray
    face: np.ndarray
    point: np.ndarray
    curves: list
    boundaries: object = None
    bands: tuple = ()
    stats: dict = field(default_factory=dict)

    def __post_init__(self):
        # plain str arrays, not object arrays of shared str: the same map pickles to the
        # same bytes after a round trip (object sharing changes pickle's memo)
        self.region_class = np.asarray(self.region_class, dtype=str)
        self.material = np.asarray(self.material, dtype=str)

    def __len__(self) -> int:
        return len(self.polygons)

    def area(self) -> np.ndarray:
        """(R,) area of each region, px^2."""
        return shapely.area(self.polygons) if len(self) else np.zeros(0)

    def classes(self) -> list:
        """The classes present, in drawing order (bottom first)."""
        return sorted(set(self.region_class.tolist()), key=class_rank)

    def to_json(self, decimals: int = 3) -> dict:
        """JSON-ready dict: per region its class, material, depth, area and rings (px)."""
        out = []
        for i, poly in enumerate(self.polygons):
            rings = [poly.exterior, *poly.interiors]
            out.append({
                "class": str(self.region_class[i]), "material": str(self.material[i]),
                "depth": None if not np.isfinite(self.depth[i]) else round(float(self.depth[i]), 6),
                "area": round(float(poly.area), decimals),
                "curves": [int(c) for c in self.curves[i]],
                "rings": [np.round(np.asarray(r.coords), decimals).tolist() for r in rings],
            })
        return {"bands": list(self.bands), "regions": out,
                "stats": {k: (round(v, 6) if isinstance(v, float) else v)
                          for k, v in sorted(self.stats.items())}}


def absorb(polys: np.ndarray, cls: np.ndarray, mat: np.ndarray, small: np.ndarray,
           index: bool = False):
    """Merge each region where ``small`` (R,) bool into the region it shares the longest
    boundary with; regions touching only small ones stay.  Polygons in px; returns the
    new (polygons, classes, materials), and with ``index`` also (R,) the new index of
    each old region (an absorbed one: that of the region it joined)."""
    thin = np.flatnonzero(small)
    same = (polys, cls, mat) + ((np.arange(len(polys)),) if index else ())
    if len(thin) == 0 or len(polys) < 2:
        return same
    solid = np.setdiff1d(np.arange(len(polys)), thin)
    tree = shapely.STRtree(polys[solid])
    si, ti = tree.query(polys[thin], predicate="intersects")
    if len(si) == 0:
        return same
    shared = shapely.length(shapely.intersection(shapely.boundary(polys[thin[si]]),
                                                 shapely.boundary(polys[solid[ti]])))
    order = np.lexsort((-shared, si))
    si, ti, shared = si[order], ti[order], shared[order]
    best = np.r_[True, si[1:] != si[:-1]] & (shared > 0)
    target = {}
    for s, t in zip(si[best], ti[best]):
        target.setdefault(int(solid[t]), []).append(int(thin[s]))
    gone = set()
    polys = polys.copy()
    for t in sorted(target):
        members = [t] + target[t]
        merged = shapely.get_parts(shapely.coverage_union_all(polys[members]))
        merged = merged[shapely.get_type_id(merged) == 3]
        polys[t] = merged[np.argmax(shapely.area(merged))] if len(merged) > 1 else merged[0]
        gone.update(target[t])
    keep = np.array([i not in gone for i in range(len(polys))])
    if not index:
        return polys[keep], cls[keep], mat[keep]
    new = np.cumsum(keep) - 1
    for t, members in target.items():
        new[members] = new[t]
    return polys[keep], cls[keep], mat[keep], new
