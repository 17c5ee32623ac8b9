"""Points on the mesh surface: locating a point on candidate faces and edges, and checking
the back-reference invariant every stage keeps.

The invariant (DESIGN.md, "Back-references"): a point with ``face >= 0`` lies on that face
at ``bary``; with ``face2 >= 0`` it lies on ``face2`` too (an intersection point lies on
both surfaces); with ``edge >= 0`` it lies on that edge at ``t``; with ``vertex >= 0`` it
is that vertex.  "Lies on" means within :data:`ON_SURFACE` times the scene's size (the
diagonal of its bounding box), which float64 arithmetic on positions keeps easily.
"""
from __future__ import annotations

import numpy as np

from stylekit.geometry.topology import edges, point_barycentric

#: A point lies on a face, an edge or a vertex when it is within this fraction of the
#: scene's bounding-box diagonal of it...
ON_SURFACE = 1e-9
#: ... or within this many float64 ulps of the scene's largest coordinate, whichever is
#: more: far from the origin (a unit model at 1e12) positions themselves are only known
#: to ~1e-4, and a point interpolated on a face is off it by that much.
ON_SURFACE_ULPS = 32


def scene_tolerance(scene) -> float:
    """World distance within which a point counts as on the surface (see ON_SURFACE)."""
    lo, hi = scene.bounds()
    extent = float(np.abs(np.r_[lo, hi]).max()) if len(scene.faces) else 0.0
    return max(ON_SURFACE * float(np.linalg.norm(hi - lo)),
               ON_SURFACE_ULPS * float(np.spacing(extent)), 1e-300)


def triangle_distance(scene, face: np.ndarray, points: np.ndarray,
                      bary: np.ndarray | None = None) -> np.ndarray:
    """(M,) distance from each point (M, 3) to the closed triangle ``face`` (M,), world
    units.  ``bary``: the points' barycentric coordinates there, if known."""
    V, F = scene.vertices, scene.faces
    tri = V[F[face]]  # (M, 3, 3)
    if bary is None:
        bary = point_barycentric(V, F, face, points)
    inside = np.all(bary >= 0, axis=1)
    proj = np.einsum("mk,mkj->mj", bary, tri)
    d = np.linalg.norm(points - proj, axis=1)  # distance to the plane
    out = np.where(inside, d, np.inf)
    rest = np.flatnonzero(~inside)
    if len(rest):  # outside the triangle: nearest point on one of its three sides
        p, t3 = points[rest], tri[rest]
        best = np.full(len(rest), np.inf)
        for i, j in ((0, 1), (1, 2), (2, 0)):
            s0, s1 = t3[:, i], t3[:, j]
            e = s1 - s0
            ee = np.einsum("ij,ij->i", e, e)
            u = np.clip(np.einsum("ij,ij->i", p - s0, e) / np.where(ee > 0, ee, 1.0), 0, 1)
            best = np.minimum(best, np.linalg.norm(p - (s0 + u[:, None] * e), axis=1))
        out[rest] = best
    return out


def faces_holding(scene, points: np.ndarray, candidates: np.ndarray):
    """Which candidate faces each point lies on.

    :param points: (M, 3) world.
    :param candidates: (M, K) face ids (-1 entries: none).
    :returns: ``on`` (M, K) bool and ``bary`` (M, K, 3) the points' barycentric
        coordinates in each candidate (NaN where the candidate is -1).
    """
    m, k = candidates.shape
    tol = scene_tolerance(scene)
    on = np.zeros((m, k), bool)
    bary = np.full((m, k, 3), np.nan)
    for j in range(k):
        c = candidates[:, j]
        ok = np.flatnonzero(c >= 0)
        if len(ok):
            bj = point_barycentric(scene.vertices, scene.faces, c[ok], points[ok])
            on[ok, j] = triangle_distance(scene, c[ok], points[ok], bj) <= tol
            bary[ok, j] = bj
    return on, bary


def first_two(on: np.ndarray, candidates: np.ndarray):
    """Column of the first True of each row of ``on`` (M, K) (-1: none), and of the next
    one naming another candidate than the first (-1: none)."""
    rows = np.arange(len(on))
    first = np.where(on.any(axis=1), np.argmax(on, axis=1), -1)
    chosen = np.where(first >= 0, candidates[rows, np.maximum(first, 0)], -1)
    other = on & (candidates != chosen[:, None])
    second = np.where(other.any(axis=1), np.argmax(other, axis=1), -1)
    return first, second


def locate_face(scene, points: np.ndarray, candidates: np.ndarray):
    """The first candidate face each point lies on, and the next one.

    :param points: (M, 3) world.
    :param candidates: (M, K) face ids in order of
        preference (-1 entries are skipped).
    :returns: ``face`` (M,) (-1: on none), ``bary`` (M, 3) there (NaN where none),
        ``face2`` (M,) the next candidate, other than ``face``, it lies on (-1: none).
    """
    on, bary_k = faces_holding(scene, points, candidates)
    first, second = first_two(on, candidates)
    rows = np.arange(len(points))
    face = np.where(first >= 0, candidates[rows, np.maximum(first, 0)], -1)
    bary = np.where((first >= 0)[:, None], bary_k[rows, np.maximum(first, 0)], np.nan)
    face2 = np.where(second >= 0, candidates[rows, np.maximum(second, 0)], -1)
    return face, bary, face2


def edges_holding(scene, points: np.ndarray, candidates: np.ndarray):
    """Which candidate mesh edges each point lies on: ``on`` (M, K) bool and ``t``
    (M, K) the point's parameter along each, from the edge's lower vertex id."""
    m, k = candidates.shape
    tol = scene_tolerance(scene)
    ev = edges(scene).vertices
    V = scene.vertices
    on = np.zeros((m, k), bool)
    t = np.full((m, k), np.nan)
    for j in range(k):
        c = candidates[:, j]
        ask = np.flatnonzero(c >= 0)
        if len(ask) == 0:
            continue
        v0, v1 = V[ev[c[ask], 0]], V[ev[c[ask], 1]]
        e = v1 - v0
        ee = np.einsum("ij,ij->i", e, e)
        u = np.clip(np.einsum("ij,ij->i", points[ask] - v0, e) / np.where(ee > 0, ee, 1.0),
                    0.0, 1.0)
        on[ask, j] = np.linalg.norm(v0 + u[:, None] * e - points[ask], axis=1) <= tol
        t[ask, j] = u
    return on, t


def locate_edge(scene, points: np.ndarray, candidates: np.ndarray):
    """The first candidate mesh edge each point lies on, and the point's parameter there.

    :param points: (M, 3) world.
    :param candidates: (M, K) EdgeTable rows (-1: skip).
    :returns: ``edge`` (M,) (-1: on none) and ``t`` (M,) in [0, 1] from the edge's lower
        vertex id (NaN where none).
    """
    on, t_k = edges_holding(scene, points, candidates)
    first, _ = first_two(on, candidates)
    rows = np.arange(len(points))
    edge = np.where(first >= 0, candidates[rows, np.maximum(first, 0)], -1)
    t = np.where(first >= 0, t_k[rows, np.maximum(first, 0)], np.nan)
    return edge, t


def back_reference_errors(curves, scene) -> dict:
    """Which points break the back-reference invariant (see the module docstring).

    :returns: rule name -> (N,) bool of the points that break it: ``face`` (not on its
        face at its ``bary``), ``face2``, ``edge``, ``vertex``.  Rules whose attributes
        the curves lack are left out.
    """
    tol = scene_tolerance(scene)
    P, at, n = curves.points, curves.attrs, curves.n_points
    out = {}
    V, F = scene.vertices, scene.faces
    if "face" in at:
        bad = np.zeros(n, bool)
        f = at["face"]
        idx = np.flatnonzero(f >= 0)
        if len(idx):
            bary = at.get("bary", np.full((n, 3), np.nan))[idx]
            at_bary = np.einsum("mk,mkj->mj", bary, V[F[f[idx]]])
            off = np.linalg.norm(at_bary - P[idx], axis=1)
            dist = triangle_distance(scene, f[idx], P[idx])
            bad[idx] = ~((off <= tol) & (dist <= tol))  # NaN bary fails too
        out["face"] = bad
    if "face2" in at:
        bad = np.zeros(n, bool)
        f = at["face2"]
        idx = np.flatnonzero(f >= 0)
        if len(idx):
            bad[idx] = ~(triangle_distance(scene, f[idx], P[idx]) <= tol)
        out["face2"] = bad
    if "edge" in at:
        bad = np.zeros(n, bool)
        e = at["edge"]
        idx = np.flatnonzero(e >= 0)
        if len(idx):
            ev = edges(scene).vertices[e[idx]]
            t = at.get("t", np.full(n, np.nan))[idx]
            q = V[ev[:, 0]] + t[:, None] * (V[ev[:, 1]] - V[ev[:, 0]])
            bad[idx] = ~((np.linalg.norm(q - P[idx], axis=1) <= tol) & (t >= -1e-12) &
                         (t <= 1 + 1e-12))
        out["edge"] = bad
    if "vertex" in at:
        bad = np.zeros(n, bool)
        v = at["vertex"]
        idx = np.flatnonzero(v >= 0)
        if len(idx):
            bad[idx] = ~(np.linalg.norm(V[v[idx]] - P[idx], axis=1) <= tol)
        out["vertex"] = bad
    return out
