"""Plain helpers the tests share: data paths, scenes from trimesh primitives, rendering,
SVG parsing, the CLI in a subprocess, distances. Fixtures live in conftest.py; this is an
ordinary module (``from helpers import ...``, tests/ is on pytest's ``pythonpath``)."""
from __future__ import annotations

import os
import re
import sys
import xml.etree.ElementTree as ET
from dataclasses import replace
from pathlib import Path

import numpy as np

DATA = Path(__file__).parent / "data"
#: the shared data folder (models, oracle, peers), ``../shared`` beside the repository;
#: tests reach it only through the ``shared`` fixture, which skips (or fails) without it
SHARED = Path(__file__).resolve().parents[2] / "shared"
SVG_NS = "{http://www.w3.org/2000/svg}"
#: the camera every cube test looks from
CUBE_EYE = (2.6, -3.4, 2.2)


def make_scene(meshes, eye, target, up=(0, 0, 1), fov=40.0, size=(640, 480), lights=()):
    """A Scene from (name, trimesh) pairs and a camera."""
    from stylekit.model.camera import Camera
    from stylekit.model.scene import Light, Mesh, Scene
    ms = [Mesh(name, np.asarray(m.vertices), np.asarray(m.faces)) for name, m in meshes]
    return Scene(ms, Camera(eye, target, up, fov, *size), [Light(v) for v in lights])


def render(scene, manager, style=None):
    """Render with the default (or given) style; returns the SVG text."""
    from stylekit.pipeline import render_frame
    from stylekit.dsl.check import check_style
    from stylekit.model.style import default_style
    st = check_style(style or default_style(), manager.registry)
    return render_frame(scene, st, manager).text


def pipeline_style(manager, **stages):
    """The default style, checked, with the given pipeline stages replaced: each value is
    an algorithm name, a ``Choice``, or a tuple of them (``contours=("crease", "border")``,
    ``visibility="voting"``, ``orientation=Choice("mrf", {...})``)."""
    from stylekit.dsl.check import check_style
    from stylekit.model.style import Choice, default_style
    st = default_style()
    pipeline = dict(st.pipeline)
    for stage, choices in stages.items():
        if not isinstance(choices, (tuple, list)):
            choices = (choices,)
        pipeline[stage] = tuple(Choice(c) if isinstance(c, str) else c for c in choices)
    return check_style(replace(st, pipeline=pipeline), manager.registry)


def render_cube(manager, style_text):
    """The FrameResult of a style given as text on the unit cube seen from ``CUBE_EYE``."""
    import trimesh

    from stylekit.dsl.load import load_style_text
    from stylekit.pipeline import render_frame
    st = load_style_text(style_text, manager.registry, "t.style")
    scene = make_scene([("c", trimesh.creation.box())], CUBE_EYE, (0, 0, 0))
    return render_frame(scene, st, manager)


def svg_paths(text):
    """[(kind, (n, 2) points, closed)] of every <path> in an SVG produced by stylekit."""
    root = ET.fromstring(text)
    out = []
    for el in root.iter(f"{SVG_NS}path"):
        d = el.get("d")
        nums = np.array([float(x) for x in re.findall(r"-?\d+(?:\.\d+)?", d)]).reshape(-1, 2)
        out.append((el.get("data-kind"), nums, d.rstrip().endswith("Z")))
    return out


def run_cli(*args, cwd=None, env=None):
    """Run ``python -m stylekit.cli ARGS`` in a subprocess; returns CompletedProcess."""
    import subprocess
    e = dict(os.environ)
    e.update(env or {})
    return subprocess.run([sys.executable, "-m", "stylekit.cli", *map(str, args)], cwd=cwd,
                          env=e, capture_output=True, text=True, timeout=300)


def interruptible(module, *args) -> list:
    """The command ``python -m MODULE ARGS`` with SIGINT at Python's own handler: started
    from a background job, a test inherits SIGINT ignored (a shell's asynchronous
    commands ignore it), and so would the child it sends Ctrl-C to."""
    code = ("import runpy, signal; signal.signal(signal.SIGINT, signal.default_int_handler); "
            f"runpy.run_module({module!r}, run_name='__main__', alter_sys=True)")
    return [sys.executable, "-c", code, *map(str, args)]


def seg_dist(p, a, b):
    """Distance from points p (n, 2) to segment a-b (2,)."""
    ab = b - a
    t = np.clip(((p - a) @ ab) / max(ab @ ab, 1e-300), 0, 1)
    return np.linalg.norm(p - (a + t[:, None] * ab), axis=1)


def ring(points, closed):
    """A path's polyline with a closed path's closing segment: its first point repeated."""
    return np.concatenate([points, points[:1]]) if closed else points


def densify(points, step=0.25):
    """Polyline points resampled every ``step`` px (both ends kept)."""
    out = [points[:1]]
    for a, b in zip(points[:-1], points[1:]):
        n = max(1, int(np.ceil(np.linalg.norm(b - a) / step)))
        t = np.arange(1, n + 1)[:, None] / n
        out.append(a + t * (b - a))
    return np.concatenate(out)


def write_plugin_dist(folder, dist, module, ep_name, source):
    """An installed distribution ``dist`` in ``folder``: ``module``.py holding ``source``
    and a dist-info whose ``stylekit`` entry point ``ep_name`` names that module."""
    (folder / f"{module}.py").write_text(source)
    info = folder / f"{dist}-1.0.dist-info"
    info.mkdir()
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {dist}\nVersion: 1.0\n")
    (info / "entry_points.txt").write_text(f"[stylekit]\n{ep_name} = {module}\n")


def installed_manager(tmp_path, monkeypatch, *plugins):
    """A manager that autoloads entry-point plugins, each (dist, module, entry point,
    source), installed in ``tmp_path`` and put on sys.path (fail-soft: see ``.broken``)."""
    from stylekit.manager import load_manager
    for dist, module, ep, source in plugins:
        write_plugin_dist(tmp_path, dist, module, ep, source)
    monkeypatch.syspath_prepend(str(tmp_path))
    return load_manager(autoload=True)
