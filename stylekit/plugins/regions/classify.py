"""Regions (stage 7): the classified planar map of the lit model (vector-art paper, 3.2).

Both algorithms build the same map -- the boundary curves of :mod:`.boundaries`, their
visible parts by ``exact`` visibility, noded and polygonised by :mod:`.planarmap` -- and
differ in how a face of the map gets its class (the rules of :mod:`.shading`):

* ``raycast``: one ray at each face's pole of inaccessibility (the interior point
  farthest from its boundary), the paper's reference method;
* ``raster``: the paper's accelerated variant: a class per pixel centre inside the face
  (one batch of rays over the model's pixels), the face takes the majority; a face with
  no pixel centre inside falls back to its pole's ray.

Neighbouring faces with the same class and material are then merged into one region,
and regions thinner than ``sliver`` px (inscribed radius) join the neighbour they share
most boundary with: near-coincident curves leave no specks.
"""
from __future__ import annotations

import time

import numpy as np
import shapely

from stylekit import hookimpl
from stylekit.plugins.regions.boundaries import boundary_curves, scene_light
from stylekit.plugins.regions.planarmap import boundary_segments, faces
from stylekit.plugins.regions.shading import Lighting, shade
from stylekit.regions import Regions, absorb
from stylekit.registry import Algorithm, Param


def lighting_of(ctx, normals: str, cast_shadows: bool) -> Lighting:
    """The style's bands and specular threshold with the scene's light."""
    spec = getattr(ctx.style, "regions", None)
    bands = tuple(sorted(float(b) for b in getattr(spec, "bands", ()) or ()))
    specular = getattr(spec, "specular", None)
    return Lighting(scene_light(ctx.scene), bands, normals == "smooth", bool(cast_shadows),
                    None if specular is None else float(specular))


def visible_boundaries(ctx, lighting: Lighting, intersections: bool, stats=None):
    """The visible boundary pieces (Curves with ``screen`` px); ``stats`` (a dict)
    gets the candidate segment count and the seconds of both steps."""
    t0 = time.perf_counter()
    cand = boundary_curves(ctx, lighting.bands, lighting.light, lighting.smooth,
                           lighting.cast_shadows, lighting.specular, intersections)
    t1 = time.perf_counter()
    algo = ctx.registry.get("visibility", "exact")
    # no depth-step test: a silhouette that is not a depth step for a line drawing (a box
    # standing on a slab: the box's face meets the slab at the same depth) still separates
    # two surfaces, which may be shaded differently
    vis = algo.fn(ctx, cand, **algo.resolve({"gap": 0.0}, "regions visibility 'exact'"))
    if stats is not None:
        stats.update({"candidate_segments": int(cand.n_points - cand.n_curves),
                      "seconds_contours": t1 - t0,
                      "seconds_visibility": time.perf_counter() - t1})
    return vis


def poles(polys: np.ndarray, tolerance: float = 0.05) -> tuple[np.ndarray, np.ndarray]:
    """(R, 2) px interior points farthest from each polygon's boundary (to
    ``tolerance`` px) and (R,) their distance to it, px."""
    if len(polys) == 0:
        return np.zeros((0, 2)), np.zeros(0)
    mic = shapely.maximum_inscribed_circle(polys, tolerance)
    c = shapely.get_coordinates(mic).reshape(-1, 2, 2)
    return c[:, 0], np.linalg.norm(c[:, 1] - c[:, 0], axis=1)


def pixel_classes(ctx, polys: np.ndarray, lighting: Lighting) -> list:
    """Per polygon, the class of every pixel centre inside it (one ray batch)."""
    xs, owner = [], []
    for i, p in enumerate(polys):
        x0, y0, x1, y1 = p.bounds
        gx = np.arange(np.floor(x0 - 0.5), np.ceil(x1 - 0.5) + 1) + 0.5
        gy = np.arange(np.floor(y0 - 0.5), np.ceil(y1 - 0.5) + 1) + 0.5
        X, Y = np.meshgrid(gx, gy)
        X, Y = X.ravel(), Y.ravel()
        inside = shapely.contains_xy(p, X, Y)
        if inside.any():
            xs.append(np.stack([X[inside], Y[inside]], axis=1))
            owner.append(np.full(int(inside.sum()), i))
    out = [np.zeros(0, object) for _ in range(len(polys))]
    if not xs:
        return out
    pts, owner = np.concatenate(xs), np.concatenate(owner)
    cls = shade(ctx, pts, lighting)["cls"]
    cuts = np.r_[0, np.flatnonzero(owner[1:] != owner[:-1]) + 1, len(owner)]
    for a, b in zip(cuts[:-1], cuts[1:]):
        out[owner[a]] = cls[a:b]
    return out


def _majority(values: np.ndarray) -> str:
    names, counts = np.unique(values.astype(str), return_counts=True)
    return str(names[np.argmax(counts)])  # ties: the first name in sorted order


def merge_same(polys, cls, mat) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Union neighbouring faces of equal class and material; one Polygon per connected
    part, in a deterministic order (class, material, then position)."""
    key = np.char.add(np.char.add(cls.astype(str), "\x00"), mat.astype(str))
    out_p, out_c, out_m = [], [], []
    for k in np.unique(key):
        idx = np.flatnonzero(key == k)
        parts = shapely.get_parts(shapely.coverage_union_all(polys[idx]))
        parts = parts[shapely.get_type_id(parts) == 3]
        out_p.extend(parts)
        out_c.extend([cls[idx[0]]] * len(parts))
        out_m.extend([mat[idx[0]]] * len(parts))
    return (np.asarray(out_p, dtype=object), np.asarray(out_c, dtype=object),
            np.asarray(out_m, dtype=object))


def bounding_curves(polys: np.ndarray, segments: np.ndarray, seg_curve: np.ndarray,
                    tol: float) -> list:
    """Per region, the sorted ids of the boundary curves its outline runs along."""
    if len(polys) == 0 or len(segments) == 0:
        return [np.zeros(0, np.int64) for _ in range(len(polys))]
    coords, which = shapely.get_coordinates(shapely.boundary(polys), return_index=True)
    # midpoints of the outline's edges (within one ring: consecutive coordinates)
    mid = (coords[1:] + coords[:-1]) / 2.0
    w = which[1:][which[1:] == which[:-1]]
    mid = mid[which[1:] == which[:-1]]
    tree = shapely.STRtree(shapely.linestrings(segments))
    qi, si = tree.query_nearest(shapely.points(mid), max_distance=tol, all_matches=False)
    out = [set() for _ in range(len(polys))]
    for r, c in zip(w[qi].tolist(), seg_curve[si].tolist()):
        if c >= 0:  # -1: the image frame
            out[r].add(c)
    return [np.asarray(sorted(s), np.int64) for s in out]


def _members(regions: np.ndarray, pole: np.ndarray, radius: np.ndarray):
    """For merged ``regions``, which face (by its ``pole`` inside it) each face went to,
    and per region its face with the largest inscribed ``radius``."""
    tree = shapely.STRtree(regions)
    fi, ri = tree.query(shapely.points(pole), predicate="within")
    member = np.full(len(pole), -1)
    member[fi] = ri
    best = np.full(len(regions), -1)
    order = np.lexsort((-radius[fi], ri))  # per region, the thickest face first
    ri_s, fi_s = ri[order], fi[order]
    first = np.r_[True, ri_s[1:] != ri_s[:-1]] if len(ri_s) else np.zeros(0, bool)
    best[ri_s[first]] = fi_s[first]
    return member, best


def build(ctx, snap: float, close: float, sliver: float, normals: str, cast_shadows: bool,
          intersections: bool, method: str) -> Regions:
    """The classified planar map (see the module docstring); ``method`` is ``raycast``
    or ``raster``."""
    lighting = lighting_of(ctx, normals, cast_shadows)
    timing = {}
    vis = visible_boundaries(ctx, lighting, intersections, timing)
    t1 = time.perf_counter()
    segs, seg_curve = boundary_segments(vis)
    # the image frame closes the regions of a model larger than the picture (boundary
    # curves run on past it and stop open); faces outside the frame are left out
    W, H = ctx.scene.camera.width, ctx.scene.camera.height
    corners = np.array([[0.0, 0.0], [W, 0.0], [W, H], [0.0, H], [0.0, 0.0]])
    segs = np.concatenate([segs, np.stack([corners[:-1], corners[1:]], axis=1)])
    seg_curve = np.r_[seg_curve, np.full(4, -1)]
    polys, stats = faces(segs, snap, close)
    pole, radius = poles(polys)
    inside = (pole[:, 0] > 0) & (pole[:, 0] < W) & (pole[:, 1] > 0) & (pole[:, 1] < H)
    polys, pole, radius = polys[inside], pole[inside], radius[inside]
    stats.update(timing)
    t2 = time.perf_counter()
    shaded = shade(ctx, pole, lighting)
    cls = shaded["cls"]
    if method == "raster":
        per_pixel = pixel_classes(ctx, polys, lighting)
        cls = np.array([_majority(v) if len(v) else c for v, c in zip(per_pixel, cls)],
                       dtype=object)
    names = np.asarray(ctx.scene.material_names + [""], dtype=object)
    mat = names[np.where(shaded["face"] >= 0,
                         ctx.scene.face_material[np.maximum(shaded["face"], 0)], -1)]
    merged, cls, mat = merge_same(polys, cls, mat)
    # a merged region is only as thin as its thickest face, or thicker: measure only the
    # few whose faces are all thin
    member, best = _members(merged, pole, radius)
    thin = np.where(best >= 0, radius[np.maximum(best, 0)], 0.0) < sliver
    if thin.any():
        thin[thin] = poles(merged[thin])[1] < sliver
    merged, cls, mat = absorb(merged, cls, mat, thin)
    fg = cls != "background"  # the map's faces off the model (and in its holes) go
    merged, cls, mat = merged[fg], cls[fg], mat[fg]
    # each region's sample: the pole of its thickest face (inside it, far from its edges)
    member, best = _members(merged, pole, radius)
    point = pole[np.maximum(best, 0)]
    at = {k: v[np.maximum(best, 0)] for k, v in shaded.items()}
    lost = np.flatnonzero(best < 0)
    if len(lost):  # only degenerate faces (a pole on the edge): the region's own pole
        point[lost] = poles(merged[lost])[0]
        again = shade(ctx, point[lost], lighting)
        for k in at:
            at[k][lost] = again[k]
    polys = merged
    t3 = time.perf_counter()
    stats.update({"regions": int(len(polys)), "mesh_faces": int(len(ctx.scene.faces)),
                  "seconds_planar_map": t2 - t1, "seconds_classification": t3 - t2})
    return Regions(polys, cls, mat, at["depth"], at["ndotl"], at["face"], point,
                   bounding_curves(polys, segs, seg_curve, max(4 * snap, 1e-3)),
                   boundaries=vis, bands=lighting.bands, stats=stats)


def raycast(ctx, _curves, snap, close, sliver, normals, cast_shadows, intersections):
    """Planar map, one ray per face at its pole of inaccessibility."""
    return build(ctx, snap, close, sliver, normals, cast_shadows, intersections, "raycast")


def raster(ctx, _curves, snap, close, sliver, normals, cast_shadows, intersections):
    """Planar map, each face classified by the majority of its pixel centres."""
    return build(ctx, snap, close, sliver, normals, cast_shadows, intersections, "raster")


_PARAMS = (
    Param("snap", "float", 1e-3, "px", 1e-6, 1.0,
          "snap-rounding grid of the planar map: curves closer than this merge"),
    Param("close", "float", 8.0, "px", 0.0, 50.0,
          "a curve end is joined to the curve ahead of it within this distance"),
    Param("sliver", "float", 0.25, "px", 0.0, 10.0,
          "regions thinner than this (inscribed radius) join their main neighbour"),
    Param("normals", "choice", "smooth", "", doc="smooth (interpolated vertex normals: "
          "smooth isophotes) or flat (face normals: band edges on mesh edges)",
          choices=("smooth", "flat")),
    Param("cast_shadows", "bool", True, "", doc="classify cast shadows (shadow rays) and "
          "bound them by cast-shadow contours"),
    Param("intersections", "bool", True, "", doc="bound regions by the curves where "
          "surfaces cross"),
)


@hookimpl
def stylekit_register_algorithms():
    return [
        Algorithm("regions", "raycast", raycast, _PARAMS,
                  "Planar map of the visible silhouettes, borders, intersections, isophotes "
                  "and shadow contours; each face classified by one ray at its pole of "
                  "inaccessibility (lit bands, shaded, shadow, specular)."),
        Algorithm("regions", "raster", raster, _PARAMS,
                  "The same planar map, each face classified by the majority of the pixel "
                  "centres inside it (the paper's accelerated variant)."),
    ]
