"""USD stages (``.usd``, ``.usda``, ``.usdc``, ``.usdz``) through Pixar's usd-core.

usd-core is an optional dependency (the ``usd`` extra, ~30 MB): it is imported only
when a USD file is read, and its absence is a one-line error naming the extra.

What a stage gives (docs/input.md, "USD"):

* every ``UsdGeom.Mesh`` the stage draws, instance proxies of native instancing and the
  prototypes of ``UsdGeom.PointInstancer`` included, in world coordinates at the time
  code (the local-to-world transform, row vectors as USD writes them); the prim's path
  is the mesh name (``/World/Hero/Body``; a point instance adds ``[i]``);
* ``visibility`` and ``purpose`` as a renderer sees them: invisible prims and ``guide``
  or ``proxy`` ones are not drawn;
* polygons of any size, ``holeIndices`` removed, ``orientation = leftHanded`` and
  mirroring transforms turned counter-clockwise;
* the bound material (``UsdShade``, material-bind ``GeomSubset`` per face) as the
  face material, named by the material prim's path: ``material`` curves run between them;
* a ``mask`` primvar (float; vertex, varying or uniform) as the line mask, else the red
  channel of a vertex/varying ``displayColor``;
* with ``subdivide`` levels, the prim's own ``subdivisionScheme`` (``catmullClark``,
  the USD default, ``loop``; ``bilinear`` and ``none`` stay as they are), its
  infinitely sharp creases and corners and ``interpolateBoundary``.
"""
from __future__ import annotations

import re
from dataclasses import dataclass, field

import numpy as np

from stylekit.errors import MeshError

#: File extensions read as USD.
EXTENSIONS = (".usd", ".usda", ".usdc", ".usdz")
#: USD's value for an infinitely sharp crease or corner (``UsdGeom.Mesh.SHARPNESS_INFINITE``).
SHARPNESS_INFINITE = 10.0
_HINT = "pip install 'stylekit[usd]' (usd-core)"


@dataclass
class Part:
    """One drawn mesh of a stage: triangles in world units, with per-face and
    per-vertex data (the fields of the mesh readers' raw objects)."""

    name: str
    vertices: np.ndarray
    faces: np.ndarray
    face_material: np.ndarray | None = None
    materials: tuple = ("default",)
    face_mask: np.ndarray | None = None
    vertex_mask: np.ndarray | None = None


@dataclass
class _Poly:
    """A mesh prim's polygons in world units, before refinement and triangulation."""

    name: str
    points: np.ndarray
    counts: np.ndarray
    indices: np.ndarray
    face_material: np.ndarray
    materials: tuple
    face_mask: np.ndarray | None
    vertex_mask: np.ndarray | None
    scheme: str
    creases: np.ndarray
    corners: np.ndarray
    boundary: str
    notes: list = field(default_factory=list)


def pxr_modules(path):
    """``(Usd, UsdGeom, UsdShade, Gf)`` from usd-core.

    :raises MeshError: naming ``path`` and the extra to install when usd-core is missing.
    """
    try:
        from pxr import Gf, Usd, UsdGeom, UsdShade
    except ImportError:
        raise MeshError(path, f"reading USD needs usd-core: {_HINT}") from None
    return Usd, UsdGeom, UsdShade, Gf


def open_stage(path):
    """The ``Usd.Stage`` of ``path``.

    :raises MeshError: usd-core missing, or the file is not a readable stage.
    """
    Usd, _, _, _ = pxr_modules(path)
    from pxr import Tf
    try:
        stage = Usd.Stage.Open(str(path))
    except Tf.ErrorException as exc:
        text = " ".join(str(exc).split())
        # "Error in 'function' at line N in file F : 'what'": keep the what
        what = re.search(r" : '([^']*)", text)
        raise MeshError(path, f"not a valid USD file "
                              f"({(what.group(1) if what else text)[:160]})") from None
    if stage is None:
        raise MeshError(path, "not a valid USD file (usd-core could not open it)")
    return stage


def default_time(stage) -> float | None:
    """The time code a still renders: the stage's start time when it has a time range,
    else None (``Usd.TimeCode.EarliestTime()``: defaults, or each attribute's first sample)."""
    if stage.HasAuthoredTimeCodeRange():
        return float(stage.GetStartTimeCode())
    return None


def time_codes(stage) -> list:
    """The stage's frames: start to end time code by 1 (``[]`` without a time range)."""
    if not stage.HasAuthoredTimeCodeRange():
        return []
    t0, t1 = float(stage.GetStartTimeCode()), float(stage.GetEndTimeCode())
    return [t0 + k for k in range(int(np.floor(t1 - t0 + 1e-9)) + 1)]


def usd_time(time):
    """``Usd.TimeCode`` of a time code number (None: ``EarliestTime``)."""
    from pxr import Usd
    return Usd.TimeCode.EarliestTime() if time is None else Usd.TimeCode(float(time))


def up_axis(stage) -> tuple:
    """The stage's up axis as a (3,) world vector: (0, 1, 0) or (0, 0, 1)."""
    from pxr import UsdGeom
    return (0.0, 0.0, 1.0) if UsdGeom.GetStageUpAxis(stage) == UsdGeom.Tokens.z \
        else (0.0, 1.0, 0.0)


def read_usd(path, time=None, subdivide: int = 0, warnings: list | None = None) -> list:
    """The drawn meshes of a USD stage as triangles in world units.

    :param path: a ``.usd``/``.usda``/``.usdc``/``.usdz`` file.
    :param time: time code (None: :func:`default_time`).
    :param subdivide: refinement levels for prims whose ``subdivisionScheme`` is
        ``catmullClark`` or ``loop`` (0: the control mesh, triangulated).
    :param warnings: a list the one-line warnings are appended to.
    :returns: list of :class:`Part`, in stage traversal order.
    :raises MeshError: usd-core missing, an unreadable stage, a malformed mesh prim.
    """
    stage = open_stage(path)
    return stage_parts(path, stage, default_time(stage) if time is None else time,
                       subdivide, warnings)


def stage_parts(path, stage, time, subdivide: int = 0, warnings: list | None = None) -> list:
    """:func:`read_usd` on an open stage at ``time`` (a time code or None)."""
    warnings = [] if warnings is None else warnings
    polys = stage_polygons(path, stage, time)
    notes = sorted({n for p in polys for n in p.notes})
    warnings += [f"{path}: warning: {n}" for n in notes]
    return [refine_and_triangulate(p, subdivide) for p in polys]


def stage_polygons(path, stage, time) -> list:
    """Every drawn mesh prim of ``stage`` at ``time`` as world-space polygons."""
    Usd, UsdGeom, _, _ = pxr_modules(path)
    t = usd_time(time)
    cache = UsdGeom.XformCache(t)
    out = []
    it = iter(Usd.PrimRange.Stage(stage, Usd.TraverseInstanceProxies(Usd.PrimDefaultPredicate)))
    for prim in it:
        if not prim.IsA(UsdGeom.Imageable):
            continue
        img = UsdGeom.Imageable(prim)
        if img.ComputeVisibility(t) == UsdGeom.Tokens.invisible or \
                img.ComputePurpose() in (UsdGeom.Tokens.guide, UsdGeom.Tokens.proxy):
            it.PruneChildren()
            continue
        if prim.IsA(UsdGeom.PointInstancer):
            out += _point_instances(path, prim, t, cache)
            it.PruneChildren()  # prototypes are drawn only through the instancer
            continue
        if prim.IsA(UsdGeom.Mesh):
            m = np.array(cache.GetLocalToWorldTransform(prim), float)
            poly = _mesh_polygons(path, prim, t, m, str(prim.GetPath()))
            if poly is not None:
                out.append(poly)
    return out


def _point_instances(path, prim, t, cache) -> list:
    """The meshes of a PointInstancer's instances: each prototype's meshes (relative to
    the prototype's parent, so the prototype root's own transform counts) times the
    instance transform times the instancer's world transform."""
    from pxr import Usd, UsdGeom
    inst = UsdGeom.PointInstancer(prim)
    protos = inst.GetPrototypesRel().GetTargets()
    mats = inst.ComputeInstanceTransformsAtTime(t, t)
    ids = inst.GetProtoIndicesAttr().Get(t)
    if mats is None or ids is None:
        return []
    world = np.array(cache.GetLocalToWorldTransform(prim), float)
    stage = prim.GetStage()
    out = []
    for i, (pi, mi) in enumerate(zip(ids, mats)):
        root = stage.GetPrimAtPath(protos[int(pi)])
        if not root:
            continue
        for sub in Usd.PrimRange(root, Usd.TraverseInstanceProxies(Usd.PrimDefaultPredicate)):
            if not sub.IsA(UsdGeom.Mesh):
                continue
            img = UsdGeom.Imageable(sub)
            if img.ComputeVisibility(t) == UsdGeom.Tokens.invisible or \
                    img.ComputePurpose() in (UsdGeom.Tokens.guide, UsdGeom.Tokens.proxy):
                continue
            rel, _ = cache.ComputeRelativeTransform(sub, root.GetParent())
            m = np.array(rel, float) @ np.array(mi, float) @ world
            name = f"{prim.GetPath()}[{i}]{str(sub.GetPath())[len(str(root.GetPath())):]}"
            poly = _mesh_polygons(path, sub, t, m, name)
            if poly is not None:
                out.append(poly)
    return out


def _get(attr, t, default=None):
    value = attr.Get(t) if attr and attr.HasValue() else None
    return default if value is None else value


def _mesh_polygons(path, prim, t, matrix: np.ndarray, name: str):
    """One mesh prim as world polygons (None without faces)."""
    from pxr import UsdGeom
    mesh = UsdGeom.Mesh(prim)
    pts = np.asarray(_get(mesh.GetPointsAttr(), t, []), np.float64).reshape(-1, 3)
    counts = np.asarray(_get(mesh.GetFaceVertexCountsAttr(), t, []), np.int64).ravel()
    idx = np.asarray(_get(mesh.GetFaceVertexIndicesAttr(), t, []), np.int64).ravel()
    if len(counts) == 0 or len(pts) == 0:
        return None
    if counts.min() < 3:
        i = int(np.flatnonzero(counts < 3)[0])
        raise MeshError(path, f"mesh {name}: face {i} has {int(counts[i])} vertices "
                              f"(faceVertexCounts; at least 3)")
    if counts.sum() != len(idx):
        raise MeshError(path, f"mesh {name}: faceVertexCounts add up to "
                              f"{int(counts.sum())} but there are {len(idx)} "
                              f"faceVertexIndices")
    if idx.min() < 0 or idx.max() >= len(pts):
        raise MeshError(path, f"mesh {name}: a face refers to point {int(idx.max())} but "
                              f"there are {len(pts)} points")
    world = pts @ matrix[:3, :3] + matrix[3, :3]  # USD: row vectors, p' = p M
    notes = []
    mats, face_mat = _materials(prim, t, len(counts))
    fmask, vmask = _masks(prim, t, len(counts), len(pts), notes)
    scheme = str(_get(mesh.GetSubdivisionSchemeAttr(), t, "catmullClark"))
    boundary = str(_get(mesh.GetInterpolateBoundaryAttr(), t, "edgeAndCorner"))
    creases, corners = _sharp_tags(mesh, t, name, notes)
    left = str(_get(mesh.GetOrientationAttr(), t, "rightHanded")) == "leftHanded"
    if left != (np.linalg.det(matrix[:3, :3]) < 0):  # either one mirrors the winding
        idx = _reverse_polygons(counts, idx)
    holes = np.asarray(_get(mesh.GetHoleIndicesAttr(), t, []), np.int64).ravel()
    if len(holes):
        keep = np.ones(len(counts), bool)
        keep[holes[(holes >= 0) & (holes < len(counts))]] = False
        corner_keep = np.repeat(keep, counts)
        idx, counts = idx[corner_keep], counts[keep]
        face_mat = face_mat[keep]
        fmask = None if fmask is None else fmask[keep]
    return _Poly(name, world, counts, idx, face_mat, mats, fmask, vmask, scheme, creases,
                 corners, boundary, notes)


def _reverse_polygons(counts, idx):
    """Each polygon's vertices in reverse order (from its first vertex)."""
    start = np.repeat(np.concatenate([[0], np.cumsum(counts)[:-1]]), counts)
    n = np.repeat(counts, counts)
    pos = np.arange(len(idx)) - start
    return idx[start + (n - pos) % n]


def _materials(prim, t, n_faces: int) -> tuple:
    """``(material names, (F,) int32 ids)``: the prim's bound material, replaced per face
    by material-bind subsets; "default" where none is bound."""
    from pxr import UsdShade
    api = UsdShade.MaterialBindingAPI(prim)
    whole = api.ComputeBoundMaterial()[0]
    names = [str(whole.GetPath()) if whole else "default"]
    ids = np.zeros(n_faces, np.int32)
    for subset in api.GetMaterialBindSubsets():
        mat = UsdShade.MaterialBindingAPI(subset.GetPrim()).ComputeBoundMaterial()[0]
        if not mat:
            continue
        name = str(mat.GetPath())
        if name not in names:
            names.append(name)
        faces = np.asarray(_get(subset.GetIndicesAttr(), t, []), np.int64).ravel()
        ids[faces[(faces >= 0) & (faces < n_faces)]] = names.index(name)
    used = np.unique(ids)  # only materials some face has, in first-listed order
    remap = np.zeros(len(names), np.int32)
    remap[used] = np.arange(len(used))
    return tuple(names[i] for i in used), remap[ids]


def _masks(prim, t, n_faces: int, n_points: int, notes: list) -> tuple:
    """``(face mask (F,) bool or None, vertex mask (V,) float or None)`` from a ``mask``
    primvar, else from a per-vertex ``displayColor``'s red channel."""
    from pxr import UsdGeom
    api = UsdGeom.PrimvarsAPI(prim)
    pv = api.GetPrimvar("mask")
    if pv and pv.HasValue():
        values = np.asarray(pv.ComputeFlattened(t), float).ravel()
        interp = pv.GetInterpolation()
        if interp in (UsdGeom.Tokens.vertex, UsdGeom.Tokens.varying) and len(values) == n_points:
            return None, np.clip(values, 0.0, 1.0)
        if interp == UsdGeom.Tokens.uniform and len(values) == n_faces:
            return values > 0.5, None
        if interp == UsdGeom.Tokens.constant and len(values) >= 1:
            return np.full(n_faces, values[0] > 0.5), None
        notes.append(f"primvar 'mask' with {interp} interpolation is ignored (vertex, "
                     f"varying, uniform or constant are read)")
        return None, None
    pv = api.GetPrimvar("displayColor")
    if pv and pv.HasValue() and pv.GetInterpolation() in (UsdGeom.Tokens.vertex,
                                                           UsdGeom.Tokens.varying):
        values = np.asarray(pv.ComputeFlattened(t), float).reshape(-1, 3)
        if len(values) == n_points:
            return None, np.clip(values[:, 0], 0.0, 1.0)
    return None, None


def _sharp_tags(mesh, t, name: str, notes: list) -> tuple:
    """``(creases (C, 2), corners (K,))``: the infinitely sharp crease edges and corners;
    finite sharpness is noted and left smooth."""
    idx = np.asarray(_get(mesh.GetCreaseIndicesAttr(), t, []), np.int64).ravel()
    lengths = np.asarray(_get(mesh.GetCreaseLengthsAttr(), t, []), np.int64).ravel()
    sharp = np.asarray(_get(mesh.GetCreaseSharpnessesAttr(), t, []), float).ravel()
    edges = []
    pos = edge_k = 0
    finite = False
    per_crease = len(sharp) == len(lengths)  # else one sharpness per edge of each crease
    for k, n in enumerate(lengths):
        chain = idx[pos:pos + n]
        pos += n
        for j in range(len(chain) - 1):
            at = k if per_crease else edge_k
            s = sharp[at] if at < len(sharp) else 0.0
            edge_k += 1
            if s >= SHARPNESS_INFINITE:
                edges.append((chain[j], chain[j + 1]))
            elif s > 0:
                finite = True
    c_idx = np.asarray(_get(mesh.GetCornerIndicesAttr(), t, []), np.int64).ravel()
    c_sharp = np.asarray(_get(mesh.GetCornerSharpnessesAttr(), t, []), float).ravel()
    corners = c_idx[c_sharp[:len(c_idx)] >= SHARPNESS_INFINITE] if len(c_sharp) >= len(c_idx) \
        else np.zeros(0, np.int64)
    if finite or (len(c_sharp) and ((c_sharp > 0) & (c_sharp < SHARPNESS_INFINITE)).any()):
        notes.append("semi-sharp creases or corners (sharpness below 10) are refined as "
                     "smooth; only infinitely sharp ones are kept")
    return np.asarray(edges, np.int64).reshape(-1, 2), corners


def refine_and_triangulate(poly: _Poly, levels: int) -> Part:
    """A prim's polygons refined by its own scheme (``levels`` > 0) and fan-triangulated,
    with materials and masks carried to the new faces and points."""
    from stylekit.geometry.subdivision import catmull_clark, loop, triangulate
    points, counts, idx = poly.points, poly.counts, poly.indices
    face_mat, fmask, vmask = poly.face_material, poly.face_mask, poly.vertex_mask
    scheme = poly.scheme
    if levels > 0 and scheme == "loop" and not (counts == 3).all():
        scheme = "catmullClark"  # Loop is for triangles; OpenSubdiv refuses such a prim
    if levels > 0 and scheme in ("catmullClark", "loop"):
        boundary = "edgeAndCorner" if poly.boundary == "edgeAndCorner" else "edgeOnly"
        data = None if vmask is None else vmask[:, None]
        if scheme == "loop":
            r = loop(points, idx.reshape(-1, 3), levels, poly.creases, poly.corners,
                     boundary, data)
        else:
            r = catmull_clark(points, counts, idx, levels, poly.creases, poly.corners,
                              boundary, data)
        points, face_mat = r.points, face_mat[r.face_parent]
        fmask = None if fmask is None else fmask[r.face_parent]
        vmask = None if r.vertex_data is None else r.vertex_data[:, 0]
        counts, idx = np.full(len(r.faces), r.faces.shape[1], np.int64), r.faces.ravel()
    tris, src = triangulate(counts, idx)
    return Part(poly.name, points, tris, face_mat[src], poly.materials,
                None if fmask is None else fmask[src], vmask)
