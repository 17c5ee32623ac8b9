"""Mesh loading and validation: OBJ, PLY, STL, OFF (readers here), GLB/glTF (trimesh), USD.

The four simple formats are read with numpy directly: ``import trimesh`` alone takes about
1.1 s on the reference machine, more than the whole render of a 75K-face model, and the
command's wall time is a product target.  glTF/GLB scene graphs are flattened with
trimesh (imported only then); ``tests/test_meshio.py`` checks every reader against
trimesh on the same files.

What loading does to a mesh, in order (docs/input.md documents it too):

1. polygons are fan-triangulated (0, i, i+1);
2. with ``weld=True`` (the default) vertices with bit-identical coordinates are merged,
   since STL stores three unshared corners per triangle and many OBJ/PLY exporters split
   vertices along UV or normal seams; nothing else is merged (no distance tolerance);
3. faces that repeat a vertex or have zero area, and exact duplicate faces, are removed
   with a warning (their normals are undefined and they would create false contours);
4. inconsistent winding (two faces crossing an edge in the same direction) is repaired
   by :func:`orient_faces`, with a warning; ``repair=False`` makes it an error.  A repaired
   closed component ends up facing outward, an open one keeps the orientation most of its
   faces had; a non-orientable one (Moebius strip) keeps the inconsistent edges no
   orientation can remove, says how many, and still renders.

Line masks come along: faces of OBJ groups named ``mask...`` (``g mask_eyes``), and the red
channel of vertex colours (PLY ``red``, OBJ ``v x y z r g b``) as a 0..1 value; a style
reads them as the ``mask`` attribute (``select mask < 0.5``).

Only regular files are read (a FIFO would block, ``/dev/zero`` never ends), and what a
header promises is checked against the file's real size before anything is allocated.
A UTF-8 byte-order mark at the start of a text file is skipped.

Errors are :class:`~stylekit.errors.MeshError` naming the file and the problem.
"""
from __future__ import annotations

import os
import re
import stat
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from stylekit.constants import MAX_COORDINATE, TOL
from stylekit.errors import MeshError
from stylekit.model.scene import Mesh

FORMATS = (".obj", ".ply", ".stl", ".off", ".glb", ".gltf", ".usd", ".usda", ".usdc", ".usdz")


@dataclass
class Loaded:
    """Meshes read from one file, and the warnings loading produced."""

    meshes: list
    warnings: list = field(default_factory=list)


@dataclass
class _Raw:
    name: str
    vertices: np.ndarray
    faces: np.ndarray
    face_material: np.ndarray | None = None
    materials: tuple = ("default",)
    face_mask: np.ndarray | None = None  # (F,) bool: face in a group named mask*
    vertex_mask: np.ndarray | None = None  # (V,) 0..1: the vertex colour's red channel
    face_polygon: np.ndarray | None = None  # (F,) the file polygon each fan triangle is of


# -- public ---------------------------------------------------------------------------------

def load_mesh(path, weld: bool = True, repair: bool = True, subdivide: int = 0,
              time=None) -> Loaded:
    """Read and validate a mesh file.

    :param path: file path; the format comes from the extension (:data:`FORMATS`).
    :param weld: merge bit-identical vertices (see the module docstring).
    :param repair: fix inconsistent winding instead of failing.
    :param subdivide: subdivision levels (``stylekit.io.refine``; USD prims by their
        own scheme, ``stylekit.io.usd``).
    :param time: USD time code to read (None: the stage's start).
    :returns: :class:`Loaded` with one :class:`~stylekit.model.scene.Mesh` per object.
    :raises MeshError: missing file, unknown format, unreadable or invalid mesh.
    """
    p = Path(path)
    try:
        st = os.stat(p)  # follows symbolic links: what would be read
    except FileNotFoundError:
        raise MeshError(path, "no such file") from None
    except OSError as exc:
        raise MeshError(path, f"cannot read: {exc.strerror or exc}") from exc
    if stat.S_ISDIR(st.st_mode):
        raise MeshError(path, "is a directory, not a mesh file")
    if not stat.S_ISREG(st.st_mode):
        # never opened: a FIFO blocks until a writer comes, a device may never end
        raise MeshError(path, f"is {_file_kind(st.st_mode)}, not a mesh file (only regular "
                              f"files are read)")
    ext = p.suffix.lower()
    if ext not in FORMATS:
        raise MeshError(path, f"unknown mesh format '{ext or p.name}' (supported: "
                              f"{', '.join(FORMATS)})")
    try:
        with open(p, "rb") as fh:
            data = fh.read()
    except OSError as exc:
        raise MeshError(path, f"cannot read: {exc.strerror or exc}") from exc
    except MemoryError:
        raise MeshError(path, f"too large to read into memory ({st.st_size} bytes)") from None
    if not data.strip():
        raise MeshError(path, "is empty")
    reader = {".obj": _read_obj, ".ply": _read_ply, ".stl": _read_stl, ".off": _read_off,
              ".glb": _read_gltf, ".gltf": _read_gltf}.get(ext, _read_usd)
    out = Loaded([])
    try:
        raws = reader(p, data) if reader is not _read_usd else \
            reader(p, data, time, subdivide, out.warnings)
    except MeshError:
        raise
    except (ValueError, IndexError, KeyError, TypeError, OverflowError, UnicodeDecodeError,
            EOFError) as exc:
        raise MeshError(path, f"not a valid {ext[1:].upper()} file ({_short(exc)})") from exc
    except MemoryError:
        raise MeshError(path, f"too large to load into memory ({len(data)} bytes read)") \
            from None
    if not raws or all(len(r.vertices) == 0 for r in raws):
        raise MeshError(path, "empty mesh: no vertices")
    if all(len(r.faces) == 0 for r in raws):
        raise MeshError(path, "has no faces (a point cloud or an empty mesh)")
    for raw in raws:
        if len(raw.faces) == 0:
            out.warnings.append(f"{path}: warning: object '{raw.name}' has no faces; skipped")
            continue
        mesh = _validate(path, raw, weld, repair, out.warnings)
        if subdivide > 0 and reader is not _read_usd:
            from stylekit.io.refine import refine_mesh
            mesh = refine_mesh(mesh, raw.face_polygon, subdivide)
        out.meshes.append(mesh)
    return out


def _short(exc) -> str:
    text = str(exc).strip().splitlines()
    return (text[0][:120] if text else type(exc).__name__)


def _file_kind(mode: int) -> str:
    if stat.S_ISFIFO(mode):
        return "a FIFO (named pipe)"
    if stat.S_ISCHR(mode):
        return "a character device"
    if stat.S_ISBLK(mode):
        return "a block device"
    if stat.S_ISSOCK(mode):
        return "a socket"
    return "not a regular file"


def check_coordinates(path, vertices: np.ndarray, label: str = "") -> None:
    """Refuse coordinates too large to draw: beyond :data:`~stylekit.constants.
    MAX_COORDINATE` (world units) squared areas overflow float64.

    :param vertices: (V, 3) float, finite.
    :param label: prefix for the message
        (``"object 'x': "``).
    :raises MeshError: naming ``path``, the first such vertex and its magnitude.
    """
    if len(vertices) == 0 or float(np.abs(vertices).max()) <= MAX_COORDINATE:
        return  # the common case: one pass, no per-row reduction
    mag = np.max(np.abs(vertices), axis=1)
    i = int(np.argmax(mag))
    if mag[i] > MAX_COORDINATE:
        raise MeshError(path, f"{label}vertex {i} has a coordinate of {mag[i]:.3g}: too large "
                              f"to draw (at most {MAX_COORDINATE:g} in magnitude, where "
                              f"squared areas still fit in float64); scale the model down")


# -- validation and repair -----------------------------------------------------------------

def _validate(path, raw: _Raw, weld: bool, repair: bool, warnings: list) -> Mesh:
    v = np.asarray(raw.vertices, dtype=np.float64).reshape(-1, 3)
    f = np.asarray(raw.faces, dtype=np.int64).reshape(-1, 3)
    mat = (np.zeros(len(f), np.int32) if raw.face_material is None
           else np.asarray(raw.face_material, np.int32))
    label = f"object '{raw.name}': " if raw.name and raw.name != Path(path).stem else ""
    if not np.isfinite(v).all():  # one flat pass first: the per-row test only on failure
        bad = ~np.all(np.isfinite(v), axis=1)
        i = int(np.flatnonzero(bad)[0])
        raise MeshError(path, f"{label}vertex {i} has a non-finite coordinate "
                              f"({', '.join(f'{x:g}' for x in v[i])}); "
                              f"{int(bad.sum())} such vertices")
    if f.min() < 0 or f.max() >= len(v):
        i = int(np.flatnonzero((f < 0).any(axis=1) | (f >= len(v)).any(axis=1))[0])
        raise MeshError(path, f"{label}face {i} refers to vertex {f[i].tolist()} but there "
                              f"are only {len(v)} vertices")
    used = np.zeros(len(v), bool)
    used[f.ravel()] = True
    check_coordinates(path, v[used] if not used.all() else v, label)
    if weld:
        v, f, raw.vertex_mask = _weld(v, f, raw.vertex_mask)
    degenerate, dup, et = _bad_faces(v, f)
    drop = degenerate | dup
    if drop.all():
        raise MeshError(path, f"{label}all {len(f)} faces are degenerate (zero area or a "
                              f"repeated vertex)")
    if degenerate.any():
        warnings.append(f"{path}: warning: {label}removed {int(degenerate.sum())} degenerate "
                        f"faces (zero area or a repeated vertex)")
    if dup.any():
        warnings.append(f"{path}: warning: {label}removed {int(dup.sum())} duplicate faces")
    fmask = None if raw.face_mask is None else np.asarray(raw.face_mask, bool)
    if drop.any():
        f, mat = f[~drop], mat[~drop]
        if raw.face_polygon is not None:
            raw.face_polygon = raw.face_polygon[~drop]
        fmask = None if fmask is None else fmask[~drop]
        et = None  # built on the faces before the drop
    f2 = _check_winding(path, label, v, f, repair, warnings, et)
    mesh = Mesh(raw.name, v, f2, mat, tuple(raw.materials), str(path), fmask,
                None if raw.vertex_mask is None else np.asarray(raw.vertex_mask, float))
    if et is not None and f2 is f and mesh.faces is f:
        from stylekit.geometry.topology import remember_edge_table
        remember_edge_table(f, et)  # the render's edge table: not built a second time
    return mesh


def _weld(v: np.ndarray, f: np.ndarray, vertex_mask):
    """Merge bit-identical vertices (``-0.0`` as ``0.0``), keeping the first of each in file
    order; returns ``(vertices, faces, vertex_mask)``.  One hash sort (exact: see
    :func:`~stylekit.geometry.sorting.group_rows`), no per-vertex Python."""
    from stylekit.geometry.sorting import group_rows

    label, first = group_rows(v + 0.0)  # + 0.0 turns -0.0 into 0.0
    if len(first) == len(v):
        return v, f, vertex_mask
    if vertex_mask is not None:
        vertex_mask = np.asarray(vertex_mask, float)[first]
    return v[first], label[f], vertex_mask


def _bad_faces(v: np.ndarray, f: np.ndarray):
    """Faces to remove, and the faces' edge table (for the winding check when none is).

    :returns: ``(degenerate, duplicate, edge_table)``: (F,) bool masks of the faces that
        repeat a vertex or have zero area, and of later copies of a face with the same
        three vertices (any order) that are not degenerate themselves.
    """
    from stylekit.geometry.sorting import group_rows
    from stylekit.geometry.topology import edge_table

    # Degenerate faces, tested on the vertices divided by a power of two near the model's
    # size: exact, so the same faces as at unit size, and the squared areas (world^4)
    # neither overflow for a model 1e70 wide nor underflow for one 1e-70 wide.
    # per coordinate: 1-D reductions and gathers are several times faster than over the
    # rows of a (V, 3) array
    x, y, z = (np.ascontiguousarray(v[:, k]) for k in range(3))
    lo = np.array([x.min(), y.min(), z.min()])
    hi = np.array([x.max(), y.max(), z.max()])
    extent = float(np.max(hi - lo))
    if np.isfinite(extent) and extent > 0:
        e = -int(np.frexp(extent)[1])
        x, y, z, lo, hi = (np.ldexp(c, e) for c in (x, y, z, lo, hi))
    diag2 = float(np.sum((hi - lo) ** 2)) or 1.0
    f0, f1, f2 = (np.ascontiguousarray(f[:, k]) for k in range(3))
    rep = (f0 == f1) | (f1 == f2) | (f0 == f2)
    ax, ay, az = x[f0], y[f0], z[f0]
    ux, uy, uz = x[f1] - ax, y[f1] - ay, z[f1] - az
    wx, wy, wz = x[f2] - ax, y[f2] - ay, z[f2] - az
    del ax, ay, az
    cx, cy, cz = uy * wz - uz * wy, uz * wx - ux * wz, ux * wy - uy * wx
    del ux, uy, uz, wx, wy, wz
    area2 = cx * cx + cy * cy + cz * cz
    degenerate = rep | (area2 <= (TOL.degenerate_area * diag2) ** 2)
    del cx, cy, cz, area2
    # Duplicates share every edge, so only faces on an edge of more than two faces, or the
    # two faces of an edge whose third vertices agree (equal vertex sums), can be one; the
    # exact grouping runs on those few.
    et = edge_table(f)
    total = f0 + f1 + f2
    two = et.face_count == 2
    a, b = et.face0[two], et.face1[two]
    pair = total[a] == total[b]
    many = np.repeat(et.face_count > 2, et.face_count)
    cand = np.unique(np.concatenate([a[pair], b[pair], et.incidence_faces[many]]))
    dup = np.zeros(len(f), bool)
    if len(cand):
        c0, c1, c2 = f0[cand], f1[cand], f2[cand]
        lo_i = np.minimum(np.minimum(c0, c1), c2)
        hi_i = np.maximum(np.maximum(c0, c1), c2)
        _, first = group_rows(np.stack([lo_i, c0 + c1 + c2 - lo_i - hi_i, hi_i], axis=1))
        dup[cand] = True
        dup[cand[first]] = False
        dup &= ~degenerate
    return degenerate, dup, et


def _check_winding(path, label, v, f, repair, warnings, et=None):
    from stylekit.geometry.topology import edge_table

    et = edge_table(f) if et is None else et
    bad = int(et.same_direction.sum())
    if bad == 0:
        return f
    if not repair:
        raise MeshError(path, f"{label}inconsistent winding: {bad} edges are crossed in the "
                              f"same direction by both their faces")
    flip, left = orient_faces(v, f, et)
    how, note = "", ""
    if left:
        how, note = " where possible", f"; {left} edges stay inconsistent (non-orientable surface?)"
    warnings.append(f"{path}: warning: {label}inconsistent winding on {bad} edges; faces "
                    f"re-oriented consistently{how} ({int(flip.sum())} of {len(f)} faces "
                    f"flipped){note}")
    return np.where(flip[:, None], f[:, [0, 2, 1]], f)


def orient_faces(vertices: np.ndarray, faces: np.ndarray, et=None) -> tuple[np.ndarray, int]:
    """Which faces to flip so that every component is consistently wound.

    Faces are connected across manifold edges (exactly two faces; as in trimesh, a
    non-manifold edge links no pair).  In each connected component a breadth-first tree from
    its lowest-index face fixes every face's orientation relative to that face; then a
    component that had an inconsistent edge is turned as a whole: outward (signed volume
    > 0) when it is closed and now consistent, otherwise to the orientation most of its
    faces had in the file (the lowest-index face's on a tie).  A non-orientable component
    keeps the file's winding unless the tree leaves fewer inconsistent edges.  Components
    without an inconsistent edge are left as they are, even closed ones facing inward.
    The result depends only on the input (no randomness, no hash order).

    scipy.sparse.csgraph rather than ``trimesh.repair.fix_winding``: that needs networkx,
    one more dependency, and ``import trimesh`` costs ~1.1 s, which the own readers exist
    to avoid; this takes 0.07-0.1 s on 166K faces (face000.ply, 30% of them flipped), plus
    ~0.2 s to import scipy.sparse.csgraph, paid only when a file needs the repair.

    :param vertices: (V, 3) float positions (for the signed volume).
    :param faces: (F, 3) int vertex ids.
    :param et: the faces' :class:`~stylekit.geometry.topology.EdgeTable` if already built.
    :returns: ``(flip, left)``: (F,) bool, True for faces whose winding must be reversed,
        and the number of edges still crossed in the same direction by both their faces
        after flipping (> 0 only for non-orientable components).
    """
    import scipy.sparse as sp
    from scipy.sparse import csgraph

    from stylekit.geometry.topology import edge_table

    faces = np.asarray(faces, np.int64).reshape(-1, 3)
    nf = len(faces)
    if nf == 0:
        return np.zeros(0, bool), 0
    et = edge_table(faces) if et is None else et
    man = et.face_count == 2
    a, b, sd = et.face0[man], et.face1[man], et.same_direction[man]
    adj = sp.coo_matrix((np.ones(len(a), np.int8), (a, b)), shape=(nf, nf))
    ncomp, comp = csgraph.connected_components(adj, directed=False)
    flip = _tree_flips(a, b, sd, comp, ncomp)
    # A non-orientable component keeps inconsistent edges however it is flipped, and the
    # tree may leave more than the file had (a Moebius strip's seam moves opposite the
    # root): keep the file's winding where the tree does not reduce their number.
    bad_in = np.bincount(comp[a[sd]], minlength=ncomp)
    left_in = np.bincount(comp[a[sd ^ flip[a] ^ flip[b]]], minlength=ncomp)
    flip = flip & (left_in < bad_in)[comp]
    left_edges = sd ^ flip[a] ^ flip[b]
    turn = _component_turns(vertices, faces, et, flip, left_edges, comp, ncomp)
    return flip ^ turn[comp], int(left_edges.sum())


def _tree_flips(a: np.ndarray, b: np.ndarray, sd: np.ndarray, comp: np.ndarray,
                ncomp: int) -> np.ndarray:
    """(F,) bool: the faces whose winding disagrees with their component's lowest-index
    face along a breadth-first tree over the manifold edges (``a`` < ``b`` their faces,
    ``sd`` crossed in the same direction by both; ``comp`` each face's component)."""
    import scipy.sparse as sp
    from scipy.sparse import csgraph
    nf = len(comp)
    _, roots = np.unique(comp, return_index=True)
    # One BFS for all components: a virtual node nf linked to every component's root face
    # (a call per component would cost O(F) each on a soup of many pieces).
    rows, cols = np.r_[a, np.full(ncomp, nf)], np.r_[b, roots]
    graph = sp.csr_matrix((np.ones(len(rows), np.int8), (rows, cols)), shape=(nf + 1, nf + 1))
    _, pred = csgraph.breadth_first_order(graph, nf, directed=False, return_predecessors=True)
    up = pred.astype(np.int64)
    up[nf] = nf
    # parity[i]: does face i disagree with its BFS parent across their shared edge?
    key = a * nf + b  # face0 < face1: the edge table lists an edge's faces in file order
    order = np.argsort(key)
    tree = np.flatnonzero(up[:nf] != nf)
    tkey = np.minimum(up[tree], tree) * nf + np.maximum(up[tree], tree)
    parity = np.zeros(nf + 1, bool)
    parity[tree] = sd[order[np.searchsorted(key[order], tkey)]]
    # Pointer jumping: after k rounds parity[i] is the XOR over 2**k tree steps towards the
    # root, so log2(depth) vectorised rounds replace a Python loop over the BFS order.
    while np.any(up[:nf] != nf):
        parity = parity ^ parity[up]
        up = up[up]
    return parity[:nf]


def _component_turns(vertices: np.ndarray, faces: np.ndarray, et, flip: np.ndarray,
                     left_edges: np.ndarray, comp: np.ndarray, ncomp: int) -> np.ndarray:
    """(ncomp,) bool: the repaired components (those that had an inconsistent edge) to
    turn as a whole after ``flip`` (the turn keeps them consistent): outward when closed
    and consistent, else to the orientation most of their faces had in the file."""
    man = et.face_count == 2
    a, sd = et.face0[man], et.same_direction[man]
    repaired = np.zeros(ncomp, bool)
    repaired[comp[a[sd]]] = True
    closed = np.ones(ncomp, bool)
    on_open_edge = np.repeat(~man, et.face_count)  # per incidence: a border or non-manifold edge
    closed[comp[et.incidence_faces[on_open_edge]]] = False
    closed[comp[a[left_edges]]] = False
    f1 = np.where(flip[:, None], faces[:, [0, 2, 1]], faces)
    p = np.asarray(vertices, np.float64)
    p = p - p.mean(axis=0)  # centred: the volume sum loses less to cancellation
    six_vol = np.einsum("ij,ij->i", p[f1[:, 0]], np.cross(p[f1[:, 1]], p[f1[:, 2]]))
    volume = np.bincount(comp, weights=six_vol, minlength=ncomp)
    flipped = np.bincount(comp, weights=flip, minlength=ncomp)
    size = np.bincount(comp, minlength=ncomp)
    return repaired & np.where(closed, volume < 0, 2 * flipped > size)


# -- readers --------------------------------------------------------------------------------

def _fan(polys: list) -> tuple[np.ndarray, np.ndarray]:
    """Triangles of polygons (lists of vertex ids) by fans; (T, 3) and (T,) source polygon."""
    tris, src = [], []
    for i, poly in enumerate(polys):
        if len(poly) < 3:
            raise ValueError(f"face {i} has {len(poly)} vertices")
        for k in range(1, len(poly) - 1):
            tris.append((poly[0], poly[k], poly[k + 1]))
            src.append(i)
    return np.asarray(tris, np.int64).reshape(-1, 3), np.asarray(src, np.int64)


def _read_off(path, data: bytes) -> list:
    text = data.decode("utf-8", errors="strict").removeprefix("\ufeff")  # a BOM
    if "#" in text:  # comments may end any line: strip them line by line
        lines = [ln.split("#", 1)[0].strip() for ln in text.splitlines()]
    else:
        lines = text.splitlines()
    lines = [ln for ln in lines if ln and not ln.isspace()]
    if not lines:
        raise ValueError("no header")
    head = lines[0].split()
    if not re.fullmatch(r"(ST)?C?N?4?n?OFF", head[0]):
        raise ValueError(f"first keyword is '{head[0][:20]}', expected OFF")
    if head[0] not in ("OFF", "COFF", "NOFF", "CNOFF"):
        raise ValueError(f"OFF variant '{head[0]}' is not supported")
    counts = head[1:] if len(head) > 1 else lines[1].split()
    body = lines[1:] if len(head) > 1 else lines[2:]
    nv, nf = int(counts[0]), int(counts[1])
    if nv < 0 or nf < 0 or len(body) < nv + nf:
        raise ValueError(f"header promises {nv} vertices and {nf} faces, file has "
                         f"{len(body)} data lines")
    v = _uniform_block(body[:nv])
    v = v[:, :3] if v is not None else np.array([ln.split()[:3] for ln in body[:nv]], float)
    if v.shape[1] != 3:
        raise ValueError("vertex lines need 3 coordinates")
    fb = _uniform_block(body[nv:nv + nf])
    if fb is not None and fb.shape[1] >= 4 and np.all(fb[:, 0] == 3):
        faces = fb[:, 1:4].astype(np.int64)
    else:
        polys = []
        for j, ln in enumerate(body[nv:nv + nf]):
            tok = ln.split()
            k = int(tok[0])
            if k < 0 or len(tok) - 1 < k:  # more is allowed: a colour may follow
                raise ValueError(f"face {j} declares {k} vertices but lists {len(tok) - 1}")
            polys.append([int(x) for x in tok[1:1 + k]])
        faces, src = _fan(polys)
        return [_Raw(Path(path).stem, v, faces, face_polygon=src)]
    return [_Raw(Path(path).stem, v, faces)]


def _uniform_block(lines: list):
    """(n, k) float array when every line has the same number k of numbers, else None."""
    if not lines:
        return np.zeros((0, 3))
    k = len(lines[0].split())
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)  # "could not be read to its end"
        flat = np.fromstring(" ".join(lines), sep=" ")  # C parser; text mode is supported
    if k == 0 or flat.size != k * len(lines):
        return None
    return flat.reshape(len(lines), k)


def _mask_group(tok: list) -> bool:
    """A ``g`` line's tokens name a mask group (a group name starting with ``mask``)."""
    return any(g.lower().startswith("mask") for g in tok[1:])


def _material(tok: list, mats: list) -> int:
    """The material id of a ``usemtl`` line's tokens, added to ``mats`` when new."""
    m = " ".join(tok[1:]) or "default"
    if m not in mats:
        mats.append(m)
    return mats.index(m)


def _read_obj(path, data: bytes) -> list:
    fast = _read_obj_vectorised(path, data)
    return fast if fast is not None else _read_obj_lines(path, data)


_WS = np.zeros(256, bool)  # blanks between tokens
_WS[[ord(c) for c in " \t"]] = True


def _read_obj_vectorised(path, data: bytes):
    """:func:`_read_obj_lines`' result for the common OBJ (ASCII; ``v`` lines all with the
    same number of values, ``f`` lines of integer indices, maybe ``i/t/n``), parsed by
    numpy over the whole file: no Python per line.  Lines that change state (``o``,
    ``g``, ``usemtl``) are few and are read one by one; every face takes the state of the
    last one before it.  None when the file is anything else (the line reader then also
    words the error)."""
    data = data.removeprefix(b"\xef\xbb\xbf")  # a BOM
    if b"\r" in data:
        data = data.replace(b"\r\n", b"\n").replace(b"\r", b"\n")
    buf = np.frombuffer(data, np.uint8)
    if len(buf) == 0 or buf.max() >= 128 or ((buf >= 28) & (buf <= 30)).any() or \
            ((buf == 11) | (buf == 12)).any():
        return None  # non-ASCII text, or line breaks splitlines knows and split does not
    nl = np.flatnonzero(buf == 10)
    starts = np.r_[0, nl + 1]
    ends = np.r_[nl, len(buf)]
    keep = ends > starts
    starts, ends = starts[keep], ends[keep]
    c0 = buf[starts]
    c1 = np.where(starts + 1 < len(buf), buf[np.minimum(starts + 1, len(buf) - 1)], 10)
    if _WS[c0].any():
        return None  # indented lines: the line reader
    one = ends - starts == 1
    is_v = (c0 == ord("v")) & _WS[c1]
    is_f = (c0 == ord("f")) & _WS[c1]
    if (((c0 == ord("v")) | (c0 == ord("f"))) & one).any():
        return None  # a bare "v" or "f"
    control = np.flatnonzero(np.isin(c0, (ord("o"), ord("g"), ord("u"))))
    # tokens per line: a non-blank byte after a blank or at the line's start
    blank = (buf == 32) | (buf == 9) | (buf == 10)
    tok_start = (~blank & np.r_[True, blank[:-1]]).view(np.uint8)
    ntok_k = np.add.reduceat(tok_start, starts, dtype=np.int64)
    nv = int(is_v.sum())
    k = ntok_k[is_v] - 1
    if nv and not (k == k[0]).all():
        return None  # mixed vertex lines (some with colours): the line reader
    kv = int(k[0]) if nv else 3
    if nv and kv < 3:
        return None
    vals = _obj_numbers(buf, starts, ends, is_v, np.float64, False) if nv else np.zeros(0)
    if vals is None or vals.size != nv * kv:
        return None
    vals = vals.reshape(nv, kv)
    v = np.ascontiguousarray(vals[:, :3])
    vmask = None
    if nv and kv >= 6:  # "v x y z r g b": red is the mask
        vmask = vals[:, 3].copy()
        vmask = vmask / 255.0 if vmask.max(initial=0) > 1 else vmask
    fk = ntok_k[is_f] - 1
    if (fk < 3).any():
        return None
    idx = _obj_numbers(buf, starts, ends, is_f, np.int64, True) if len(fk) else \
        np.zeros(0, np.int64)
    if idx is None or idx.size != int(fk.sum()):
        return None
    # relative indices count back from the vertices read before the face's line
    before = np.repeat(np.cumsum(is_v)[is_f], fk)
    if (idx == 0).any() or (before + idx < 0)[idx < 0].any():
        return None
    idx = np.where(idx > 0, idx - 1, before + idx)
    # state of each face line: object, material, mask, from the control lines in order
    f_line = np.flatnonzero(is_f)
    names, mats_of, f_obj, f_mat, f_mask = _obj_states(path, buf, starts, ends, control,
                                                       f_line)
    return _obj_objects(path, v, vmask, idx, fk, names, mats_of, f_obj, f_mat, f_mask)


def _obj_objects(path, v, vmask, idx, fk, names, mats_of, f_obj, f_mat, f_mask) -> list:
    """The OBJ's objects as :class:`_Raw`: polygons (vertex ids ``idx``, ``fk`` per face
    line) fanned (0, i, i+1) in file order, each object's used vertices renumbered."""
    offs = np.r_[0, np.cumsum(fk)]
    ntri = fk - 2
    poly = np.repeat(np.arange(len(fk)), ntri)
    i = np.arange(int(ntri.sum())) - np.repeat(np.r_[0, np.cumsum(ntri)][:-1], ntri) + 1
    base = offs[:-1][poly]
    tris = np.stack([idx[base], idx[base + i], idx[base + i + 1]], axis=1)
    out = []
    for o in range(len(names)):
        mine = f_obj[poly] == o
        if not mine.any():
            continue
        t, src = tris[mine], poly[mine]
        used, local = np.unique(t, return_inverse=True)
        if used[-1] >= len(v):
            raise MeshError(path, f"object '{names[o]}' refers to vertex {int(used[-1]) + 1} "
                                  f"but there are only {len(v)} vertices")
        fmask = f_mask[src] if f_mask[f_obj == o].any() else None
        out.append(_Raw(names[o], v[used], local.reshape(-1, 3), f_mat[src],
                        tuple(mats_of[o]), fmask, None if vmask is None else vmask[used],
                        face_polygon=np.unique(src, return_inverse=True)[1]))
    if not out:
        out.append(_Raw(Path(path).stem, v, np.zeros((0, 3), np.int64)))
    if len(out) > 1:
        _unique_names(out)
    return out


def _obj_numbers(buf, starts, ends, mask_lines, dtype, strip_slash):
    """The numbers on the lines ``mask_lines`` of an OBJ text (``buf`` bytes, lines
    ``starts:ends``), their one-letter keyword skipped; with ``strip_slash`` each token
    only up to its first '/'.  None when a token is not a number."""
    b = buf.copy()
    b[starts[mask_lines]] = 32  # the keyword letter
    mark = np.zeros(len(b) + 1, np.int8)  # +1 where a chosen line starts, -1 after it
    mark[starts[mask_lines]] = 1  # lines never touch: no index is set twice
    mark[ends[mask_lines]] = -1
    b = b[np.cumsum(mark[:-1], dtype=np.int8).view(bool)]
    if strip_slash and (b == ord("/")).any():
        # "i/t/n": blank each token from its first '/', leaving the vertex index
        bl = (b == 32) | (b == 9) | (b == 10)
        at = np.arange(len(b), dtype=np.int32)
        last_blank = np.maximum.accumulate(np.where(bl, at, -1))
        slash = b == ord("/")
        if (slash & (last_blank == at - 1)).any():
            return None  # "/2": no vertex index
        last_slash = np.maximum.accumulate(np.where(slash, at, -1))
        b[(last_slash > last_blank) & ~bl] = 32
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        try:
            return np.fromstring(b.tobytes(), dtype=dtype, sep=" ")
        except ValueError:  # text that is not numbers: the line reader says where
            return None


def _obj_states(path, buf, starts, ends, control, f_line):
    """Objects, materials and masks of an OBJ's face lines, from its few state lines
    (``o``, ``g``, ``usemtl``: ``control``) read one by one, as the line reader does.

    :returns: ``(names, materials, face_object, face_material, face_mask)``: each
        object's name and material list, and per face line (``f_line``) its object,
        material id and mask flag.
    """
    mats = ["default"]
    names, mats_of = [Path(path).stem], [mats]
    seg_at, seg_obj, seg_mat, seg_mask = [-1], [0], [0], [False]
    mat_id, masked, obj_no, closed, opened = 0, False, 0, 0, -1
    for li in control:
        tok = bytes(buf[starts[li]:ends[li]]).decode("ascii").split()
        head = tok[0] if tok else ""
        if head == "o":
            # the object before closes; it counts when it has faces (unnamed objects
            # are numbered by the objects kept so far)
            if np.searchsorted(f_line, li) > np.searchsorted(f_line, opened, side="right"):
                closed += 1
            opened = li
            name = " ".join(tok[1:]) or f"object{closed}"
            obj_no += 1
            mats, mat_id = ["default"], 0
            names.append(name), mats_of.append(mats)
        elif head == "g":
            masked = _mask_group(tok)
        elif head == "usemtl":
            mat_id = _material(tok, mats)
        else:
            continue
        seg_at.append(li), seg_obj.append(obj_no), seg_mat.append(mat_id)
        seg_mask.append(masked)
    seg = np.searchsorted(np.asarray(seg_at), f_line, side="right") - 1
    f_obj = np.asarray(seg_obj)[seg]
    f_mat = np.asarray(seg_mat, np.int32)[seg]
    f_mask = np.asarray(seg_mask, bool)[seg]
    return names, mats_of, f_obj, f_mat, f_mask


def _read_obj_lines(path, data: bytes) -> list:
    verts, objects = [], []
    name, mats, mat_id = Path(path).stem, ["default"], 0
    polys, poly_mat = [], []

    colors = []
    masked, poly_mask = False, []

    def close_object():
        if polys:
            objects.append((name, list(polys), list(poly_mat), list(mats), list(poly_mask)))

    text = data.decode("utf-8", errors="replace").removeprefix("\ufeff")  # a BOM
    for lineno, raw in enumerate(text.splitlines(), 1):
        tok = raw.split()
        if not tok or tok[0].startswith("#"):
            continue
        head = tok[0]
        if head == "v":
            if len(tok) < 4:
                raise ValueError(f"line {lineno}: vertex needs 3 coordinates")
            verts.append((float(tok[1]), float(tok[2]), float(tok[3])))
            if len(tok) >= 7:  # the common "v x y z r g b" extension: keep red as a mask
                colors.append(float(tok[4]))
        elif head == "f":
            n = len(verts)
            idx = []
            for t in tok[1:]:
                i = int(t.split("/", 1)[0])
                if i == 0:
                    raise ValueError(f"line {lineno}: vertex index 0")
                if i < 0 and n + i < 0:  # relative: counts back from the last vertex so far
                    raise MeshError(path, f"line {lineno}: face refers to vertex {i} (relative), "
                                          f"but only {n} vertices come before it")
                idx.append(i - 1 if i > 0 else n + i)
            polys.append(idx)
            poly_mat.append(mat_id)
            poly_mask.append(masked)
        elif head == "o":
            close_object()
            name = " ".join(tok[1:]) or f"object{len(objects)}"
            polys, poly_mat, mats, mat_id, poly_mask = [], [], ["default"], 0, []
        elif head == "g":
            masked = _mask_group(tok)
        elif head == "usemtl":
            mat_id = _material(tok, mats)
    close_object()
    v = np.asarray(verts, np.float64).reshape(-1, 3)
    vmask = None
    if colors and len(colors) == len(verts):
        vmask = np.asarray(colors, float)
        vmask = vmask / 255.0 if vmask.max(initial=0) > 1 else vmask
    out = []
    for oname, opolys, omat, omats, omask in objects:
        tris, src = _fan(opolys)
        used, local = np.unique(tris, return_inverse=True)
        if len(used) and (used[0] < 0 or used[-1] >= len(v)):
            raise MeshError(path, f"object '{oname}' refers to vertex {int(used[-1]) + 1} but "
                                  f"there are only {len(v)} vertices")
        # Used materials only, in first-use order.
        mat = np.asarray(omat, np.int32)[src]
        fmask = np.asarray(omask, bool)[src] if any(omask) else None
        out.append(_Raw(oname, v[used], local.reshape(-1, 3), mat, tuple(omats), fmask,
                        None if vmask is None else vmask[used], src))
    if not objects:
        out.append(_Raw(Path(path).stem, v, np.zeros((0, 3), np.int64)))
    if len(out) > 1:
        _unique_names(out)
    return out


def _unique_names(raws):
    seen = {}
    for r in raws:
        if r.name in seen:
            seen[r.name] += 1
            r.name = f"{r.name}.{seen[r.name]}"
        else:
            seen[r.name] = 0


_PLY_TYPES = {"char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1", "short": "i2",
              "int16": "i2", "ushort": "u2", "uint16": "u2", "int": "i4", "int32": "i4",
              "uint": "u4", "uint32": "u4", "float": "f4", "float32": "f4", "double": "f8",
              "float64": "f8"}


def _read_ply(path, data: bytes) -> list:
    data = data.removeprefix(b"\xef\xbb\xbf")  # a UTF-8 BOM before the magic
    end = data.find(b"end_header")
    if not data.startswith(b"ply") or end < 0:
        raise ValueError("missing 'ply' magic or 'end_header'")
    nl = data.find(b"\n", end)
    header = data[:end].decode("ascii", errors="replace").splitlines()
    body = data[nl + 1:] if nl >= 0 else b""
    fmt, elements = None, []
    for line in header[1:]:
        tok = line.split()
        if not tok or tok[0] in ("comment", "obj_info"):
            continue
        if tok[0] == "format":
            fmt = tok[1]
        elif tok[0] == "element":
            count = int(tok[2])
            if count < 0:
                raise ValueError(f"element {tok[1]} has a negative count ({count})")
            # every element takes at least one byte of the body: a header that promises
            # more must not make the readers allocate for it
            if count > len(body):
                raise ValueError(f"header promises {count} {tok[1]} elements, but only "
                                 f"{len(body)} bytes follow it")
            elements.append((tok[1], count, []))
        elif tok[0] == "property":
            if not elements:
                raise ValueError("property before any element")
            if tok[1] == "list":
                elements[-1][2].append((tok[4], "list", _PLY_TYPES[tok[2]], _PLY_TYPES[tok[3]]))
            else:
                elements[-1][2].append((tok[2], _PLY_TYPES[tok[1]], None, None))
    if fmt not in ("ascii", "binary_little_endian", "binary_big_endian"):
        raise ValueError(f"unknown format '{fmt}'")
    values = _ply_ascii(body, elements) if fmt == "ascii" else \
        _ply_binary(body, elements, "<" if fmt == "binary_little_endian" else ">")
    vert = values.get("vertex")
    if vert is None:
        raise ValueError("no vertex element")
    v = np.stack([np.asarray(vert[c], np.float64) for c in ("x", "y", "z")], axis=1)
    vmask = None
    if "red" in vert:  # vertex colours: the red channel is the line mask
        red = np.asarray(vert["red"], np.float64)
        vmask = red / 255.0 if red.max(initial=0) > 1 or np.asarray(vert["red"]).dtype.kind \
            in "iu" else red
    face = values.get("face", {})
    lists = face.get("vertex_indices", face.get("vertex_index"))
    if lists is None:
        faces = np.zeros((0, 3), np.int64)
    elif isinstance(lists, np.ndarray):
        faces = lists.astype(np.int64)
    else:
        faces, src = _fan(lists)
        return [_Raw(Path(path).stem, v, faces, vertex_mask=vmask, face_polygon=src)]
    return [_Raw(Path(path).stem, v, faces, vertex_mask=vmask)]


def _ply_binary(body: bytes, elements, order) -> dict:
    out, pos = {}, 0
    for name, count, props in elements:
        has_list = any(p[1] == "list" for p in props)
        if not has_list:
            dt = np.dtype([(p[0], order + p[1]) for p in props])
            arr = np.frombuffer(body, dt, count, pos)
            pos += dt.itemsize * count
            out[name] = {p[0]: arr[p[0]] for p in props}
            continue
        # Fast path: every list has 3 entries (a triangle mesh).
        fields = []
        for p in props:
            if p[1] == "list":
                fields += [(p[0] + "#n", order + p[2]), (p[0], order + p[3], (3,))]
            else:
                fields.append((p[0], order + p[1]))
        dt = np.dtype(fields)
        if pos + dt.itemsize * count <= len(body):
            arr = np.frombuffer(body, dt, count, pos)
            if all(np.all(arr[p[0] + "#n"] == 3) for p in props if p[1] == "list"):
                pos += dt.itemsize * count
                out[name] = {p[0]: arr[p[0]] for p in props}
                continue
        rows = {p[0]: [] for p in props}
        for row in range(count):
            for p in props:
                if p[1] == "list":
                    ct = np.dtype(order + p[2])
                    k = int(np.frombuffer(body, ct, 1, pos)[0])
                    if k < 0:  # frombuffer would read "all the rest" for -1
                        raise ValueError(f"{name} {row} has a list of {k} entries")
                    pos += ct.itemsize
                    it = np.dtype(order + p[3])
                    rows[p[0]].append(np.frombuffer(body, it, k, pos).tolist())
                    pos += it.itemsize * k
                else:
                    t = np.dtype(order + p[1])
                    rows[p[0]].append(np.frombuffer(body, t, 1, pos)[0])
                    pos += t.itemsize
        out[name] = rows
    return out


def _ply_ascii(body: bytes, elements) -> dict:
    lines = body.decode("ascii", errors="replace").splitlines()
    out, li = {}, 0
    for name, count, props in elements:
        rows = {p[0]: [] for p in props}
        for row in range(count):
            while li < len(lines) and not lines[li].strip():
                li += 1
            if li >= len(lines):
                raise ValueError(f"file ends before {name} {row} of {count}")
            tok = lines[li].split()
            need = sum(1 for p in props if p[1] != "list")
            if len(tok) < need:
                raise ValueError(f"{name} {row} has {len(tok)} values, expected {need}")
            li += 1
            k = 0
            for p in props:
                if p[1] == "list":
                    n = int(tok[k])
                    if n < 0 or len(tok) - k - 1 < n:
                        raise ValueError(f"{name} {row} declares {n} list entries but has "
                                         f"{len(tok) - k - 1}")
                    rows[p[0]].append([int(x) for x in tok[k + 1:k + 1 + n]])
                    k += 1 + n
                else:
                    rows[p[0]].append(float(tok[k]))
                    k += 1
        out[name] = rows
    return out


def _read_stl(path, data: bytes) -> list:
    if len(data) >= 84:
        n = int(np.frombuffer(data, "<u4", 1, 80)[0])
        if len(data) == 84 + 50 * n:
            dt = np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")])
            tri = np.frombuffer(data, dt, n, 84)["v"].astype(np.float64)
            return [_Raw(Path(path).stem, tri.reshape(-1, 3),
                         np.arange(3 * n, dtype=np.int64).reshape(-1, 3))]
    text = data.removeprefix(b"\xef\xbb\xbf").decode("ascii", errors="replace")  # a BOM
    if not text.lstrip().startswith("solid"):
        raise ValueError("neither binary STL (size mismatch) nor ASCII STL ('solid')")
    nums = re.findall(r"vertex\s+(\S+)\s+(\S+)\s+(\S+)", text)
    v = np.asarray(nums, dtype=np.float64).reshape(-1, 3)
    if len(v) % 3:
        raise ValueError("ASCII STL facet without 3 vertices")
    return [_Raw(Path(path).stem, v, np.arange(len(v), dtype=np.int64).reshape(-1, 3))]


def _read_gltf(path, data: bytes) -> list:
    import trimesh  # only for glTF: scene graphs, buffers, transforms

    try:
        scene = trimesh.load(str(path), force="scene", process=False)
    except Exception as exc:
        raise MeshError(path, f"not a valid glTF file ({_short(exc)})") from exc
    out = []
    for node in sorted(scene.graph.nodes_geometry):
        transform, geom_name = scene.graph[node]
        geom = scene.geometry.get(geom_name)
        if not isinstance(geom, trimesh.Trimesh):
            continue
        v = trimesh.transformations.transform_points(np.asarray(geom.vertices), transform)
        mat = getattr(getattr(geom, "visual", None), "material", None)
        mat_name = getattr(mat, "name", None) or "default"
        out.append(_Raw(str(node), v, np.asarray(geom.faces, np.int64), None, (mat_name,)))
    _unique_names(out)
    return out


def _read_usd(path, data: bytes, time=None, subdivide: int = 0, warnings=None) -> list:
    """USD stages: ``stylekit.io.usd`` (usd-core, the ``usd`` extra)."""
    from stylekit.io.usd import read_usd
    return [_Raw(p.name, p.vertices, p.faces, p.face_material, p.materials, p.face_mask,
                 p.vertex_mask) for p in read_usd(path, time, subdivide, warnings)]

