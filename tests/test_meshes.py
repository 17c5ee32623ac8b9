"""Mesh loading: every reader against trimesh, and every kind of bad input."""
from __future__ import annotations

import numpy as np
import pytest
import trimesh
from helpers import DATA, run_cli

from stylekit.cli import main
from stylekit.errors import ExitCode, MeshError
from stylekit.io.meshes import load_mesh


def _canon(vertices, faces):
    """Faces as sets of rounded corner positions: compares meshes up to vertex order."""
    tri = np.round(np.asarray(vertices)[np.asarray(faces)], 5)
    return sorted(tuple(sorted(map(tuple, t))) for t in tri.tolist())


@pytest.mark.parametrize("ext,kw", [
    ("obj", {}), ("off", {}), ("stl", {}), ("stl", {"file_type": "stl_ascii"}),
    ("ply", {"encoding": "binary"}), ("ply", {"encoding": "ascii"}), ("glb", {}),
])
def test_reader_matches_trimesh(tmp_path, ext, kw):
    mesh = trimesh.creation.icosphere(subdivisions=2)
    mesh.apply_translation((0.25, -1.0, 2.0))
    path = tmp_path / f"m.{ext}"
    data = mesh.export(file_type=kw.pop("file_type", ext), **kw)
    path.write_bytes(data if isinstance(data, bytes) else data.encode())
    loaded = load_mesh(path)
    assert len(loaded.meshes) == 1 and not loaded.warnings
    m = loaded.meshes[0]
    assert len(m.vertices) == len(mesh.vertices) and len(m.faces) == len(mesh.faces)
    assert _canon(m.vertices, m.faces) == _canon(mesh.vertices, mesh.faces)


@pytest.mark.parametrize("name,verts,faces", [
    ("cow.obj", 2903, 5804), ("elephant.off", 2775, 5558), ("fandisk.off", 6475, 12946)])
def test_shared_models_load_as_the_manifest_says(name, verts, faces):
    m = load_mesh(DATA / name).meshes[0]
    assert (len(m.vertices), len(m.faces)) == (verts, faces)
    ref = trimesh.load(DATA / name, force="mesh", process=True)
    assert _canon(m.vertices, m.faces) == _canon(ref.vertices, ref.faces)


def test_polygons_are_triangulated_and_obj_objects_kept_apart(tmp_path):
    p = tmp_path / "two.obj"
    p.write_text("o quad\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nusemtl red\nf 1 2 3 4\n"
                 "o tri\nv 0 0 1\nv 1 0 1\nv 0 1 1\nf -3/1/1 -2/2/2 -1/3/3\n")
    meshes = load_mesh(p).meshes
    assert [m.name for m in meshes] == ["quad", "tri"]
    assert len(meshes[0].faces) == 2 and len(meshes[1].faces) == 1
    assert meshes[0].materials[meshes[0].face_material[0]] == "red"
    assert np.allclose(meshes[1].vertices[:, 2], 1.0)


def test_glb_scene_graph_is_flattened_with_transforms(tmp_path):
    a = trimesh.creation.box()
    b = trimesh.creation.box()
    scene = trimesh.Scene()
    move = trimesh.transformations.translation_matrix
    scene.add_geometry(a, node_name="left", transform=move((-2, 0, 0)))
    scene.add_geometry(b, node_name="right", transform=move((2, 0, 0)))
    p = tmp_path / "s.glb"
    p.write_bytes(scene.export(file_type="glb"))
    meshes = load_mesh(p).meshes
    assert sorted(m.name for m in meshes) == ["left", "right"]
    centres = sorted(float(m.vertices[:, 0].mean()) for m in meshes)
    assert np.allclose(centres, [-2, 2])


def test_weld_merges_only_identical_vertices(tmp_path):
    p = tmp_path / "w.off"
    # vertex 3 repeats vertex 1 exactly; vertex 4 is 1e-9 away and must stay separate
    p.write_text("OFF\n5 2 0\n0 0 0\n1 0 0\n0 1 0\n1 0 0\n1 1e-9 0\n3 0 1 2\n3 3 4 2\n")
    welded = load_mesh(p).meshes[0]
    kept = load_mesh(p, weld=False).meshes[0]
    assert len(welded.vertices) == 4 and len(kept.vertices) == 5


# -- bad input: one line naming the file and the problem, a documented exit code ---------

def _render(tmp_path, content, name, *extra):
    p = tmp_path / name
    if isinstance(content, bytes):
        p.write_bytes(content)
    elif content is not None:
        p.write_text(content)
    out = tmp_path / "out.svg"
    return p, out, ["render", str(p), "-o", str(out), *extra]


BAD = [
    ("missing", None, "gone.obj", "no such file"),
    ("unknown format", "hello", "mesh.xyz", "unknown mesh format '.xyz'"),
    ("empty file", "", "empty.off", "is empty"),
    ("no faces", "OFF\n3 0 0\n0 0 0\n1 0 0\n0 1 0\n", "points.off", "has no faces"),
    ("no vertices", "OFF\n0 0 0\n", "none.off", "empty mesh: no vertices"),
    ("nan", "OFF\n3 1 0\n0 0 0\nnan 0 0\n0 1 0\n3 0 1 2\n", "nan.off",
     "vertex 1 has a non-finite coordinate"),
    ("inf", "v 0 0 0\nv inf 0 0\nv 0 1 0\nf 1 2 3\n", "inf.obj", "non-finite coordinate"),
    ("bad index", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n", "idx.off",
     "face 0 refers to vertex [0, 1, 7] but there are only 3 vertices"),
    ("all degenerate", "OFF\n3 1 0\n0 0 0\n1 0 0\n2 0 0\n3 0 1 2\n", "flat.off",
     "all 1 faces are degenerate"),
    ("garbage ply", b"ply\nformat ascii 1.0\nelement vertex 2\nend_header\nx y\n", "g.ply",
     "not a valid PLY file"),
    ("truncated binary ply", b"ply\nformat binary_little_endian 1.0\nelement vertex 9\n"
     b"property float x\nproperty float y\nproperty float z\nend_header\n\x00\x01", "t.ply",
     "not a valid PLY file"),
    ("not off", "OBJ\n1 2 3\n", "x.off", "not a valid OFF file"),
    ("short header", "OFF\n4 2 0\n0 0 0\n", "short.off", "not a valid OFF file"),
    ("bad stl", b"solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nendloop\n", "b.stl",
     "not a valid STL file"),
]


@pytest.mark.parametrize("label,content,name,message", BAD, ids=[b[0] for b in BAD])
def test_bad_input_is_one_line_and_exit_code(tmp_path, capsys, label, content, name, message):
    path, out, argv = _render(tmp_path, content, name)
    code = main(argv)
    err = capsys.readouterr().err.strip().splitlines()
    assert code == ExitCode.INPUT_ERROR == 3
    assert len(err) == 1 and err[0].startswith(f"stylekit: error: {path}: ")
    assert message in err[0]
    assert not out.exists() and not list(tmp_path.glob(".out.svg*"))


def test_bad_input_has_no_traceback_unless_debug(tmp_path):
    path, out, argv = _render(tmp_path, "OFF\n3 0 0\n0 0 0\n1 0 0\n0 1 0\n", "p.off")
    r = run_cli(*argv)
    assert r.returncode == 3 and "Traceback" not in r.stderr and r.stderr.count("\n") == 1
    r = run_cli(*argv, "--debug")
    assert r.returncode != 0 and "Traceback" in r.stderr and "MeshError" in r.stderr


def test_degenerate_faces_are_removed_with_a_warning(tmp_path, capsys):
    content = ("OFF\n5 3 0\n0 0 0\n1 0 0\n0 1 0\n2 0 0\n0 0 1\n"
               "3 0 1 2\n3 0 1 3\n3 0 2 4\n")
    path, out, argv = _render(tmp_path, content, "deg.off")
    assert main(argv) == 0
    err = capsys.readouterr().err
    assert "removed 1 degenerate faces" in err and out.exists()
    assert len(load_mesh(path).meshes[0].faces) == 2


def test_inconsistent_winding_is_repaired_or_refused(tmp_path, capsys):
    box = trimesh.creation.box()
    faces = np.asarray(box.faces).copy()
    faces[[0, 5]] = faces[[0, 5]][:, ::-1]  # flip two faces
    content = "OFF\n8 12 0\n" + "".join(f"{x} {y} {z}\n" for x, y, z in box.vertices) + \
        "".join(f"3 {a} {b} {c}\n" for a, b, c in faces)
    path, out, argv = _render(tmp_path, content, "flipped.off")
    assert main(argv) == 0
    assert "inconsistent winding" in capsys.readouterr().err
    fixed = load_mesh(path).meshes[0]
    from stylekit.geometry.topology import edge_table
    assert not edge_table(fixed.faces).same_direction.any()
    assert main(argv + ["--no-repair"]) == ExitCode.INPUT_ERROR
    assert "inconsistent winding" in capsys.readouterr().err
    with pytest.raises(MeshError):
        load_mesh(path, repair=False)


def _signed_volume(vertices, faces):
    a, b, c = (vertices[faces[:, i]] for i in range(3))
    return float(np.einsum("ij,ij->", a, np.cross(b, c))) / 6


def _write(path, vertices, faces):
    """An OFF or OBJ file (by the suffix) with the given vertices and 0-based faces."""
    if path.suffix == ".off":
        text = f"OFF\n{len(vertices)} {len(faces)} 0\n"
        text += "".join(f"{x!r} {y!r} {z!r}\n" for x, y, z in vertices.tolist())
        text += "".join(f"3 {a} {b} {c}\n" for a, b, c in faces.tolist())
    else:
        text = "".join(f"v {x!r} {y!r} {z!r}\n" for x, y, z in vertices.tolist())
        text += "".join(f"f {a + 1} {b + 1} {c + 1}\n" for a, b, c in faces.tolist())
    path.write_text(text)


@pytest.mark.parametrize("ext", ["off", "obj"])
def test_mixed_winding_is_made_consistent_and_outward(tmp_path, capsys, ext):
    from stylekit.geometry.topology import edge_table
    sphere = trimesh.creation.icosphere(subdivisions=2)
    v, f = np.asarray(sphere.vertices), np.asarray(sphere.faces)
    flip = np.random.default_rng(7).random(len(f)) < 0.3
    path, out, argv = _render(tmp_path, None, f"mixed.{ext}")
    _write(path, v, np.where(flip[:, None], f[:, ::-1], f))
    assert main(argv) == 0 and out.exists()
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"{path}: warning: inconsistent winding on " in err[0]
    assert f"re-oriented consistently ({int(flip.sum())} of {len(f)} faces flipped)" in err[0]
    assert "fix_winding" not in err[0] and "stay inconsistent" not in err[0]
    m = load_mesh(path).meshes[0]
    assert _canon(m.vertices, m.faces) == _canon(v, f)  # the same triangles, only re-wound
    assert not edge_table(m.faces).same_direction.any()
    assert _signed_volume(m.vertices, m.faces) > 0  # outward
    assert main(argv + ["--no-repair"]) == ExitCode.INPUT_ERROR
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"stylekit: error: {path}: inconsistent winding")


def test_open_mesh_keeps_the_orientation_most_faces_had(tmp_path):
    from stylekit.geometry.topology import edge_table
    sphere = trimesh.creation.icosphere(subdivisions=2)
    v, f = np.asarray(sphere.vertices), np.asarray(sphere.faces)
    cap = f[v[f].mean(axis=1)[:, 2] > 0.3]  # an open cap whose file normals point up (+z)
    flip = np.random.default_rng(3).random(len(cap)) < 0.3
    path = tmp_path / "cap.off"
    _write(path, v, np.where(flip[:, None], cap[:, ::-1], cap))
    loaded = load_mesh(path)
    m = loaded.meshes[0]
    assert len(loaded.warnings) == 1 and "re-oriented consistently" in loaded.warnings[0]
    assert not edge_table(m.faces).same_direction.any()
    a, b, c = (m.vertices[m.faces[:, i]] for i in range(3))
    assert np.all(np.cross(b - a, c - a)[:, 2] > 0)


def _moebius(segments=40, width=0.4):
    """A Moebius strip: 2 x ``segments`` vertices, ``2 * segments`` triangles."""
    u = 2 * np.pi * np.arange(segments) / segments
    w = np.array([-width, width])
    r = 1 + w[None, :] * np.cos(u / 2)[:, None]
    v = np.stack([r * np.cos(u)[:, None], r * np.sin(u)[:, None],
                  w[None, :] * np.sin(u / 2)[:, None]], axis=-1).reshape(-1, 3)
    i = np.arange(segments)
    p0, p1 = 2 * i, 2 * i + 1
    q0, q1 = 2 * ((i + 1) % segments), 2 * ((i + 1) % segments) + 1
    q0[-1], q1[-1] = 1, 0  # the half twist: the strip comes back with its sides swapped
    return v, np.concatenate([np.stack([p0, q0, q1], 1), np.stack([p0, q1, p1], 1)])


@pytest.mark.parametrize("flip_share", [0.0, 0.3])
def test_moebius_strip_renders_with_a_warning(tmp_path, capsys, flip_share):
    from stylekit.geometry.topology import edge_table
    v, f = _moebius()
    flip = np.random.default_rng(5).random(len(f)) < flip_share
    path, out, argv = _render(tmp_path, None, "moebius.off")
    _write(path, v, np.where(flip[:, None], f[:, ::-1], f))
    assert main(argv) == 0 and out.exists()
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"stylekit: {path}: warning: inconsistent")
    assert "Traceback" not in err[0] and "fix_winding" not in err[0]
    m = load_mesh(path).meshes[0]
    left = int(edge_table(m.faces).same_direction.sum())
    assert left >= 1  # no winding of a Moebius strip is consistent everywhere
    assert f"; {left} edges stay inconsistent (non-orientable surface?)" in err[0]
    if flip_share == 0:  # the file's winding is already the best: nothing is flipped
        assert left == 1 and np.array_equal(m.faces, f)


def test_winding_repair_does_not_import_trimesh(tmp_path):
    import subprocess
    import sys
    v, f = np.asarray(trimesh.creation.box().vertices), np.asarray(trimesh.creation.box().faces)
    path = tmp_path / "flipped.obj"
    _write(path, v, np.r_[f[:1, ::-1], f[1:]])
    code = ("import sys; from stylekit.io.meshes import load_mesh; "
            f"w = load_mesh({str(path)!r}).warnings; "
            "assert len(w) == 1 and 'trimesh' not in sys.modules, (w, 'trimesh' in sys.modules)")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr


def test_unwritable_output_is_an_error_and_leaves_nothing(tmp_path, capsys):
    argv = ["render", str(DATA / "elephant.off"), "-o", str(tmp_path / "no" / "x.svg")]
    assert main(argv) == ExitCode.OUTPUT_ERROR
    assert "does not exist" in capsys.readouterr().err
    assert not (tmp_path / "no").exists()


def test_existing_output_survives_a_failed_render(tmp_path):
    out = tmp_path / "keep.svg"
    out.write_text("old")
    assert main(["render", str(tmp_path / "missing.off"), "-o", str(out)]) == 3
    assert out.read_text() == "old"


def test_binary_ply_with_quads_and_extra_properties(tmp_path):
    import struct
    header = (b"ply\nformat binary_little_endian 1.0\ncomment quads\nelement vertex 4\n"
              b"property float x\nproperty float y\nproperty float z\nproperty uchar red\n"
              b"element face 1\nproperty list uchar int vertex_indices\nproperty float q\n"
              b"end_header\n")
    verts = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0)]
    body = b"".join(struct.pack("<fffB", *v, 200) for v in verts)
    body += struct.pack("<B4if", 4, 0, 1, 2, 3, 0.5)
    p = tmp_path / "quad.ply"
    p.write_bytes(header + body)
    m = load_mesh(p).meshes[0]
    assert m.faces.tolist() == [[0, 1, 2], [0, 2, 3]]
    assert np.allclose(m.vertices, verts)
