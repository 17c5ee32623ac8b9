"""Threads: contour generators and ray batches run side by side without changing a byte
of the output, and pymeshlab (unsafe beside other threads) only ever runs alone."""
from __future__ import annotations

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
    import stylekit.raycast as rc
    monkeypatch.setattr(rc, "PARALLEL_MIN_RAYS", 1000)  # split even this small scene's rays
    one = _render(manager, monkeypatch, 1)
    two = _render(manager, monkeypatch, 2)
    assert one.text == two.text and one.warnings == two.warnings
    assert one.text.count("<path") > 50


def test_pymeshlab_never_runs_beside_other_threads(manager, monkeypatch):
    pymeshlab = pytest.importorskip("pymeshlab")
    real = pymeshlab.MeshSet
    seen = []

    def guarded(*a, **k):
        # no contour worker may be alive (idle ray-pool threads sleep on a queue)
        seen.append((threading.current_thread() is threading.main_thread(),
                     [t.name for t in threading.enumerate()
                      if t.name.startswith("stylekit-contours")]))
        return real(*a, **k)
    monkeypatch.setattr(pymeshlab, "MeshSet", guarded)
    _render(manager, monkeypatch, 2)
    assert len(seen) >= 2  # the two curvature fits of suggestive contours
    assert all(main and not workers for main, workers in seen)


def test_curvature_is_never_fitted_in_a_contour_worker():
    """Suggestive contours run beside the other generators; their pymeshlab fit is
    prepared before the workers start, and a worker that found it missing would refuse
    to fit rather than run pymeshlab beside other threads."""
    from concurrent.futures import ThreadPoolExecutor

    import trimesh
    from conftest import make_scene

    from stylekit.plugins.levelsets import curvature_fits
    scene = make_scene([("s", trimesh.creation.icosphere(subdivisions=2))], (0, -5, 0),
                       (0, 0, 0))
    with ThreadPoolExecutor(1, thread_name_prefix="stylekit-contours") as pool:
        with pytest.raises(RuntimeError, match="beside other threads"):
            pool.submit(curvature_fits, scene).result()
    assert curvature_fits(scene) is not None  # in this (main) thread it fits
    with ThreadPoolExecutor(1, thread_name_prefix="stylekit-contours") as pool:
        assert pool.submit(curvature_fits, scene).result() is not None  # now cached
