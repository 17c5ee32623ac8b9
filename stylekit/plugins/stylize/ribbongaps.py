"""Gaps left inside a layer's ribbons: white slivers, lenses and star arms.

Trimming cuts each ribbon where it would overlap another, and its rules (medial axis,
depth, T-junctions) do not always meet exactly: where several ribbons close round a
narrow region (between a cow's tail and its leg, inside an ear, where a knot's tube
passes behind itself) they can leave a hole between them of white slivers and
star-shaped arms that no ribbon covers.  An artist fills such a gap with the ribbon's
colour.  Here, for the union of a layer's ribbon polygons (both sides), every hole
narrower than :data:`REACH` ribbon widths across (its largest inscribed circle's
diameter, px: two facing ribbons of that width would have covered it) is filled by the
ribbon pieces round it, each taking the part of it nearer its own border than any
other's and reaching :data:`SEAM` px over the borders it meets (each ribbon goes on to
meet the next half way, as trimming meant it to: which colour fills where changes as
little from frame to frame as the ribbons do).  Only holes on the object are filled: a
hole where the background shows through (a gap between two bones, between a leg and the
body) is a gap the drawing shows, narrow or not.  The lines drawn through a
hole stay in sight: the fill leaves :data:`LINE` px either side of every curve open (the
lines are drawn below the ribbons).  A hole that lies mostly along the drawn curves
(:data:`ON_CURVE` of its border within :data:`NEAR` px of one: a small closed loop's
inside, which no ribbon faces) is left as it is.
"""
from __future__ import annotations

import numpy as np

from stylekit.geometry.polyline import segment_samples

#: holes narrower across than this many ribbon widths are filled
REACH = 1.5
#: a hole with at least this share of its border on a drawn curve is a loop's inside
ON_CURVE = 0.9
#: px: a border point this close to a curve point lies on the curve
NEAR = 0.6
#: px^2: fill parts smaller than this are dropped (rounding specks)
SPECK = 0.05
#: px: the fill stays this far from every curve (half the default 1 px line)
LINE = 0.5
#: px: each share of a fill reaches this far over the borders it meets: two polygons that
#: only abut show a light hairline between them where the renderer anti-aliases both
SEAM = 0.25


def filled_gaps(items: list, width: float, curve_points: np.ndarray, on_object) -> list:
    """``items`` (ribbon :class:`~stylekit.model.drawing.Polygon` items, px) with the
    narrow parts of the holes between them filled (see the module docstring); ``width``
    px: the widest ribbon the layer draws; ``curve_points`` (K, 2) px: points along the
    drawn curves, at most 0.5 px apart; ``on_object``: (M, 2) screen px -> (M,) bool,
    whether the object covers each point."""
    import shapely
    from scipy.spatial import cKDTree
    from shapely.ops import polylabel

    if len(items) < 1 or width <= 0:
        return items
    polys = [shapely.Polygon(it.points, list(it.holes) or None) for it in items]  # valid
    union = shapely.union_all(polys)
    tree = cKDTree(curve_points) if len(curve_points) else None
    fills = []
    for g in getattr(union, "geoms", [union]):
        if g.geom_type != "Polygon":
            continue
        rings = list(g.interiors)
        for i, ring in enumerate(rings):
            hole = shapely.Polygon(ring)
            if hole.area <= SPECK or not hole.is_valid:
                continue
            pole = polylabel(hole, 0.1)
            if 2 * hole.exterior.distance(pole) >= REACH * width or \
                    not on_object(np.array([pole.coords[0]]))[0]:
                continue
            if tree is not None and _on_curve(hole, tree) >= ON_CURVE:
                continue
            thin = hole
            lines = _lines_in(hole, curve_points)
            if lines is not None:
                thin = thin.difference(lines)
            # a share reaches over the ribbons round its hole, never past them
            reach = shapely.Polygon(g.exterior, rings[:i] + rings[i + 1:])
            reach = reach if lines is None else reach.difference(lines)
            fills.extend((p, reach) for p in getattr(thin, "geoms", [thin])
                         if p.geom_type == "Polygon" and p.area > SPECK)
    if not fills:
        return items
    index = shapely.STRtree(polys)
    changed = set()
    for part, reach in fills:
        for k, share in _shares(part, polys, index.query(part.buffer(0.01))):
            # over its neighbours' borders (no hairline seam), within the ribbons round
            # its hole and clear of the lines through it
            merged = polys[k].union(share.buffer(SEAM).intersection(reach))
            if merged.geom_type == "Polygon" and merged.is_valid:
                polys[k] = merged
                changed.add(k)
    for k in sorted(changed):
        it, poly = items[k], shapely.geometry.polygon.orient(polys[k])  # ccw, y up
        it.points = np.asarray(poly.exterior.coords)[:-1]
        it.holes = tuple(np.asarray(h.coords)[:-1] for h in poly.interiors)
        if it.holes:
            it.paint["fill-rule"] = "evenodd"
    return items


def _shares(part, polys: list, near) -> list:
    """``[(piece index, polygon)]``: ``part`` (a fill) cut between the pieces ``near`` it
    (indices into ``polys``) by nearest border: the Voronoi cells of points every 0.5 px
    along each piece's border where it meets ``part``, joined per piece."""
    import shapely

    grown = part.buffer(0.05)
    pts, owner = [], []
    for k in np.asarray(near).tolist():
        border = polys[k].boundary.intersection(grown)
        if border.is_empty:
            continue
        xy = shapely.get_coordinates(shapely.segmentize(border, 0.5))
        pts.append(xy)
        owner.append(np.full(len(xy), k))
    if not pts:
        return []
    owner = np.concatenate(owner)
    if len(np.unique(owner)) == 1:
        return [(int(owner[0]), part)]
    points = shapely.points(np.concatenate(pts))
    cells = list(shapely.voronoi_polygons(shapely.multipoints(points),
                                          extend_to=part.buffer(1.0)).geoms)
    inside, cell = shapely.STRtree(cells).query(points, predicate="within")
    of_cell = np.full(len(cells), -1)
    of_cell[cell] = owner[inside]
    out = []
    for k in np.unique(owner).tolist():
        mine = [cells[c] for c in np.flatnonzero(of_cell == k)]
        share = shapely.union_all(mine).intersection(part) if mine else None
        for g in getattr(share, "geoms", [share]) if share is not None else []:
            if g.geom_type == "Polygon" and g.area > SPECK:
                out.append((k, g))
    return out


def _lines_in(hole, curve_points: np.ndarray):
    """The drawn curves' points inside ``hole``'s box, each grown by :data:`LINE` px
    (None: there are none)."""
    import shapely

    x0, y0, x1, y1 = hole.bounds
    m = LINE + 1.0
    box = (curve_points[:, 0] >= x0 - m) & (curve_points[:, 0] <= x1 + m) & \
        (curve_points[:, 1] >= y0 - m) & (curve_points[:, 1] <= y1 + m)
    if not box.any():
        return None
    return shapely.union_all(shapely.buffer(shapely.points(curve_points[box]), LINE,
                                            quad_segs=4))


def _on_curve(hole, tree) -> float:
    """Share of ``hole``'s border (px) within :data:`NEAR` px of a curve point."""
    ring = np.asarray(hole.exterior.coords)
    mid, w = segment_samples(ring[:-1], ring[1:], 0.25, 0.5)
    d, _ = tree.query(mid)
    return float(w[d <= NEAR].sum() / max(w.sum(), 1e-300))
