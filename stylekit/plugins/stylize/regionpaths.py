"""SVG path data for region outlines: polylines, or Bezier curves fitted once per arc.

With a fitting tolerance, every ring is cut at its junctions (vertices where three or
more regions meet, or where the neighbour on the other side changes) into arcs; each
arc is fitted once (:func:`stylekit.geometry.bezier.fit_polyline`, corners kept) and
both regions along it use the same curve, reversed on one side, so fitted neighbours
still share their boundary exactly.  ``sloppy`` instead fits each region on its own and
moves its control points by seeded noise of that size (px): the paper's loose,
misaligned look.
"""
from __future__ import annotations

import numpy as np
import shapely

from stylekit.geometry.bezier import fit_polyline, fit_shared, path_data as bezier_data

_DECIMALS = 3


def _polyline(ring: np.ndarray) -> str:
    f = f"%.{_DECIMALS}f,%.{_DECIMALS}f"
    pts = ring[:-1] if len(ring) > 1 and np.all(ring[0] == ring[-1]) else ring
    return ("M" + f + (" L" + f) * (len(pts) - 1) + " Z") % tuple(pts.ravel().tolist())


def _rings(poly) -> list:
    """Every ring (exteriors and holes) of a Polygon or MultiPolygon, as (n, 2) px."""
    return [np.asarray(r.coords) for part in shapely.get_parts(poly)
            for r in (part.exterior, *part.interiors)]


def ring_paths(ctx, polys: np.ndarray, fit: float, sloppy: float) -> list:
    """Per polygon (px), its path data (all rings; fill it even-odd)."""
    if fit <= 0 and sloppy <= 0:
        return [" ".join(_polyline(r) for r in _rings(p)) for p in polys]
    tol = fit if fit > 0 else 0.5
    if sloppy > 0:
        out = []
        for p in polys:
            key = tuple(np.round(p.representative_point().coords[0], 1).tolist())
            rng = ctx.rng("sloppy", key)
            parts = []
            for r in _rings(p):
                seg = fit_polyline(r[:-1], closed=True, tolerance=tol)
                seg = seg + rng.normal(0.0, sloppy / 2.0, (1, 1, 2))  # the whole ring moves
                seg[:, 1:3] += rng.normal(0.0, sloppy / 2.0, seg[:, 1:3].shape)
                seg[1:, 0] = seg[:-1, 3]
                seg[0, 0] = seg[-1, 3]
                parts.append(bezier_data(seg, True, _DECIMALS))
            out.append(" ".join(parts))
        return out
    return _shared_fit(polys, tol)


def _vertex_keys(pts: np.ndarray) -> list:
    """Hashable keys of (n, 2) px vertices, equal for vertices within 1e-6 px."""
    return [tuple(v) for v in np.round(pts / 1e-6).astype(np.int64).tolist()]


def _shared_fit(polys: np.ndarray, tol: float) -> list:
    """Fit every boundary arc once; assemble each ring from its arcs."""
    rings = [(i, r) for i, p in enumerate(polys) for r in _rings(p)]
    # how many rings pass through each vertex, and with which neighbours around it
    owners: dict = {}
    keys = []
    for i, r in rings:
        k = _vertex_keys(r[:-1])
        keys.append(k)
        for v in k:
            owners.setdefault(v, set()).add(i)
    edge_owner: dict = {}
    for (i, _), k in zip(rings, keys):
        for a, b in zip(k, k[1:] + k[:1]):
            edge_owner.setdefault(frozenset((a, b)), set()).add(i)
    # pass 1: every ring as a list of (arc key, reversed?) pieces; each arc listed once
    todo: dict = {}  # key -> (points, closed)
    plan = []  # per ring: (region, [(key, reverse, align_pts)])
    for ri, (i, r) in enumerate(rings):
        k = keys[ri]
        n = len(k)
        pts = r[:-1]
        # a junction: more than two regions meet, or the far side changes along the ring
        side = [frozenset(edge_owner[frozenset((k[j], k[(j + 1) % n]))] - {i})
                for j in range(n)]
        junction = [j for j in range(n) if len(owners[k[j]]) > 2 or side[j] != side[j - 1]]
        if not junction:
            key = ("ring", frozenset(k))
            todo.setdefault(key, (pts, True))
            plan.append((i, [(key, False, pts)]))
            continue
        pieces = []
        for a, b in zip(junction, junction[1:] + [junction[0] + n]):
            idx = np.arange(a, b + 1) % n
            fwd = (k[idx[0]], k[idx[-1]], len(idx), k[idx[len(idx) // 2]])
            rev = (k[idx[-1]], k[idx[0]], len(idx), k[idx[len(idx) // 2]])
            if rev in todo and fwd not in todo:
                pieces.append((rev, True, None))
            else:
                todo.setdefault(fwd, (pts[idx], False))
                pieces.append((fwd, False, None))
        plan.append((i, pieces))
    # pass 2: one batched fit of every arc (each exactly as fitted alone)
    names = list(todo)
    fits = dict(zip(names, fit_shared([todo[k][0] for k in names],
                                      [todo[k][1] for k in names], tolerance=tol)))
    # pass 3: assemble
    out = [[] for _ in polys]
    for i, pieces in plan:
        if len(pieces) == 1 and pieces[0][0][0] == "ring":
            key, _, pts = pieces[0]
            seg = fits[key]
            if todo[key][0] is not pts:  # the same ring met from its other side
                seg = _align_closed(seg, pts)
            out[i].append(bezier_data(seg, True, _DECIMALS))
            continue
        segs = [_reverse(fits[key]) if back else fits[key] for key, back, _ in pieces]
        out[i].append(bezier_data(np.concatenate(segs), True, _DECIMALS))
    return [" ".join(p) for p in out]


def _reverse(seg: np.ndarray) -> np.ndarray:
    return seg[::-1, ::-1].copy()


def _align_closed(seg: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """A closed fit made for the same ring traversed the other way: reversed."""
    area = np.sum(pts[:-1, 0] * pts[1:, 1] - pts[1:, 0] * pts[:-1, 1])
    s_pts = seg[:, 0]
    s_area = np.sum(s_pts[:-1, 0] * s_pts[1:, 1] - s_pts[1:, 0] * s_pts[:-1, 1])
    return _reverse(seg) if np.sign(area) != np.sign(s_area) else seg
