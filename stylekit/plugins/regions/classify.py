"""Regions (stage 7): the classified planar map of the lit model (vector-art paper, 3.2).

Both algorithms build the same map -- the boundary curves of :mod:`.boundaries`, their
visible parts by ``exact`` visibility (through the visibility hook:
:func:`stylekit.dispatch.run_stage`), noded and polygonised by :mod:`.planarmap` -- and
differ in how a face of the map gets its class (the rules of :mod:`.shading`):

* ``raycast``: one ray at an interior point of each face, clear of its boundary (a
  cheap interior point, the pole of inaccessibility only where that one is not clear:
  :func:`sample_points`), the paper's reference method;
* ``raster``: the paper's accelerated variant: a class per pixel centre inside the face
  (one batch of rays over the model's pixels), the face takes the majority; a face with
  no pixel centre inside falls back to the ray at its sample point.

Neighbouring faces with the same class and material are then merged into one region,
and regions thinner than ``sliver`` px (inscribed radius) join the neighbour they share
most boundary with: near-coincident curves leave no specks.
"""
from __future__ import annotations

import time

import numpy as np
import shapely

from stylekit import hookimpl
from stylekit.dispatch import run_stage
from stylekit.geometry.shading import scene_light
from stylekit.plugins.regions.boundaries import boundary_curves
from stylekit.plugins.regions.planarmap import boundary_segments, faces, nearest_segments
from stylekit.plugins.regions.shading import Lighting, shade
from stylekit.model.regions import Regions, absorb
from stylekit.model.style import Choice
from stylekit.registry import Algorithm, Param


def lighting_of(ctx, normals: str, cast_shadows: bool, crease_angle: float = 134.0) -> Lighting:
    """The style's bands and specular threshold with the scene's light; ``normals``
    smooth, flat or creased (smooth, split at edges sharper than ``crease_angle``
    degrees, dihedral)."""
    spec = getattr(ctx.style, "regions", None)
    bands = tuple(sorted(float(b) for b in getattr(spec, "bands", ()) or ()))
    specular = getattr(spec, "specular", None)
    return Lighting(scene_light(ctx.scene), bands, normals != "flat", bool(cast_shadows),
                    None if specular is None else float(specular),
                    float(crease_angle) if normals == "creased" else None)


def visible_boundaries(ctx, lighting: Lighting, intersections: bool, stats=None):
    """The visible boundary pieces (Curves with ``screen`` px); ``stats`` (a dict)
    gets the candidate segment count and the seconds of both steps."""
    t0 = time.perf_counter()
    cand = boundary_curves(ctx, lighting.bands, lighting.light, lighting.smooth,
                           lighting.cast_shadows, lighting.specular, intersections,
                           lighting.crease)
    t1 = time.perf_counter()
    algo = ctx.registry.get("visibility", "exact")
    # no depth-step test: a silhouette that is not a depth step for a line drawing (a box
    # standing on a slab: the box's face meets the slab at the same depth) still separates
    # two surfaces, which may be shaded differently
    exact = Choice("exact", algo.resolve({"gap": 0.0}, "regions visibility 'exact'"))
    vis = run_stage(ctx, "visibility", cand, exact)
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


def _transposed(polys: np.ndarray) -> np.ndarray:
    return shapely.transform(polys, lambda c: c[:, ::-1])


def sample_points(polys: np.ndarray, clear: float = 0.1):
    """(R, 2) px interior sample points and (R,) their distance to the boundary, px (a
    lower bound on each polygon's inscribed radius).

    The interior point GEOS gives cheaply (the middle of the widest horizontal chord) is
    kept unless it lies closer than ``clear`` px to the boundary, and closer than area /
    perimeter (half the inscribed radius of a convex polygon; a sliver or a jagged face
    is not worth a search); then the better of the centroid (when inside) and the middle
    of the widest vertical chord, and only where neither is clear either, the pole of
    inaccessibility.  The isophotes are exact, so a point inside its face shades like
    the face: the pole's extra distance buys nothing, and most faces of the map are
    small, where the pole is the cost (knot2: 2.7K faces, 0.16 s of poles)."""
    if len(polys) == 0:
        return np.zeros((0, 2)), np.zeros(0)
    rings = shapely.boundary(polys)
    pos = shapely.point_on_surface(polys)
    d = np.nan_to_num(shapely.distance(pos, rings), nan=0.0)
    pt = np.zeros((len(polys), 2))
    ok = ~shapely.is_empty(pos)
    pt[ok] = shapely.get_coordinates(pos[ok])
    want = np.minimum(clear, shapely.area(polys) / np.maximum(shapely.length(polys), 1e-300))
    redo = np.flatnonzero(d < want)
    if len(redo):
        sub = polys[redo]
        alts = [shapely.centroid(sub),
                _transposed(shapely.point_on_surface(_transposed(sub)))]
        for alt in alts:
            da = np.where(shapely.contains(sub, alt), shapely.distance(alt, rings[redo]), 0.0)
            better = np.flatnonzero(np.nan_to_num(da, nan=0.0) > d[redo])
            if len(better):
                pt[redo[better]] = shapely.get_coordinates(alt[better])
                d[redo[better]] = da[better]
        redo = redo[d[redo] < want[redo]]
    if len(redo):
        pt[redo], d[redo] = poles(polys[redo])
    return pt, d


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


def merge_same(polys, cls, mat, points=None):
    """Union neighbouring faces of equal class and material; one Polygon per connected
    part, in a deterministic order (class, material, then position).  With ``points``
    (R, 2) px, one inside each face, also (R,) the index of the part each face went to
    (-1: in none, a degenerate face)."""
    key = np.char.add(np.char.add(cls.astype(str), "\x00"), mat.astype(str))
    out_p, out_c, out_m = [], [], []
    member = np.full(len(polys), -1)
    for k in np.unique(key):
        idx = np.flatnonzero(key == k)
        parts = shapely.get_parts(shapely.coverage_union_all(polys[idx]))
        parts = parts[shapely.get_type_id(parts) == 3]
        if points is not None and len(parts) == 1:
            member[idx] = len(out_p)
        elif points is not None:  # which part holds each face's interior point
            for j, part in enumerate(parts):
                inside = shapely.contains_xy(part, points[idx, 0], points[idx, 1])
                member[idx[inside]] = len(out_p) + j
        out_p.extend(parts)
        out_c.extend([cls[idx[0]]] * len(parts))
        out_m.extend([mat[idx[0]]] * len(parts))
    out = (np.asarray(out_p, dtype=object), np.asarray(out_c, dtype=object),
           np.asarray(out_m, dtype=object))
    return out if points is None else out + (member,)


def bounding_curves(polys: np.ndarray, segments: np.ndarray, seg_curve: np.ndarray,
                    tol: float, tree=None) -> list:
    """Per region, the sorted ids of the boundary curves its outline runs along (the
    curve of the segment nearest to each outline edge's middle, within ``tol`` px).
    ``tree``: an STRtree of the segments' LineStrings, if the caller has one."""
    if len(polys) == 0 or len(segments) == 0:
        return [np.zeros(0, np.int64) for _ in range(len(polys))]
    rings, owner = shapely.get_rings(polys, return_index=True)
    coords, which = shapely.get_coordinates(rings, return_index=True)
    # midpoints of the outline's edges (within one ring: consecutive coordinates)
    ring = which[1:] == which[:-1]
    mid = ((coords[1:] + coords[:-1]) / 2.0)[ring]
    qi, si = nearest_segments(mid, segments, tol, tree)
    region, curve = owner[which[1:][ring][qi]], seg_curve[si]
    keep = curve >= 0  # -1: the image frame
    span = max(int(curve.max()) + 1, 1) if len(curve) else 1
    pair = np.unique(region[keep].astype(np.int64) * span + curve[keep])
    region, curve = pair // span, pair % span
    cuts = np.searchsorted(region, np.arange(len(polys) + 1))
    return [curve[cuts[r]:cuts[r + 1]].astype(np.int64) for r in range(len(polys))]


def _thinner(polys: np.ndarray, width: float) -> np.ndarray:
    """(R,) bool: polygons whose inscribed radius is below ``width`` px (to 0.01 px).  A
    sample point that clear of the boundary proves the contrary cheaply; the fine pole
    of inaccessibility decides the rest."""
    out = np.zeros(len(polys), bool)
    check = np.flatnonzero(sample_points(polys)[1] < width)
    if len(check):
        out[check] = poles(polys[check], 0.01)[1] < width
    return out


def _thickest(member: np.ndarray, radius: np.ndarray, n: int) -> np.ndarray:
    """(n,) per region the face (index into ``member``, the region of each face, -1:
    none) with the largest inscribed ``radius``; -1 where a region has no face."""
    f = np.flatnonzero(member >= 0)
    best = np.full(n, -1)
    if len(f):
        order = np.lexsort((-radius[f], member[f]))  # per region, the thickest face first
        r_s, f_s = member[f][order], f[order]
        first = np.r_[True, r_s[1:] != r_s[:-1]]
        best[r_s[first]] = f_s[first]
    return best


def build(ctx, snap: float, close: float, sliver: float, normals: str, cast_shadows: bool,
          intersections: bool, method: str, crease_angle: float = 134.0) -> Regions:
    """The classified planar map (see the module docstring); ``method`` is ``raycast``
    or ``raster``."""
    lighting = lighting_of(ctx, normals, cast_shadows, crease_angle)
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
    lines = shapely.linestrings(segs)
    tree = shapely.STRtree(lines)  # for the gap connectors and the curve ids
    polys, stats = faces(segs, snap, close, lines, tree)
    pole, radius = sample_points(polys)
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
    merged, cls, mat, member = merge_same(polys, cls, mat, pole)
    # a merged region is at least as thick as its faces' sample clearance (a lower bound
    # of their inscribed radius): measure, finely, only the few where that is not enough
    best = _thickest(member, radius, len(merged))
    thin = np.where(best >= 0, radius[np.maximum(best, 0)], 0.0) < sliver
    if thin.any():
        thin[thin] = _thinner(merged[thin], sliver)
    merged, cls, mat, moved = absorb(merged, cls, mat, thin, index=True)
    fg = cls != "background"  # the map's faces off the model (and in its holes) go
    merged, cls, mat = merged[fg], cls[fg], mat[fg]
    renum = np.where(fg, np.cumsum(fg) - 1, -1)
    member = np.where(member >= 0, moved[np.maximum(member, 0)], -1)
    member = np.where(member >= 0, renum[np.maximum(member, 0)], -1)
    # each region's sample: the interior point of its thickest face (inside it, away
    # from its edges)
    best = _thickest(member, radius, len(merged))
    point = pole[np.maximum(best, 0)]
    at = {k: v[np.maximum(best, 0)] for k, v in shaded.items()}
    lost = np.flatnonzero((best < 0) | ~shapely.contains_xy(merged, point[:, 0], point[:, 1])) \
        if len(merged) else np.zeros(0, np.int64)
    if len(lost):  # only degenerate faces (a point on the edge): the region's own pole
        point[lost] = poles(merged[lost])[0]
        again = shade(ctx, point[lost], lighting)
        for k in at:
            at[k][lost] = again[k]
    polys = merged
    t3 = time.perf_counter()
    stats.update({"regions": int(len(polys)), "mesh_faces": int(len(ctx.scene.faces)),
                  "seconds_planar_map": t2 - t1, "seconds_classification": t3 - t2})
    return Regions(polys, cls, mat, at["depth"], at["ndotl"], at["face"], point,
                   bounding_curves(polys, segs, seg_curve, max(4 * snap, 1e-3), tree),
                   boundaries=vis, bands=lighting.bands, stats=stats)


def raycast(ctx, _curves, snap, close, sliver, normals, crease_angle, cast_shadows,
            intersections):
    """Planar map, one ray per face at an interior point clear of its boundary."""
    return build(ctx, snap, close, sliver, normals, cast_shadows, intersections, "raycast",
                 crease_angle)


def raster(ctx, _curves, snap, close, sliver, normals, crease_angle, cast_shadows,
           intersections):
    """Planar map, each face classified by the majority of its pixel centres."""
    return build(ctx, snap, close, sliver, normals, cast_shadows, intersections, "raster",
                 crease_angle)


_PARAMS = (
    Param("snap", "float", 1e-3, "px", 1e-6, 1.0,
          "snap-rounding grid of the planar map: curves closer than this merge"),
    Param("close", "float", 8.0, "px", 0.0, 50.0,
          "a curve end is joined to the curve ahead of it within this distance"),
    Param("sliver", "float", 0.25, "px", 0.0, 10.0,
          "regions thinner than this (inscribed radius) join their main neighbour"),
    Param("normals", "choice", "creased", "", doc="smooth (interpolated vertex normals: "
          "smooth isophotes), flat (face normals: band edges on mesh edges) or creased "
          "(smooth, split at sharp edges: a box's faces stay flat, a sphere smooth)",
          choices=("smooth", "flat", "creased")),
    Param("crease_angle", "float", 134.0, "deg", 0.0, 180.0,
          "with normals = creased, an edge splits the normals when its dihedral angle is "
          "below this (180 = flat; the crease contour's rule)"),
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
                  "and shadow contours; each face classified by one ray at an interior "
                  "point clear of its boundary (lit bands, shaded, shadow, specular).",
                  implied=True),
        Algorithm("regions", "raster", raster, _PARAMS,
                  "The same planar map, each face classified by the majority of the pixel "
                  "centres inside it (the paper's accelerated variant)."),
    ]
