"""First-hit ray casting against a scene's combined mesh with Embree (embreex).

The BVH is built once per geometry and cached on the scene; Embree reads the mesh's
arrays in place where it can (``stylekit.geometry.embreeshared``).  Embree works in
float32 and multiplies coordinates together: measured on a sphere, at 1e15 units wide no
ray hits it, at 1e-12 units 5 % of the rays hit the wrong face or none; and in float32 a
model offset by 1e12 keeps no digit of its shape.  So everything Embree sees is in a
normalised frame: world minus the scene's bounding-box centre, divided by a power of two
near half the box's longest side (exact in binary: the frame of a model scaled by 2**k is
bit-identical).
Origins and directions of rays go through the same similarity transform, which leaves
every ray parameter ``t`` unchanged, so callers work in world units only and see the same
hits at any scale and offset that float64 represents.
"""
from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

import numpy as np

from stylekit.errors import BackendUnavailable
from stylekit.geometry import embreeshared
from stylekit.parallel import workers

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
_F32_MAX = float(np.finfo(np.float32).max)
_POOLS: dict = {}  # thread count -> executor, made on first use


def _pool(n: int) -> ThreadPoolExecutor:
    if n not in _POOLS:
        _POOLS[n] = ThreadPoolExecutor(n, thread_name_prefix="stylekit-rays")
    return _POOLS[n]


class RayCaster:
    """Cast rays against the triangles of one scene (vertices (V, 3), faces (F, 3)).

    Rays are given in world units, or (the ``*_local`` methods) relative to
    :attr:`origin`: a point a hair off a surface (1e-5 of the scene size) cannot be
    written in world coordinates when the scene sits 1e12 from the world origin, but
    relative to the scene's centre it keeps every digit.
    """

    def __init__(self, vertices: np.ndarray, faces: np.ndarray):
        if _EMBREE_ERROR is not None:
            raise BackendUnavailable(f"ray casting needs embreex, which failed to import: "
                                     f"{_EMBREE_ERROR}")
        vertices = np.asarray(vertices, np.float64)
        lo = vertices.min(axis=0) if len(vertices) else np.zeros(3)
        hi = vertices.max(axis=0) if len(vertices) else np.zeros(3)
        #: (3,) world centre of the normalised frame (the bounding box's centre).
        self.origin = lo / 2.0 + hi / 2.0  # halves first: lo + hi may overflow
        #: world units per normalised unit (a power of two, 1 for an empty or point scene).
        self.scale = _power_of_two_scale(np.max(hi / 2.0 - lo / 2.0) * 2.0
                                         if len(vertices) else 0.0)
        self.n_faces = len(faces)
        self._scene = _rtcs.EmbreeScene()
        #: True when Embree reads the mesh in place (``stylekit.geometry.embreeshared``),
        #: not a copy.
        self.shared = False
        if len(faces):
            frame = (self.local(vertices) / self.scale).astype(np.float32)
            self._buffers = embreeshared.attach(self._scene, frame, faces)
            self.shared = self._buffers is not None
            if not self.shared:
                _mc.TriangleMesh(self._scene, frame, faces.astype(np.int32))

    def local(self, points) -> np.ndarray:
        """(..., 3) float64 world points relative to :attr:`origin` (world units)."""
        return np.asarray(points, np.float64) - self.origin

    def first_hit_from(self, origins: np.ndarray, targets: np.ndarray, tmax: float = 1.0):
        """Like :meth:`first_hit` with one origin per ray: (N, 3) origins, (N, 3) targets."""
        origins = np.asarray(origins, np.float64)
        d = np.asarray(targets, np.float64) - origins  # in world: both ends' own digits
        return self._cast(self.local(origins), d, tmax)

    def first_hit_local(self, origins: np.ndarray, targets: np.ndarray, tmax: float = 1.0):
        """:meth:`first_hit_from` for origins and targets (N, 3) given relative to
        :attr:`origin` (see :meth:`local`), world units."""
        origins = np.asarray(origins, np.float64)
        return self._cast(origins, np.asarray(targets, np.float64) - origins, tmax)

    def first_hit(self, origin: np.ndarray, targets: np.ndarray, tmax: float = 1.0):
        """Cast one ray from ``origin`` (3,) towards each of ``targets`` (N, 3), world.

        The direction is ``target - origin`` unnormalised, so the ray parameter is 1 at the
        target and the hit depth is ``t * depth(target)`` for a camera ray.

        :returns: ``face`` (N,) int64 global face id (-1: no hit before ``tmax``) and ``t``
            (N,) float64 ray parameter of the hit (``tmax`` where none).
        """
        origin = np.asarray(origin, np.float64)
        d = np.asarray(targets, np.float64).reshape(-1, 3) - origin
        return self._cast(self.local(origin), d, tmax)

    def _cast(self, o_local: np.ndarray, d: np.ndarray, tmax: float):
        """(N,) hit face and ray parameter for rays from ``o_local`` ((3,) for all, or
        (N, 3); relative to :attr:`origin`) along ``d`` (N, 3), world units; see
        :meth:`first_hit`."""
        n = len(d)
        if n == 0 or self.n_faces == 0:
            return np.full(n, -1, np.int64), np.full(n, float(tmax))
        o = (o_local / self.scale).astype(np.float32)
        if o.ndim == 1:
            o = np.broadcast_to(o, (n, 3))
        # The directions are also divided by one power of two 2**e that brings the largest
        # component of the batch into [0.5, 1) in the normalised frame: a ray 1 world unit
        # long is 1e-20 long in the frame of a 1e20-unit scene, and Embree hits nothing
        # with directions that short (measured: fine to 1e-15, nothing at 1e-20).  Powers
        # of two keep every bit; the ray parameter grows by 2**e and is scaled back.
        with np.errstate(invalid="ignore"):
            big = float(np.max(np.abs(d))) / self.scale
        grow = float(np.ldexp(1.0, int(np.frexp(big)[1]))) if np.isfinite(big) else 1.0
        d = (d * (1.0 / (self.scale * grow))).astype(np.float32)  # exact: a power of two
        dists = np.full(n, min(float(tmax) * grow, _F32_MAX), np.float32)
        face, tfar = self._run(o, d, dists)
        return face, np.where(face >= 0, tfar / grow, float(tmax))

    def _run(self, o: np.ndarray, d: np.ndarray, dists: np.ndarray):
        """(N,) primID and tfar (float64) for float32 origins, directions and ray lengths
        in the normalised frame, over all cores for big batches."""
        n = len(d)

        def trace(lo, hi):
            res = self._scene.run(np.ascontiguousarray(o[lo:hi]),
                                  np.ascontiguousarray(d[lo:hi]),
                                  dists=np.ascontiguousarray(dists[lo:hi]), output=1)
            return res["primID"].astype(np.int64), res["tfar"].astype(np.float64)
        k = workers()
        if k < 2 or n < PARALLEL_MIN_RAYS:
            return trace(0, n)
        cuts = np.linspace(0, n, k + 1).astype(int)
        parts = list(_pool(k).map(trace, cuts[:-1], cuts[1:]))
        return np.concatenate([p[0] for p in parts]), np.concatenate([p[1] for p in parts])


def _power_of_two_scale(extent: float) -> float:
    """The power of two nearest half of ``extent`` (world units), or 1 when that is 0
    or not finite: dividing by it is exact, so it moves no bit of the model's shape."""
    half = float(extent) / 2.0
    if not (np.isfinite(half) and half > 0.0):
        return 1.0
    return float(2.0 ** round(np.log2(half)))


def caster(scene) -> RayCaster:
    """The scene's cached :class:`RayCaster`."""
    return scene.cached("raycaster", lambda: RayCaster(scene.vertices, scene.faces))
