"""Scene files built in the tests: a USD stage (usd-core) and a glTF file (trimesh), each
with meshes under transforms, a camera and a directional light, and, computed here with
numpy from the same numbers (not read back through usd-core or trimesh), the flattened
world triangles and the camera as the oracle takes it (eye, target, up, fov, size).
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np


def rot(axis: str, deg: float) -> np.ndarray:
    """(4, 4) column-vector rotation about a coordinate axis, degrees."""
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    i, j = {"x": (1, 2), "y": (2, 0), "z": (0, 1)}[axis]
    m = np.eye(4)
    m[i, i], m[i, j], m[j, i], m[j, j] = c, -s, s, c
    return m


def trans(v) -> np.ndarray:
    m = np.eye(4)
    m[:3, 3] = v
    return m


def scale(v) -> np.ndarray:
    return np.diag([*np.broadcast_to(np.asarray(v, float), 3), 1.0])


def box_polys(size=(1.0, 1.0, 1.0)):
    """(8, 3) points and six counter-clockwise (outward) quads of a centred box."""
    sx, sy, sz = np.asarray(size, float) / 2
    p = np.array([[x, y, z] for x in (-sx, sx) for y in (-sy, sy) for z in (-sz, sz)])
    quads = [[0, 1, 3, 2], [4, 6, 7, 5], [0, 4, 5, 1], [2, 3, 7, 6], [0, 2, 6, 4], [1, 5, 7, 3]]
    return p, quads


def prism_polys(n=5, r=0.5, h=0.8):
    """A prism on an n-gon: two n-sided caps and n quads (polygons of any size)."""
    a = 2 * np.pi * np.arange(n) / n
    ring = np.stack([r * np.cos(a), r * np.sin(a)], 1)
    p = np.concatenate([np.c_[ring, np.full(n, -h / 2)], np.c_[ring, np.full(n, h / 2)]])
    polys = [list(range(n - 1, -1, -1)), list(range(n, 2 * n))]
    polys += [[i, (i + 1) % n, n + (i + 1) % n, n + i] for i in range(n)]
    return p, polys


def world_triangles(points, polys, matrix) -> tuple:
    """Fan triangles of ``polys`` with ``points`` under the column-vector ``matrix``."""
    p = np.c_[points, np.ones(len(points))] @ np.asarray(matrix).T
    tris = [(q[0], q[k], q[k + 1]) for q in polys for k in range(1, len(q) - 1)]
    return p[:, :3], np.asarray(tris, np.int64)


def write_obj(path: Path, parts) -> Path:
    """One OBJ with every (vertices, triangles) part."""
    lines, v0 = [], 0
    for v, f in parts:
        lines += [f"v {float(x)!r} {float(y)!r} {float(z)!r}" for x, y, z in v]
        lines += [f"f {a + 1 + v0} {b + 1 + v0} {c + 1 + v0}" for a, b, c in f]
        v0 += len(v)
    path.write_text("\n".join(lines) + "\n")
    return path


def camera_args(matrix, fov: float, size) -> list:
    """Oracle/CLI camera flags of a camera looking down its local -Z with +Y up."""
    m = np.asarray(matrix)
    eye, fwd, up = m[:3, 3], -m[:3, 2], m[:3, 1]
    vec = lambda v: ",".join(repr(float(x)) for x in v)  # noqa: E731
    return [f"--eye={vec(eye)}", f"--target={vec(eye + fwd)}", f"--up={vec(up)}",
            "--fov", repr(float(fov)), "--size", f"{size[0]}x{size[1]}"]


# -- USD --------------------------------------------------------------------------------

#: the stage's camera: focal length and apertures (mm) and where it is
USD_FOCAL, USD_H_AP, USD_V_AP = 42.0, 36.0, 20.25
USD_CAM = trans((7.0, -9.0, 4.5)) @ rot("z", 38.0) @ rot("x", 72.0)
USD_SIZE = (640, 360)
RIG = trans((0.3, -0.2, 0.4)) @ rot("z", 30.0) @ rot("y", 20.0) @ rot("x", 10.0) @ scale(1.2)
ARM = trans((1.6, 0.1, 0.5)) @ rot("z", 40.0)
INSTANCES = (trans((-1.8, 1.5, 0.0)), trans((-1.5, -1.8, 0.3)) @ rot("z", 25.0))
LIGHT_DIR = rot("z", 30.0) @ rot("x", -40.0)


def usd_fov() -> float:
    return math.degrees(2 * math.atan(USD_V_AP / (2 * USD_FOCAL)))


def write_usd_shot(path: Path, camera: bool = True) -> dict:
    """A Z-up stage: a rig (prism body, parented box arm), two native instances of a box
    prototype, an invisible and a guide box in view, a camera and a distant light.

    :returns: ``{"parts": [(V, F) world triangles drawn], "camera": oracle flags,
        "light": (3,) towards the light}``.
    """
    from pxr import Gf, Usd, UsdGeom, UsdLux

    stage = Usd.Stage.CreateNew(str(path))
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.z)
    stage.SetStartTimeCode(1)
    stage.SetEndTimeCode(1)

    def xform(prim_path, ops):
        x = UsdGeom.Xform.Define(stage, prim_path)
        for kind, value in ops:
            {"t": lambda v: x.AddTranslateOp().Set(Gf.Vec3d(*v)),
             "rz": lambda v: x.AddRotateZOp().Set(v),
             "ry": lambda v: x.AddRotateYOp().Set(v),
             "rx": lambda v: x.AddRotateXOp().Set(v),
             "s": lambda v: x.AddScaleOp().Set(Gf.Vec3f(v, v, v))}[kind](value)
        return x

    def mesh(prim_path, points, polys):
        m = UsdGeom.Mesh.Define(stage, prim_path)
        m.CreatePointsAttr([Gf.Vec3f(*map(float, q)) for q in points])
        m.CreateFaceVertexCountsAttr([len(q) for q in polys])
        m.CreateFaceVertexIndicesAttr([i for q in polys for i in q])
        m.CreateSubdivisionSchemeAttr("none")
        return m

    # xformOps apply in order to column vectors from the right: T Rz Ry Rx S
    xform("/World/Rig", [("t", (0.3, -0.2, 0.4)), ("rz", 30.0), ("ry", 20.0), ("rx", 10.0),
                         ("s", 1.2)])
    body_p, body_q = prism_polys()
    mesh("/World/Rig/Body", body_p, body_q)
    xform("/World/Rig/Arm", [("t", (1.6, 0.1, 0.5)), ("rz", 40.0)])
    arm_p, arm_q = box_polys((0.9, 0.3, 0.3))
    mesh("/World/Rig/Arm/Geom", arm_p, arm_q)
    # the prototype: a class prim (abstract: not drawn itself), referenced by two
    # instanceable prims
    stage.CreateClassPrim("/Proto")
    box_p, box_q = box_polys((0.7, 0.7, 0.7))
    mesh("/Proto/Box", box_p, box_q)
    for k, (tx, rz) in enumerate((((-1.8, 1.5, 0.0), 0.0), ((-1.5, -1.8, 0.3), 25.0))):
        inst = xform(f"/World/Inst{k}", [("t", tx), ("rz", rz)])
        inst.GetPrim().GetReferences().AddInternalReference("/Proto")
        inst.GetPrim().SetInstanceable(True)
    hidden = mesh("/World/Hidden", *box_polys((3.0, 3.0, 0.2)))
    hidden.CreateVisibilityAttr(UsdGeom.Tokens.invisible)
    guide = mesh("/World/Guide", *box_polys((0.2, 4.0, 4.0)))
    guide.CreatePurposeAttr(UsdGeom.Tokens.guide)
    if camera:
        cam_x = UsdGeom.Camera.Define(stage, "/World/Cam")
        cam_x.AddTranslateOp().Set(Gf.Vec3d(7.0, -9.0, 4.5))
        cam_x.AddRotateZOp().Set(38.0)
        cam_x.AddRotateXOp().Set(72.0)
        cam_x.CreateFocalLengthAttr(USD_FOCAL)
        cam_x.CreateHorizontalApertureAttr(USD_H_AP)
        cam_x.CreateVerticalApertureAttr(USD_V_AP)
        cam_x.CreateClippingRangeAttr(Gf.Vec2f(0.1, 100.0))
    light = UsdLux.DistantLight.Define(stage, "/World/Sun")
    light.AddRotateZOp().Set(30.0)
    light.AddRotateXOp().Set(-40.0)
    stage.GetRootLayer().Save()

    parts = [world_triangles(body_p, body_q, RIG), world_triangles(arm_p, arm_q, RIG @ ARM)]
    parts += [world_triangles(box_p, box_q, m) for m in INSTANCES]
    return {"parts": parts, "camera": camera_args(USD_CAM, usd_fov(), USD_SIZE),
            "light": LIGHT_DIR[:3, 2]}


# -- glTF -------------------------------------------------------------------------------

GLTF_YFOV = 0.62  # radians
GLTF_ASPECT = 1.5
GLTF_SIZE = (600, 400)


def _quat(m) -> list:
    """(x, y, z, w) of the rotation part of a (4, 4) matrix."""
    r = np.asarray(m)[:3, :3]
    w = math.sqrt(max(0.0, 1 + r[0, 0] + r[1, 1] + r[2, 2])) / 2
    x = math.copysign(math.sqrt(max(0.0, 1 + r[0, 0] - r[1, 1] - r[2, 2])) / 2, r[2, 1] - r[1, 2])
    y = math.copysign(math.sqrt(max(0.0, 1 - r[0, 0] + r[1, 1] - r[2, 2])) / 2, r[0, 2] - r[2, 0])
    z = math.copysign(math.sqrt(max(0.0, 1 - r[0, 0] - r[1, 1] + r[2, 2])) / 2, r[1, 0] - r[0, 1])
    return [x, y, z, w]


GLTF_PARENT = trans((0.5, 0.0, -0.3)) @ rot("y", 35.0)
GLTF_CHILD = trans((1.4, 0.6, 0.0)) @ rot("x", 50.0)
GLTF_CAM_RIG = trans((1.0, 1.0, 0.0))
GLTF_CAM = trans((2.5, 2.0, 6.5)) @ rot("y", 22.0) @ rot("x", -18.0)


def write_gltf_shot(path: Path) -> dict:
    """A glTF (Y up): a box under a parent node, a prism under a child of it, a camera
    under its own parent node and a KHR_lights_punctual directional light."""
    import trimesh

    box_p, box_q = box_polys((1.0, 0.6, 0.8))
    pr_p, pr_q = prism_polys(6, 0.4, 0.7)
    box_v, box_f = world_triangles(box_p, box_q, np.eye(4))
    pr_v, pr_f = world_triangles(pr_p, pr_q, np.eye(4))
    scene = trimesh.Scene()
    scene.add_geometry(trimesh.Trimesh(box_v, box_f, process=False), node_name="Box",
                       geom_name="box")
    scene.add_geometry(trimesh.Trimesh(pr_v, pr_f, process=False), node_name="Prism",
                       geom_name="prism")
    files = trimesh.exchange.gltf.export_gltf(scene, embed_buffers=True)
    doc = json.loads(files["model.gltf"])
    by_name = {n.get("name"): i for i, n in enumerate(doc["nodes"])}
    nodes = doc["nodes"]
    box_i, prism_i = by_name["Box"], by_name["Prism"]
    for n in nodes:  # the exporter's own transforms are identities here; ours replace them
        n.pop("matrix", None)
    nodes[box_i].update(translation=list(GLTF_PARENT[:3, 3]), rotation=_quat(GLTF_PARENT),
                        children=[prism_i])
    nodes[prism_i].update(translation=list(GLTF_CHILD[:3, 3]), rotation=_quat(GLTF_CHILD))
    doc["cameras"] = [{"type": "perspective", "perspective": {
        "yfov": GLTF_YFOV, "aspectRatio": GLTF_ASPECT, "znear": 0.05, "zfar": 100.0}}]
    cam_i = len(nodes)
    nodes.append({"name": "ShotCam", "camera": 0, "translation": list(GLTF_CAM[:3, 3]),
                  "rotation": _quat(GLTF_CAM)})
    nodes.append({"name": "CamRig", "translation": list(GLTF_CAM_RIG[:3, 3]),
                  "children": [cam_i]})
    doc.setdefault("extensionsUsed", []).append("KHR_lights_punctual")
    doc["extensions"] = {"KHR_lights_punctual": {"lights": [{"type": "directional"}]}}
    light_m = rot("y", 40.0) @ rot("x", -50.0)
    nodes.append({"name": "Sun", "rotation": _quat(light_m),
                  "extensions": {"KHR_lights_punctual": {"light": 0}}})
    root = doc["scenes"][doc.get("scene", 0)]["nodes"]
    doc["scenes"][doc.get("scene", 0)]["nodes"] = [i for i in root if i != prism_i] + \
        [cam_i + 1, cam_i + 2]
    path.write_text(json.dumps(doc))
    parts = [world_triangles(box_p, box_q, GLTF_PARENT),
             world_triangles(pr_p, pr_q, GLTF_PARENT @ GLTF_CHILD)]
    return {"parts": parts,
            "camera": camera_args(GLTF_CAM_RIG @ GLTF_CAM, math.degrees(GLTF_YFOV), GLTF_SIZE),
            "light": light_m[:3, 2]}
