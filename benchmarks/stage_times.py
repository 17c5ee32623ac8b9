"""Per-stage median times of stylekit's line pipeline (contours -> SVG), in process.

Scenes: unions of icospheres with 10K, 100K and 500K faces at 1024x1024 (the oracle's
bench convention: no single icosphere has those counts), and every shared model at
1024x1024 framed by the Freestyle harness's autocam.py.  Each repetition builds a fresh
Scene, so caches (edge table, BVH) are rebuilt every time: the numbers are what a render
of a new mesh costs.  Interpreter start-up and mesh loading are excluded (loading is
reported in its own column).

    python benchmarks/stage_times.py [--repeat 5] [--models] [--only NAME]
"""
from __future__ import annotations

import argparse
import sys
import time

import numpy as np

sys.path.insert(0, str(__import__("pathlib").Path(__file__).parent))
from common import MODELS, UP, autocam, median, table  # noqa: E402

from stylekit.model.camera import frame_sphere  # noqa: E402
from stylekit.manager import load_manager  # noqa: E402
from stylekit.io.meshes import load_mesh  # noqa: E402
from stylekit.pipeline import render_frame  # noqa: E402
from stylekit.plugins.observers import Profiler  # noqa: E402
from stylekit.registry import STAGES  # noqa: E402
from stylekit.model.scene import Light, Mesh, Scene  # noqa: E402
from stylekit.model.style import default_style  # noqa: E402
from stylekit.dsl.check import check_style  # noqa: E402


def icospheres(levels):
    import trimesh
    out = []
    for i, lv in enumerate(levels):
        m = trimesh.creation.icosphere(subdivisions=lv)
        m.apply_translation((0.8 * i, 0.0, 0.0))  # overlapping, like the oracle's bench
        out.append(Mesh(f"ico{i}", m.vertices, m.faces))
    return out


def measure(name, meshes, camera, repeat, load_s=None, style_spec=None, lights=()):
    prof = Profiler()
    mgr = load_manager(extra_objects=[prof])
    if style_spec:
        from stylekit.dsl.load import load_style
        style = load_style(style_spec, mgr.registry)
    else:
        style = check_style(default_style(), mgr.registry)
    totals = []
    for _ in range(repeat):
        prof.rows.clear()
        scene = Scene(meshes, camera, list(lights))
        t0 = time.perf_counter()
        render_frame(scene, style, mgr)
        totals.append(time.perf_counter() - t0)
        per = {r[0]: r[2] for r in prof.rows}
        measure.per.setdefault(name, []).append(per)
    stage = {s: median([p[s] for p in measure.per[name]]) for s in STAGES
             if all(s in p for p in measure.per[name])}
    faces = sum(len(m.faces) for m in meshes)
    return [name, f"{faces:,}", "" if load_s is None else f"{load_s:.3f}"] + \
        [f"{stage.get(s, 0.0):.4f}" for s in shown_stages(style)] + \
        [f"**{median(totals):.3f}**"]


def shown_stages(style) -> tuple:
    """The columns: the line pipeline's, plus every other stage the style selects."""
    base = ("contours", "visibility", "chaining", "stylize", "emit")
    return tuple(s for s in STAGES if s in base or style.choices(s))


measure.per = {}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--no-models", action="store_true", help="icospheres only")
    ap.add_argument("--only", help="only this scene/model name")
    ap.add_argument("--style", help="time this style (name or path) instead of the default")
    a = ap.parse_args()
    rows = []
    for name, levels in (("icospheres 10K", (4, 4)), ("icospheres 100K", (6, 5)),
                         ("icospheres 500K", (7, 6, 6))):
        if a.only and a.only != name:
            continue
        meshes = icospheres(levels)
        c, r = Scene(meshes, None).bounding_sphere()
        rows.append(measure(name, meshes, frame_sphere(c, r, up=(0, 0, 1), size=(1024, 1024)),
                            a.repeat, style_spec=a.style, lights=[Light((0.4, -0.6, 1.0))]))
        print(rows[-1], file=sys.stderr)
    if not a.no_models:
        from stylekit.cli import build_parser, load_scene
        for model, up in UP.items():
            if a.only and a.only != model:
                continue
            path = MODELS / model
            t0 = time.perf_counter()
            load_mesh(path)
            load_s = time.perf_counter() - t0
            args = build_parser().parse_args(["render", str(path), *autocam(path, up),
                                              "--size", "1024x1024"])
            scene, _ = load_scene(args)
            rows.append(measure(model, scene.meshes, scene.camera, a.repeat, load_s,
                                style_spec=a.style, lights=[Light((0.4, -0.6, 1.0))]))
            print(rows[-1], file=sys.stderr)
    print(f"Per-stage medians of {a.repeat} runs, seconds, 1024x1024, "
          f"{a.style or 'default'} style (numpy {np.__version__}):\n")
    if a.style:
        from stylekit.dsl.load import load_style
        stages = shown_stages(load_style(a.style, load_manager().registry))
    else:
        stages = ("contours", "visibility", "chaining", "stylize", "emit")
    print(table(["scene", "faces", "load", *stages, "contours→SVG"], rows))


if __name__ == "__main__":
    main()
