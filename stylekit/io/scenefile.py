"""The cameras and lights a scene file carries: USD stages and glTF/GLB files.

* USD: every ``UsdGeom.Camera`` (perspective; focal length and vertical aperture give
  the vertical field of view, the apertures' ratio the aspect; the camera looks down its
  local -Z with +Y up, under its world transform at the time code) and every
  ``UsdLux.DistantLight`` (it shines down its local -Z, so the direction towards the
  light is its world +Z).  Named by prim path.
* glTF: every node with a ``perspective`` camera (``yfov`` radians, ``aspectRatio``;
  -Z forward, +Y up under the node's world matrix) and every node with a
  ``KHR_lights_punctual`` ``directional`` light (-Z, as above).  Named by node name
  (``node<i>`` without one).

Not read: orthographic cameras (refused by name), aperture offsets, depth of field,
clipping planes (the pipeline draws everything in front of the eye), light colour and
intensity, and point, spot, sphere, rect, dome lights (none is directional).
"""
from __future__ import annotations

import json
import math
import struct
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from stylekit.errors import MeshError, UsageError
from stylekit.model.camera import Camera

#: Image width of a file camera's picture when no size is given, px.
DEFAULT_WIDTH = 1024


@dataclass(frozen=True)
class FileCamera:
    """A perspective camera read from a file.

    :param name: prim path (USD) or node name (glTF).
    :param eye: (3,) world position.
    :param forward: (3,) unit world view direction.
    :param up: (3,) unit world image-up direction.
    :param fov: full vertical field of view, degrees.
    :param aspect: width / height of its picture, or None (glTF without aspectRatio).
    :param clipping: (near, far) world units, or None.
    """

    name: str
    eye: tuple
    forward: tuple
    up: tuple
    fov: float
    aspect: float | None = None
    clipping: tuple | None = None

    def camera(self, size=None) -> Camera:
        """The :class:`~stylekit.model.camera.Camera`: ``size`` (width, height) px, or
        :data:`DEFAULT_WIDTH` wide with the file's aspect (4:3 without one).  A size of
        another aspect keeps the vertical field of view."""
        if size is None:
            aspect = self.aspect or 4.0 / 3.0
            size = (DEFAULT_WIDTH, max(1, int(round(DEFAULT_WIDTH / aspect))))
        eye = np.asarray(self.eye, float)
        return Camera(tuple(eye), tuple(eye + np.asarray(self.forward)), tuple(self.up),
                      float(self.fov), int(size[0]), int(size[1]))


def is_usd(path) -> bool:
    from stylekit.io.usd import EXTENSIONS
    return Path(path).suffix.lower() in EXTENSIONS


def is_gltf(path) -> bool:
    return Path(path).suffix.lower() in (".gltf", ".glb")


def file_cameras(path, time=None) -> list:
    """Every perspective camera of a USD or glTF file (``[]`` for other formats).

    :param time: USD time code (None: the stage's start).
    :raises MeshError: an unreadable file; UsageError: an orthographic camera.
    """
    if is_usd(path):
        return _usd_cameras(path, time)
    if is_gltf(path):
        return _gltf_checked(path, _gltf_cameras)
    return []


def file_lights(path, time=None) -> list:
    """(3,) world directions towards each directional light of a USD or glTF file."""
    if is_usd(path):
        return _usd_lights(path, time)
    if is_gltf(path):
        return _gltf_checked(path, _gltf_lights)
    return []


def pick_camera(cameras: list, name: str | None, source: str) -> FileCamera | None:
    """The camera named ``name`` (its full name, or the last part of a prim path), the
    only camera when ``name`` is None, else None.

    :raises UsageError: ``name`` given and no camera has it (the message lists them).
    """
    if name is None:
        return cameras[0] if len(cameras) == 1 else None
    hits = [c for c in cameras if c.name == name] or \
        [c for c in cameras if c.name.rsplit("/", 1)[-1] == name]
    if len(hits) == 1:
        return hits[0]
    listed = ", ".join(c.name for c in cameras) or "none"
    if hits:
        raise UsageError(f"--camera {name}: several cameras match in {source} ({listed}); "
                         f"give the full path")
    raise UsageError(f"--camera {name}: no such camera in {source} (cameras: {listed})")


# -- USD -----------------------------------------------------------------------------------

def _usd_world(cache, prim) -> np.ndarray:
    return np.array(cache.GetLocalToWorldTransform(prim), float)


def _unit(v) -> tuple:
    v = np.asarray(v, float)
    return tuple(float(x) for x in v / np.linalg.norm(v))


def _usd_cameras(path, time) -> list:
    from stylekit.io.usd import default_time, open_stage, usd_time
    from pxr import Usd, UsdGeom
    stage = open_stage(path)
    t = usd_time(default_time(stage) if time is None else time)
    cache = UsdGeom.XformCache(t)
    out = []
    for prim in Usd.PrimRange.Stage(stage, Usd.TraverseInstanceProxies(Usd.PrimDefaultPredicate)):
        if not prim.IsA(UsdGeom.Camera):
            continue
        out.append(usd_camera(path, prim, t, cache))
    return out


def usd_camera(path, prim, t, cache) -> FileCamera:
    """One ``UsdGeom.Camera`` prim at ``t`` (``Usd.TimeCode``) as a :class:`FileCamera`."""
    from pxr import UsdGeom
    cam = UsdGeom.Camera(prim)
    name = str(prim.GetPath())
    if cam.GetProjectionAttr().Get(t) == UsdGeom.Tokens.orthographic:
        raise UsageError(f"{path}: camera {name} is orthographic; only perspective cameras "
                         f"are supported")
    focal = float(cam.GetFocalLengthAttr().Get(t))
    h_ap = float(cam.GetHorizontalApertureAttr().Get(t))
    v_ap = float(cam.GetVerticalApertureAttr().Get(t))
    if not (focal > 0 and h_ap > 0 and v_ap > 0):
        raise MeshError(path, f"camera {name}: focal length {focal:g} and apertures "
                              f"{h_ap:g} x {v_ap:g} must be positive")
    m = _usd_world(cache, prim)  # row vectors: p' = p M
    eye = m[3, :3]
    forward = -m[2, :3]
    up = m[1, :3]
    clip = cam.GetClippingRangeAttr().Get(t)
    return FileCamera(name, tuple(float(x) for x in eye), _unit(forward), _unit(up),
                      math.degrees(2.0 * math.atan(v_ap / (2.0 * focal))), h_ap / v_ap,
                      None if clip is None else (float(clip[0]), float(clip[1])))


def _usd_lights(path, time) -> list:
    from stylekit.io.usd import default_time, open_stage, usd_time
    from pxr import Usd, UsdGeom
    try:
        from pxr import UsdLux
    except ImportError:  # usd-core always has it; a trimmed build might not
        return []
    stage = open_stage(path)
    t = usd_time(default_time(stage) if time is None else time)
    cache = UsdGeom.XformCache(t)
    out = []
    for prim in Usd.PrimRange.Stage(stage, Usd.TraverseInstanceProxies(Usd.PrimDefaultPredicate)):
        if prim.IsA(UsdLux.DistantLight):
            if UsdGeom.Imageable(prim).ComputeVisibility(t) == UsdGeom.Tokens.invisible:
                continue
            out.append(_unit(_usd_world(cache, prim)[2, :3]))
    return out


# -- glTF ----------------------------------------------------------------------------------

def gltf_json(path) -> dict:
    """The JSON document of a .gltf or .glb file (buffers are not read)."""
    p = Path(path)
    data = p.read_bytes()
    try:
        if p.suffix.lower() == ".glb":
            magic, _, _ = struct.unpack_from("<III", data, 0)
            if magic != 0x46546C67:  # "glTF"
                raise ValueError("bad GLB magic")
            length, kind = struct.unpack_from("<II", data, 12)
            if kind != 0x4E4F534A:  # the first chunk is the JSON one
                raise ValueError("GLB without a leading JSON chunk")
            return json.loads(data[20:20 + length])
        return json.loads(data)
    except (ValueError, struct.error, UnicodeDecodeError) as exc:
        raise MeshError(path, f"not a valid glTF file ({exc})") from None


def _gltf_checked(path, read) -> list:
    """``read(path)``, a malformed node, camera or light a one-line error."""
    try:
        return read(path)
    except (KeyError, IndexError, TypeError, ValueError, AttributeError) as exc:
        raise MeshError(path, f"invalid glTF camera or light ({type(exc).__name__}: "
                              f"{exc})") from None


def _gltf_worlds(doc: dict) -> dict:
    """``{node: (4, 4) world matrix}`` (column vectors) of the default scene's nodes."""
    nodes = doc.get("nodes", [])
    parent = {c: i for i, n in enumerate(nodes) for c in n.get("children", [])}
    scenes = doc.get("scenes") or [{"nodes": [i for i in range(len(nodes)) if i not in parent]}]
    roots = scenes[doc.get("scene", 0)].get("nodes", [])
    out, stack = {}, [(r, np.eye(4)) for r in roots]
    while stack:
        i, above = stack.pop()
        m = above @ _gltf_local(nodes[i])
        out[i] = m
        stack += [(c, m) for c in nodes[i].get("children", [])]
    return out


def _gltf_local(node: dict) -> np.ndarray:
    if "matrix" in node:
        return np.asarray(node["matrix"], float).reshape(4, 4).T  # column-major in glTF
    x, y, z, w = np.asarray(node.get("rotation", (0, 0, 0, 1)), float)
    n = math.sqrt(x * x + y * y + z * z + w * w) or 1.0
    x, y, z, w = x / n, y / n, z / n, w / n
    r = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                  [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                  [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
    m = np.eye(4)
    m[:3, :3] = r * np.asarray(node.get("scale", (1, 1, 1)), float)
    m[:3, 3] = node.get("translation", (0, 0, 0))
    return m


def _node_name(doc: dict, i: int) -> str:
    return doc["nodes"][i].get("name") or f"node{i}"


def _gltf_cameras(path) -> list:
    doc = gltf_json(path)
    cams = doc.get("cameras", [])
    out = []
    for i, m in sorted(_gltf_worlds(doc).items()):
        k = doc["nodes"][i].get("camera")
        if k is None:
            continue
        cam = cams[k]
        name = _node_name(doc, i)
        if cam.get("type") != "perspective":
            raise UsageError(f"{path}: camera {name} is {cam.get('type')}; only perspective "
                             f"cameras are supported")
        pers = cam["perspective"]
        clip = (float(pers.get("znear", 0.0)), float(pers.get("zfar", math.inf)))
        eye = tuple(float(x) for x in m[:3, 3])
        out.append(FileCamera(name, eye, _unit(-m[:3, 2]), _unit(m[:3, 1]),
                              math.degrees(float(pers["yfov"])),
                              float(pers["aspectRatio"]) if pers.get("aspectRatio") else None,
                              clip))
    return out


def _gltf_lights(path) -> list:
    doc = gltf_json(path)
    lights = doc.get("extensions", {}).get("KHR_lights_punctual", {}).get("lights", [])
    out = []
    for i, m in sorted(_gltf_worlds(doc).items()):
        k = doc["nodes"][i].get("extensions", {}).get("KHR_lights_punctual", {}).get("light")
        if k is not None and lights[k].get("type") == "directional":
            out.append(_unit(m[:3, 2]))
    return out


# -- over a scene's input files ------------------------------------------------------------

def _paths(inputs) -> list:
    import os
    if inputs is None:
        return []
    if isinstance(inputs, (str, os.PathLike)):
        return [inputs]
    if hasattr(inputs, "faces"):
        return []
    return [i for i in inputs if isinstance(i, (str, os.PathLike))]


def inputs_camera(inputs, name: str | None = None, time=None,
                  warnings: list | None = None) -> FileCamera | None:
    """The file camera a scene made of ``inputs`` (paths and in-memory meshes) uses:
    the one named ``name``, or the only camera of all the files together (None when
    there is none or there are several and no name: then a line goes to ``warnings``)."""
    cams, sources = [], []
    for p in _paths(inputs):
        cams += file_cameras(p, time)
        sources.append(str(p))
    if name is not None and not cams:
        raise UsageError(f"--camera {name}: no camera in {', '.join(sources) or 'the input'} "
                         f"(cameras are read from USD and glTF files)")
    if name is None and len(cams) > 1 and warnings is not None:
        warnings.append(f"{', '.join(sources)}: warning: {len(cams)} cameras "
                        f"({', '.join(c.name for c in cams)}); framing the default camera "
                        f"instead (pick one with --camera)")
    return pick_camera(cams, name, ", ".join(sources))


def inputs_lights(inputs, time=None) -> list:
    """The directional lights of all USD and glTF files among ``inputs``, in order."""
    out = []
    for p in _paths(inputs):
        out += file_lights(p, time)
    return out


def inputs_up(inputs) -> tuple | None:
    """The up axis of the first USD stage among ``inputs`` (None: no stage)."""
    for p in _paths(inputs):
        if is_usd(p) and Path(p).is_file():
            from stylekit.io.usd import open_stage, up_axis
            return up_axis(open_stage(p))
    return None
