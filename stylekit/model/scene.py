"""The scene data model: named meshes with materials, a camera, lights and a frame.

All meshes of a scene are also seen as one *combined* mesh (vertices and faces
concatenated, in scene order).  Every stage works on the combined mesh, so a face index
or a vertex index in a curve attribute is always a *global* index; ``face_mesh`` maps a
global face back to its mesh.  Derived data (normals, edge adjacency, the ray-casting
BVH) is cached on the scene and keyed on a hash of the geometry, so animation frames with
new vertex positions never reuse stale data.
"""
from __future__ import annotations

import hashlib
import threading
from dataclasses import dataclass, field

import numpy as np

from stylekit.model.camera import Camera


@dataclass(frozen=True)
class Mesh:
    """One triangle mesh.

    :param name: object name (unique within a scene).
    :param vertices: (V, 3) float64, world units.
    :param faces: (F, 3) int64 vertex indices, counter-clockwise seen from outside.
    :param face_material: (F,) int32 index into ``materials``.
    :param materials: material names.
    :param source: the file it came from ("" for meshes made in code).
    :param face_mask: (F,) bool, faces whose curves a style may mask out, or None.
    :param vertex_mask: (V,) float 0..1 painted line mask per vertex, or None.
    :param fallback_normals: (V, 3) float painted world directions per vertex, or None:
        where the side of a curve's 2D normal is ambiguous, ``mrf`` orientation turns it
        towards this direction projected to the canvas (ribbons paper section 5); a zero
        row paints nothing.
    """

    name: str
    vertices: np.ndarray
    faces: np.ndarray
    face_material: np.ndarray | None = None
    materials: tuple = ("default",)
    source: str = ""
    face_mask: np.ndarray | None = None
    vertex_mask: np.ndarray | None = None
    fallback_normals: np.ndarray | None = None

    def __post_init__(self):
        object.__setattr__(self, "vertices", np.ascontiguousarray(self.vertices, dtype=np.float64))
        object.__setattr__(self, "faces", np.ascontiguousarray(self.faces, dtype=np.int64))
        if self.face_material is None:
            object.__setattr__(self, "face_material", np.zeros(len(self.faces), dtype=np.int32))
        else:
            object.__setattr__(self, "face_material",
                               np.ascontiguousarray(self.face_material, dtype=np.int32))


@dataclass(frozen=True)
class Light:
    """A directional light; ``direction`` (3,) points from the surface towards the light."""

    direction: tuple
    intensity: float = 1.0


@dataclass
class Scene:
    """What one frame renders: meshes, a camera, lights, and the frame number."""

    meshes: list
    camera: Camera
    lights: list = field(default_factory=list)
    frame: int = 0
    _cache: dict = field(default_factory=dict, repr=False, compare=False)
    # contour generators run side by side and share these caches: one lock per entry,
    # so each is built once
    _locks: dict = field(default_factory=dict, init=False, repr=False, compare=False)
    _guard: object = field(default_factory=threading.Lock, init=False, repr=False,
                           compare=False)

    def with_lights(self, lights: list) -> "Scene":
        """The same scene with other lights, sharing this one's geometry caches (lights
        change no cached mesh data)."""
        out = Scene(self.meshes, self.camera, list(lights), self.frame)
        out._cache, out._locks, out._guard = self._cache, self._locks, self._guard
        return out

    # -- pickling ----------------------------------------------------------------------
    def __getstate__(self) -> dict:
        # Locks do not pickle, and the caches hold native objects (the Embree BVH) and can
        # be far larger than the meshes: a copy in another process rebuilds what it needs
        state = dict(self.__dict__)
        for name in ("_cache", "_locks", "_guard"):
            state.pop(name, None)
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._cache = {}
        self._locks = {}
        self._guard = threading.Lock()

    # -- the combined mesh -------------------------------------------------------------
    @property
    def vertices(self) -> np.ndarray:
        """(V, 3) float64 world positions of all meshes, concatenated."""
        return self._combined()[0]

    @property
    def faces(self) -> np.ndarray:
        """(F, 3) int64 global vertex indices of all faces."""
        return self._combined()[1]

    @property
    def face_mesh(self) -> np.ndarray:
        """(F,) int32 index of the mesh each global face belongs to."""
        return self._combined()[2]

    @property
    def face_material(self) -> np.ndarray:
        """(F,) int32 global material id (index into :attr:`material_names`)."""
        return self._combined()[3]

    @property
    def material_names(self) -> list:
        """Global material names, ``"mesh/material"``."""
        return [f"{m.name}/{mat}" for m in self.meshes for mat in m.materials]

    @property
    def line_mask(self) -> tuple[np.ndarray, np.ndarray]:
        """(F,) float face mask and (V,) float vertex mask of the combined mesh (0 = none)."""
        def build():
            fm = [np.zeros(len(m.faces)) if m.face_mask is None else
                  np.asarray(m.face_mask, float) for m in self.meshes]
            vm = [np.zeros(len(m.vertices)) if m.vertex_mask is None else
                  np.asarray(m.vertex_mask, float) for m in self.meshes]
            return (np.concatenate(fm) if fm else np.zeros(0),
                    np.concatenate(vm) if vm else np.zeros(0))
        return self.cached("line_mask", build)

    @property
    def fallback_normals(self) -> np.ndarray | None:
        """(V, 3) painted fallback normals of the combined mesh (zero rows where a mesh
        has none), or None when no mesh has any (see :class:`Mesh`)."""
        if all(m.fallback_normals is None for m in self.meshes):
            return None
        return self.cached("fallback_normals", lambda: np.concatenate(
            [np.zeros((len(m.vertices), 3)) if m.fallback_normals is None else
             np.asarray(m.fallback_normals, float).reshape(-1, 3) for m in self.meshes]))

    def _combined(self):
        hit = self._cache.get("combined")
        if hit is not None:
            return hit
        vs, fs, fm, mats = [], [], [], []
        v0 = m0 = 0
        for i, m in enumerate(self.meshes):
            vs.append(m.vertices)
            fs.append(m.faces + v0)
            fm.append(np.full(len(m.faces), i, dtype=np.int32))
            mats.append(m.face_material + m0)
            v0 += len(m.vertices)
            m0 += len(m.materials)
        if not vs:
            out = (np.zeros((0, 3)), np.zeros((0, 3), np.int64), np.zeros(0, np.int32),
                   np.zeros(0, np.int32))
        else:
            out = (np.concatenate(vs), np.concatenate(fs), np.concatenate(fm),
                   np.concatenate(mats).astype(np.int32))
        self._cache["combined"] = out
        return out

    def geometry_key(self) -> str:
        """Hash of the combined vertex and face arrays: the key of every derived cache."""
        key = self._cache.get("geometry_key")
        if key is None:
            h = hashlib.blake2b(digest_size=16)
            h.update(self.vertices.tobytes())
            h.update(self.faces.tobytes())
            key = h.hexdigest()
            self._cache["geometry_key"] = key
        return key

    def cached(self, name: str, build):
        """Return ``build()`` cached under ``name`` for this geometry (see module doc)."""
        key = (name, self.geometry_key())
        hit = self._cache.get(key)
        if hit is not None:
            return hit
        with self._guard:
            lock = self._locks.setdefault(key, threading.RLock())
        with lock:
            if key not in self._cache:
                self._cache[key] = build()
        return self._cache[key]

    # -- bounds --------------------------------------------------------------------------
    def bounds(self) -> np.ndarray:
        """(2, 3) axis-aligned bounding box of all vertices that faces use, world units."""
        def build():
            if len(self.faces) == 0:
                return np.zeros((2, 3))
            used = np.zeros(len(self.vertices), bool)
            used[self.faces.ravel()] = True
            v = self.vertices[used]
            return np.stack([v.min(axis=0), v.max(axis=0)])
        return self.cached("bounds", build)

    def bounding_sphere(self) -> tuple[np.ndarray, float]:
        """Centre and radius of the bounding box's circumsphere (as autocam.py frames it)."""
        lo, hi = self.bounds()
        return (lo + hi) / 2.0, float(np.linalg.norm(hi - lo) / 2.0)
