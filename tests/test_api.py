"""The Python API: ``stylekit.render`` is ``stylekit render`` as a function (same bytes),
results save atomically, cameras, and jobs / scenes / styles / errors that pickle."""
from __future__ import annotations

import dataclasses
import multiprocessing
import os
import pickle
import subprocess
import sys
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pytest
import trimesh
from helpers import DATA

import stylekit
from stylekit.build import build_scene
from stylekit import api
from stylekit import errors as E
from stylekit.cli import main
from stylekit.model.scene import Mesh

COW = str(DATA / "cow.obj")


def cli_svg(tmp_path, *args) -> str:
    """The SVG ``stylekit render ARGS`` writes (in this process)."""
    out = tmp_path / "cli.svg"
    assert main(["render", *map(str, args), "-o", str(out)]) == 0
    return out.read_text(encoding="utf-8")


def same(a, b) -> bool:
    """Structural equality that understands numpy arrays (dataclass == does not)."""
    if type(a) is not type(b):
        return False
    if isinstance(a, np.ndarray):
        return a.dtype == b.dtype and a.shape == b.shape and bool(np.all(a == b))
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
    if isinstance(a, (list, tuple)):
        return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b))
    if dataclasses.is_dataclass(a):
        return all(same(getattr(a, f.name), getattr(b, f.name))
                   for f in dataclasses.fields(a))
    return a == b


# -- the same bytes as the command ----------------------------------------------------------

def test_render_a_file_matches_the_cli(tmp_path):
    result = stylekit.render(COW)
    assert result.svg == cli_svg(tmp_path, COW)
    assert result.svg.startswith("<?xml") and result.svg.count("<path") > 20
    assert result.warnings == [] and result.frame.text == result.svg


def test_builtin_style_with_override_matches_the_cli(tmp_path):
    result = stylekit.render(DATA / "cow.obj", style="ink", overrides={"width": "2.5px"})
    assert result.svg == cli_svg(tmp_path, COW, "--style", "ink", "--set", "width=2.5px")
    assert 'stroke-width="2.5"' in result.svg
    assert result.svg != stylekit.render(COW, style="ink").svg


def test_style_objects_render_like_their_names(manager):
    from stylekit.dsl.load import load_style
    from stylekit.model.style import default_style
    checked = load_style("ink", manager.registry, {"width": "3px"})
    assert stylekit.render(COW, style=checked).svg == \
        stylekit.render(COW, style="ink", overrides={"width": "3px"}).svg
    assert stylekit.render(COW, style=default_style()).svg == stylekit.render(COW).svg
    with pytest.raises(E.UsageError, match="not to a Style object"):
        stylekit.render(COW, style=checked, overrides={"width": "1px"})
    with pytest.raises(E.UsageError, match="style text"):
        stylekit.render(COW, style="ink", overrides={"width": 2})


def test_demo_scene_from_python_matches_cli_demo(tmp_path):
    from stylekit.demo import demo_lights, demo_meshes
    result = stylekit.render(demo_meshes(), up=(0, 0, 1), lights=[(-0.45, -0.6, 1.0)])
    assert result.svg == cli_svg(tmp_path, "--demo")
    assert result.svg == stylekit.render(demo_meshes(), up=(0, 0, 1),
                                         lights=demo_lights()).svg


def test_trimesh_objects_render_like_the_same_arrays():
    sphere = trimesh.creation.icosphere(subdivisions=3, radius=1.0)
    box = trimesh.creation.box(extents=(1.0, 1.0, 1.0))
    box.apply_translation((1.2, 0.0, 0.3))
    from_trimesh = stylekit.render([sphere, box], size=(400, 300))
    as_arrays = [Mesh("mesh", np.asarray(m.vertices), np.asarray(m.faces))
                 for m in (sphere, box)]
    assert from_trimesh.svg == stylekit.render(as_arrays, size=(400, 300)).svg
    assert 'width="400"' in from_trimesh.svg and from_trimesh.svg.count("<path") > 3
    # names are made unique as for files: mesh, mesh.1
    scene, _ = build_scene([sphere, box])
    assert [m.name for m in scene.meshes] == ["mesh", "mesh.1"]


def test_mixed_inputs_and_file_warnings_are_returned_not_printed(tmp_path, capsys):
    bad = tmp_path / "bad.obj"
    bad.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n"
                   "f 1 3 2\nf 1 2 4\nf 2 3 4\nf 3 1 4\nf 1 1 2\n")
    sphere = trimesh.creation.icosphere(subdivisions=2, radius=0.3)
    result = stylekit.render([bad, sphere], style="ink")
    assert capsys.readouterr() == ("", "")
    assert len(result.warnings) == 1 and "degenerate" in result.warnings[0]
    assert "\n" not in result.warnings[0]
    # the CLI prints exactly these lines, prefixed
    out = tmp_path / "o.svg"
    assert main(["render", str(bad), "--style", "ink", "-o", str(out)]) == 0
    assert capsys.readouterr().err == f"stylekit: {result.warnings[0]}\n"


def test_repr_svg_is_the_document():
    result = stylekit.render(COW, size=(320, 240))
    assert result._repr_svg_() == result.svg


def test_bad_inputs_raise_stylekit_errors():
    with pytest.raises(E.MeshError, match="no such file"):
        stylekit.render(DATA / "nope.obj")
    with pytest.raises(E.MeshError, match="face indices"):
        stylekit.render(Mesh("m", np.eye(3), [[0, 1, 5]]))
    with pytest.raises(E.StyleError, match="no such style"):
        stylekit.render(COW, style="no-such-style")
    with pytest.raises(E.UsageError, match="overrides need a style"):
        stylekit.render(COW, overrides={"width": "2px"})
    with pytest.raises(E.UsageError, match="nothing to render"):
        stylekit.render([])
    with pytest.raises(TypeError):
        stylekit.render(42)


def test_load_returns_meshes():
    meshes = stylekit.load(COW)
    assert len(meshes) == 1 and isinstance(meshes[0], Mesh)
    assert meshes[0].faces.shape[1] == 3 and meshes[0].source


# -- saving ---------------------------------------------------------------------------------

def test_save_writes_atomically_and_replaces_only_on_success(tmp_path, monkeypatch):
    result = stylekit.render(COW, size=(320, 240))
    target = tmp_path / "out.svg"
    target.write_text("old")
    result.save(target)
    assert target.read_text(encoding="utf-8") == result.svg
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.svg"]  # no temporary left
    dash = tmp_path / "-"  # not stdout here
    result.save(str(dash))
    assert dash.read_text(encoding="utf-8") == result.svg

    target.write_text("old")

    def fail(src, dst):
        raise OSError(28, "No space left on device")
    monkeypatch.setattr(os, "replace", fail)
    with pytest.raises(E.OutputError, match="No space left"):
        result.save(target)
    assert target.read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["-", "out.svg"]
    with pytest.raises(E.OutputError, match="does not exist"):
        result.save(tmp_path / "missing" / "x.svg")


# -- cameras --------------------------------------------------------------------------------

def test_camera_from_eye_and_target_matches_cli_options(tmp_path):
    cam = stylekit.Camera((2.0, 1.5, 3.0), (0.0, 0.2, 0.0), (0.0, 1.0, 0.0), 40.0, 640, 480)
    assert cam == stylekit.Camera.look_at((2, 1.5, 3), (0, 0.2, 0), fov=40, size=(640, 480))
    result = stylekit.render(COW, style="ink", camera=cam)
    assert result.camera == cam
    assert result.svg == cli_svg(tmp_path, COW, "--style", "ink", "--eye", "2,1.5,3",
                                 "--target", "0,0.2,0", "--fov", "40", "--size", "640x480")
    with pytest.raises(E.UsageError):
        stylekit.render(COW, camera=cam, size=(100, 100))  # which one counts?


def test_default_framing_is_the_cli_camera(tmp_path):
    framed = stylekit.Camera.framing(stylekit.load(COW))
    assert stylekit.render(COW).camera == framed
    assert framed.size == (1024, 768) and framed.fov == 35.0
    scene, _ = build_scene(COW)
    assert stylekit.Camera.framing(scene) == framed
    with pytest.raises(TypeError, match="stylekit.load"):
        stylekit.Camera.framing(COW)  # the data model reads no files
    up = stylekit.Camera.framing(stylekit.load(COW), up=(0, 0, 1), fov=50, size=(300, 200))
    assert stylekit.render(COW, up=(0, 0, 1), fov=50, size=(300, 200)).svg == \
        stylekit.render(COW, camera=up).svg == \
        cli_svg(tmp_path, COW, "--up", "0,0,1", "--fov", "50", "--size", "300x200")


# -- pickling and jobs ------------------------------------------------------------------------

def test_job_pickles_and_renders_the_same_in_a_spawned_worker():
    from stylekit.manager import load_manager
    mesh = stylekit.load(COW)[0]
    style = api.resolve_style("hidden-lines", load_manager().registry)
    cam = stylekit.Camera.look_at((2, 1, 3), (0, 0, 0), size=(400, 300))
    jobs = [stylekit.RenderJob(COW, style="ink", overrides={"width": "2px"}),
            stylekit.RenderJob([mesh, trimesh.creation.icosphere(2, 0.2)], style=style,
                               camera=cam, lights=[(1, 1, 1)]),
            stylekit.RenderJob([DATA / "nope.obj"])]
    for job in jobs:
        again = pickle.loads(pickle.dumps(job))
        assert same(again, job)
    assert jobs[0] == pickle.loads(pickle.dumps(jobs[0])) and hash(jobs[0])
    local = [stylekit.render_job(j).svg for j in jobs[:2]]
    assert local[0] == stylekit.render(COW, style="ink", overrides={"width": "2px"}).svg
    ctx = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=1, mp_context=ctx) as pool:
        futures = [pool.submit(stylekit.render_job, j) for j in jobs]
        remote = [f.result().svg for f in futures[:2]]
        with pytest.raises(E.MeshError) as info:  # the worker's error, unpickled here
            futures[2].result()
    assert remote == local
    assert info.value.problem == "no such file" and info.value.path.endswith("nope.obj")


def test_render_job_loads_plugins_once_per_process(monkeypatch):
    import stylekit.jobs as J
    import stylekit.manager
    calls = []
    real = stylekit.manager.load_manager

    def counting(**kw):
        calls.append(kw)
        return real(**kw)
    monkeypatch.setattr(stylekit.manager, "load_manager", counting)
    monkeypatch.setattr(J, "_MANAGERS", {})
    job = stylekit.RenderJob(trimesh.creation.box(), size=(200, 150))
    first, second = J.render_job(job), J.render_job(job)
    assert first.svg == second.svg and len(calls) == 1


def test_scene_pickles_after_rendering_without_its_caches(manager):
    from stylekit.pipeline import render_frame
    from stylekit.dsl.check import check_style
    from stylekit.model.style import default_style
    scene, _ = build_scene(COW, lights=[(0, 1, 1)])
    style = check_style(default_style(), manager.registry)
    text = render_frame(scene, style, manager).text
    assert len(scene._cache) > 2  # normals, edges, the BVH, ...
    again = pickle.loads(pickle.dumps(scene))
    assert again._cache == {} and again._locks == {} and again._guard is not scene._guard
    assert same(again.meshes, scene.meshes) and again.camera == scene.camera
    assert again.lights == scene.lights and again.frame == scene.frame
    assert render_frame(again, style, manager).text == text
    assert len(scene._cache) > 2  # the original keeps its caches


def test_every_builtin_style_pickles(manager):
    from stylekit.dsl.load import builtin_styles, load_style
    from stylekit.pipeline import render_frame
    scene, _ = build_scene(trimesh.creation.icosphere(2), lights=[(0, 1, 1)],
                                        size=(200, 150))
    for name in builtin_styles():
        style = load_style(name, manager.registry)
        again = pickle.loads(pickle.dumps(style))
        assert same(again, style), name
        outs = []
        for st in (style, again):
            try:
                outs.append(render_frame(scene, st, manager).text)
            except E.StylekitError as exc:  # a style needing a stage not built yet
                outs.append(str(exc))
        assert outs[0] == outs[1], name


def _error_instances():
    from stylekit.dsl.ast import Loc
    loc = Loc("a.style", 2, 5, 2, 9)
    made = {E.MeshError: E.MeshError("/m/x.obj", "has no faces"),
            E.StyleError: E.StyleError("unknown name 'foo'", loc, "did you mean 'for'?",
                                       "line one\nlet foo = 1\n"),
            E.StyleSyntaxError: E.StyleSyntaxError("unexpected '}'", loc, None, "a\nb c d e f\n")}

    def subclasses(cls):
        for sub in cls.__subclasses__():
            yield sub
            yield from subclasses(sub)
    classes = [E.StylekitError, *subclasses(E.StylekitError)]
    return [made.get(c) or c(f"{c.__name__}: something went wrong") for c in classes]


@pytest.mark.parametrize("exc", _error_instances(), ids=lambda e: type(e).__name__)
def test_every_error_class_pickles(exc):
    again = pickle.loads(pickle.dumps(exc))
    assert type(again) is type(exc)
    assert str(again) == str(exc) and again.args == exc.args
    assert again.exit_code == exc.exit_code
    assert vars(again) == vars(exc)


def test_style_error_keeps_its_caret_across_pickling():
    from stylekit.dsl.ast import Loc
    exc = E.StyleError("unknown name 'foo'", Loc("a.style", 2, 5, 2, 8), "did you mean "
                       "'for'?", "line one\nlet foo = 1\n")
    text = str(pickle.loads(pickle.dumps(exc)))
    assert text == str(exc)
    assert text.startswith("a.style:2:5: error:") and "^^^" in text and "hint:" in text


# -- import cost ------------------------------------------------------------------------------

def test_import_stylekit_stays_cheap():
    code = ("import sys, stylekit; from stylekit import hookimpl; "
            "assert 'numpy' not in sys.modules, 'numpy'; "
            "assert 'stylekit.api' not in sys.modules; "
            "assert callable(stylekit.render) and 'numpy' in sys.modules")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
