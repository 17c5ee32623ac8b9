"""The vectorised loaders give exactly what the line-by-line reader and the old row-wise
validation gave: same vertices, faces, objects, materials and masks, same errors."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from stylekit.errors import MeshError
from stylekit.geometry.sorting import group_rows, stable_argsort
from stylekit.io import meshes as mio

OBJS = {
    "triangle": "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
    "slashes, a quad, relative indices": "# c\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\n"
                                        "vn 0 0 1\nf 1/1/1 2/1/1 3//1 4\nf -4 -3 -1\n",
    "objects, groups, materials": "mtllib x.mtl\no a\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl red\n"
                                  "f 1 2 3\no\no b\nv 0 0 1\ng mask_eyes\nusemtl blue\nf 1 2 4\n"
                                  "g other\nusemtl red\nf 2 3 4\no\nf 1 3 4\n",
    "vertex colours": "v 0 0 0 255 0 0\nv 1 0 0 0 10 0\nv 0 1 0 128 0 0\nf 1 2 3\n",
    "CRLF": "v 0 0 0\r\nv 1 0 0\r\nv 0 1 0\r\nf 1 2 3\r\n\r\n",
    "unnamed and empty objects": "o\nv 0 0 0\nv 1 0 0\nv 0 1 0\no\nf 1 2 3\no\no\nf 3 2 1\n",
    "repeated names": "o a\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\no a\nf 1 3 2\n",
    "w coordinate": "v 0 0 0 1\nv 1 0 0 1\nv 0 1 0 1\nf 1 2 3\n",
    "pentagon and other lines": "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv -1 0.5 0\n"
                                "f 1 2 3 4 5\ns off\nl 1 2\n",
    "tabs": "v\t0 0 0\nv 1\t0 0\nv 0 1 0  \nf\t1 2\t3 \n",
}
#: files the fast reader hands to the line reader, which words the error (or reads them)
LINE_READER = {
    "mixed colours": "v 0 0 0 1 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
    "indented": "  v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
    "no vertex index": "v 0 0 0\nv 1 0 0\nv 0 1 0\nf /1 2 3\n",
    "index 0": "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n",
    "relative too far": "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -4 1 2\n",
    "two-vertex face": "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2\n",
    "comment after a face": "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3 # x\n",
    "not UTF-8": "o caf\u00e9\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
}


def same(a, b) -> bool:
    assert len(a) == len(b)
    for x, y in zip(a, b):
        assert (x.name, x.materials) == (y.name, y.materials)
        for f in ("vertices", "faces", "face_material", "face_mask", "vertex_mask"):
            p, q = getattr(x, f), getattr(y, f)
            assert (p is None) == (q is None), f
            if p is not None:
                p, q = np.asarray(p), np.asarray(q)
                assert p.dtype == q.dtype and p.shape == q.shape and np.array_equal(p, q), f
    return True


@pytest.mark.parametrize("name", OBJS)
def test_vectorised_obj_reads_what_the_line_reader_reads(name):
    data = OBJS[name].encode()
    fast = mio._read_obj_vectorised(Path("x.obj"), data)
    assert fast is not None, "the common case must take the vectorised path"
    assert same(fast, mio._read_obj_lines(Path("x.obj"), data))


@pytest.mark.parametrize("name", LINE_READER)
def test_unusual_obj_goes_to_the_line_reader_with_its_errors(name, tmp_path):
    data = LINE_READER[name].encode()
    assert mio._read_obj_vectorised(Path("x.obj"), data) is None
    p = tmp_path / "x.obj"
    p.write_bytes(data)
    try:
        expected = mio._read_obj_lines(p, data)
    except (MeshError, ValueError) as exc:
        with pytest.raises(MeshError) as err:  # the line reader's own words, one line
            mio.load_mesh(p)
        assert str(exc).splitlines()[0][:60] in str(err.value)
    else:
        assert same(mio._read_obj(p, data), expected)


def test_shared_obj_models_read_the_same(shared):
    for p in sorted((shared / "models").glob("*.obj")):
        data = p.read_bytes()
        assert same(mio._read_obj_vectorised(p, data), mio._read_obj_lines(p, data))


@pytest.mark.parametrize("hash_bits", [None, 1, 3])
def test_group_rows_is_exact_even_when_hashes_collide(hash_bits):
    rng = np.random.default_rng(1)
    for rows in (rng.integers(0, 6, (3000, 3)).astype(np.int64),
                 np.repeat(rng.normal(size=(500, 3)), 3, axis=0)[rng.permutation(1500)]):
        label, first = group_rows(rows, hash_bits)
        _, fi, inv = np.unique(rows, axis=0, return_index=True, return_inverse=True)
        order = np.argsort(fi)
        remap = np.empty(len(fi), np.int64)
        remap[order] = np.arange(len(fi))
        assert np.array_equal(first, fi[order])
        assert np.array_equal(label, remap[inv.ravel()])


def test_stable_argsort_is_numpys_stable_argsort():
    rng = np.random.default_rng(2)
    for hi in (3, 1000, 1 << 40, 1 << 62):  # the last does not fit beside the index
        k = rng.integers(0, hi, 20000)
        assert np.array_equal(stable_argsort(k), np.argsort(k, kind="stable"))


def test_duplicate_and_degenerate_faces_removed_as_before(tmp_path):
    """Duplicates found through the edge table: repeated faces in any vertex order, on
    edges shared by more than two faces, and a degenerate face's copy."""
    v = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nv 1 1 1\n"
    f = ("f 1 2 3\nf 2 3 1\nf 3 2 1\nf 1 2 4\nf 1 4 2\nf 2 3 4\nf 1 1 2\nf 2 1 1\n"
         "f 1 2 5\nf 5 1 2\n")
    p = tmp_path / "d.obj"
    p.write_text(v + f)
    out = mio.load_mesh(p)
    faces = out.meshes[0].faces
    key = {tuple(sorted(x)) for x in faces.tolist()}
    assert len(key) == len(faces)  # no duplicate left
    assert any("removed 2 degenerate" in w for w in out.warnings)
    assert any("duplicate faces" in w for w in out.warnings)


def test_a_loaded_meshs_edge_table_is_reused_only_for_its_own_faces(tmp_path):
    import dataclasses

    import trimesh

    from stylekit.geometry.topology import edge_table, edges
    from stylekit.model.scene import Mesh, Scene
    p = tmp_path / "s.ply"
    p.write_bytes(trimesh.creation.icosphere(subdivisions=2).export(file_type="ply"))
    mesh = mio.load_mesh(p).meshes[0]
    got = edges(Scene([mesh], None))
    fresh = edge_table(mesh.faces.copy())
    for f in dataclasses.fields(fresh):
        assert np.array_equal(getattr(got, f.name), getattr(fresh, f.name))
    with pytest.raises(ValueError):  # the table stays true to its faces: they are frozen
        mesh.faces[0, 0] = 1
    other = Mesh("o", mesh.vertices, mesh.faces[:, [0, 2, 1]])
    assert edges(Scene([other], None)).same_direction.sum() == 0
    assert not np.array_equal(edges(Scene([other], None)).face_edges, got.face_edges)


def test_heap_setting_is_harmless():
    from stylekit.heap import return_freed_arrays
    assert return_freed_arrays() in (True, False)
    assert np.ones(1 << 20).sum() == 1 << 20
