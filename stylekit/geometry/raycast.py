"""First-hit ray casting against a scene's combined mesh with Embree (embreex).

The BVH is built once per geometry and cached on the scene.  Embree works in float32, so
vertices are shifted to the scene's bounding-box centre first: that keeps the relative
precision of a hit near 1e-7 of the scene size wherever the model sits in world space.
"""
from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

import numpy as np

from ..errors import BackendUnavailable
from ..parallel import workers

try:  # trimesh-style wrapper: the original ImportError surfaces when a ray is needed
    from embreex import mesh_construction as _mc
    from embreex import rtcore_scene as _rtcs
    _EMBREE_ERROR = None
except Exception as exc:  # pragma: no cover - depends on the installation
    _EMBREE_ERROR = exc

has_embree = _EMBREE_ERROR is None

#: Batches of at least this many rays are split over the CPU's cores: Embree releases the
#: GIL while it traces, so threads scale (2 cores: 1.9x on 1M rays).  The split changes
#: nothing in the answer, ray by ray.
PARALLEL_MIN_RAYS = 40_000
_POOLS: dict = {}  # thread count -> executor, made on first use


def _pool(n: int) -> ThreadPoolExecutor:
    if n not in _POOLS:
        _POOLS[n] = ThreadPoolExecutor(n, thread_name_prefix="stylekit-rays")
    return _POOLS[n]


class RayCaster:
    """Cast rays against the triangles of one scene (vertices (V, 3), faces (F, 3))."""

    def __init__(self, vertices: np.ndarray, faces: np.ndarray):
        if _EMBREE_ERROR is not None:
            raise BackendUnavailable(f"ray casting needs embreex, which failed to import: "
                                     f"{_EMBREE_ERROR}")
        lo = vertices.min(axis=0) if len(vertices) else np.zeros(3)
        hi = vertices.max(axis=0) if len(vertices) else np.zeros(3)
        self.origin = (lo + hi) / 2.0
        self.n_faces = len(faces)
        self._scene = _rtcs.EmbreeScene()
        if len(faces):
            _mc.TriangleMesh(self._scene, (vertices - self.origin).astype(np.float32),
                             faces.astype(np.int32))

    def first_hit_from(self, origins: np.ndarray, targets: np.ndarray, tmax: float = 1.0):
        """Like :meth:`first_hit` with one origin per ray: (N, 3) origins, (N, 3) targets."""
        n = len(targets)
        if n == 0 or self.n_faces == 0:
            return np.full(n, -1, np.int64), np.full(n, float(tmax))
        o = (np.asarray(origins) - self.origin).astype(np.float32)
        d = (np.asarray(targets) - np.asarray(origins)).astype(np.float32)
        face, tfar = self._run(o, d, tmax)
        return face, np.where(face >= 0, tfar, float(tmax))

    def _run(self, o: np.ndarray, d: np.ndarray, tmax: float):
        """(N,) primID and tfar for float32 origins and directions (relative to origin),
        over all cores for big batches."""
        n = len(d)

        def trace(lo, hi):
            res = self._scene.run(np.ascontiguousarray(o[lo:hi]),
                                  np.ascontiguousarray(d[lo:hi]),
                                  dists=np.full(hi - lo, tmax, np.float32), output=1)
            return res["primID"].astype(np.int64), res["tfar"].astype(np.float64)
        k = workers()
        if k < 2 or n < PARALLEL_MIN_RAYS:
            return trace(0, n)
        cuts = np.linspace(0, n, k + 1).astype(int)
        parts = list(_pool(k).map(trace, cuts[:-1], cuts[1:]))
        return np.concatenate([p[0] for p in parts]), np.concatenate([p[1] for p in parts])

    def first_hit(self, origin: np.ndarray, targets: np.ndarray, tmax: float = 1.0):
        """Cast one ray from ``origin`` (3,) towards each of ``targets`` (N, 3), world.

        The direction is ``target - origin`` unnormalised, so the ray parameter is 1 at the
        target and the hit depth is ``t * depth(target)`` for a camera ray.

        :returns: ``face`` (N,) int64 global face id (-1: no hit before ``tmax``) and ``t``
            (N,) float64 ray parameter of the hit (``tmax`` where none).
        """
        n = len(targets)
        if n == 0 or self.n_faces == 0:
            return np.full(n, -1, np.int64), np.full(n, float(tmax))
        o = np.broadcast_to((np.asarray(origin) - self.origin).astype(np.float32), (n, 3))
        d = (np.asarray(targets) - np.asarray(origin)).astype(np.float32)
        face, tfar = self._run(o, d, tmax)
        return face, np.where(face >= 0, tfar, float(tmax))


def caster(scene) -> RayCaster:
    """The scene's cached :class:`RayCaster`."""
    return scene.cached("raycaster", lambda: RayCaster(scene.vertices, scene.faces))
