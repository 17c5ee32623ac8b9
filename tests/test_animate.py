"""stylekit animate: frame order, topology checks, cameras, procedural motion, motion
attributes, topology reuse, the flip-book in a real browser, atomic and deterministic
outputs, video."""
from __future__ import annotations

import io
import json
import subprocess

import numpy as np
import pytest
import trimesh
from helpers import DATA

from stylekit.animation import (Bend, CameraPath, Orbit, ProgressPrinter, Turntable, Twist,
                                animate, frame_paths, load_sequence, natural_key,
                                parse_cameras)
from stylekit.model.camera import Camera
from stylekit.cli import main
from stylekit.errors import MeshError, UsageError
from stylekit.geometry.topology import edge_table, edges
from stylekit.model.scene import Mesh

SIZE = (96, 96)


def _write_obj(path, vertices, faces):
    lines = [f"v {float(x)!r} {float(y)!r} {float(z)!r}" for x, y, z in vertices]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in faces]
    path.write_text("\n".join(lines) + "\n")


def _box_frames(folder, numbers, shift=0.25):
    """A box OBJ per frame number, moved ``number * shift`` along x (same topology)."""
    folder.mkdir(parents=True, exist_ok=True)
    box = trimesh.creation.box()
    for k in numbers:
        _write_obj(folder / f"frame_{k}.obj", box.vertices + [k * shift, 0, 0], box.faces)
    return box


def _elephant():
    m = trimesh.load(DATA / "elephant.off", process=False)
    return Mesh("elephant", np.asarray(m.vertices), np.asarray(m.faces))


# -- frames ----------------------------------------------------------------------------------

def test_frames_are_ordered_by_the_number_in_their_names(tmp_path):
    _box_frames(tmp_path / "shot", [10, 2, 1, 33])
    names = [p.name for p in frame_paths(tmp_path / "shot")]
    assert names == ["frame_1.obj", "frame_2.obj", "frame_10.obj", "frame_33.obj"]
    assert [p.name for p in frame_paths(str(tmp_path / "shot" / "frame_*.obj"))] == names
    seq = load_sequence(tmp_path / "shot")
    # each frame is the box moved by its number: the order of the positions is the files'
    x_min = [float(p[:, 0].min()) for p in seq.positions]
    assert np.allclose(x_min, [-0.5 + 0.25 * k for k in (1, 2, 10, 33)])
    faerie = ["faerie_010_run11.obj", "faerie_002_run3.obj", "faerie_000_run1.obj"]
    assert sorted(faerie, key=natural_key) == faerie[::-1]


def test_frames_keep_their_vertex_order_and_weld_only_what_coincides_in_every_frame(tmp_path):
    # two triangles sharing an edge, stored with a split (seam) vertex pair 1/3 and 2/4;
    # in frame 1 vertex 0 also happens to coincide with vertex 5 (no seam: not welded)
    base = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0.2]],
                    float)
    faces = np.array([[0, 1, 2], [3, 5, 4]])
    moved = base.copy()
    moved[5] = moved[0]
    moved[[1, 3], 2] = moved[[1, 3], 2] + 0.5  # the seam pair moves together
    _write_obj(tmp_path / "f_0.obj", base, faces)
    _write_obj(tmp_path / "f_1.obj", moved, faces)
    welded = load_sequence(tmp_path)
    assert len(welded.meshes[0].vertices) == 4  # the seam pairs merged, 0 and 5 not
    assert welded.meshes[0].faces.tolist() == [[0, 1, 2], [1, 3, 2]]
    raw = load_sequence(tmp_path, weld=False)
    assert np.array_equal(raw.positions[1], moved)  # the file's vertices, in its order


def test_a_frame_with_another_topology_is_one_line_naming_it_and_writes_nothing(tmp_path,
                                                                             capsys):
    _box_frames(tmp_path / "shot", [1, 2, 3, 4])
    ball = trimesh.creation.icosphere(1)
    _write_obj(tmp_path / "shot" / "frame_3.obj", ball.vertices, ball.faces)
    out = tmp_path / "out"
    code = main(["animate", str(tmp_path / "shot"), "-o", str(out), "--size", "64x64"])
    err = capsys.readouterr().err
    assert code == 3
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err
    assert "frame_3.obj" in lines[0] and "topology differs" in lines[0]
    assert "frame_1.obj" in lines[0]  # what it was compared with
    assert not out.exists() or not any(out.iterdir())  # no frame, no temporary file


# -- cameras ---------------------------------------------------------------------------------

def test_camera_json_single_list_frames_and_keyframes(tmp_path):
    one = {"eye": [0, 0, 5], "target": [0, 0, 0], "up": [0, 1, 0], "fov": 40, "size": "80x60"}
    cam = parse_cameras(one)
    assert isinstance(cam, Camera) and cam.size == (80, 60) and cam.fov == 40
    two = [dict(one, size=[80, 60]), dict(one, eye=[5, 0, 0], size=[80, 60])]
    for doc in (two, {"frames": two}):
        cams = parse_cameras(doc)
        assert [c.eye for c in cams] == [(0, 0, 5), (5, 0, 0)]
    keys = parse_cameras([dict(one, frame=0), dict(one, eye=[0, 0, 9], frame=4)])
    assert isinstance(keys, CameraPath)
    assert keys.camera(0).eye == (0, 0, 5) and keys.camera(4).eye == (0, 0, 9)
    z = [keys.camera(i).eye[2] for i in range(5)]
    assert all(a < b for a, b in zip(z, z[1:]))  # between the keys, no overshoot
    assert keys.camera(9).eye == (0, 0, 9)  # held after the last key
    path = tmp_path / "cam.json"
    path.write_text(json.dumps([dict(one, zoom=2)]))
    with pytest.raises(UsageError, match=r"cam\.json: camera 0: unknown camera key\(s\) zoom"):
        from stylekit.animation import load_camera_json
        load_camera_json(path)


def test_a_camera_file_with_one_camera_per_frame_drives_the_frames(tmp_path, capsys):
    cams = [{"eye": [3 * np.cos(a), 3 * np.sin(a), 1.0], "target": [0, 0, 0], "up": [0, 0, 1],
             "fov": 40, "size": [64, 48]} for a in np.linspace(0, 1, 3)]
    (tmp_path / "cams.json").write_text(json.dumps({"frames": cams}))
    ball = trimesh.creation.icosphere(2)
    _write_obj(tmp_path / "ball.obj", ball.vertices, ball.faces)
    out = tmp_path / "out"
    code = main(["animate", str(tmp_path / "ball.obj"), "--camera-json",
                 str(tmp_path / "cams.json"), "-o", str(out), "-q"])
    assert code == 0, capsys.readouterr().err
    frames = sorted(p.name for p in out.glob("frame_*.svg"))
    assert frames == ["frame_0000.svg", "frame_0001.svg", "frame_0002.svg"]
    assert 'width="64"' in (out / "frame_0001.svg").read_text()


# -- procedural motion -----------------------------------------------------------------------

@pytest.mark.parametrize("kind, degrees", [(Twist, 80.0), (Bend, 30.0)])
def test_twist_and_bend_keep_vertices_start_at_the_model_and_ease(kind, degrees):
    v = _elephant().vertices
    m = kind(degrees).bind((0.0, 0.0, 1.0), tuple((v.min(0) + v.max(0)) / 2))
    assert m.apply(v, 0.0, 24) is v  # frame 0 is the model itself
    end = m.apply(v, 1.0, 24)
    assert end.shape == v.shape and np.all(np.isfinite(end))
    step = [np.abs(m.apply(v, t + 1e-3, 24) - m.apply(v, t, 24)).max() for t in
            (0.0, 0.5, 1.0 - 1e-3)]
    # smoothstep: the rate at the ends is O(dt) of the rate in the middle (zero velocity)
    assert step[0] < 0.01 * step[1] and step[2] < 0.01 * step[1]
    # a vertex stays next to its neighbours (smooth, order kept): edges stretch little
    e = edge_table(_elephant().faces)
    a, b = e.vertices[:, 0], e.vertices[:, 1]
    ratio = np.linalg.norm(end[a] - end[b], axis=1) / np.linalg.norm(v[a] - v[b], axis=1)
    assert 0.5 < ratio.min() and ratio.max() < 2.0
    if kind is Twist:  # a twist turns about the axis: distances to it and heights are kept
        c = np.asarray(m.center)
        r0, r1 = np.linalg.norm((v - c)[:, :2], axis=1), np.linalg.norm((end - c)[:, :2], axis=1)
        assert np.allclose(r0, r1) and np.allclose(v[:, 2], end[:, 2])


def _collect(records):
    def on_frame(i, scene, result):
        records.append((i, scene, result))
    return on_frame


def test_speed_is_zero_for_a_still_sequence(tmp_path):
    mesh = _elephant()
    records = []
    res = animate([mesh, mesh, mesh], tmp_path / "still", up=(0, 0, 1), size=SIZE,
                  on_frame=_collect(records))
    assert len(res.frames) == 3
    for _, _, r in records:
        c = r.curves
        assert c.n_points > 0
        assert np.array_equal(c.attrs["speed"], np.zeros(c.n_points))
        assert np.array_equal(c.attrs["world_velocity"], np.zeros((c.n_points, 3)))
    assert np.allclose(records[2][2].curves.attrs["time"], 2 / 24.0)


def test_turntable_speed_on_screen_is_radius_times_angle_times_focal_over_depth(tmp_path):
    mesh = _elephant()
    lo, hi = mesh.vertices.min(0), mesh.vertices.max(0)
    c = (lo + hi) / 2
    # looking straight down the turntable's axis: every point keeps its depth, and moves
    # rho * sin(w) per frame (central difference) across the picture, F / z px per unit
    cam = Camera(tuple(c + [0, 0, 3.0]), tuple(c), (0, 1, 0), 40.0, *SIZE)
    n, total = 6, 12.0
    w = np.radians(total / n)
    records = []
    animate(mesh, tmp_path / "turn", camera=cam, motion=Turntable(total, axis=(0, 0, 1)),
            frames=n, on_frame=_collect(records))
    curves = records[2][2].curves
    p, z = curves.points, curves.attrs["depth"]
    rho = np.linalg.norm((p - c)[:, :2], axis=1)
    expected = rho * np.sin(w) * cam.focal / z
    err = np.abs(curves.attrs["speed"] - expected) / expected.max()
    assert np.median(err) < 1e-6 and np.mean(err < 1e-3) > 0.98
    vel = curves.attrs["velocity"]
    # the turn is counter-clockwise seen from above: velocity is perpendicular to the
    # radius on screen
    radial = curves.attrs["screen"] - cam.project(c[None])[0]
    cosang = np.einsum("ij,ij->i", vel, radial) / (np.linalg.norm(vel, axis=1)
                                                    * np.linalg.norm(radial, axis=1) + 1e-12)
    assert np.median(np.abs(cosang)) < 1e-3


def test_an_orbit_moves_the_picture_not_the_model_and_topology_is_reused(tmp_path):
    records = []
    res = animate(_elephant(), tmp_path / "orbit", motion=Orbit(30), up=(0, 0, 1),
                  frames=3, size=SIZE, on_frame=_collect(records))
    mid = records[1][2].curves
    assert np.all(mid.attrs["world_velocity"] == 0) and np.median(mid.attrs["speed"]) > 0.1
    eyes = [cam.eye for cam in res.cameras]
    assert len(set(eyes)) == 3
    scenes = [s for _, s, _ in records]
    assert "edges" in res.reused
    assert edges(scenes[0]) is edges(scenes[2])  # built once, not per frame
    assert scenes[0].geometry_key() == scenes[2].geometry_key()  # the orbit moves no vertex


# -- outputs ---------------------------------------------------------------------------------

def test_the_same_animation_twice_gives_the_same_bytes(tmp_path):
    for name in ("a", "b"):
        animate(DATA / "elephant.off", tmp_path / name, motion=Twist(60), frames=3,
                up=(0, 0, 1), size=SIZE)
    a = sorted(p.name for p in (tmp_path / "a").iterdir())
    assert a == ["frame_0000.svg", "frame_0001.svg", "frame_0002.svg", "index.html"]
    for name in a:
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes()
    assert (tmp_path / "a" / a[0]).read_bytes() != (tmp_path / "a" / a[2]).read_bytes()


def test_demo_animates_at_least_24_frames_with_progress_lines(tmp_path, capsys):
    out = tmp_path / "demo"
    assert main(["animate", "--demo", "--size", "64x48", "-o", str(out)]) == 0
    err = capsys.readouterr().err
    n = len(list(out.glob("frame_*.svg")))
    assert n >= 24
    assert f"frame {n}/{n}" in err and "ETA" in err  # plain lines: stderr is not a terminal
    html = (out / "index.html").read_text()
    assert f"frame_{n - 1:04d}.svg" in html and "http" not in html  # no network


def test_progress_is_a_bar_on_a_terminal():
    class Tty(io.StringIO):
        def isatty(self):
            return True
    s = Tty()
    p = ProgressPrinter(s)
    for i in range(1, 5):
        p(i, 4, 0.01)
    text = s.getvalue()
    assert text.count("\r") == 4 and "4/4 frames" in text and "ETA" in text
    assert text.endswith("\n") and text.count("\n") == 1


def test_the_flipbook_plays_the_frames_in_a_headless_browser(tmp_path, browser):
    out = tmp_path / "book"
    animate(DATA / "elephant.off", out, motion=Turntable(90), frames=6, up=(0, 0, 1),
            size=(160, 120), fps=4)
    url = (out / "index.html").as_uri()
    base = [browser, "--headless", "--no-sandbox", "--disable-gpu",
            f"--user-data-dir={tmp_path / 'profile'}"]

    def run(*args):
        r = subprocess.run(base + list(args) + [url], capture_output=True, text=True,
                           timeout=60, cwd=tmp_path)
        assert r.returncode == 0, r.stderr[-2000:]
        return r.stdout

    dom = run("--virtual-time-budget=600", "--dump-dom")  # 2 ticks of 250 ms
    import re
    shown = re.search(r'<img id="view"[^>]*>', dom).group(0)
    frame = int(re.search(r'data-frame="(\d+)"', shown).group(1))
    loaded = int(re.search(r'data-loaded="(\d+)"', shown).group(1))
    assert frame > 0 and loaded > 0  # it played on, and the browser drew a later frame
    assert re.search(rf'id="label">frame {frame + 1} / 6<', dom)  # counted from 1 to N
    from PIL import Image
    shots = []
    for i, budget in enumerate((50, 600)):  # at 4 fps: frame 0, then frame 2
        png = tmp_path / f"shot{i}.png"
        run(f"--virtual-time-budget={budget}", f"--screenshot={png}", "--window-size=400,300")
        shots.append(np.asarray(Image.open(png).convert("L"), float))
    assert (shots[0] < 128).sum() > 50  # a drawing is shown
    assert np.abs(shots[0] - shots[1]).max() > 100  # and it changed


def test_a_gif_video_has_every_frame(tmp_path):
    pytest.importorskip("imageio")
    import imageio.v3 as iio
    res = animate(DATA / "elephant.off", tmp_path / "v", motion=Bend(40), frames=4,
                  up=(0, 0, 1), size=(64, 48), video=tmp_path / "v.gif")
    frames = iio.imread(res.video, index=None)
    assert frames.shape[:3] == (4, 48, 64)
    assert frames.min() < 100 and np.abs(frames[0].astype(int) - frames[3]).max() > 50
    assert [p.name for p in tmp_path.iterdir() if p.name.endswith(".tmp") or
            p.name.startswith(".")] == []


def test_an_mp4_video_and_a_clear_error_for_an_unknown_format(tmp_path):
    pytest.importorskip("imageio_ffmpeg")
    import imageio.v3 as iio
    res = animate(DATA / "elephant.off", tmp_path / "v", motion=Twist(40), frames=3,
                  up=(0, 0, 1), size=(64, 48), video=tmp_path / "v.mp4")
    assert iio.imread(res.video, index=None).shape[0] == 3
    with pytest.raises(UsageError, match=r"v\.avi: unknown video format '\.avi'"):
        animate(DATA / "elephant.off", tmp_path / "w", motion=Twist(40), frames=3,
                up=(0, 0, 1), size=(64, 48), video=tmp_path / "v.avi")


def test_static_model_without_motion_and_bad_frame_counts_are_usage_errors(tmp_path):
    with pytest.raises(UsageError, match="nothing moving"):
        animate(DATA / "elephant.off", tmp_path / "x")
    _box_frames(tmp_path / "shot", [1, 2])
    with pytest.raises(UsageError, match="the sequence has 2 frames"):
        animate(tmp_path / "shot", tmp_path / "x", frames=5)
    (tmp_path / "empty").mkdir()
    with pytest.raises(MeshError, match="empty: no mesh files in this folder"):
        animate(tmp_path / "empty", tmp_path / "y", motion=Twist(10))
    assert not (tmp_path / "x").exists() and not (tmp_path / "y").exists()


def test_video_without_the_extra_is_a_clear_error_before_any_frame(tmp_path, monkeypatch,
                                                                   capsys):
    monkeypatch.setitem(__import__("sys").modules, "imageio", None)  # import fails
    out = tmp_path / "o"
    code = main(["animate", str(DATA / "elephant.off"), "--twist", "30", "--frames", "2",
                 "--size", "64x48", "-o", str(out), "--video", str(tmp_path / "v.gif")])
    err = capsys.readouterr().err.strip()
    assert code != 0 and len(err.splitlines()) == 1
    assert "needs imageio" in err and "stylekit[video]" in err
    assert not list(out.glob("frame_*"))


def _animated_gltf(path, glb: bool):
    """A box (node 'box') under a parent turned 90 degrees about z; one morph target lifts
    its top by 1, and a 1 s animation drives the weight 0 -> 1 and the box's translation
    (0, 0, 0) -> (2, 0, 0)."""
    import base64
    import struct
    box = trimesh.creation.box()
    v = box.vertices.astype(np.float32)
    target = np.zeros_like(v)
    target[v[:, 2] > 0, 2] = 1.0
    arrays = [(v, 5126, "VEC3"), (box.faces.astype(np.uint16).ravel(), 5123, "SCALAR"),
              (target, 5126, "VEC3"), (np.array([0, 1], np.float32), 5126, "SCALAR"),
              (np.array([0, 1], np.float32), 5126, "SCALAR"),
              (np.array([[0, 0, 0], [2, 0, 0]], np.float32), 5126, "VEC3")]
    blob, views, accessors = b"", [], []
    for i, (a, ctype, kind) in enumerate(arrays):
        data = a.tobytes()
        views.append({"buffer": 0, "byteOffset": len(blob), "byteLength": len(data)})
        acc = {"bufferView": i, "componentType": ctype, "type": kind,
               "count": len(a) if kind == "VEC3" else a.size}
        if i == 0:
            acc.update(min=v.min(0).tolist(), max=v.max(0).tolist())
        accessors.append(acc)
        blob += data + b"\0" * (-len(data) % 4)
    q = [0, 0, float(np.sin(np.pi / 4)), float(np.cos(np.pi / 4))]
    doc = {"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}],
           "nodes": [{"name": "root", "rotation": q, "children": [1]},
                     {"name": "box", "mesh": 0, "weights": [0.0]}],
           "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1,
                                       "targets": [{"POSITION": 2}]}]}],
           "accessors": accessors, "bufferViews": views,
           "buffers": [{"byteLength": len(blob)}],
           "animations": [{"samplers": [{"input": 3, "output": 4}, {"input": 3, "output": 5}],
                           "channels": [
                               {"sampler": 0, "target": {"node": 1, "path": "weights"}},
                               {"sampler": 1, "target": {"node": 1, "path": "translation"}}]}]}
    if glb:
        js = json.dumps(doc).encode()
        js += b" " * (-len(js) % 4)
        body = struct.pack("<II", len(js), 0x4E4F534A) + js + struct.pack(
            "<II", len(blob), 0x004E4942) + blob
        path.write_bytes(struct.pack("<III", 0x46546C67, 2, 12 + len(body)) + body)
    else:
        doc["buffers"][0]["uri"] = "data:application/octet-stream;base64," + \
            base64.b64encode(blob).decode()
        path.write_text(json.dumps(doc))
    return v, target


@pytest.mark.parametrize("name", ["box.glb", "box.gltf"])
def test_gltf_morph_targets_and_node_animation_are_played(tmp_path, name):
    from stylekit.build import load
    from stylekit.animation.motion import rotation
    v, target = _animated_gltf(tmp_path / name, glb=name.endswith(".glb"))
    seq = load_sequence(tmp_path / name, weld=False, fps=4)
    assert seq.n_frames == 5 and [m.name for m in seq.meshes] == ["box"]
    turn = rotation((0, 0, 1), 90)
    for k, t in enumerate(np.linspace(0, 1, 5)):
        expected = (v + t * target + [2 * t, 0, 0]) @ turn.T
        assert np.allclose(seq.positions[k], expected, atol=1e-6)
    # the rest pose agrees with trimesh's reading of the same file
    rest = load(tmp_path / name, weld=False)[0].vertices
    assert np.allclose(np.sort(rest, axis=0), np.sort(seq.positions[0], axis=0), atol=1e-6)
    records = []
    res = animate(tmp_path / name, tmp_path / "out", fps=4, size=SIZE, up=(0, 0, 1),
                  on_frame=_collect(records))
    assert len(res.frames) == 5
    assert np.median(records[2][2].curves.attrs["speed"]) > 0.5


def test_a_bad_style_fails_before_the_output_folder_is_made(tmp_path, capsys):
    out = tmp_path / "o"
    code = main(["animate", "--demo", "--frames", "2", "-o", str(out), "--style", "nope"])
    assert code == 4 and "nope" in capsys.readouterr().err
    assert not out.exists()
