"""Subdivision surfaces: Catmull–Clark for polygon meshes, Loop for triangle meshes.

Both are vectorised numpy over the mesh's corners (one row per face corner), with the
rules OpenSubdiv and USD use for infinitely sharp features: an edge tagged as a crease,
a border edge (used by one face) and a non-manifold edge (more than two) are *sharp*:
their new edge point is the midpoint and a vertex on exactly two of them follows the
crease rule (3/4 itself, 1/8 each sharp neighbour for Loop; 6/8 and 1/16 … as 1/8 of the
two for Catmull–Clark); a vertex on more than two, or tagged as a corner, or a border
vertex of a single face (USD's default ``interpolateBoundary = edgeAndCorner``), stays
where it is.  Semi-sharp (finite) crease values are not modelled: the caller decides
what to do with them.

Why not a library: trimesh's ``subdivide_loop`` and pymeshlab's filters know neither
crease tags nor corners, and give no map from a new face to the face it came from (the
materials, masks and back-references of a refined mesh need it); OpenSubdiv has no
maintained Python binding on PyPI.

Every level gives, besides the new points and faces, ``face_parent`` (the input face of
each new face) and the input vertex data linearly carried along (masks), so per-face
and per-vertex attributes stay true on the refined mesh.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class Refined:
    """A refined mesh.

    :param points: (V, 3) float64 positions, world units.
    :param faces: (F, k) int64 vertex ids: quads (k = 4) from Catmull–Clark, triangles
        (k = 3) from Loop; counter-clockwise as the input.
    :param face_parent: (F,) int64 index of the input face each face lies in.
    :param vertex_data: (V, d) float64 input vertex data interpolated linearly, or None.
    :param creases: (C, 2) int64 sharp-tagged edges of the refined mesh.
    :param corners: (K,) int64 corner-tagged vertices of the refined mesh.
    """

    points: np.ndarray
    faces: np.ndarray
    face_parent: np.ndarray
    vertex_data: np.ndarray | None
    creases: np.ndarray
    corners: np.ndarray


class _Corners:
    """The corners of a polygon mesh and its undirected edges."""

    def __init__(self, counts: np.ndarray, indices: np.ndarray, n_points: int):
        counts = np.asarray(counts, np.int64)
        self.counts = counts
        self.v = np.asarray(indices, np.int64)
        self.face = np.repeat(np.arange(len(counts)), counts)
        start = np.concatenate([[0], np.cumsum(counts)[:-1]])
        pos = np.arange(len(self.v)) - start[self.face]
        last = pos == counts[self.face] - 1
        self.next = np.where(last, start[self.face], np.arange(len(self.v)) + 1)
        self.prev = np.where(pos == 0, start[self.face] + counts[self.face] - 1,
                             np.arange(len(self.v)) - 1)
        a, b = self.v, self.v[self.next]
        lo, hi = np.minimum(a, b), np.maximum(a, b)
        key = lo * n_points + hi
        self.keys, first, self.edge = np.unique(key, return_index=True, return_inverse=True)
        self.edge = self.edge.ravel()
        self.ends = np.stack([lo[first], hi[first]], axis=1)  # (E, 2)
        self.n_points = n_points
        self.face_count = np.bincount(self.edge, minlength=len(self.keys))

    def edge_ids(self, pairs: np.ndarray) -> np.ndarray:
        """Edge ids of (k, 2) vertex pairs; -1 for a pair that is no edge."""
        pairs = np.asarray(pairs, np.int64).reshape(-1, 2)
        if len(pairs) == 0:
            return np.zeros(0, np.int64)
        key = pairs.min(axis=1) * self.n_points + pairs.max(axis=1)
        i = np.searchsorted(self.keys, key)
        i = np.minimum(i, len(self.keys) - 1)
        return np.where(self.keys[i] == key, i, -1)


def _sharp(c: _Corners, creases, corners, boundary: str):
    """(E,) bool sharp edges, (V,) bool corner vertices and (V,) number of sharp edges."""
    sharp = c.face_count != 2
    if creases is not None and len(creases):
        ids = c.edge_ids(creases)
        sharp[ids[ids >= 0]] = True
    n_sharp = np.bincount(c.ends[sharp].ravel(), minlength=c.n_points)
    corner = n_sharp > 2
    if corners is not None and len(corners):
        corner[np.asarray(corners, np.int64)] = True
    if boundary == "edgeAndCorner":
        border = c.face_count == 1
        on_border = np.bincount(c.ends[border].ravel(), minlength=c.n_points)
        faces_at = np.bincount(c.v, minlength=c.n_points)
        corner |= (on_border == 2) & (faces_at == 1)
    return sharp, corner, n_sharp


def _crease_points(p, c: _Corners, sharp, n_sharp, weight_self: float):
    """(V, 3) crease-rule positions: ``weight_self`` itself and the rest shared by its
    two sharp neighbours (meaningful where ``n_sharp == 2``)."""
    e = c.ends[sharp]
    nb = np.zeros_like(p)
    np.add.at(nb, e[:, 0], p[e[:, 1]])
    np.add.at(nb, e[:, 1], p[e[:, 0]])
    return weight_self * p + (1.0 - weight_self) / 2.0 * nb


def _carry_creases(c: _Corners, sharp, offset: int) -> np.ndarray:
    """The two halves of every sharp-tagged edge, with the edge point ``offset + e``."""
    ids = np.flatnonzero(sharp)
    mid = offset + ids
    return np.concatenate([np.stack([c.ends[ids, 0], mid], 1),
                           np.stack([mid, c.ends[ids, 1]], 1)]).astype(np.int64)


def _tags(creases, corners) -> tuple:
    """(C, 2) crease pairs and (K,) corners as int64 arrays (empty for None)."""
    cr = np.zeros((0, 2), np.int64) if creases is None else \
        np.asarray(creases, np.int64).reshape(-1, 2)
    co = np.zeros(0, np.int64) if corners is None else np.asarray(corners, np.int64).ravel()
    return cr, co


def catmull_clark(points, counts, indices, levels: int = 1, creases=None, corners=None,
                  boundary: str = "edgeAndCorner", vertex_data=None) -> Refined:
    """Refine a polygon mesh ``levels`` times by Catmull–Clark.

    :param points: (V, 3) float positions, world units.
    :param counts: (F,) vertices per polygon (any size >= 3).
    :param indices: (sum(counts),) vertex ids, polygon after polygon, counter-clockwise.
    :param levels: refinement levels (>= 1); each turns a polygon of n sides into n quads.
    :param creases: (C, 2) vertex pairs of infinitely sharp edges, or None.
    :param corners: (K,) infinitely sharp corner vertices, or None.
    :param boundary: ``"edgeAndCorner"`` (border edges sharp, a vertex of one face a
        corner: USD's default) or ``"edgeOnly"`` (border edges sharp only).
    :param vertex_data: (V, d) float per-vertex values to carry along, or None.
    :returns: :class:`Refined` with quads.
    """
    p = np.asarray(points, np.float64).reshape(-1, 3)
    counts = np.asarray(counts, np.int64)
    idx = np.asarray(indices, np.int64)
    parent = np.arange(len(counts))
    data = None if vertex_data is None else np.asarray(vertex_data, np.float64).reshape(len(p), -1)
    cr, co = _tags(creases, corners)
    for _ in range(max(int(levels), 0)):
        p, quads, fp, data, cr, co = _cc_level(p, counts, idx, cr, co, boundary, data)
        parent = parent[fp]
        counts = np.full(len(quads), 4, np.int64)
        idx = quads.ravel()
    faces = idx.reshape(-1, 4) if len(counts) and (counts == 4).all() else None
    if faces is None:  # levels == 0 on a mesh that is not all quads: nothing refined
        raise ValueError("catmull_clark needs levels >= 1 for a mesh that is not all quads")
    return Refined(p, faces, parent, data, cr, co)


def _cc_level(p, counts, idx, creases, corners, boundary, data):
    nv = len(p)
    c = _Corners(counts, idx, nv)
    nf, ne = len(counts), len(c.keys)
    sharp, corner, n_sharp = _sharp(c, creases, corners, boundary)
    face_pt = np.zeros((nf, 3))
    np.add.at(face_pt, c.face, p[c.v])
    face_pt /= counts[:, None]
    # edge points: the average of the ends and the two face points; midpoints on sharp edges
    fsum = np.zeros((ne, 3))
    np.add.at(fsum, c.edge, face_pt[c.face])
    mid = (p[c.ends[:, 0]] + p[c.ends[:, 1]]) / 2.0
    edge_pt = np.where(sharp[:, None], mid, (2.0 * mid + fsum) / np.maximum(
        2 + c.face_count, 1)[:, None])
    # vertex points: (Q + 2R + (n - 3) V) / n, Q the mean of the faces around, R of the
    # edges' midpoints, n the valence; crease rule on two sharp edges; corners stay
    valence = np.bincount(c.ends.ravel(), minlength=nv).astype(float)
    n_faces = np.bincount(c.v, minlength=nv).astype(float)
    q = np.zeros((nv, 3))
    np.add.at(q, c.v, face_pt[c.face])
    r = np.zeros((nv, 3))
    np.add.at(r, c.ends[:, 0], mid)
    np.add.at(r, c.ends[:, 1], mid)
    with np.errstate(invalid="ignore", divide="ignore"):
        smooth = (q / n_faces[:, None] + 2.0 * r / valence[:, None]
                  + (valence - 3.0)[:, None] * p) / valence[:, None]
    crease = _crease_points(p, c, sharp, n_sharp, 0.75)
    vert_pt = np.where((n_sharp >= 2)[:, None], crease, smooth)
    vert_pt = np.where(corner[:, None] | (valence == 0)[:, None], p, vert_pt)
    out = np.concatenate([vert_pt, edge_pt, face_pt])
    quads = np.stack([c.v, nv + c.edge, nv + ne + c.face, nv + c.edge[c.prev]], axis=1)
    if data is not None:
        e_data = (data[c.ends[:, 0]] + data[c.ends[:, 1]]) / 2.0
        f_data = np.zeros((nf, data.shape[1]))
        np.add.at(f_data, c.face, data[c.v])
        data = np.concatenate([data, e_data, f_data / counts[:, None]])
    return out, quads, c.face, data, _carry_creases(c, sharp & (c.face_count == 2), nv), \
        np.flatnonzero(corner)


def loop(points, faces, levels: int = 1, creases=None, corners=None,
         boundary: str = "edgeAndCorner", vertex_data=None) -> Refined:
    """Refine a triangle mesh ``levels`` times by Loop (each triangle into four).

    :param points: (V, 3) float positions, world units.
    :param faces: (F, 3) int vertex ids, counter-clockwise.
    :param levels: refinement levels (>= 1).
    :param creases: (C, 2) vertex pairs of infinitely sharp edges, or None.
    :param corners: (K,) infinitely sharp corner vertices, or None.
    :param boundary: as for :func:`catmull_clark`.
    :param vertex_data: (V, d) float per-vertex values to carry along, or None.
    :returns: :class:`Refined` with triangles.
    """
    p = np.asarray(points, np.float64).reshape(-1, 3)
    f = np.asarray(faces, np.int64).reshape(-1, 3)
    parent = np.arange(len(f))
    data = None if vertex_data is None else np.asarray(vertex_data, np.float64).reshape(len(p), -1)
    cr, co = _tags(creases, corners)
    for _ in range(max(int(levels), 0)):
        p, f, fp, data, cr, co = _loop_level(p, f, cr, co, boundary, data)
        parent = parent[fp]
    return Refined(p, f, parent, data, cr, co)


def _loop_level(p, f, creases, corners, boundary, data):
    nv, nf = len(p), len(f)
    c = _Corners(np.full(nf, 3), f.ravel(), nv)
    ne = len(c.keys)
    sharp, corner, n_sharp = _sharp(c, creases, corners, boundary)
    # edge points: 3/8 the ends and 1/8 the two opposite vertices; midpoints when sharp
    opp = np.zeros((ne, 3))
    np.add.at(opp, c.edge, p[c.v[c.prev]])
    mid = (p[c.ends[:, 0]] + p[c.ends[:, 1]]) / 2.0
    edge_pt = np.where(sharp[:, None], mid, 0.75 * mid + opp / 8.0)
    # vertex points: Loop's beta over the neighbours; crease rule; corners stay
    valence = np.bincount(c.ends.ravel(), minlength=nv).astype(float)
    nb = np.zeros((nv, 3))
    np.add.at(nb, c.ends[:, 0], p[c.ends[:, 1]])
    np.add.at(nb, c.ends[:, 1], p[c.ends[:, 0]])
    with np.errstate(invalid="ignore", divide="ignore"):
        beta = (5.0 / 8.0 - (3.0 / 8.0 + np.cos(2.0 * np.pi / valence) / 4.0) ** 2) / valence
    beta = np.nan_to_num(beta)
    smooth = (1.0 - valence * beta)[:, None] * p + beta[:, None] * nb
    crease = _crease_points(p, c, sharp, n_sharp, 0.75)
    vert_pt = np.where((n_sharp >= 2)[:, None], crease, smooth)
    vert_pt = np.where(corner[:, None] | (valence == 0)[:, None], p, vert_pt)
    out = np.concatenate([vert_pt, edge_pt])
    e = (nv + c.edge).reshape(nf, 3)  # e[:, k]: the edge from corner k to corner k + 1
    new = np.concatenate([np.stack([f[:, 0], e[:, 0], e[:, 2]], 1),
                          np.stack([f[:, 1], e[:, 1], e[:, 0]], 1),
                          np.stack([f[:, 2], e[:, 2], e[:, 1]], 1),
                          e], axis=0)
    # face i's four children are rows i, F + i, 2F + i, 3F + i: regroup them per face
    order = np.arange(4 * nf).reshape(4, nf).T.ravel()
    new = new[order]
    parent = np.repeat(np.arange(nf), 4)
    if data is not None:
        data = np.concatenate([data, (data[c.ends[:, 0]] + data[c.ends[:, 1]]) / 2.0])
    return out, new, parent, data, _carry_creases(c, sharp & (c.face_count == 2), nv), \
        np.flatnonzero(corner)


def triangulate(counts, indices) -> tuple[np.ndarray, np.ndarray]:
    """Fan triangles (0, i, i + 1) of polygons, vectorised.

    :param counts: (F,) vertices per polygon (>= 3).
    :param indices: (sum(counts),) vertex ids.
    :returns: ``(triangles (T, 3) int64, source polygon (T,) int64)``, polygon order.
    """
    counts = np.asarray(counts, np.int64)
    idx = np.asarray(indices, np.int64)
    if len(counts) and counts.min() < 3:
        i = int(np.flatnonzero(counts < 3)[0])
        raise ValueError(f"face {i} has {int(counts[i])} vertices")
    start = np.concatenate([[0], np.cumsum(counts)[:-1]])
    n_tri = counts - 2
    src = np.repeat(np.arange(len(counts)), n_tri)
    k = np.arange(len(src)) - np.repeat(np.cumsum(n_tri) - n_tri, n_tri) + 1
    s = start[src]
    tris = np.stack([idx[s], idx[s + k], idx[s + k + 1]], axis=1)
    return tris.reshape(-1, 3), src


def polygons_of_fans(faces, face_polygon) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The polygons back from their fan triangles (as :func:`triangulate` makes them).

    :param faces: (T, 3) triangles, each polygon's fan contiguous and in order.
    :param face_polygon: (T,) source polygon id of each triangle.
    :returns: ``(counts (P,), indices, triangle ids (P,) of each polygon's first)``;
        a polygon whose fan is broken (a triangle removed, another order) is split back
        into its triangles.
    """
    f = np.asarray(faces, np.int64).reshape(-1, 3)
    src = np.asarray(face_polygon, np.int64).ravel()
    if len(f) == 0:
        return np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros(0, np.int64)
    new_poly = np.concatenate([[True], src[1:] != src[:-1]])
    # a triangle continues its polygon's fan when it shares the apex and the last edge
    cont = ~new_poly
    cont[1:] &= (f[1:, 0] == f[:-1, 0]) & (f[1:, 1] == f[:-1, 2])
    starts = ~cont
    poly_id = np.cumsum(starts) - 1
    counts = np.bincount(poly_id) + 2
    # each polygon: its first triangle's three vertices, then every further triangle's third
    first = np.flatnonzero(starts)
    pieces = np.zeros((len(f), 3), np.int64) - 1
    pieces[first] = f[first]
    pieces[cont, 0] = f[cont, 2]
    flat = pieces.ravel()
    return counts, flat[flat >= 0], first
