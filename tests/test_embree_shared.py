"""Embree reads the mesh in place: the same hits as embreex's copying path, no copy."""
import threading
import time
from pathlib import Path

import numpy as np
import pytest
import trimesh

from stylekit.geometry import embreeshared
from stylekit.geometry.raycast import RayCaster

embreex = pytest.importorskip("embreex")
from embreex import mesh_construction, rtcore_scene  # noqa: E402

DATA = Path(__file__).parent / "data"


def _cow():
    mesh = trimesh.load(DATA / "cow.obj", process=False)
    return np.asarray(mesh.vertices), np.asarray(mesh.faces)


def _rays(n, seed=3):
    rng = np.random.default_rng(seed)
    origins = rng.uniform(-1.2, 1.2, (n, 3))
    aims = rng.normal(scale=0.3, size=(n, 3))  # towards the model's middle, mostly
    return origins.astype(np.float32), (aims - origins).astype(np.float32)


def test_shared_buffers_are_used_with_the_installed_embreex():
    # If embreex's layout changes the caster silently copies again (correct, but 0.6 s per
    # million faces slower): this test is what notices.
    vertices, faces = _cow()
    assert RayCaster(vertices, faces).shared


def test_shared_scene_hits_exactly_what_the_copied_scene_hits():
    vertices, faces = _cow()
    frame = ((vertices - vertices.mean(axis=0)) / np.abs(vertices).max()).astype(np.float32)
    copied = rtcore_scene.EmbreeScene()
    mesh_construction.TriangleMesh(copied, frame, faces.astype(np.int32))
    shared = rtcore_scene.EmbreeScene()
    assert embreeshared.attach(shared, frame, faces) is not None
    origins, directions = _rays(20_000)
    a = copied.run(origins, directions, output=1)
    b = shared.run(origins, directions, output=1)
    assert 0.2 < np.mean(a["primID"] >= 0) < 0.9  # the rays do meet the cow
    for key in ("primID", "tfar", "u", "v", "Ng"):
        assert np.array_equal(a[key], b[key]), key


def test_a_committed_or_foreign_scene_is_left_alone():
    vertices, faces = _cow()
    scene = rtcore_scene.EmbreeScene()
    scene.is_committed = 1
    assert embreeshared.attach(scene, vertices, faces) is None
    assert embreeshared.attach(object(), vertices, faces) is None


def test_the_bvh_builds_while_other_threads_run():
    # The copying path held the GIL for the copy and the build: a thread counting beside
    # it stood still.  Now the build runs with the GIL released.
    sphere = trimesh.creation.icosphere(subdivisions=6)  # 81,920 faces
    vertices, faces = np.asarray(sphere.vertices), np.asarray(sphere.faces)
    ticks, stop = [0], threading.Event()

    def count():
        while not stop.is_set():
            ticks[0] += 1
    beside = threading.Thread(target=count)
    beside.start()
    try:
        time.sleep(0.05)
        before = ticks[0]
        caster = RayCaster(vertices, faces)
        during = ticks[0] - before
    finally:
        stop.set()
        beside.join()
    assert caster.shared and during > 0
    face, t = caster.first_hit(np.array([0.0, 0.0, 5.0]), np.zeros((1, 3)))
    assert face[0] >= 0 and t[0] == pytest.approx(0.8, abs=0.01)


def test_an_unknown_embreex_layout_falls_back_to_the_copy(monkeypatch):
    # a later embreex whose scene type the layout check does not recognise: the caster
    # copies the mesh as embreex does, and casts the same rays to the same faces
    vertices, faces = _cow()
    origins, directions = _rays(5_000, seed=5)
    shared = RayCaster(vertices, faces)
    monkeypatch.setattr(embreeshared, "_scene_handle", lambda scene: None)
    copied = RayCaster(vertices, faces)
    assert shared.shared and not copied.shared
    o = origins.astype(np.float64) * shared.scale + shared.origin
    targets = o + directions.astype(np.float64) * shared.scale
    for a, b in zip(shared.first_hit_from(o, targets), copied.first_hit_from(o, targets)):
        assert np.array_equal(a, b)
