"""Suggestive contours (stage 1; DeCarlo et al. 2003): zero crossings of the radial
curvature where its derivative along the projected view direction is positive, on
front-facing surface.

Principal curvatures come from one of two estimators (the ``curvature`` parameter):

* ``rusinkiewicz`` -- :mod:`stylekit.geometry.curvature`, in this process and thread
  (numpy only), from vertex normals with Max's weights, as in DeCarlo and
  Rusinkiewicz's own rtsc;
* ``pymeshlab`` -- pymeshlab's quadric fit, run in worker processes
  (:func:`stylekit.parallel.in_processes`): it is unsafe beside other threads and
  aborts its process on some meshes, which then is a one-line error naming the mesh.

Either way the generator runs in a contour thread beside the others.
"""
from __future__ import annotations

import hashlib

import numpy as np

from stylekit import hookimpl
from stylekit.errors import MeshError
from stylekit.geometry import curvature as rusinkiewicz
from stylekit.geometry.topology import edge_table, edges, face_normals, vertex_normals
from stylekit.parallel import in_processes
from stylekit.geometry.edgecurves import EDGE_ATTRS
from stylekit.geometry.levelsets import level_set
from stylekit.registry import Algorithm, Param


#: The estimators suggestive contours can take principal curvatures from.
ESTIMATORS = ("rusinkiewicz", "pymeshlab")

#: pymeshlab's quadric fit at a vertex reads its 1-ring; with this many rings of margin
#: around the wanted vertices, their values are bit-identical to a whole-mesh fit
#: (measured: 2 rings suffice; tests/test_levelsets.py checks it).
CURVATURE_MARGIN_RINGS = 3


def principal_curvatures(scene, wanted: np.ndarray | None = None,
                         estimator: str = "rusinkiewicz"):
    """(V,) k1, (V,) k2 (1/world unit) and (V, 3) unit directions d1, d2 per vertex of
    the combined mesh (cached per geometry, estimator and ``wanted``).

    :param wanted: (V,) bool: only these vertices are needed; the others are NaN.
        Default all.  The values on them are the whole-mesh ones, bit for bit.
    :param estimator: ``rusinkiewicz`` (k1 >= k2; NaN where a vertex has no proper face)
        or ``pymeshlab`` (k1 is the value measured along d1, not necessarily the larger;
        0, or NaN with ``wanted``, at vertices no fitted face uses).
    :raises MeshError: pymeshlab failed or its worker process died on this mesh.
    """
    if estimator == "rusinkiewicz":
        return scene.cached("rusinkiewicz_curvatures" + _wanted_key(wanted),
                            lambda: rusinkiewicz.principal_curvatures(
                                scene.vertices, scene.faces, curvature_normals(scene),
                                wanted))
    if estimator != "pymeshlab":
        raise ValueError(f"unknown curvature estimator {estimator!r}")
    key = "principal_curvatures" + _wanted_key(wanted)

    def build():
        fits = curvature_fits(scene, wanted)
        if isinstance(fits, CurvatureFailed):
            raise MeshError(", ".join(m.name for m in scene.meshes),
                            f"suggestive contours need curvature, and pymeshlab could not "
                            f"fit it here ({fits})")
        if fits is None:
            nan = np.full(len(scene.vertices), np.nan)
            return nan, nan, np.full((len(nan), 3), np.nan), np.full((len(nan), 3), np.nan)
        used, k_max, dir1, dir2, k_min = fits
        nv = len(scene.vertices)

        def full(values, shape=()):
            arr = np.full((nv,) + shape, np.nan if wanted is not None else 0.0)
            arr[used] = values
            return arr
        ka, kb = full(k_max), full(k_min)
        d1, d2 = full(dir1, (3,)), full(dir2, (3,))
        # Which value belongs to d1 is not documented: measure the normal curvature along
        # d1 from the one-ring (2 n.(pj - pi) / |pj - pi|^2, weighted by alignment) and
        # give d1 the closer of the two values.
        kd1 = _curvature_along(scene, d1, wanted)
        swap = np.abs(kd1 - kb) < np.abs(kd1 - ka)
        k1, k2 = np.where(swap, kb, ka), np.where(swap, ka, kb)
        if wanted is not None:  # the margin's fits saw a cut neighbourhood: not exact
            for arr in (k1, k2, d1, d2):
                arr[~wanted] = np.nan
        return k1, k2, d1, d2
    return scene.cached(key, build)


def _wanted_key(wanted) -> str:
    if wanted is None or wanted.all():
        return ""
    return "-" + hashlib.blake2b(np.packbits(wanted).tobytes(), digest_size=8).hexdigest()


def curvature_normals(scene) -> np.ndarray:
    """(V, 3) unit vertex normals for the Rusinkiewicz estimator: Max's weights, as in
    rtsc (exact on a sphere's inscribed mesh, where area weights are 5-6 % off on an
    icosphere's uneven faces); cached."""
    return scene.cached("max_weighted_normals", lambda: rusinkiewicz.max_weighted_normals(
        scene.vertices, scene.faces))


def curvature_fits(scene, wanted: np.ndarray | None = None):
    """pymeshlab's two quadric fits around ``wanted`` (:data:`CURVATURE_MARGIN_RINGS`
    rings of faces beyond them), cached: (used vertices, their max curvature,
    direction 1, direction 2, min curvature), or None when there is nothing to fit, or
    a :class:`CurvatureFailed` reason.  The fits run in worker processes, so this is
    safe in any thread."""
    def build():
        faces = scene.faces
        if wanted is not None and not wanted.all():
            vm = np.asarray(wanted, bool).copy()
            for _ in range(CURVATURE_MARGIN_RINGS):
                fm = vm[faces].any(axis=1)
                vm[faces[fm]] = True
            faces = faces[vm[faces].all(axis=1)]
        faces = _with_interior_vertices(faces)
        if len(faces) == 0:
            return None
        # pymeshlab drops unreferenced vertices: give it only the used ones, map back after
        used, local = np.unique(faces, return_inverse=True)
        verts, tris = scene.vertices[used], local.reshape(-1, 3).astype(np.int32)
        # one value per call, the two calls in two worker processes at once: a crash in
        # pymeshlab (it aborts on some meshes) ends the worker, not the render
        try:
            (k_max, dir1, dir2), (k_min, _, _) = in_processes(
                [(_fit_curvature, (verts, tris, "Max Curvature")),
                 (_fit_curvature, (verts, tris, "Min Curvature"))])
        except Exception as e:  # noqa: BLE001 - pymeshlab's own errors, or the worker's end
            return CurvatureFailed(str(e).splitlines()[0] if str(e) else type(e).__name__)
        return used, k_max, dir1, dir2, k_min
    return scene.cached("curvature_fits" + _wanted_key(wanted), build)


class CurvatureFailed(str):
    """Why pymeshlab failed: what :func:`curvature_fits` gives then (cached like a result)."""


def _with_interior_vertices(faces: np.ndarray) -> np.ndarray:
    """The faces of the connected parts that have at least one vertex off their border.
    pymeshlab's curvature fit aborts the process (``double free or corruption``) on a
    part made only of border vertices, such as a flat strip two vertices wide or an
    open tube one face tall: such parts are left out (their curvature stays NaN)."""
    if len(faces) == 0:
        return faces
    import scipy.sparse as sp
    from scipy.sparse.csgraph import connected_components

    nv, nf = int(faces.max()) + 1, len(faces)
    et = edge_table(faces)
    border = np.zeros(nv, bool)
    border[et.vertices[et.face_count == 1].ravel()] = True
    used = np.zeros(nv, bool)
    used[faces.ravel()] = True
    # faces and vertices as one graph: a face joins its three vertices
    graph = sp.coo_matrix((np.ones(3 * nf, bool), (np.repeat(np.arange(nf), 3),
                                                    faces.ravel())), shape=(nf, nv)).tocsr()
    n, label = connected_components(sp.bmat([[None, graph], [graph.T, None]]),
                                    directed=False)
    good = np.zeros(n, bool)
    good[label[nf:][used & ~border]] = True
    return faces[good[label[:nf]]]


def _front_vertices(scene) -> np.ndarray:
    """(V,) bool: vertices of front-facing faces, where suggestive contours can be
    (cached per eye position)."""
    eye = scene.camera.eye_array

    def build():
        V, Fa = scene.vertices, scene.faces
        # face centres column by column (the sum and division of V[Fa].mean(axis=1), in
        # 1-D gathers: several times faster than gathering (F, 3, 3) rows)
        centre = np.empty((len(Fa), 3))
        for c in range(3):
            x = np.ascontiguousarray(V[:, c])
            centre[:, c] = (x[Fa[:, 0]] + x[Fa[:, 1]] + x[Fa[:, 2]]) / 3.0
        view_all = eye - centre
        wanted = np.zeros(len(V), bool)
        wanted[Fa[np.einsum("ij,ij->i", face_normals(scene), view_all) > 0]] = True
        return wanted
    return scene.cached("front_vertices-" + eye.astype(float).tobytes().hex(), build)


def _fit_curvature(verts, tris, value: str):
    """pymeshlab's quadric-fitting principal curvature: (V,) the chosen ``value`` and
    (V, 3) both principal directions (unit).  Run in a worker process."""
    import pymeshlab  # imported only for suggestive contours

    ms = pymeshlab.MeshSet()
    ms.add_mesh(pymeshlab.Mesh(vertex_matrix=verts, face_matrix=tris))
    ms.compute_curvature_principal_directions_per_vertex(curvcolormethod=value)
    m = ms.current_mesh()
    return (m.vertex_scalar_array().copy(), m.vertex_curvature_principal_dir1_matrix().copy(),
            m.vertex_curvature_principal_dir2_matrix().copy())


def _curvature_along(scene, direction: np.ndarray, only: np.ndarray | None = None):
    """(V,) normal curvature estimated along a tangent direction per vertex (1/world
    unit); with ``only`` (V,) bool, just at those vertices (0 elsewhere)."""
    et = edges(scene)
    V, n = scene.vertices, vertex_normals(scene)
    num = np.zeros(len(V))
    den = np.zeros(len(V))
    dl = np.maximum(np.linalg.norm(direction, axis=1), 1e-300)
    for i, j in ((et.vertices[:, 0], et.vertices[:, 1]), (et.vertices[:, 1], et.vertices[:, 0])):
        if only is not None:
            keep = only[i]
            i, j = i[keep], j[keep]
        d = V[j] - V[i]
        dd = np.einsum("ij,ij->i", d, d)
        kappa = -2.0 * np.einsum("ij,ij->i", n[i], d) / np.maximum(dd, 1e-300)
        t = d - np.einsum("ij,ij->i", d, n[i])[:, None] * n[i]
        cos = np.einsum("ij,ij->i", t, direction[i]) / (
            np.maximum(np.linalg.norm(t, axis=1), 1e-300) * dl[i])
        w = cos ** 4
        num += np.bincount(i, weights=w * kappa, minlength=len(V))
        den += np.bincount(i, weights=w, minlength=len(V))
    return num / np.maximum(den, 1e-300)


def radial_curvature(scene, wanted: np.ndarray | None = None,
                     estimator: str = "rusinkiewicz") -> np.ndarray:
    """(V,) curvature of the surface along the view direction projected into the tangent
    plane (DeCarlo et al.), 1/world unit: k1 cos^2(phi) + k2 sin^2(phi); NaN outside
    ``wanted``."""
    k1, k2, d1, _ = principal_curvatures(scene, wanted, estimator)
    # the tangent plane d1 lies in: the normals the estimator measured from
    n = curvature_normals(scene) if estimator == "rusinkiewicz" else vertex_normals(scene)
    v = scene.camera.eye_array - scene.vertices
    w = v - np.einsum("ij,ij->i", v, n)[:, None] * n
    wl = np.linalg.norm(w, axis=1)
    d1l = np.linalg.norm(d1, axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        c = np.einsum("ij,ij->i", w, d1) / (wl * d1l)
    c2 = np.nan_to_num(c, nan=1.0) ** 2
    return k1 * c2 + k2 * (1 - c2)


def suggestive(ctx, _data, min_derivative: float, curvature: str):
    """Suggestive contours: zero crossings of radial curvature where its derivative along
    the projected view direction is positive, on front-facing surface."""
    scene = ctx.scene
    # curvature is estimated only where it can matter: the vertices of front-facing
    # faces (the same test as the final one in suggestive_lines), about half of a
    # closed mesh
    wanted = _front_vertices(scene)
    with np.errstate(invalid="ignore", divide="ignore"):  # NaN off the wanted part
        kr = radial_curvature(scene, wanted, curvature)
    return suggestive_lines(scene, kr, min_derivative)


def suggestive_lines(scene, kr: np.ndarray, min_derivative: float = 0.0):
    """The suggestive contours of a radial-curvature field: its zero crossings (``kr``
    (V,), 1/world unit, linear on each face; no line through a face with a NaN corner)
    where its derivative along the projected view exceeds ``min_derivative``, on
    front-facing faces.  Curves of kind ``suggestive``."""
    with np.errstate(invalid="ignore", divide="ignore"):
        c = level_set(scene, kr, "suggestive")
    if c.n_curves == 0:
        return c
    face = c.attrs["face"][0::2]
    F, V = scene.faces[face], scene.vertices
    tri = V[F]
    # gradient of the linear kr on each face, and the view direction projected on it
    e1, e2 = tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]
    nrm = np.cross(e1, e2)
    area2 = np.einsum("ij,ij->i", nrm, nrm)
    k = kr[F]
    with np.errstate(invalid="ignore", divide="ignore"):
        grad = (np.cross(nrm, e2) * (k[:, 1] - k[:, 0])[:, None] +
                np.cross(e1, nrm) * (k[:, 2] - k[:, 0])[:, None]) / area2[:, None]
    nhat = nrm / np.sqrt(np.maximum(area2, 1e-300))[:, None]
    view = scene.camera.eye_array - tri.mean(axis=1)
    w = view - np.einsum("ij,ij->i", view, nhat)[:, None] * nhat
    dist = np.linalg.norm(view, axis=1)
    deriv = np.einsum("ij,ij->i", np.nan_to_num(grad), w) / np.maximum(dist, 1e-300)
    front = np.einsum("ij,ij->i", nhat, view) > 0
    keep = front & (deriv > min_derivative)
    return c.select_curves(keep)


@hookimpl
def stylekit_register_algorithms():
    return [
        Algorithm("contours", "suggestive", suggestive, (
            Param("min_derivative", "float", 0.0, "", 0.0, None,
                  "keep zero crossings whose radial-curvature derivative along the view "
                  "exceeds this (per world unit, scaled by distance); raise it to thin out"),
            Param("curvature", "choice", "rusinkiewicz", "",
                  doc="principal curvature estimator: rusinkiewicz (in process, numpy) or "
                      "pymeshlab (quadric fit, in worker processes)", choices=ESTIMATORS),
        ), "Suggestive contours (DeCarlo et al.): zero crossings of radial curvature with "
           "positive derivative along the view, on front-facing surface; principal "
           "curvatures by Rusinkiewicz's estimator (or pymeshlab's quadric fit).",
           EDGE_ATTRS, concurrent=True, emits=("suggestive",)),
    ]
