"""Speed regression check: a 2x slowdown of loading, the edge table or a small render fails.

Not a benchmark (figures come from ``benchmarks/``): each workload's time is divided by
that of a fixed numpy kernel (a sort and a gather of 2M int64, the kind of work the
pipeline is made of) timed in the same run, interleaved with it, the best of several
rounds each, in CPU seconds of the calling thread, so the ratio does not depend on how
fast or how loaded the machine is.
``tests/data/speed_ratios.json`` holds the ratios recorded on the reference machine; a
ratio more than :data:`MARGIN` times its recorded value fails.  Rays use one thread here
(``STYLEKIT_THREADS=1``), so a busy second core slows the workload and the kernel alike.

Re-record after a deliberate change of cost (and say so in the commit):
``STYLEKIT_RECORD_SPEED=1 python -m pytest -n 0 tests/test_speed_regression.py``.
"""
from __future__ import annotations

import json
import os
import time
from pathlib import Path

import numpy as np
import pytest

DATA = Path(__file__).parent / "data"
RATIOS = DATA / "speed_ratios.json"
#: A ratio this many times its recorded value fails: below 2, so a 2x slowdown fails
#: (the second test checks that doubling the work reads as more than this), above the
#: spread of the best-of-rounds ratio on a machine shared with other jobs.
MARGIN = 1.5
ROUNDS = 4

pytestmark = [pytest.mark.speed, pytest.mark.xdist_group("speed")]


_RNG = np.random.default_rng(0)
_KEYS = _RNG.integers(0, 1 << 40, 2_000_000)
_PERM = _RNG.permutation(len(_KEYS))


def kernel():
    """The in-run yardstick: sort 2M random int64 and gather them in a random order."""
    np.sort(_KEYS)
    return _KEYS[_PERM].sum()


def best_ratio(work) -> float:
    """min(work time) / min(kernel time), the two interleaved over ROUNDS rounds.  CPU
    time of this thread (everything runs in it with one thread allowed): with other jobs
    on the machine, wall time also counts the waits for a core, which hit a long workload
    and the short kernel unevenly, and the process's CPU time counts native pools' idle
    spinning (Embree's build threads) in whatever is timed next."""
    work()  # warm: imports, first-touch pages
    kernel()
    w, k = [], []
    for _ in range(ROUNDS):
        t0 = time.thread_time()
        work()
        w.append(time.thread_time() - t0)
        t0 = time.thread_time()
        kernel()
        k.append(time.thread_time() - t0)
    return min(w) / min(k)


@pytest.fixture(scope="module")
def sphere_ply(tmp_path_factory):
    """A 327,680-face icosphere as binary PLY."""
    import trimesh
    path = tmp_path_factory.mktemp("speed") / "sphere.ply"
    m = trimesh.creation.icosphere(subdivisions=7)
    path.write_bytes(m.export(file_type="ply", encoding="binary"))
    return path


def small_scene():
    """Two overlapping icospheres (40,960 faces): every line stage, intersections too."""
    import trimesh
    from stylekit.model.camera import Camera
    from stylekit.model.scene import Light, Mesh, Scene
    meshes = []
    for i in range(2):
        m = trimesh.creation.icosphere(subdivisions=5)
        meshes.append(Mesh(f"s{i}", np.asarray(m.vertices) + (0.8 * i, 0, 0),
                           np.asarray(m.faces)))
    return Scene(meshes, Camera((1.5, -4.0, 2.0), (0.4, 0, 0), (0, 0, 1), 35.0, 512, 512),
                 [Light((0.4, -0.6, 1.0))])


def workloads(sphere_ply):
    from stylekit.dsl.check import check_style
    from stylekit.dsl.load import load_style
    from stylekit.geometry.topology import edge_table
    from stylekit.io.meshes import load_mesh
    from stylekit.manager import load_manager
    from stylekit.model.style import default_style
    from stylekit.pipeline import render_frame

    mgr = load_manager()
    faces = load_mesh(sphere_ply).meshes[0].faces.copy()
    default = check_style(default_style(), mgr.registry)
    ribbons = load_style(str(Path(__file__).parents[1] / "benchmarks" /
                             "ribbons-voting-mrf.style"), mgr.registry)
    scene = small_scene()

    def fresh(style):  # a new Scene each time: caches (edge table, BVH) are rebuilt
        return lambda: render_frame(type(scene)(scene.meshes, scene.camera, scene.lights),
                                    style, mgr)
    return {"load_binary_ply_327k": lambda: load_mesh(sphere_ply),
            "edge_table_327k": lambda: edge_table(faces),
            "render_default_41k": fresh(default),
            "render_ribbons_voting_mrf_41k": fresh(ribbons)}


def test_no_workload_is_twice_as_slow_as_recorded(sphere_ply, monkeypatch):
    monkeypatch.setenv("STYLEKIT_THREADS", "1")
    measured = {name: best_ratio(work) for name, work in workloads(sphere_ply).items()}
    if os.environ.get("STYLEKIT_RECORD_SPEED"):
        RATIOS.write_text(json.dumps({k: round(v, 3) for k, v in measured.items()},
                                     indent=2, sort_keys=True) + "\n")
        pytest.skip(f"recorded {RATIOS.name}: {measured}")
    recorded = json.loads(RATIOS.read_text())
    assert set(recorded) == set(measured), "re-record: the workloads changed"
    slow = {k: f"{measured[k]:.2f} vs recorded {recorded[k]:.2f} kernel times"
            for k in measured if measured[k] > MARGIN * recorded[k]}
    assert not slow, f"slower than {MARGIN}x the recorded cost: {slow}"


def test_the_check_catches_a_doubled_cost(sphere_ply):
    """The ratio really moves with the workload's cost: doing a workload twice reads as
    more than MARGIN times the ratio, so a 2x slowdown fails the first test."""
    from stylekit.geometry.topology import edge_table
    from stylekit.io.meshes import load_mesh
    faces = load_mesh(sphere_ply).meshes[0].faces.copy()
    once = best_ratio(lambda: edge_table(faces))
    twice = best_ratio(lambda: (edge_table(faces), edge_table(faces)))
    assert twice / once > MARGIN, (once, twice)
