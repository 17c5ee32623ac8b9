"""Derived mesh data over a scene's combined mesh, vectorised and cached per geometry.

Everything here is a pure function of (vertices, faces); :func:`edges` and
:func:`face_normals` cache their result on the :class:`~stylekit.model.scene.Scene`.
"""
from __future__ import annotations

import weakref
from dataclasses import dataclass

import numpy as np

from stylekit.geometry.sorting import sort_with_order


def face_normals_raw(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Unnormalised (F, 3) face normals (cross product; length = 2 x area, world^2)."""
    if len(faces) == 0:
        return np.zeros((0, 3))
    # per coordinate: 1-D gathers are several times faster than rows of a (V, 3) array;
    # the same products and differences as np.cross(b - a, c - a), so the same bits
    x, y, z = (np.ascontiguousarray(vertices[:, k], dtype=np.float64) for k in range(3))
    f0, f1, f2 = (np.ascontiguousarray(faces[:, k]) for k in range(3))
    ax, ay, az = x[f0], y[f0], z[f0]
    ux, uy, uz = x[f1] - ax, y[f1] - ay, z[f1] - az
    wx, wy, wz = x[f2] - ax, y[f2] - ay, z[f2] - az
    out = np.empty((len(faces), 3))
    np.subtract(uy * wz, uz * wy, out=out[:, 0])
    np.subtract(uz * wx, ux * wz, out=out[:, 1])
    np.subtract(ux * wy, uy * wx, out=out[:, 2])
    return out


def row_norms(v: np.ndarray) -> np.ndarray:
    """(N,) Euclidean length of each row of an (N, 3) array: what
    ``np.linalg.norm(v, axis=1)`` gives, bit for bit, in 1-D passes (several times
    faster on large arrays)."""
    x, y, z = v[:, 0], v[:, 1], v[:, 2]
    return np.sqrt(x * x + y * y + z * z)


def take_rows(a: np.ndarray, idx: np.ndarray) -> np.ndarray:
    """``a[idx]`` for an (N, ...) array and non-negative indices (M,), gathered one column
    at a time (``np.take`` of each column into the output): the same values, several
    times faster than numpy's gather of rows on large arrays."""
    a, idx = np.asarray(a), np.asarray(idx)
    out = np.empty((len(idx),) + a.shape[1:], a.dtype)
    k = int(np.prod(a.shape[1:], dtype=np.int64))
    src, dst = a.reshape(len(a), k), out.reshape(len(idx), k)
    for j in range(k):
        np.take(src[:, j], idx, out=dst[:, j])
    return out


def face_normals(scene) -> np.ndarray:
    """(F, 3) unit face normals of the combined mesh (zero rows for degenerate faces)."""
    def build():
        n = face_normals_raw(scene.vertices, scene.faces)
        length = row_norms(n)[:, None]
        with np.errstate(invalid="ignore", divide="ignore"):
            out = np.where(length > 0, n / length, 0.0)
        return out
    return scene.cached("face_normals", build)


@dataclass(frozen=True)
class EdgeTable:
    """Unique undirected edges and their faces.

    :param vertices: (E, 2) int64 global vertex ids, ``v0 < v1``.
    :param face_count: (E,) int number of faces using the edge (1 border, 2 manifold).
    :param face0: (E,) int64 first face using the edge.
    :param face1: (E,) int64 second face, -1 for a border edge.
    :param incidence_faces: (M,) int64 faces of every edge, grouped by edge (CSR).
    :param incidence_offsets: (E + 1,) int64 offsets into ``incidence_faces``.
    :param same_direction: (E,) bool, True where two faces traverse a manifold edge in the
        same direction (their winding is inconsistent).
    :param face_edges: (F, 3) int64 row of each face's edges (v0v1, v1v2, v2v0).
    """

    vertices: np.ndarray
    face_count: np.ndarray
    face0: np.ndarray
    face1: np.ndarray
    incidence_faces: np.ndarray
    incidence_offsets: np.ndarray
    same_direction: np.ndarray
    face_edges: np.ndarray


def edge_table(faces: np.ndarray) -> EdgeTable:
    """Build the :class:`EdgeTable` of an (F, 3) face array (no caching).

    One packed sort of the 3F directed edges' keys; everything else is sequential or 1-D
    (2-D fancy indexing of the (3F, 2) edge rows costs several times more)."""
    faces = np.ascontiguousarray(faces)
    nf = len(faces)
    src = faces.reshape(-1)
    dst = np.empty_like(faces)
    dst[:, :2] = faces[:, 1:]
    dst[:, 2] = faces[:, 0]
    dst = dst.reshape(-1)
    lo = np.minimum(src, dst)
    hi = np.maximum(src, dst)
    forward = src < dst
    # Sort by a single int64 key: lexicographic (lo, hi) without np.unique(axis=0)'s cost.
    n_vert = int(faces.max()) + 1 if nf else 1
    key = lo * n_vert + hi
    del lo, hi
    order, key_s = sort_with_order(key, n_vert * n_vert)
    del key
    new = np.empty(len(key_s), bool)
    new[:1] = True
    np.not_equal(key_s[1:], key_s[:-1], out=new[1:])
    start = np.flatnonzero(new)
    offsets = np.r_[start, len(key_s)].astype(np.int64)
    count = np.diff(offsets)
    first_key = key_s[start]
    verts = np.stack([first_key // n_vert, first_key % n_vert], axis=1)
    inc_faces = order // 3
    face0 = inc_faces[start]
    nxt = np.minimum(start + 1, len(order) - 1)
    face1 = np.where(count >= 2, inc_faces[nxt], -1)
    fwd_s = forward[order]
    same_dir = (count == 2) & (fwd_s[start] == fwd_s[nxt])
    # the edge row of every directed edge, from the same sort (no second search)
    row = np.empty(len(key_s), np.int64)
    row[order] = np.cumsum(new) - 1
    return EdgeTable(verts, count, face0, face1, inc_faces, offsets, same_dir,
                     row.reshape(nf, 3))


#: Edge tables built by the mesh loader, by ``id`` of the (read-only) face array they
#: describe; an entry goes when its array is freed.
_KNOWN: dict = {}


def remember_edge_table(faces: np.ndarray, table: EdgeTable) -> None:
    """Keep ``table`` (built from ``faces``) for :func:`edges` of a scene whose only mesh
    has this very face array, so a loaded mesh's table is not built twice.  ``faces`` is
    made read-only: the table stays true to it."""
    faces.flags.writeable = False
    key = id(faces)
    _KNOWN[key] = (weakref.ref(faces, lambda _ref: _KNOWN.pop(key, None)), table)


def _known_table(scene):
    if len(scene.meshes) != 1:
        return None
    faces = scene.meshes[0].faces
    hit = _KNOWN.get(id(faces))
    if hit is None or hit[0]() is not faces or faces.flags.writeable:
        return None
    return hit[1]


def edges(scene) -> EdgeTable:
    """The cached :class:`EdgeTable` of the scene's combined mesh."""
    def build():
        known = _known_table(scene)
        return edge_table(scene.faces) if known is None else known
    return scene.cached("edges", build)


def vertex_barycentric(faces: np.ndarray, face: np.ndarray, vertex: np.ndarray) -> np.ndarray:
    """(N, 3) barycentric coordinates of mesh vertex ``vertex[i]`` inside face ``face[i]``.

    One-hot at the corner of ``face`` that is ``vertex``; a zero row when the vertex is not
    a corner of the face.
    """
    corners = faces[face]
    return (corners == vertex[:, None]).astype(np.float64)


def face_edges(scene) -> np.ndarray:
    """(F, 3) EdgeTable row of each face's edges (v0v1, v1v2, v2v0), cached."""
    return edges(scene).face_edges


def vertex_normals(scene) -> np.ndarray:
    """(V, 3) unit vertex normals: the adjacent face normals weighted by the face's angle
    at the vertex (Thuermer and Wuethrich; trimesh's rule too), so a vertex normal does
    not depend on how the surface around it is cut into triangles."""
    def build():
        V, F = scene.vertices, scene.faces
        fn = face_normals_raw(V, F)
        fn = fn / np.maximum(np.linalg.norm(fn, axis=1, keepdims=True), 1e-300)
        angles = corner_angles(scene)
        nv = len(V)
        vn = np.zeros((nv, 3))
        for k in range(3):
            # bincount, not np.add.at: ~10x faster, and the same sums in the same order
            vn += np.stack([np.bincount(F[:, k], weights=fn[:, c] * angles[:, k],
                                        minlength=nv) for c in range(3)], axis=1)
        length = np.linalg.norm(vn, axis=1, keepdims=True)
        return np.where(length > 0, vn / np.maximum(length, 1e-300), 0.0)
    return scene.cached("vertex_normals", build)


def edge_corners(scene) -> tuple:
    """``(edge, ia0, ib0, ia1, ib1)``, cached: the two-face edges (EdgeTable rows) and the
    corner (0..2) of each end ``a < b`` in the edge's first and second face."""
    def build():
        et, F = edges(scene), scene.faces
        man = np.flatnonzero(et.face_count == 2)
        a, b = et.vertices[man, 0], et.vertices[man, 1]
        out = [man]
        for f in (et.face0[man], et.face1[man]):
            out += [np.argmax(F[f] == a[:, None], axis=1), np.argmax(F[f] == b[:, None], axis=1)]
        return tuple(out)
    return scene.cached("edge_corners", build)


def sharp_edges(scene, angle: float) -> np.ndarray:
    """Indices into :func:`edges` of the sharp edges: two faces whose dihedral angle is
    below ``angle`` degrees (180 = flat; the ``crease`` contour's rule), or an edge of
    more than two faces; cached (the regions and several contours ask)."""
    def build():
        et = edges(scene)
        fn = face_normals(scene)
        man = np.flatnonzero(et.face_count == 2)
        cos = np.einsum("ij,ij->i", take_rows(fn, et.face0[man]), take_rows(fn, et.face1[man]))
        # the normals are 180 - dihedral apart
        sharp = man[cos < np.cos(np.radians(180.0 - angle))]
        return np.sort(np.r_[sharp, np.flatnonzero(et.face_count > 2)])
    return scene.cached(f"sharp_edges_{float(angle)!r}", build)


def corner_fans(scene, angle: float) -> np.ndarray:
    """(F, 3) fan id of each face corner, cached: the faces round a vertex fall into fans
    separated by sharp edges (:func:`sharp_edges` with ``angle`` degrees); corners of
    one fan share an id (the vertex index where no edge is sharp)."""
    def build():
        F = scene.faces
        et = edges(scene)
        sharp = sharp_edges(scene, angle)
        if len(sharp) == 0:
            return F.astype(np.int64)  # one fan per vertex
        man, ia0, ib0, ia1, ib1 = edge_corners(scene)
        keep = ~np.isin(man, sharp)  # a smooth edge joins its faces' corners at both ends
        f0, f1 = et.face0[man][keep] * 3, et.face1[man][keep] * 3
        links = np.concatenate([np.stack([f0 + ia0[keep], f1 + ia1[keep]], axis=1),
                                np.stack([f0 + ib0[keep], f1 + ib1[keep]], axis=1)])
        root = component_roots(3 * len(F), links[:, 0], links[:, 1])
        # numbered by lowest corner, as scipy's connected_components numbers them
        rank = np.cumsum(root == np.arange(len(root))) - 1
        return rank[root].reshape(len(F), 3).astype(np.int64)
    return scene.cached(f"corner_fans_{float(angle)!r}", build)


def corner_normals(scene, angle: float) -> np.ndarray:
    """(F, 3 corners, 3) unit normals split at sharp edges: each fan of
    :func:`corner_fans` shares the angle-weighted normal of its faces (as
    :func:`vertex_normals`, per fan: a cube's faces stay flat, a sphere stays smooth)."""
    def build():
        F = scene.faces
        if len(sharp_edges(scene, angle)) == 0:
            # one fan per vertex: the vertex normals
            return take_rows(vertex_normals(scene), F.ravel()).reshape(len(F), 3, 3)
        fan = corner_fans(scene, angle).ravel()
        fn = face_normals(scene)
        w = corner_angles(scene).ravel()
        sums = np.stack([np.bincount(fan, weights=np.repeat(fn[:, c], 3) * w,
                                     minlength=fan.max() + 1)
                         for c in range(3)], axis=1)
        length = np.linalg.norm(sums, axis=1, keepdims=True)
        unit = np.where(length > 0, sums / np.maximum(length, 1e-300), 0.0)
        return take_rows(unit, fan).reshape(len(F), 3, 3)
    return scene.cached(f"corner_normals_{float(angle)!r}", build)


def corner_angles(scene) -> np.ndarray:
    """(F, 3) interior angle of each face at each corner, radians; cached (the vertex
    normals and the split corner normals both weight by it)."""
    return scene.cached("corner_angles", lambda: _corner_angles(scene.vertices, scene.faces))


def _corner_angles(V: np.ndarray, F: np.ndarray) -> np.ndarray:
    """(F, 3) interior angle of each face at each corner, radians."""
    tri = V[F]
    # corner k's sides are edge k (k -> k+1) and minus edge k+2 (k+2 -> k): negating is
    # exact, so three edges and three lengths give the bits of six differences
    e = [tri[:, (k + 1) % 3] - tri[:, k] for k in range(3)]
    length = [row_norms(x) for x in e]
    out = np.zeros(F.shape)
    for k in range(3):
        j = (k + 2) % 3
        cos = -np.einsum("ij,ij->i", e[k], e[j]) / np.maximum(length[k] * length[j], 1e-300)
        out[:, k] = np.arccos(np.clip(cos, -1.0, 1.0))
    return out


def point_barycentric(vertices: np.ndarray, faces: np.ndarray, face: np.ndarray,
                      points: np.ndarray) -> np.ndarray:
    """(N, 3) barycentric coordinates of points (N, 3) in triangles ``faces[face]``."""
    tri = vertices[faces[face]]
    e0, e1, p = tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0], points - tri[:, 0]
    d00, d01, d11 = (np.einsum("ij,ij->i", x, y) for x, y in ((e0, e0), (e0, e1), (e1, e1)))
    d20, d21 = np.einsum("ij,ij->i", p, e0), np.einsum("ij,ij->i", p, e1)
    den = d00 * d11 - d01 * d01
    den = np.where(den != 0, den, 1.0)
    w1, w2 = (d11 * d20 - d01 * d21) / den, (d00 * d21 - d01 * d20) / den
    return np.stack([1 - w1 - w2, w1, w2], axis=1)


def within_rings(scene, f: np.ndarray, h: np.ndarray, rings: int) -> np.ndarray:
    """(M,) bool: is face ``h[i]`` within ``rings`` rings of face ``f[i]`` (ring 1: the
    faces sharing a vertex with it; ring k+1: those sharing a vertex with ring k)?"""
    out = f == h
    if rings <= 0 or len(f) == 0:
        return out
    F = scene.faces
    if rings == 1:
        a, b = F[h], F[f]
        for i in range(3):
            for j in range(3):
                out |= a[:, i] == b[:, j]
        return out
    keys = _vertex_reach_keys(scene, rings - 1)
    nv = len(scene.vertices)
    for a in range(3):
        for b in range(3):
            k = F[h, a].astype(np.int64) * nv + F[f, b]
            pos = np.minimum(np.searchsorted(keys, k), len(keys) - 1)
            out |= keys[pos] == k
    return out


def _vertex_reach_keys(scene, hops: int) -> np.ndarray:
    """Sorted u * V + w for vertex pairs at most ``hops`` edges apart (cached)."""
    def build():
        import scipy.sparse as sp
        nv = len(scene.vertices)
        e = edges(scene).vertices
        adj = sp.coo_matrix((np.ones(2 * len(e) + nv, bool),
                             (np.r_[e[:, 0], e[:, 1], np.arange(nv)],
                              np.r_[e[:, 1], e[:, 0], np.arange(nv)])), shape=(nv, nv)).tocsr()
        reach = adj
        for _ in range(hops - 1):
            reach = (reach @ adj).astype(bool)
        reach = reach.tocoo()
        return np.sort(reach.row.astype(np.int64) * nv + reach.col)
    return scene.cached(f"vertex_reach_{hops}", build)


def edge_chains(vertices: np.ndarray, edge_vertices: np.ndarray) -> tuple:
    """Chains of a set of edges: the connected components of the graph the edges make
    on their vertices (two edges are in one chain when a path of the set's edges joins
    them, through junctions too).

    :param vertices: (V, 3) vertex positions, world units.
    :param edge_vertices: (E, 2) int vertex ids of the edges.
    :returns: ``(chain, length, size)``: (E,) int64 chain id of each edge (0..C-1); (C,)
        total edge length of each chain and (C,) its size, the diagonal of the chain's
        axis-aligned bounding box, both world units (a straight chain's size is its
        length; a tangle of short edges is much smaller than its length).
    """
    edge_vertices = np.asarray(edge_vertices, dtype=np.int64).reshape(-1, 2)
    if len(edge_vertices) == 0:
        return np.zeros(0, np.int64), np.zeros(0), np.zeros(0)
    used, inverse = np.unique(edge_vertices, return_inverse=True)
    inverse = inverse.reshape(-1, 2)
    # components numbered by their lowest vertex, as scipy's connected_components
    # numbers them (numpy only: a crease render need not import scipy.sparse)
    label = component_roots(len(used), inverse[:, 0], inverse[:, 1])
    chain = np.unique(label[inverse[:, 0]], return_inverse=True)[1].astype(np.int64)
    count = int(chain.max()) + 1
    a, b = vertices[edge_vertices[:, 0]], vertices[edge_vertices[:, 1]]
    length = np.bincount(chain, weights=np.linalg.norm(b - a, axis=1), minlength=count)
    lo = np.full((count, 3), np.inf)
    hi = np.full((count, 3), -np.inf)
    for p in (a, b):
        np.minimum.at(lo, chain, p)
        np.maximum.at(hi, chain, p)
    return chain, length, np.linalg.norm(hi - lo, axis=1)


def component_roots(n: int, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """(n,) int64 the lowest node of each node's connected component in the undirected
    graph with edges ``u[k] -- v[k]`` over nodes 0..n-1: hooking of roots and pointer
    jumping (a handful of numpy rounds, each O(n + edges))."""
    parent = np.arange(n, dtype=np.int64)
    u, v = np.asarray(u, np.int64), np.asarray(v, np.int64)
    while True:
        pu, pv = parent[u], parent[v]
        differ = pu != pv
        if not differ.any():
            return parent
        # hook the higher of two linked trees' nodes under the lower (parent <= node
        # always, so the lowest node of a component ends as its root)
        np.minimum.at(parent, np.maximum(pu, pv)[differ], np.minimum(pu, pv)[differ])
        while True:
            up = parent[parent]
            if np.array_equal(up, parent):
                break
            parent = up


def ranges(starts: np.ndarray, sizes: np.ndarray) -> np.ndarray:
    """Concatenation of ``arange(s, s + n)`` for each start s and size n, vectorised: the
    entries of CSR rows (e.g. an edge table's incidence lists) in one index array."""
    sizes = np.asarray(sizes, dtype=np.int64)
    total = int(sizes.sum())
    if total == 0:
        return np.zeros(0, np.int64)
    ends = np.cumsum(sizes)
    shift = np.repeat(np.asarray(starts, np.int64) - (ends - sizes), sizes)
    return np.arange(total, dtype=np.int64) + shift
