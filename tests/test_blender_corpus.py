"""The Blender corpus (tests/data/blender, made by make_corpus.py and make_usd.py): a quad
"character" with a parented arm, a camera, a sun and 12 frames, as Blender's glTF export
and as a USD stage of the same scene.

Rendered through the file's camera, its outline must match the oracle's for the mesh
and camera flattened here with numpy from Blender's own numbers (shot.json: world
matrices, lens, sensor, render size), not read through stylekit; animating the stage
must give the frames a mesh sequence of the same meshes gives, byte for byte.
"""
from __future__ import annotations

import json
import math

import numpy as np
import pytest
import shots
from helpers import DATA, run_cli

pytest.importorskip("pxr", reason="usd-core (the usd extra) is not installed")

CORPUS = DATA / "blender"
SHOT = json.loads((CORPUS / "shot.json").read_text())
#: Blender Z up to glTF Y up, as its exporter converts: (x, y, z) -> (x, z, -y)
Y_UP = np.array([[1, 0, 0, 0], [0, 0, 1, 0], [0, -1, 0, 0], [0, 0, 0, 1]], float)


def _blender_parts(frame: int = 0, to=None) -> list:
    to = np.eye(4) if to is None else to
    f = SHOT["frames"][frame]
    out = []
    for name in ("Body", "Arm"):
        src = SHOT[name]
        counts, idx = src["counts"], src["indices"]
        polys, k = [], 0
        for n in counts:
            polys.append(idx[k:k + n])
            k += n
        out.append(shots.world_triangles(np.asarray(src["points"]), polys,
                                         to @ np.asarray(f[name])))
    return out


def _blender_camera(frame: int = 0, to=None, width: int = 640) -> list:
    to = np.eye(4) if to is None else to
    c = SHOT["camera"]
    w, h = c["resolution"]
    fov = math.degrees(2 * math.atan(c["sensor_width"] * h / w / (2 * c["lens"])))
    return shots.camera_args(to @ np.asarray(SHOT["frames"][frame]["Camera"]), fov,
                             (width, round(width * h / w)))


@pytest.mark.oracle
@pytest.mark.parametrize("name", ["shot.usda", "shot.glb"])
def test_corpus_renders_through_its_camera_like_the_oracle(tmp_path, shared, name):
    from test_usd import _oracle_f1
    svg = tmp_path / "out.svg"
    r = run_cli("render", CORPUS / name, "--size", "640x480", "-o", svg)
    assert r.returncode == 0, r.stderr
    to = Y_UP if name.endswith(".glb") else np.eye(4)
    lines = _oracle_f1(shared, tmp_path, svg, _blender_parts(0, to), _blender_camera(0, to))
    print(name, "F1", lines["f1"])
    assert lines["f1"] >= 0.99, lines


def test_corpus_files_agree_on_camera_and_light():
    from stylekit.io.scenefile import file_cameras, file_lights
    usd, = file_cameras(CORPUS / "shot.usda")
    glb, = file_cameras(CORPUS / "shot.glb")
    assert abs(usd.fov - glb.fov) < 1e-4 and abs(usd.aspect - glb.aspect) < 1e-6
    np.testing.assert_allclose(Y_UP[:3, :3] @ usd.eye, glb.eye, atol=1e-5)
    np.testing.assert_allclose(Y_UP[:3, :3] @ usd.forward, glb.forward, atol=1e-5)
    (lu,), (lg,) = file_lights(CORPUS / "shot.usda"), file_lights(CORPUS / "shot.glb")
    np.testing.assert_allclose(Y_UP[:3, :3] @ lu, lg, atol=1e-5)


def test_animating_the_stage_equals_animating_its_mesh_sequence(tmp_path):
    """12 time codes of the stage against 12 OBJ files of the same meshes (written from
    the stage's frames with exact float text) and the same per-frame cameras."""
    import stylekit
    from stylekit.animation.stage import stage_cameras
    from stylekit.io.meshes import load_mesh
    from stylekit.io.scenefile import file_lights
    stage = CORPUS / "shot.usda"
    times = [float(t) for t in range(1, 13)]
    seq_dir = tmp_path / "seq"
    seq_dir.mkdir()
    for k, t in enumerate(times):
        lines = []
        v0 = 0
        for m in load_mesh(stage, weld=False, time=t).meshes:
            lines.append(f"o {m.name}")
            lines += [f"v {float(x)!r} {float(y)!r} {float(z)!r}" for x, y, z in m.vertices]
            lines += [f"f {a + 1 + v0} {b + 1 + v0} {c + 1 + v0}" for a, b, c in m.faces]
            v0 += len(m.vertices)
        (seq_dir / f"frame_{k:02d}.obj").write_text("\n".join(lines) + "\n")
    cams = stage_cameras(stage, None, times)
    lights = file_lights(stage, times[0])
    a = stylekit.animate(stage, tmp_path / "a")
    b = stylekit.animate(seq_dir, tmp_path / "b", camera=cams, lights=lights)
    assert len(a.frames) == len(b.frames) == 12
    for fa, fb in zip(a.frames, b.frames):
        assert fa.read_bytes() == fb.read_bytes(), fa.name
    # the arm moves, and so do the frames
    assert a.frames[0].read_bytes() != a.frames[-1].read_bytes()


def test_frames_selects_time_codes(tmp_path):
    out = tmp_path / "sel"
    r = run_cli("animate", CORPUS / "shot.usda", "--frames", "3:9:3", "-o", out, "-q")
    assert r.returncode == 0, r.stderr
    assert sorted(p.name for p in out.glob("*.svg")) == [f"frame_{i:04d}.svg" for i in range(3)]


def _drawn_crease_px(meshes, camera) -> float:
    """Length of the drawn crease strokes, px."""
    import stylekit
    from helpers import svg_paths
    res = stylekit.render(meshes, camera=camera)
    return sum(float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum())
               for kind, p, _ in svg_paths(res.svg) if kind == "crease")


def _crease_edges(mesh, degrees: float = 46.0) -> int:
    """Edges whose two face normals differ by more than ``degrees`` (the oracle's and
    Blender's crease rule)."""
    import trimesh
    tm = trimesh.Trimesh(mesh.vertices, mesh.faces, process=False)
    return int((tm.face_adjacency_angles > math.radians(degrees)).sum())


def _body(levels: int):
    from stylekit.io.meshes import load_mesh
    return [m for m in load_mesh(CORPUS / "shot.usda", subdivide=levels).meshes
            if m.name.endswith("BodyMesh")]


def test_refinement_converges_to_a_smooth_surface():
    """The largest dihedral angle about halves with every level: the control cage's
    folds become a smooth (tangent-continuous) limit surface."""
    import trimesh
    worst = []
    for levels in range(1, 5):
        m = _body(levels)[0]
        worst.append(float(trimesh.Trimesh(m.vertices, m.faces,
                                           process=False).face_adjacency_angles.max()))
    ratios = np.array(worst[1:]) / np.array(worst[:-1])
    assert np.all((ratios > 0.4) & (ratios < 0.65)), np.degrees(worst)


def test_refined_character_draws_no_creases_where_the_limit_surface_is_smooth():
    """Three levels (the control cage's narrow leg rings still fold by up to 54 deg after
    two, 30 after three; test_refinement_converges_to_a_smooth_surface)."""
    from stylekit.io.scenefile import file_cameras
    cam = file_cameras(CORPUS / "shot.usda")[0].camera((640, 480))
    body, refined = _body(0), _body(3)
    assert len(refined[0].faces) > 32 * len(body[0].faces)
    edges = _crease_edges(body[0]), _crease_edges(refined[0])
    drawn = _drawn_crease_px(body, cam), _drawn_crease_px(refined, cam)
    print("crease edges", edges, "drawn crease px", drawn)
    assert edges[0] >= 40 and drawn[0] >= 300
    assert edges[1] <= 0.05 * edges[0] and drawn[1] <= 0.05 * drawn[0]
