"""Threads: contour generators and ray batches run side by side without changing a byte
of the output, and pymeshlab (unsafe beside other threads) only ever runs alone."""
from __future__ import annotations

import sys
import threading

import pytest
from conftest import DATA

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
    """Record, in this process, every pymeshlab.MeshSet made and which contour workers
    were alive then (idle ray-pool threads sleep on a queue)."""
    import pymeshlab
    real = pymeshlab.MeshSet
    seen = []

    def guarded(*a, **k):
        seen.append((threading.current_thread() is threading.main_thread(),
                     [t.name for t in threading.enumerate()
                      if t.name.startswith("stylekit-contours")]))
        return real(*a, **k)
    monkeypatch.setattr(pymeshlab, "MeshSet", guarded)
    return seen


def test_pymeshlab_never_runs_beside_other_threads(manager, monkeypatch):
    """Where it can fork, stylekit fits curvature in child processes (this process never
    runs pymeshlab); where it cannot, pymeshlab runs here.  Either way no contour worker
    is alive then, and the drawing is the same."""
    from stylekit.parallel import can_fork, in_children
    seen = _guard_meshset(monkeypatch)
    forked = _render(manager, monkeypatch, 2)
    if can_fork():
        assert seen == []  # every fit ran in a child (started with no worker alive)
    monkeypatch.setenv("STYLEKIT_FORK", "0")
    assert not can_fork() and in_children([(pow, (2, 5))]) == [32]
    here = _render(manager, monkeypatch, 2)
    assert len(seen) >= 2  # the two curvature fits, now in this process
    assert all(main and not workers for main, workers in seen)
    assert here.text == forked.text


#: Process isolation is Linux only (macOS and Windows compute in this process).
FORKS = pytest.mark.skipif(not sys.platform.startswith("linux"),
                           reason="forked child processes are used on Linux only")


def test_without_fork_the_work_runs_here(monkeypatch):
    from stylekit.parallel import can_fork, in_children
    monkeypatch.setenv("STYLEKIT_FORK", "0")
    assert not can_fork()
    assert in_children([(divmod, (7, 2)), (max, ((1, 5, 3),))]) == [(3, 1), 5]
    with pytest.raises(ZeroDivisionError):  # the error itself, from this process
        in_children([(divmod, (1, 0))])


@FORKS
def test_child_errors_are_reported():
    from stylekit.parallel import can_fork, in_children
    assert can_fork()
    assert in_children([(divmod, (7, 2)), (max, ((1, 5, 3),))]) == [(3, 1), 5]
    with pytest.raises(ChildProcessError, match="ZeroDivisionError"):
        in_children([(divmod, (1, 0)), (max, ((1, 2),))])
    import os
    with pytest.raises(ChildProcessError):  # every child was reaped
        os.waitpid(-1, os.WNOHANG)


@FORKS
def test_a_crash_in_pymeshlab_is_an_error_message(tmp_path):
    """pymeshlab aborts the process on some meshes (a flat grid with holes: a double
    free); the fit runs in child processes, so the render ends with a one-line error
    naming the mesh and nothing written."""
    from conftest import run_cli

    import numpy as np
    import trimesh
    rng = np.random.default_rng(5)  # a 6 x 6 grid with these holes aborts pymeshlab
    nx, ny = rng.integers(2, 8, 2)
    xs, ys = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
    verts = np.stack([xs.ravel(), ys.ravel(), np.zeros(nx * ny)], 1).astype(float)
    i, j = np.meshgrid(np.arange(nx - 1), np.arange(ny - 1), indexing="ij")
    a = (i * ny + j).ravel()
    faces = np.r_[np.stack([a, a + ny, a + ny + 1], 1), np.stack([a, a + ny + 1, a + 1], 1)]
    faces = faces[rng.random(len(faces)) > 0.3]
    mesh = tmp_path / "holes.obj"
    trimesh.Trimesh(verts, faces, process=False).export(mesh)
    style = tmp_path / "s.style"
    style.write_text('style "s" pipeline { contours: suggestive } layer a { stroke width 1px }')
    out = tmp_path / "o.svg"
    res = run_cli("render", str(mesh), "--style", str(style), "-o", str(out))
    assert res.returncode == 3 and not out.exists()
    lines = [ln for ln in res.stderr.splitlines() if ln.startswith("stylekit:")]
    assert len(lines) == 1 and "holes" in lines[0] and "pymeshlab could not fit" in lines[0]
    assert "Traceback" not in res.stderr


def test_curvature_is_never_fitted_in_a_contour_worker():
    """Suggestive contours run beside the other generators; their pymeshlab fit is
    prepared before the workers start, and a worker that found it missing would refuse
    to fit rather than run pymeshlab beside other threads."""
    from concurrent.futures import ThreadPoolExecutor

    import trimesh
    from conftest import make_scene

    from stylekit.plugins.contours.suggestive import curvature_fits
    scene = make_scene([("s", trimesh.creation.icosphere(subdivisions=2))], (0, -5, 0),
                       (0, 0, 0))
    with ThreadPoolExecutor(1, thread_name_prefix="stylekit-contours") as pool:
        with pytest.raises(RuntimeError, match="beside other threads"):
            pool.submit(curvature_fits, scene).result()
    assert curvature_fits(scene) is not None  # in this (main) thread it fits
    with ThreadPoolExecutor(1, thread_name_prefix="stylekit-contours") as pool:
        assert pool.submit(curvature_fits, scene).result() is not None  # now cached


@FORKS
@pytest.mark.parametrize("seed", range(24))
def test_curvature_fit_never_takes_the_process_down(seed):
    """Small odd meshes (random soups, grids with holes, fans, single triangles): the
    fit either gives finite-or-NaN values or a CurvatureFailed reason; this process
    survives whatever pymeshlab does to its children."""
    import numpy as np
    import pymeshlab  # noqa: F401  - imported here once, so the children start fast

    from conftest import make_scene

    from stylekit.plugins.contours.suggestive import CurvatureFailed, curvature_fits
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
