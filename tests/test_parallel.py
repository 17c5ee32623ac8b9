"""Threads and processes: contour generators and ray batches run side by side without
changing a byte of the output; suggestive contours render in any thread of any host
(curvature in process by default, pymeshlab's fit only in worker processes, whose
death is a one-line error and leaves this process working)."""
from __future__ import annotations

import os
import threading
import time

import pytest
from helpers import DATA

from stylekit.cli import build_parser, load_scene
from stylekit.dsl.load import load_style_text
from stylekit.pipeline import render_frame

ALL = ('style "all" pipeline { contours: silhouette, crease, border, material, '
       'intersection, smooth_silhouette, isophote(value = 0.5), shadow_boundary, '
       'cast_shadow, suggestive  visibility: voting } layer a { stroke width 1px }')


def _render(manager, monkeypatch, threads):
    monkeypatch.setenv("STYLEKIT_THREADS", str(threads))
    args = build_parser().parse_args(["render", str(DATA / "cow.obj"), "--light", "1,1,1"])
    scene, _ = load_scene(args)
    return render_frame(scene, load_style_text(ALL, manager.registry, "all.style"), manager)


def test_threads_change_nothing(manager, monkeypatch):
    import stylekit.geometry.raycast as rc
    monkeypatch.setattr(rc, "PARALLEL_MIN_RAYS", 1000)  # split even this small scene's rays
    one = _render(manager, monkeypatch, 1)
    two = _render(manager, monkeypatch, 2)
    assert one.text == two.text and one.warnings == two.warnings
    assert one.text.count("<path") > 50


def _guard_meshset(monkeypatch):
    """Record every pymeshlab.MeshSet made in this process (there must be none: the
    workers are other processes, which this patch does not reach)."""
    import pymeshlab
    real = pymeshlab.MeshSet
    seen = []

    def guarded(*a, **k):
        seen.append(threading.current_thread().name)
        return real(*a, **k)
    monkeypatch.setattr(pymeshlab, "MeshSet", guarded)
    return seen


def _suggestive_style(manager, estimator):
    return load_style_text(f'style "s" pipeline {{ contours: silhouette, '
                           f'suggestive(curvature = {estimator}) visibility: ray }} '
                           f'layer a {{ stroke width 1px }}', manager.registry, "s.style")


def _torus_scene():
    import trimesh
    from helpers import make_scene
    return make_scene([("t", trimesh.creation.torus(1, 0.35, 96, 48))], (0, -3, 1.2),
                      (0, 0, 0))


@pytest.mark.parametrize("estimator", ["rusinkiewicz", "pymeshlab"])
def test_suggestive_renders_inside_a_thread_beside_others(manager, monkeypatch, estimator):
    """What a Dask worker, a Jupyter kernel or a web server does: render from a thread
    of its own while other threads of the host are alive.  The drawing is the same as
    from the main thread, byte for byte, and pymeshlab never runs in this process."""
    seen = _guard_meshset(monkeypatch)
    style = _suggestive_style(manager, estimator)
    here = render_frame(_torus_scene(), style, manager)
    stop = threading.Event()
    busy = [threading.Thread(target=stop.wait, name=f"host-{i}") for i in range(3)]
    for t in busy:
        t.start()
    out = {}

    def job():
        try:
            out["res"] = render_frame(_torus_scene(), style, manager)
        except BaseException as e:  # noqa: BLE001 - reported below
            out["res"] = e
    try:
        worker = threading.Thread(target=job, name="host-render")
        worker.start()
        worker.join(120)
    finally:
        stop.set()
        for t in busy:
            t.join()
    res = out["res"]
    assert not isinstance(res, BaseException), res
    assert res.text == here.text and 'data-kind="suggestive"' in res.text
    assert seen == []


@pytest.mark.parametrize("estimator", ["rusinkiewicz", "pymeshlab"])
def test_suggestive_is_deterministic(manager, monkeypatch, estimator):
    """The same SVG twice, on fresh scenes, with 1 and 2 threads."""
    style = _suggestive_style(manager, estimator)
    texts = []
    for threads in (2, 1, 2):
        monkeypatch.setenv("STYLEKIT_THREADS", str(threads))
        texts.append(render_frame(_torus_scene(), style, manager).text)
    assert texts[0] == texts[1] == texts[2]


def test_pymeshlab_runs_in_a_worker_process():
    """The worker processes are started by a fork server (or spawned), never forked from
    this multi-threaded process, and are reused from call to call."""
    from stylekit.parallel import in_processes, process_pool, start_method
    assert start_method() in ("forkserver", "spawn")
    pool = process_pool()
    assert pool._mp_context.get_start_method() == start_method()
    pids = set(in_processes([(os.getpid, ()), (os.getpid, ())]))
    assert os.getpid() not in pids
    assert in_processes([(divmod, (7, 2)), (max, ((1, 5, 3),))]) == [(3, 1), 5]
    assert process_pool() is pool  # reused
    with pytest.raises(ZeroDivisionError):  # the worker's own error, re-raised here
        in_processes([(divmod, (1, 0))])
    assert process_pool() is pool  # an error is not a death


def test_a_dead_worker_is_an_error_and_the_pool_is_made_anew():
    from stylekit.parallel import in_processes, process_pool
    before = process_pool()
    with pytest.raises(ChildProcessError, match="worker process died"):
        in_processes([(os.abort, ())])
    assert process_pool() is not before
    assert in_processes([(pow, (2, 5))]) == [32]


def test_another_callers_crash_does_not_fail_this_call():
    """Threads share the pool: a worker's death fails every call in it, so the calls
    are tried once more in a pool of their own; only the crashing call fails."""
    from stylekit.parallel import in_processes
    out = {}

    def slow():
        try:
            out["slow"] = in_processes([(time.sleep, (2.0,)), (pow, (3, 2))])
        except BaseException as e:  # noqa: BLE001 - reported below
            out["slow"] = e
    t = threading.Thread(target=slow)
    t.start()
    time.sleep(0.3)  # the slow call is in the pool now (queued or running)
    with pytest.raises(ChildProcessError):
        in_processes([(os.abort, ())])
    t.join(60)
    assert out["slow"] == [None, 9]


def _holes_mesh():
    """A 6 x 6 flat grid with holes: pymeshlab's fit aborts its process on it."""
    import numpy as np
    import trimesh
    rng = np.random.default_rng(5)
    nx, ny = rng.integers(2, 8, 2)
    xs, ys = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
    verts = np.stack([xs.ravel(), ys.ravel(), np.zeros(nx * ny)], 1).astype(float)
    i, j = np.meshgrid(np.arange(nx - 1), np.arange(ny - 1), indexing="ij")
    a = (i * ny + j).ravel()
    faces = np.r_[np.stack([a, a + ny, a + ny + 1], 1), np.stack([a, a + ny + 1, a + 1], 1)]
    faces = faces[rng.random(len(faces)) > 0.3]
    return trimesh.Trimesh(verts, faces, process=False)


def test_a_crash_in_pymeshlab_is_an_error_message(tmp_path):
    """pymeshlab aborts its process on some meshes (a flat grid with holes: a double
    free); the fit runs in worker processes, so the render ends with a one-line error
    naming the mesh (exit 3) and nothing written.  The default estimator draws it."""
    from helpers import run_cli
    mesh = tmp_path / "holes.obj"
    _holes_mesh().export(mesh)
    style = tmp_path / "s.style"
    out = tmp_path / "o.svg"
    style.write_text('style "s" pipeline { contours: suggestive(curvature = pymeshlab) } '
                     'layer a { stroke width 1px }')
    res = run_cli("render", str(mesh), "--style", str(style), "-o", str(out))
    assert res.returncode == 3 and not out.exists()
    lines = [ln for ln in res.stderr.splitlines() if ln.startswith("stylekit:")]
    assert len(lines) == 1 and "holes" in lines[0] and "pymeshlab could not fit" in lines[0]
    assert "Traceback" not in res.stderr
    style.write_text('style "s" pipeline { contours: suggestive } layer a { stroke width 1px }')
    res = run_cli("render", str(mesh), "--style", str(style), "-o", str(out))
    assert res.returncode == 0 and out.exists(), res.stderr


def test_this_process_survives_a_crash_in_pymeshlab(manager):
    """In process (as a notebook or a server would see it): a MeshError with one line
    naming the mesh, and the next render with pymeshlab works."""
    from helpers import make_scene

    from stylekit.errors import MeshError
    style = _suggestive_style(manager, "pymeshlab")
    holes = make_scene([("holes", _holes_mesh())], (2, -5, 4), (2, 2, 0))
    with pytest.raises(MeshError) as err:
        render_frame(holes, style, manager)
    msg = str(err.value)
    assert "holes" in msg and "pymeshlab could not fit" in msg and "\n" not in msg
    res = render_frame(_torus_scene(), style, manager)
    assert 'data-kind="suggestive"' in res.text


def test_curvature_is_fitted_in_a_contour_worker_thread():
    """No prepare step: the pymeshlab fit may start from a contour thread (its work is
    in other processes), and the in-process estimator from any thread."""
    from concurrent.futures import ThreadPoolExecutor

    from stylekit.plugins.contours.suggestive import curvature_fits, principal_curvatures
    scene = _torus_scene()
    with ThreadPoolExecutor(2, thread_name_prefix="stylekit-contours") as pool:
        fits = pool.submit(curvature_fits, scene)
        k = pool.submit(principal_curvatures, scene)
        assert len(fits.result()) == 5 and len(k.result()) == 4


@pytest.mark.parametrize("seed", range(24))
def test_curvature_fit_never_takes_the_process_down(seed):
    """Small odd meshes (random soups, grids with holes, fans, single triangles): the
    fit either gives finite-or-NaN values or a CurvatureFailed reason; this process
    survives whatever pymeshlab does to its worker processes.  The in-process estimator
    gives finite-or-NaN values on them all."""
    import numpy as np

    from helpers import make_scene

    from stylekit.plugins.contours.suggestive import (CurvatureFailed, curvature_fits,
                                                      principal_curvatures)
    rng = np.random.default_rng(seed)
    kind = seed % 4
    if kind == 0:  # a random soup
        verts = rng.random((30, 3))
        faces = rng.integers(0, 30, (40, 3))
    elif kind == 1:  # a grid with holes, flat or bumpy
        nx, ny = rng.integers(2, 8, 2)
        xs, ys = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
        verts = np.stack([xs.ravel(), ys.ravel(), rng.random(nx * ny) * (seed % 3 == 0)],
                         1).astype(float)
        i, j = np.meshgrid(np.arange(nx - 1), np.arange(ny - 1), indexing="ij")
        a = (i * ny + j).ravel()
        faces = np.r_[np.stack([a, a + ny, a + ny + 1], 1), np.stack([a, a + ny + 1, a + 1], 1)]
        faces = faces[rng.random(len(faces)) > 0.3]
    elif kind == 2:  # one or two lone triangles
        verts = rng.random((6, 3))
        faces = np.array([[0, 1, 2], [3, 4, 5]])[: 1 + seed % 2]
    else:  # a fan, perhaps with a missing wedge
        n = int(rng.integers(3, 9))
        ang = np.linspace(0, 2 * np.pi, n, endpoint=False)
        verts = np.r_[[[0, 0, rng.random()]], np.c_[np.cos(ang), np.sin(ang), np.zeros(n)]]
        faces = np.array([[0, 1 + k, 1 + (k + 1) % n] for k in range(n)])[: n - seed % 2]
    faces = faces[(faces[:, 0] != faces[:, 1]) & (faces[:, 1] != faces[:, 2]) &
                  (faces[:, 0] != faces[:, 2])]
    assert len(faces)  # every generator above leaves real triangles

    class _M:  # a bare mesh for make_scene
        pass
    m = _M()
    m.vertices, m.faces = verts, faces
    scene = make_scene([("odd", m)], (0, -5, 2), (0.5, 0.5, 0))
    fits = curvature_fits(scene)
    assert fits is None or isinstance(fits, CurvatureFailed) or len(fits) == 5
    k1, k2, d1, d2 = principal_curvatures(scene)
    assert not np.isinf(np.r_[k1, k2]).any() and np.all((k1 >= k2) | np.isnan(k1))
