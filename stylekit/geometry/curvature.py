"""Principal curvatures of a triangle mesh, in this process (numpy only).

Rusinkiewicz 2004, "Estimating Curvatures and Their Derivatives on Triangle Meshes"
(3DPVT), the estimator of trimesh2 and of DeCarlo and Rusinkiewicz's rtsc:

1. per face, the second fundamental form II (a symmetric 2x2 tensor in an orthonormal
   frame (t, b) of the face's plane) is fitted by least squares to the differences of
   the vertex normals along the three edges, ``II e_j = dn_j`` (dn_j: the normal at the
   edge's head minus the one at its tail);
2. each face's tensor is re-expressed in the tangent frame of each of its three
   vertices (that frame first rotated about ``n_vertex x n_face`` onto the face's plane)
   and averaged there with Voronoi corner-area weights (Meyer et al. 2003, with the
   obtuse-triangle rule, as trimesh2 computes them);
3. the 2x2 tensor per vertex is diagonalised in closed form.

All faces are processed at once, no per-vertex or per-face Python loop: vectors are kept
component-major, (3, N), so every step is a few whole-array operations and a bincount
(strided views of (N, 3) arrays were several times slower to combine).

Sign convention: curvature is positive where the surface bends away from its normal
(a sphere with outward normals has k = +1/r), as pymeshlab's fit on consistently
outward-wound faces.  Units: curvature in 1/world unit; directions are unit length and
tangent to the vertex normal.
"""
from __future__ import annotations

import numpy as np


def _dot(a, b):
    """Row-wise dot product of two (3, N) component-major arrays: (N,)."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _cross(a, b):
    """Cross product of two (3, N) component-major arrays: (3, N)."""
    return np.stack([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                     a[0] * b[1] - a[1] * b[0]])


def _edges(vertices_t: np.ndarray, faces: np.ndarray) -> list:
    """Edge j of every face, opposite corner j, from corner j+1 to corner j+2: three
    (3, F) arrays (world units)."""
    p = [vertices_t[:, faces[:, k]] for k in range(3)]
    return [p[2] - p[1], p[0] - p[2], p[1] - p[0]]


def _corner_areas(e: list, area: np.ndarray) -> np.ndarray:
    """(3, F) Voronoi corner areas from the edges (:func:`_edges`) and face areas."""
    l2 = [_dot(x, x) for x in e]
    # d[j] = e_(j+1) . e_(j+2): minus |e||e| cos(angle at corner j)
    d = [_dot(e[1], e[2]), _dot(e[2], e[0]), _dot(e[0], e[1])]
    # barycentric weights of the circumcentre: <= 0 at an obtuse (or right) corner j
    bcw = [l2[j] * (l2[(j + 1) % 3] + l2[(j + 2) % 3] - l2[j]) for j in range(3)]
    with np.errstate(invalid="ignore", divide="ignore"):
        scale = 0.5 * area / (bcw[0] + bcw[1] + bcw[2])
        out = np.stack([scale * (bcw[(j + 1) % 3] + bcw[(j + 2) % 3]) for j in range(3)])
        for j in (2, 1, 0):  # the first obtuse corner wins, as in trimesh2
            nb, pc = (j + 1) % 3, (j + 2) % 3
            # the neighbours keep the part of the face on their side of the perpendicular
            # bisectors of their edges to corner j; corner j gets the rest
            c_nb = -0.25 * l2[pc] * area / d[nb]
            c_pc = -0.25 * l2[nb] * area / d[pc]
            obtuse = np.empty_like(out)
            obtuse[nb], obtuse[pc], obtuse[j] = c_nb, c_pc, area - c_nb - c_pc
            out = np.where(bcw[j] <= 0, obtuse, out)
    return np.where(np.isfinite(out) & (area > 0), out, 0.0)


def corner_areas(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(F, 3) Voronoi area of each face corner (world units^2), summing to the face's
    area: the part of the face nearer to that corner than to the other two.  In an
    obtuse face the circumcentre lies outside, so the region is clipped to the face (the
    rule of Meyer et al. 2003 as trimesh2 computes it).  Zero for degenerate faces."""
    faces = np.asarray(faces, np.int64).reshape(-1, 3)
    e = _edges(np.asarray(vertices, np.float64).T, faces)
    n = _cross(e[0], e[1])
    return _corner_areas(e, 0.5 * np.sqrt(_dot(n, n))).T


def max_weighted_normals(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(V, 3) unit vertex normals with Max's 1999 weights: the face normal times twice
    the face's area over the squared lengths of the corner's two edges (exact for a
    sphere's inscribed mesh) -- what trimesh2 and rtsc use.  Zero rows for vertices
    without a proper face."""
    faces = np.asarray(faces, np.int64).reshape(-1, 3)
    vt = np.asarray(vertices, np.float64).T
    p = [vt[:, faces[:, k]] for k in range(3)]
    a, b, c = p[0] - p[1], p[1] - p[2], p[2] - p[0]
    la, lb, lc = _dot(a, a), _dot(b, b), _dot(c, c)
    ok = (la > 0) & (lb > 0) & (lc > 0)
    fn = _cross(a, b)
    nv = len(vt[0])
    vn = np.zeros((3, nv))
    with np.errstate(invalid="ignore", divide="ignore"):
        for k, w in enumerate((1 / (la * lc), 1 / (lb * la), 1 / (lc * lb))):
            w = np.where(ok, w, 0.0)
            for i in range(3):
                vn[i] += np.bincount(faces[:, k], weights=w * fn[i], minlength=nv)
    length = np.sqrt(_dot(vn, vn))
    return np.where(length > 0, vn / np.maximum(length, 1e-300), 0.0).T


def tangent_frames(normals: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(V, 3) u, (V, 3) v: a right-handed orthonormal tangent frame per unit normal n
    (u x v = n).  u is made from the world axis least aligned with n, so it is well
    conditioned and depends on n alone (the curvature tensor does not depend on it)."""
    axis = np.zeros_like(normals)
    axis[np.arange(len(normals)), np.argmin(np.abs(normals), axis=1)] = 1.0
    u = np.cross(axis, normals)
    u /= np.maximum(np.linalg.norm(u, axis=1, keepdims=True), 1e-300)
    return u, np.cross(normals, u)


def principal_curvatures(vertices: np.ndarray, faces: np.ndarray, normals: np.ndarray,
                         wanted: np.ndarray | None = None):
    """Rusinkiewicz's per-vertex principal curvatures (see the module doc).

    :param vertices: (V, 3) float positions, world units.
    :param faces: (F, 3) int vertex ids, consistently wound (the normals' side is +).
    :param normals: (V, 3) unit vertex normals the second fundamental form is measured
        from (and whose tangent planes hold d1, d2).
    :param wanted: (V,) bool: only these vertices are needed; only the faces touching
        them are fitted, which gives exactly the whole-mesh values there (a vertex reads
        its one ring of faces, and a face only its own vertices' normals).  Default all.
    :returns: (V,) k1, (V,) k2 with k1 >= k2 (1/world unit), (V, 3) d1, (V, 3) d2 unit
        principal directions (d2 = n x d1).  NaN outside ``wanted`` and where a vertex
        has no non-degenerate face or no normal.
    """
    vt = np.asarray(vertices, np.float64).T
    faces = np.asarray(faces, np.int64).reshape(-1, 3)
    normals = np.asarray(normals, np.float64)
    if wanted is not None:
        faces = faces[np.asarray(wanted, bool)[faces].any(axis=1)]
    faces, tensor, frame, area = _face_tensors(vt, faces, normals)
    n_unit = normals / np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-300)
    pu, pv = tangent_frames(n_unit)
    sums = _vertex_tensors(faces, tensor, frame, area, n_unit, pu, pv)

    # the Voronoi-area weighted mean at each vertex, and its eigen-decomposition:
    # [[a, h], [h, c]] has k1 = mean + half along the angle theta from pu
    total = sums[0]
    with np.errstate(invalid="ignore", divide="ignore"):
        a, h, c = sums[1] / total, sums[2] / total, sums[3] / total
    mean, half = 0.5 * (a + c), np.hypot(0.5 * (a - c), h)
    theta = 0.5 * np.arctan2(2 * h, a - c)
    d1 = np.cos(theta)[:, None] * pu + np.sin(theta)[:, None] * pv
    d2 = np.cross(n_unit, d1)
    bad = ~(total > 0) | ~(np.linalg.norm(normals, axis=1) > 0)
    if wanted is not None:
        bad |= ~np.asarray(wanted, bool)
    k1, k2 = mean + half, mean - half
    for arr in (k1, k2, d1, d2):
        arr[bad] = np.nan
    return k1, k2, d1, d2


def _face_tensors(vt: np.ndarray, faces: np.ndarray, normals: np.ndarray) -> tuple:
    """Step 1: each face's second fundamental form, fitted to the normal differences
    along its edges.

    :param vt: (3, V) component-major vertex positions, world units.
    :returns: ``(faces, (L, M, N), (t, b, fn), area)`` of the faces with a proper fit
        (not degenerate, edges not collinear): (F', 3) faces; II = [[L, M], [M, N]] in
        1/world unit, each (F',); the face frame, each (3, F') unit; (3, F') Voronoi
        corner areas, world units^2.
    """
    e = _edges(vt, faces)
    nt = normals.T
    dn = _edges(nt, faces)  # normal differences along the same edges

    # an orthonormal frame (t, b) of each face's plane, its normal fn = t x b
    t = e[0] / np.maximum(np.sqrt(_dot(e[0], e[0])), 1e-300)
    fn = _cross(e[0], e[1])
    twice_area = np.sqrt(_dot(fn, fn))
    fn = fn / np.maximum(twice_area, 1e-300)
    b = _cross(fn, t)

    # least squares for II = [[L, M], [M, N]]:  II (u_j, v_j) = (dn_j.t, dn_j.b), j = 0..2
    eu, ev = [_dot(x, t) for x in e], [_dot(x, b) for x in e]
    du, dv = [_dot(x, t) for x in dn], [_dot(x, b) for x in dn]
    suu, svv = sum(x * x for x in eu), sum(x * x for x in ev)
    suv = sum(x * y for x, y in zip(eu, ev))
    m0 = sum(x * y for x, y in zip(du, eu))
    m1 = sum(x * y + z * w for x, y, z, w in zip(du, ev, dv, eu))
    m2 = sum(x * y for x, y in zip(dv, ev))
    # the normal equations' matrix [[suu, suv, 0], [suv, tr, suv], [0, suv, svv]] (tr =
    # suu + svv) has determinant tr (suu svv - suv^2): zero only for collinear edges;
    # solved by its adjugate
    tr, gram = suu + svv, suu * svv - suv * suv
    ok = (twice_area > 0) & (gram > 1e-12 * tr * tr)
    with np.errstate(invalid="ignore", divide="ignore"):
        det = tr * gram
        L = ((tr * svv - suv * suv) * m0 - suv * svv * m1 + suv * suv * m2) / det
        M = (-suv * svv * m0 + suu * svv * m1 - suu * suv * m2) / det
        N = (suv * suv * m0 - suu * suv * m1 + (suu * tr - suv * suv) * m2) / det
    area = _corner_areas([x[:, ok] for x in e], 0.5 * twice_area[ok])
    return faces[ok], (L[ok], M[ok], N[ok]), (t[:, ok], b[:, ok], fn[:, ok]), area


def _vertex_tensors(faces: np.ndarray, tensor: tuple, frame: tuple, area: np.ndarray,
                    n_unit: np.ndarray, pu: np.ndarray, pv: np.ndarray) -> np.ndarray:
    """Step 2: the face tensors (:func:`_face_tensors`) in each corner vertex's tangent
    frame ``pu``, ``pv`` (each (V, 3)), summed with the corner areas as weights.

    :returns: (4, V): the weight (world units^2) and the weighted tensor entries ku, kuv,
        kv (1/world unit times the weight).
    """
    L, M, N = tensor
    t, b, fn = frame
    nv = len(n_unit)
    # Each face's tensor in the tangent frame (pu, pv) of each of its corners' vertices,
    # that frame first rotated about n x fn so that its normal n becomes the face's fn
    # (Rusinkiewicz's rot_coord_sys).  With pu, pv _|_ n, the rotated pu has in the face
    # frame u1 = pu.t - (n.t)(pu.fn) q, v1 = pu.b - (n.b)(pu.fn) q with q = 1/(1 + n.fn),
    # and the same for pv: nine dot products of the two frames per corner.
    frames = np.concatenate([pu.T, pv.T, n_unit.T])            # (9, V)
    sums = np.zeros((4, nv))                                    # weight, ku, kuv, kv
    for j in range(3):  # corner j of every face at once
        vid = faces[:, j]
        g = frames[:, vid]
        fu, fv, fnv = g[0:3], g[3:6], g[6:9]
        pu_t, pu_b, pu_n = _dot(fu, t), _dot(fu, b), _dot(fu, fn)
        pv_t, pv_b, pv_n = _dot(fv, t), _dot(fv, b), _dot(fv, fn)
        n_t, n_b, ndot = _dot(fnv, t), _dot(fnv, b), _dot(fnv, fn)
        # opposite normals: rtsc just turns the frame over, which leaves the projected
        # tensor (quadratic in the frame) as it is -- so the sign is not applied at all
        with np.errstate(invalid="ignore", divide="ignore"):
            q = np.where(ndot > -1.0 + 1e-12, 1.0 / (1.0 + ndot), 0.0)
        u1, v1 = pu_t - n_t * pu_n * q, pu_b - n_b * pu_n * q
        u2, v2 = pv_t - n_t * pv_n * q, pv_b - n_b * pv_n * q
        # (a1, b1) = II (u1, v1); then the tensor's entries in the (pu, pv) frame
        a1, b1 = L * u1 + M * v1, M * u1 + N * v1
        w = area[j]
        sums[0] += np.bincount(vid, weights=w, minlength=nv)
        sums[1] += np.bincount(vid, weights=w * (a1 * u1 + b1 * v1), minlength=nv)
        sums[2] += np.bincount(vid, weights=w * (a1 * u2 + b1 * v2), minlength=nv)
        sums[3] += np.bincount(vid, weights=w * ((L * u2 + M * v2) * u2 + (M * u2 + N * v2) * v2),
                               minlength=nv)
    return sums
