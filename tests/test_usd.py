"""USD stages and glTF scene files: meshes under their transforms, the file's camera and
lights, rendered and scored against the oracle on the same flattened mesh and camera.

The scenes are built here (``tests/shots.py``: usd-core, trimesh), and their world
triangles and camera computed with numpy from the same numbers, not read back through
stylekit, so a wrong transform order, aperture or up axis makes the outlines disagree.
"""
from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
import shots
from helpers import run_cli

pytest.importorskip("pxr", reason="usd-core (the usd extra) is not installed")

from stylekit.errors import MeshError  # noqa: E402
from stylekit.io.meshes import load_mesh  # noqa: E402


def _oracle_f1(shared, tmp_path, svg, parts, camera, name="ref") -> dict:
    oracle = shared / "oracle"
    obj = shots.write_obj(tmp_path / f"{name}.obj", parts)
    ref = tmp_path / name
    subprocess.run([sys.executable, str(oracle / "reference.py"), str(obj), *camera,
                    "--out", str(ref)], check=True, capture_output=True)
    out = tmp_path / f"{name}.json"
    subprocess.run([sys.executable, str(oracle / "score.py"), "--ref", str(ref), "--svg",
                    str(svg), "--lines-only", "--out", str(out)], check=True,
                   capture_output=True)
    return json.loads(out.read_text())["lines"]


# -- reading ---------------------------------------------------------------------------

def test_stage_meshes_are_the_drawn_prims_in_world_units(tmp_path):
    exp = shots.write_usd_shot(tmp_path / "shot.usda")
    loaded = load_mesh(tmp_path / "shot.usda")
    # the invisible and the guide prim are not drawn; instance proxies are, by their path
    assert [m.name for m in loaded.meshes] == ["/World/Rig/Body", "/World/Rig/Arm/Geom",
                                              "/World/Inst0/Box", "/World/Inst1/Box"]
    for mesh, (v, f) in zip(loaded.meshes, exp["parts"]):
        assert len(mesh.faces) == len(f)  # pentagons and quads fan-triangulated
        np.testing.assert_allclose(mesh.vertices, v, atol=1e-6)  # float32 points
        # counter-clockwise seen from outside: positive volume
        p = mesh.vertices[mesh.faces]
        assert np.einsum("ij,ij->i", p[:, 0], np.cross(p[:, 1], p[:, 2])).sum() > 0


def test_materials_masks_holes_and_left_handed_prims(tmp_path):
    from pxr import Usd, UsdGeom, UsdShade, Vt
    path = tmp_path / "m.usda"
    stage = Usd.Stage.CreateNew(str(path))
    pts, quads = shots.box_polys()
    m = UsdGeom.Mesh.Define(stage, "/Box")
    m.CreatePointsAttr([tuple(map(float, q)) for q in pts])
    m.CreateFaceVertexCountsAttr([4] * 6)
    m.CreateFaceVertexIndicesAttr([i for q in quads for i in q])
    m.CreateHoleIndicesAttr([5])  # the +x/+z... last quad is a hole
    red = UsdShade.Material.Define(stage, "/Looks/Red")
    blue = UsdShade.Material.Define(stage, "/Looks/Blue")
    UsdShade.MaterialBindingAPI.Apply(m.GetPrim()).Bind(red)
    sub = UsdShade.MaterialBindingAPI(m.GetPrim()).CreateMaterialBindSubset(
        "top", Vt.IntArray([1, 3]))
    UsdShade.MaterialBindingAPI.Apply(sub.GetPrim()).Bind(blue)
    UsdGeom.PrimvarsAPI(m.GetPrim()).CreatePrimvar(
        "mask", __import__("pxr").Sdf.ValueTypeNames.FloatArray,
        UsdGeom.Tokens.vertex).Set([1.0, 0, 0, 0, 0, 0, 0, 0.5])
    left = UsdGeom.Mesh.Define(stage, "/Left")
    left.CreatePointsAttr([(x + 3.0, y, z) for x, y, z in pts.tolist()])
    left.CreateFaceVertexCountsAttr([4] * 6)
    left.CreateFaceVertexIndicesAttr([i for q in quads for i in q[::-1]])
    left.CreateOrientationAttr(UsdGeom.Tokens.leftHanded)
    stage.GetRootLayer().Save()
    box, lefty = load_mesh(path, weld=False).meshes
    assert len(box.faces) == 10  # one quad of six is a hole
    assert box.materials == ("/Looks/Red", "/Looks/Blue")
    assert np.bincount(box.face_material).tolist() == [6, 4]
    assert box.vertex_mask.tolist() == [1.0, 0, 0, 0, 0, 0, 0, 0.5]
    p = lefty.vertices[lefty.faces]  # reversed quads, declared left-handed: outward again
    assert np.einsum("ij,ij->i", p[:, 0] - [3, 0, 0],
                     np.cross(p[:, 1] - [3, 0, 0], p[:, 2] - [3, 0, 0])).sum() > 0


def test_point_instancer_draws_each_instance(tmp_path):
    from pxr import Gf, Usd, UsdGeom
    path = tmp_path / "pi.usda"
    stage = Usd.Stage.CreateNew(str(path))
    inst = UsdGeom.PointInstancer.Define(stage, "/Field")
    pts, quads = shots.box_polys((0.5, 0.5, 0.5))
    proto = UsdGeom.Mesh.Define(stage, "/Field/Protos/Cube")
    proto.CreatePointsAttr([tuple(map(float, q)) for q in pts])
    proto.CreateFaceVertexCountsAttr([4] * 6)
    proto.CreateFaceVertexIndicesAttr([i for q in quads for i in q])
    inst.CreatePrototypesRel().SetTargets(["/Field/Protos/Cube"])
    inst.CreateProtoIndicesAttr([0, 0, 0])
    inst.CreatePositionsAttr([Gf.Vec3f(0, 0, 0), Gf.Vec3f(2, 0, 0), Gf.Vec3f(0, 3, 0)])
    stage.GetRootLayer().Save()
    meshes = load_mesh(path).meshes
    assert [m.name for m in meshes] == ["/Field[0]", "/Field[1]", "/Field[2]"]
    assert [tuple(np.round(m.vertices.mean(0), 6)) for m in meshes] == \
        [(0, 0, 0), (2, 0, 0), (0, 3, 0)]


def test_missing_usd_core_is_a_one_line_error_naming_the_extra(tmp_path, monkeypatch):
    shots.write_usd_shot(tmp_path / "shot.usda")
    monkeypatch.setitem(sys.modules, "pxr", None)  # "import pxr" now raises ImportError
    with pytest.raises(MeshError) as info:
        load_mesh(tmp_path / "shot.usda")
    assert "stylekit[usd]" in str(info.value) and "\n" not in str(info.value)


MESH = 'def Mesh "M" {{\n int[] faceVertexCounts = {c}\n int[] faceVertexIndices = {i}\n' \
    ' point3f[] points = [(0,0,0), (1,0,0), (0,1,0)]\n}}\n'


@pytest.mark.parametrize("name,text,says", [
    ("syntax.usda", '#usda 1.0\ndef Mesh "x" {\n  point3f[] points = [(0, 0\n', "not a valid"),
    ("garbage.usdc", "garbage", "not a valid USD file (File too small"),
    ("two.usda", "#usda 1.0\n" + MESH.format(c="[3, 2]", i="[0, 1, 2, 0, 1]"),
     "face 1 has 2 vertices"),
    ("sum.usda", "#usda 1.0\n" + MESH.format(c="[3]", i="[0, 1, 2, 0]"), "add up to 3"),
    ("index.usda", "#usda 1.0\n" + MESH.format(c="[3]", i="[0, 1, 7]"), "refers to point 7"),
    ("empty.usda", '#usda 1.0\ndef Xform "X" {\n}\n', "no vertices"),
])
def test_a_broken_stage_is_a_one_line_cli_error(tmp_path, name, text, says):
    bad = tmp_path / name
    bad.write_text(text)
    r = run_cli("render", bad, "-o", tmp_path / "o.svg")
    assert r.returncode != 0
    assert len(r.stderr.strip().splitlines()) == 1 and name in r.stderr, r.stderr
    assert says in r.stderr, r.stderr
    assert not (tmp_path / "o.svg").exists()


def test_file_camera_sets_the_default_size_and_a_stage_its_up_axis(tmp_path):
    from stylekit.build import build_scene
    shots.write_usd_shot(tmp_path / "shot.usda")
    scene, _ = build_scene(str(tmp_path / "shot.usda"))
    assert scene.camera.size == (1024, 576)  # 36 x 20.25 mm apertures: 16:9
    assert abs(scene.camera.fov - shots.usd_fov()) < 1e-9
    assert len(scene.lights) == 1
    np.testing.assert_allclose(scene.lights[0].direction, shots.LIGHT_DIR[:3, 2], atol=1e-9)
    shots.write_usd_shot(tmp_path / "nocam.usda", camera=False)
    scene, _ = build_scene(str(tmp_path / "nocam.usda"))
    assert scene.camera.up == (0.0, 0.0, 1.0)  # the stage is Z up
    scene, _ = build_scene(str(tmp_path / "shot.usda"), lights=[(0, 0, 1)])
    assert [lt.direction for lt in scene.lights] == [(0.0, 0.0, 1.0)]  # --light wins


def test_camera_by_name_and_unknown_camera(tmp_path):
    shots.write_usd_shot(tmp_path / "shot.usda")
    r = run_cli("render", tmp_path / "shot.usda", "--camera", "Nope", "-o", tmp_path / "o.svg")
    assert r.returncode != 0 and "/World/Cam" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1


# -- against the oracle ------------------------------------------------------------------

@pytest.mark.oracle
def test_usd_shot_renders_through_its_camera_like_the_oracle(tmp_path, shared):
    exp = shots.write_usd_shot(tmp_path / "shot.usda")
    svg = tmp_path / "shot.svg"
    r = run_cli("render", tmp_path / "shot.usda", "--camera", "/World/Cam", "--size",
                "640x360", "-o", svg)
    assert r.returncode == 0, r.stderr
    good = _oracle_f1(shared, tmp_path, svg, exp["parts"], exp["camera"])
    print("F1", good["f1"])
    assert good["f1"] >= 0.99, good
    # the same drawing against a camera with the aperture read wrong (horizontal as
    # vertical) must fail: the test tells a wrong camera from a right one
    wrong = list(exp["camera"])
    wrong[wrong.index("--fov") + 1] = repr(float(np.degrees(
        2 * np.arctan(shots.USD_H_AP / (2 * shots.USD_FOCAL)))))
    bad = _oracle_f1(shared, tmp_path, svg, exp["parts"], wrong, "wrong")
    print("F1 wrong", bad["f1"])
    assert bad["f1"] < 0.8, bad


@pytest.mark.oracle
def test_gltf_shot_renders_through_its_camera_like_the_oracle(tmp_path, shared):
    exp = shots.write_gltf_shot(tmp_path / "shot.gltf")
    svg = tmp_path / "shot.svg"
    r = run_cli("render", tmp_path / "shot.gltf", "--size", "600x400", "-o", svg)
    assert r.returncode == 0, r.stderr
    good = _oracle_f1(shared, tmp_path, svg, exp["parts"], exp["camera"])
    print("F1", good["f1"])
    assert good["f1"] >= 0.99, good
    # the child's transform applied without its parent's must fail
    parts = list(exp["parts"])
    v, f = parts[1]
    inv = np.linalg.inv(shots.GLTF_PARENT)
    parts[1] = ((np.c_[v, np.ones(len(v))] @ inv.T)[:, :3], f)
    bad = _oracle_f1(shared, tmp_path, svg, parts, exp["camera"], "wrong")
    print("F1 wrong", bad["f1"])
    assert bad["f1"] < 0.9, bad


def test_batch_renders_a_folder_of_usd_files_through_their_cameras(tmp_path):
    lib = tmp_path / "lib"
    (lib / "sub").mkdir(parents=True)
    shots.write_usd_shot(lib / "shot.usda")
    shots.write_usd_shot(lib / "sub" / "nocam.usda", camera=False)
    out = tmp_path / "out"
    r = run_cli("batch", lib, "-s", "ink", "-o", out, "--jobs", "1", "-q")
    assert r.returncode == 0, r.stderr
    svgs = sorted(p.relative_to(out).as_posix() for p in out.rglob("*.svg"))
    assert svgs == ["shot.usda.svg", "sub/nocam.usda.svg"]
    # the file's camera sets the picture's size (16:9); the other one is framed by default
    assert 'viewBox="0,0,1024,576"' in (out / "shot.usda.svg").read_text()
    assert 'viewBox="0,0,1024,768"' in (out / "sub" / "nocam.usda.svg").read_text()


def test_time_sampled_points_and_an_animated_camera(tmp_path):
    from pxr import Gf, Usd, UsdGeom

    from stylekit.animation.sequence import load_sequence
    from stylekit.animation.stage import stage_cameras
    path = tmp_path / "anim.usda"
    stage = Usd.Stage.CreateNew(str(path))
    stage.SetStartTimeCode(1)
    stage.SetEndTimeCode(4)
    p, q = shots.box_polys()
    m = UsdGeom.Mesh.Define(stage, "/Box")
    m.CreateFaceVertexCountsAttr([4] * 6)
    m.CreateFaceVertexIndicesAttr([i for f in q for i in f])
    pts = m.CreatePointsAttr()
    for t in range(1, 5):  # the box stretches along z: points, not a transform
        pts.Set([Gf.Vec3f(x, y, z * t) for x, y, z in p.tolist()], Usd.TimeCode(t))
    cam = UsdGeom.Camera.Define(stage, "/Cam")
    move = cam.AddTranslateOp()
    for t in range(1, 5):
        move.Set(Gf.Vec3d(0.5 * t, 0, 10), Usd.TimeCode(t))
    stage.GetRootLayer().Save()
    seq = load_sequence(path)
    assert seq.n_frames == 4
    for t, pos in zip(range(1, 5), seq.positions):
        assert np.allclose(np.abs(pos[:, 2]).max(), 0.5 * t)
    cams = stage_cameras(path, None, [1.0, 2.0, 3.0, 4.0])
    assert [c.eye for c in cams] == [(0.5 * t, 0.0, 10.0) for t in range(1, 5)]
    assert load_sequence(path, times=(2, 4, 2)).n_frames == 2


def test_a_gltf_camera_pointing_nowhere_is_a_one_line_error(tmp_path):
    exp_path = tmp_path / "shot.gltf"
    shots.write_gltf_shot(exp_path)
    doc = json.loads(exp_path.read_text())
    doc["cameras"] = []  # the camera node refers to camera 0, which is gone
    exp_path.write_text(json.dumps(doc))
    r = run_cli("render", exp_path, "-o", tmp_path / "o.svg")
    assert r.returncode != 0 and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert "shot.gltf" in r.stderr


def test_several_cameras_without_a_name_frame_the_default_camera_with_a_warning(tmp_path):
    from pxr import Usd, UsdGeom

    from stylekit.build import build_scene
    path = tmp_path / "shot.usda"
    shots.write_usd_shot(path)
    stage = Usd.Stage.Open(str(path))
    UsdGeom.Camera.Define(stage, "/World/Other")
    stage.GetRootLayer().Save()
    scene, warnings = build_scene(str(path))
    assert scene.camera.size == (1024, 768)  # the default framing
    assert any("2 cameras" in w and "--camera" in w for w in warnings), warnings
    scene, _ = build_scene(str(path), file_camera="Cam")  # the last part of its path
    assert abs(scene.camera.fov - shots.usd_fov()) < 1e-9
