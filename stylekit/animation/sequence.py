"""Mesh sequences: per-frame meshes with one topology, loaded without per-frame welding.

A sequence is given as a folder (its mesh files), a glob pattern, or a list of files, and
is ordered by the numbers in the file names (natural order: ``frame_2`` before
``frame_10``, ``faerie_000_run1`` before ``faerie_001_run2``).  Every frame must have the
same objects, vertex count and faces as the first, vertex ``i`` being the same point of
the body in every frame.  Per-frame welding would break that (two vertices that happen to
coincide in one frame are merged there and not in the next), so each file is read with
its own vertices, and with ``weld=True`` only vertices that are bit-identical in *every*
frame are merged (UV/normal seams of an exported animation; one weld map for all frames).

A single glTF/GLB file with morph targets or an animation is a sequence too
(:func:`load_gltf_animation`): trimesh reads only its rest pose, so its morph targets and
node animation are read here with numpy and sampled at the animation's frame rate.
"""
from __future__ import annotations

import glob as _glob
import math
import os
import re
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from stylekit.errors import MeshError, UsageError
from stylekit.model.scene import Mesh

_NUMBER = re.compile(r"(\d+)")


def natural_key(name: str) -> tuple:
    """Sort key of a file name by its numbers: ``frame_2`` < ``frame_10``.

    Text and numbers alternate, so keys of any two names compare (the text parts first
    case-folded, then exactly, so the order never depends on the file system)."""
    parts = _NUMBER.split(name)
    key = []
    for i, part in enumerate(parts):
        key.append((1, int(part), part) if i % 2 else (0, part.casefold(), part))
    return tuple(key)


def frame_paths(spec) -> list:
    """The frame files ``spec`` names, in frame order.

    :param spec: a folder (its files with a mesh extension, not recursive), a glob pattern
        (``"shot/frame_*.obj"``), a single file, or a list of files (each one frame).
    :returns: list of :class:`~pathlib.Path`, sorted by :func:`natural_key` of the name
        (then the full path, for equal names in different folders).
    :raises MeshError: a folder without mesh files, a pattern matching nothing.
    """
    from stylekit.io.meshes import FORMATS
    if isinstance(spec, (str, os.PathLike)):
        text = os.fspath(spec)
        if os.path.isdir(text):
            found = [Path(text) / n for n in os.listdir(text)
                     if n.lower().endswith(FORMATS) and (Path(text) / n).is_file()]
            if not found:
                raise MeshError(text, f"no mesh files in this folder (looked for "
                                      f"{', '.join(FORMATS)})")
        elif _glob.has_magic(text):
            found = [Path(p) for p in _glob.glob(text) if Path(p).is_file()]
            if not found:
                raise MeshError(text, "no file matches this pattern")
        else:
            found = [Path(text)]
    else:
        found = [Path(os.fspath(p)) for p in spec]
        if not found:
            raise UsageError("an animation needs at least one frame; the list is empty")
    return sorted(found, key=lambda p: (natural_key(p.name), str(p)))


@dataclass
class MeshSequence:
    """Frames of one topology.

    :param meshes: the first frame's :class:`~stylekit.model.scene.Mesh` objects: names, faces,
        materials and masks of every frame.
    :param positions: per frame, the (V, 3) float64 world positions of the combined mesh
        (all meshes' vertices, concatenated in scene order).
    :param sources: per frame, the file it came from ("" for meshes made in code).
    :param warnings: one-line loading warnings.
    """

    meshes: list
    positions: list
    sources: list
    warnings: list = field(default_factory=list)

    @property
    def n_frames(self) -> int:
        return len(self.positions)

    def frame_meshes(self, vertices: np.ndarray) -> list:
        """The meshes of a frame whose combined vertex array is ``vertices`` (V, 3)."""
        out, v0 = [], 0
        for m in self.meshes:
            n = len(m.vertices)
            out.append(replace(m, vertices=vertices[v0:v0 + n]))
            v0 += n
        return out


def _describe_difference(first: list, other: list) -> str | None:
    """Why the meshes ``other`` do not have the topology of ``first`` (None: they do)."""
    if len(first) != len(other):
        return f"{len(other)} objects, the first frame has {len(first)}"
    for a, b in zip(first, other):
        label = f"object '{b.name}': " if len(first) > 1 else ""
        if len(a.vertices) != len(b.vertices):
            return f"{label}{len(b.vertices)} vertices, the first frame has {len(a.vertices)}"
        if a.faces.shape != b.faces.shape:
            return f"{label}{len(b.faces)} faces, the first frame has {len(a.faces)}"
        diff = np.flatnonzero((a.faces != b.faces).any(axis=1))
        if len(diff):
            i = int(diff[0])
            return (f"{label}face {i} is {b.faces[i].tolist()}, in the first frame "
                    f"{a.faces[i].tolist()} ({len(diff)} faces differ)")
    return None


def _frame_label(item, index: int, time=None) -> str:
    if isinstance(item, Path):
        return str(item) if time is None else f"{item} at time code {time:g}"
    return f"<frame {index}>"


def load_sequence(frames, weld: bool = True, repair: bool = True,
                  fps: float = 24.0, subdivide: int = 0, times=None) -> MeshSequence:
    """Load and check a sequence.

    :param frames: what :func:`frame_paths` takes, or a list whose items are each one
        frame: a file path, a :class:`~stylekit.model.scene.Mesh`, a trimesh.Trimesh, or a list
        of Mesh objects (a frame of several objects).  A single glTF/GLB file with morph
        targets or an animation is its own sequence (:func:`load_gltf_animation`, sampled
        at ``fps`` frames per second).
    :param weld: merge vertices bit-identical in every frame (see the module docstring).
    :param repair: fix inconsistent winding instead of failing (per frame; the result
        must still be one topology).
    :param subdivide: subdivision levels of every frame (``--subdivide``).
    :param times: a USD stage's time codes to read, ``(A, B, STEP)``; a single USD file
        is a sequence of its time codes (``stylekit.animation.stage``).
    :raises MeshError: an unreadable frame, or the first frame whose topology differs from
        the first one (naming its file and what differs).
    """
    from stylekit.build import in_memory, unique_names
    from stylekit.io.meshes import load_mesh
    if isinstance(frames, (str, os.PathLike)):
        items = frame_paths(frames)
    elif isinstance(frames, Mesh) or hasattr(frames, "faces"):
        items = [frames]  # one static model
    else:
        items = list(frames)
        if items and all(isinstance(i, (str, os.PathLike)) for i in items):
            items = frame_paths(items)
    if not items:
        raise UsageError("an animation needs at least one frame; none given")
    stage_time = [None] * len(items)
    if len(items) == 1 and isinstance(items[0], Path) and items[0].is_file():
        from stylekit.animation.stage import is_stage, stage_times
        if is_stage(items[0]):
            stage_time = stage_times(items[0], times)
            items = items * len(stage_time)
        elif times is not None:
            raise UsageError(f"--frames A:B[:STEP] selects time codes of a USD stage; "
                             f"{items[0]} is not one")
    if len(items) == 1 and isinstance(items[0], Path) and \
            items[0].suffix.lower() in (".glb", ".gltf") and items[0].is_file():
        animated = load_gltf_animation(items[0], fps)
        if animated is not None:
            if subdivide:
                raise UsageError(f"{items[0]}: --subdivide is not supported on an animated "
                                 f"glTF (its frames are read without the mesh loader)")
            return _weld_all_frames(animated) if weld else animated
    warnings: list = []
    template, positions, sources = None, [], []
    for index, item in enumerate(items):
        if isinstance(item, Path):
            loaded = load_mesh(item, weld=False, repair=repair, subdivide=subdivide,
                               time=stage_time[index])
            meshes = list(loaded.meshes)
            source = str(item) if stage_time[index] is None else f"{item}@{stage_time[index]:g}"
            frame_warnings = loaded.warnings
        else:
            parts = item if isinstance(item, (list, tuple)) else [item]
            meshes, source, frame_warnings = [in_memory(m, index) for m in parts], "", []
            if subdivide:
                from stylekit.io.refine import refine_mesh
                meshes = [refine_mesh(m, None, subdivide) for m in meshes]
        if template is None:
            template = unique_names(meshes)
        else:
            why = _describe_difference(template, meshes)
            if why is not None:
                hint = ""
                if any("removed" in w for w in frame_warnings):
                    hint = " (loading removed degenerate or duplicate faces from this frame)"
                raise MeshError(_frame_label(item, index, stage_time[index]),
                                f"topology differs from the first frame "
                                f"{_frame_label(items[0], 0)}: {why}{hint}")
        warnings += frame_warnings if index == 0 else \
            [w for w in frame_warnings if "winding" in w]
        positions.append(np.concatenate([m.vertices for m in meshes]))
        sources.append(source)
    seq = MeshSequence(template, positions, sources, warnings)
    return _weld_all_frames(seq) if weld else seq


def _weld_all_frames(seq: MeshSequence) -> MeshSequence:
    """Merge the vertices of each mesh that are bit-identical in every frame; faces that
    then repeat a vertex (degenerate in every frame) are dropped."""
    stack = np.stack(seq.positions, axis=1) + 0.0  # (V, T, 3); + 0.0 turns -0.0 into 0.0
    meshes, keep_rows, v0 = [], [], 0
    for m in seq.meshes:
        n = len(m.vertices)
        rows = np.ascontiguousarray(stack[v0:v0 + n].reshape(n, -1))
        key = rows.view(np.dtype((np.void, rows.dtype.itemsize * rows.shape[1]))).ravel()
        _, first, inv = np.unique(key, return_index=True, return_inverse=True)
        if len(first) == n:
            meshes.append(m)
            keep_rows.append(np.arange(v0, v0 + n))
        else:
            order = np.argsort(first)  # vertices keep the file's order of first appearance
            remap = np.empty(len(first), np.int64)
            remap[order] = np.arange(len(first))
            f = remap[inv.ravel()][m.faces]
            ok = (f[:, 0] != f[:, 1]) & (f[:, 1] != f[:, 2]) & (f[:, 0] != f[:, 2])
            per_vertex = {name: np.asarray(getattr(m, name))[first[order]]
                          for name in ("vertex_mask", "fallback_normals")
                          if getattr(m, name, None) is not None}  # painted per vertex
            meshes.append(replace(m, vertices=m.vertices[first[order]], faces=f[ok],
                                  face_material=m.face_material[ok],
                                  face_mask=None if m.face_mask is None else m.face_mask[ok],
                                  **per_vertex))
            keep_rows.append(v0 + first[order])
            if not ok.all():
                seq.warnings.append(f"{m.source or m.name}: warning: removed "
                                    f"{int((~ok).sum())} faces degenerate in every frame")
        v0 += n
    rows = np.concatenate(keep_rows)
    if len(rows) == len(stack):
        return seq
    return MeshSequence(meshes, [p[rows] for p in seq.positions], seq.sources, seq.warnings)


# -- glTF animation ---------------------------------------------------------------------
# trimesh (5.x) reads a glTF scene's rest pose only: neither morph targets nor animations.
# So an animated glTF is read here with numpy: the scene's mesh nodes, their morph targets
# (dense and sparse POSITION) mixed by the node's weights, and the node transforms, both
# driven by the file's first animation (LINEAR, STEP; CUBICSPLINE keys without their
# tangents), sampled at the animation's frame rate.  Skins are not applied.

_COMPONENTS = {5120: np.int8, 5121: np.uint8, 5122: np.int16, 5123: np.uint16,
               5125: np.uint32, 5126: np.float32}
_WIDTH = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT4": 16}
_NORMALIZE = {5120: 127.0, 5121: 255.0, 5122: 32767.0, 5123: 65535.0}


def _gltf_document(path: Path) -> tuple:
    """``(json document, buffers as bytes)`` of a .gltf or .glb file."""
    import base64
    import json
    import struct
    data = path.read_bytes()
    chunk = None
    if path.suffix.lower() == ".glb":
        magic, _, total = struct.unpack_from("<III", data, 0)
        if magic != 0x46546C67:  # "glTF"
            raise ValueError("not a GLB file (bad magic)")
        pos, doc = 12, None
        while pos + 8 <= min(total, len(data)):
            length, kind = struct.unpack_from("<II", data, pos)
            body = data[pos + 8:pos + 8 + length]
            if kind == 0x4E4F534A:  # "JSON"
                doc = json.loads(body)
            elif kind == 0x004E4942 and chunk is None:  # "BIN"
                chunk = body
            pos += 8 + length
        if doc is None:
            raise ValueError("GLB without a JSON chunk")
    else:
        doc = json.loads(data)
    buffers = []
    for i, buf in enumerate(doc.get("buffers", [])):
        uri = buf.get("uri")
        if uri is None:
            if chunk is None:
                raise ValueError(f"buffer {i} has no uri and the file no BIN chunk")
            buffers.append(chunk)
        elif uri.startswith("data:"):
            buffers.append(base64.b64decode(uri.split(",", 1)[1]))
        else:
            from urllib.parse import unquote
            buffers.append((path.parent / unquote(uri)).read_bytes())
    return doc, buffers


def _accessor(doc: dict, buffers: list, index: int) -> np.ndarray:
    """Accessor ``index`` as float64 (count, width) (integers as they are, normalised ones
    scaled to 0..1 or -1..1), sparse substitutions applied."""
    acc = doc["accessors"][index]
    width = _WIDTH[acc["type"]]
    ctype = _COMPONENTS[acc["componentType"]]
    count = int(acc["count"])

    def read(view_index, offset, n, dtype, w):
        view = doc["bufferViews"][view_index]
        raw = buffers[view.get("buffer", 0)]
        start = view.get("byteOffset", 0) + offset
        item = np.dtype(dtype).itemsize * w
        stride = view.get("byteStride") or item
        if n == 0:
            return np.zeros((0, w), dtype)
        need = start + stride * (n - 1) + item
        if need > len(raw):
            raise ValueError(f"accessor {index} reads past the end of its buffer")
        rows = np.lib.stride_tricks.as_strided(
            np.frombuffer(raw, np.uint8, count=need - start, offset=start),
            shape=(n, item), strides=(stride, 1))
        return np.ascontiguousarray(rows).view(dtype).reshape(n, w)

    if "bufferView" in acc:
        out = read(acc["bufferView"], acc.get("byteOffset", 0), count, ctype, width)
        out = out.astype(np.float64)
    else:
        out = np.zeros((count, width))
    sparse = acc.get("sparse")
    if sparse:
        k = int(sparse["count"])
        ind = sparse["indices"]
        idx = read(ind["bufferView"], ind.get("byteOffset", 0), k,
                   _COMPONENTS[ind["componentType"]], 1).ravel().astype(np.int64)
        val = sparse["values"]
        out = out.copy()
        out[idx] = read(val["bufferView"], val.get("byteOffset", 0), k, ctype, width)
    if acc.get("normalized") and acc["componentType"] in _NORMALIZE:
        out = np.maximum(out / _NORMALIZE[acc["componentType"]], -1.0)
    return out


def _quat_matrix(q) -> np.ndarray:
    x, y, z, w = np.asarray(q, float) / (np.linalg.norm(q) or 1.0)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def _local_matrix(trs: dict) -> np.ndarray:
    m = np.eye(4)
    if "matrix" in trs:
        return np.asarray(trs["matrix"], float).reshape(4, 4).T  # column-major in glTF
    m[:3, :3] = _quat_matrix(trs.get("rotation", (0, 0, 0, 1))) * np.asarray(
        trs.get("scale", (1, 1, 1)), float)
    m[:3, 3] = trs.get("translation", (0, 0, 0))
    return m


def _world_matrix(i: int, trs: dict, parent: dict, memo: dict) -> np.ndarray:
    """(4, 4) world transform of node ``i``: its parents' times its own (memoised)."""
    if i not in memo:
        m = _local_matrix(trs[i])
        memo[i] = _world_matrix(parent[i], trs, parent, memo) @ m if i in parent else m
    return memo[i]


def _sample(times, values, interpolation: str, t: float, path: str) -> np.ndarray:
    """A channel's value at time ``t`` (s): LINEAR (slerp for rotations), STEP; a
    CUBICSPLINE channel's keys hold (in-tangent, value, out-tangent): its values are
    interpolated linearly."""
    if interpolation == "CUBICSPLINE":
        values = values.reshape(len(times), 3, -1)[:, 1]
    values = values.reshape(len(times), -1)
    if t <= times[0]:
        return values[0]
    if t >= times[-1]:
        return values[-1]
    k = int(np.searchsorted(times, t, side="right")) - 1
    if interpolation == "STEP":
        return values[k]
    w = (t - times[k]) / (times[k + 1] - times[k])
    a, b = values[k], values[k + 1]
    if path != "rotation":
        return a + w * (b - a)
    a, b = a / np.linalg.norm(a), b / np.linalg.norm(b)
    dot = float(a @ b)
    if dot < 0:  # the short way round
        b, dot = -b, -dot
    if dot > 0.9995:
        q = a + w * (b - a)
        return q / np.linalg.norm(q)
    th = math.acos(dot)
    return (math.sin((1 - w) * th) * a + math.sin(w * th) * b) / math.sin(th)


def load_gltf_animation(path, fps: float = 24.0) -> MeshSequence | None:
    """The frames of an animated glTF/GLB file, or None when it has neither morph targets
    nor an animation (then it is a static model: :func:`stylekit.load` reads it).

    Every mesh node of the default scene is one :class:`~stylekit.model.scene.Mesh` (its
    triangle primitives concatenated, named after the node), in world coordinates.  The
    first animation is sampled every ``1 / fps`` s from its first key to its last; with
    morph targets and no animation there is one frame (the file's weights).

    :raises MeshError: an unreadable file or a malformed accessor, naming the file.
    """
    p = Path(path)
    try:
        doc, buffers = _gltf_document(p)
        return _gltf_frames(p, doc, buffers, float(fps))
    except MeshError:
        raise
    except (OSError, ValueError, KeyError, IndexError, TypeError, UnicodeDecodeError) as exc:
        text = (str(exc).strip().splitlines() or [type(exc).__name__])[0]
        raise MeshError(path, f"cannot read its animation ({text})") from exc


def _gltf_frames(path: Path, doc: dict, buffers: list, fps: float) -> MeshSequence | None:
    """The frames of ``doc`` (see :func:`load_gltf_animation`), None without morph targets
    and animations; ``fps``: frames per second."""
    animations = doc.get("animations") or []
    has_targets = any(prim.get("targets") for mesh in doc.get("meshes", [])
                      for prim in mesh.get("primitives", []))
    if not animations and not has_targets:
        return None
    warnings = []
    nodes = doc.get("nodes", [])
    parent = {c: i for i, n in enumerate(nodes) for c in n.get("children", [])}
    in_scene = _scene_nodes(doc, nodes, parent)
    if any("skin" in nodes[i] for i in in_scene):
        warnings.append(f"{path}: warning: skins are not applied (the skeleton's pose is "
                        f"ignored); morph targets and node transforms are")
    channels = _channels(path, doc, buffers, animations, warnings)
    times = [t for _, _, t, _, _ in channels]
    if times:
        t0 = min(float(t[0]) for t in times if len(t))
        t1 = max(float(t[-1]) for t in times if len(t))
        n_frames = int(round((t1 - t0) * fps)) + 1
    else:
        t0, n_frames = 0.0, 1
    mesh_nodes = [i for i in in_scene if "mesh" in nodes[i]]
    if not mesh_nodes:
        raise MeshError(path, "has no mesh in its scene")
    parts = [part for part in (_node_part(path, doc, buffers, i, warnings) for i in mesh_nodes)
             if part is not None]
    if not parts:
        raise MeshError(path, "has no triangles in its scene")
    positions = [_frame_positions(nodes, parent, parts, channels, t0 + f / fps)
                 for f in range(n_frames)]
    names, meshes, v0 = {}, [], 0
    for i, base, _, _, faces in parts:
        name = nodes[i].get("name") or f"node{i}"
        names[name] = names.get(name, 0) + 1
        if names[name] > 1:
            name = f"{name}.{names[name] - 1}"
        meshes.append(Mesh(name, positions[0][v0:v0 + len(base)], faces, source=str(path)))
        v0 += len(base)
    from stylekit.build import in_memory
    for m in meshes:  # shape, index and coordinate checks, as for any in-memory mesh
        in_memory(m, 0)
    return MeshSequence(meshes, positions, [str(path)] * n_frames, warnings)


def _scene_nodes(doc: dict, nodes: list, parent: dict) -> list:
    """The default scene's nodes, depth first in file order (the meshes' order in the
    scene); without scenes, every root node's tree."""
    scenes = doc.get("scenes") or [{"nodes": [i for i in range(len(nodes)) if i not in parent]}]
    roots = scenes[doc.get("scene", 0)]["nodes"]
    in_scene, stack = [], list(roots)
    while stack:
        i = stack.pop(0)
        in_scene.append(i)
        stack[:0] = nodes[i].get("children", [])
    return in_scene


def _channels(path: Path, doc: dict, buffers: list, animations: list,
              warnings: list) -> list:
    """The first animation's node channels (translation, rotation, scale, weights):
    ``[(node, path, key times (s), values, interpolation)]``."""
    channels = []
    if not animations:
        return channels
    anim = animations[0]
    if len(animations) > 1:
        warnings.append(f"{path}: warning: {len(animations)} animations; playing the "
                        f"first ('{anim.get('name', '0')}')")
    for ch in anim.get("channels", []):
        target = ch.get("target", {})
        if "node" not in target or target.get("path") not in (
                "translation", "rotation", "scale", "weights"):
            continue
        smp = anim["samplers"][ch["sampler"]]
        t = _accessor(doc, buffers, smp["input"]).ravel()
        v = _accessor(doc, buffers, smp["output"])
        channels.append((target["node"], target["path"], t, v,
                         smp.get("interpolation", "LINEAR")))
    return channels


def _node_part(path: Path, doc: dict, buffers: list, i: int, warnings: list):
    """Mesh node ``i``'s triangle primitives, concatenated: ``(i, rest positions (V, 3),
    morph targets [(V, 3)], default weights, faces (F, 3))``, or None without
    triangles."""
    node = doc["nodes"][i]
    mesh = doc["meshes"][node["mesh"]]
    base, targets, faces, v0 = [], [], [], 0
    for prim in mesh.get("primitives", []):
        if prim.get("mode", 4) != 4:
            warnings.append(f"{path}: warning: node {i}: a primitive of mode "
                            f"{prim.get('mode')} (not triangles) is skipped")
            continue
        pos = _accessor(doc, buffers, prim["attributes"]["POSITION"])
        idx = (_accessor(doc, buffers, prim["indices"]).ravel().astype(np.int64)
               if "indices" in prim else np.arange(len(pos)))
        base.append(pos)
        faces.append(idx.reshape(-1, 3) + v0)
        targets.append([_accessor(doc, buffers, t["POSITION"]) if "POSITION" in t
                        else np.zeros_like(pos) for t in prim.get("targets", [])])
        v0 += len(pos)
    if not base:
        return None
    n_t = {len(t) for t in targets}
    if len(n_t) > 1:
        raise MeshError(path, f"node {i}: its primitives have different numbers of "
                              f"morph targets")
    k = n_t.pop()
    stacked = [np.concatenate([t[j] for t in targets]) for j in range(k)]
    weights = np.asarray(node.get("weights", mesh.get("weights", [0.0] * k)), float)
    return i, np.concatenate(base), stacked, weights, np.concatenate(faces)


def _frame_positions(nodes: list, parent: dict, parts: list, channels: list,
                     t: float) -> np.ndarray:
    """(V, 3) world positions of every part at time ``t`` (s): morph targets mixed by the
    animated (or default) weights, then the animated node transforms."""
    trs = {i: dict(n) for i, n in enumerate(nodes)}
    live_weights = {}
    for node, what, keys, values, interp in channels:
        value = _sample(keys, values, interp, t, what)
        if what == "weights":
            live_weights[node] = value
        else:
            trs[node].pop("matrix", None)
            trs[node][what] = value.tolist()
    world: dict = {}
    frame = []
    for i, base, stacked, weights, _ in parts:
        w = live_weights.get(i, weights)
        v = base.copy()
        for j, target in enumerate(stacked):
            if j < len(w) and w[j]:
                v += w[j] * target
        m = _world_matrix(i, trs, parent, world)
        frame.append(v @ m[:3, :3].T + m[:3, 3])
    return np.concatenate(frame)
