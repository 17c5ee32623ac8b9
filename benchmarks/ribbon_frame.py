"""Median warm ribbon-frame time per stage (issue 21's speed point), in process.

The built-in ``inside-outside`` style (outline chaining, pixar clean-up, mrf orientation,
medial_axis + depth + tjunction trimming) on the elephant and bunny00, framed by the
Freestyle harness's autocam.py like benchmarks/continuity.py (fov 35, 1024x768).  One
frame per model is rendered first and not counted (imports, first-call caches); each
timed frame then builds a fresh Scene, so the mesh's caches (edge table, BVH) are rebuilt
as for a new mesh.  Mesh loading is excluded.  Targets: elephant <= 0.3 s, bunny00 <= 1.5 s.

    python benchmarks/ribbon_frame.py [--repeat 7] [--only elephant.off] [--json FILE]
"""
from __future__ import annotations

import argparse
import json
import sys
import time

sys.path.insert(0, str(__import__("pathlib").Path(__file__).parent))
from common import MODELS, UP, autocam, median, table  # noqa: E402

from stylekit.manager import load_manager  # noqa: E402
from stylekit.model.scene import Scene  # noqa: E402
from stylekit.pipeline import render_frame  # noqa: E402
from stylekit.plugins.observers import Profiler  # noqa: E402
from stylekit.registry import STAGES  # noqa: E402

#: The models of the acceptance point and their targets, seconds.
TARGETS = {"elephant.off": 0.3, "bunny00.off": 1.5}


def frames(model: str, style_name: str, size: str, repeat: int) -> list:
    """``repeat`` warm frames of ``model``: one dict per frame, stage -> seconds,
    ``frame`` -> the whole frame's seconds and ``cpu`` -> its process CPU seconds (all
    threads; steadier than wall time on a shared machine)."""
    from stylekit.cli import build_parser, load_scene
    from stylekit.dsl.load import load_style
    path = MODELS / model
    args = build_parser().parse_args(["render", str(path), *autocam(path, UP[model]),
                                      "--size", size])
    scene, _ = load_scene(args)
    prof = Profiler()
    mgr = load_manager(extra_objects=[prof])
    style = load_style(style_name, mgr.registry)
    out = []
    for i in range(repeat + 1):
        prof.rows.clear()
        fresh = Scene(scene.meshes, scene.camera, list(scene.lights))
        t0, c0 = time.perf_counter(), time.process_time()
        render_frame(fresh, style, mgr)
        seconds, cpu = time.perf_counter() - t0, time.process_time() - c0
        if i:  # the first frame warms the process up
            per = {r[0]: r[2] for r in prof.rows if "/" not in r[0]}
            out.append({**per, "frame": seconds, "cpu": cpu})
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--only", help="only this model (elephant.off, bunny00.off)")
    ap.add_argument("--style", default="inside-outside")
    ap.add_argument("--size", default="1024x768")
    ap.add_argument("--json", help="write every frame's stage times here")
    a = ap.parse_args()
    runs = {m: frames(m, a.style, a.size, a.repeat) for m in TARGETS
            if not a.only or a.only == m}
    # the stages the style runs (a stage without algorithms reports about 0 s)
    stages = [s for s in STAGES if any(f.get(s, 0.0) > 1e-4 for fs in runs.values()
                                       for f in fs)]
    rows = []
    for model, fs in runs.items():
        med = {s: median([f.get(s, 0.0) for f in fs]) for s in [*stages, "frame", "cpu"]}
        rows.append([model, *(f"{med[s]:.4f}" for s in stages),
                     f"**{med['frame']:.3f}**", f"{med['cpu']:.3f}", f"{TARGETS[model]:.1f}"])
    print(f"Warm ribbon frames, medians of {a.repeat}, seconds, {a.size}, {a.style}:\n")
    print(table(["model", *stages, "frame", "CPU s", "target"], rows))
    if a.json:
        with open(a.json, "w") as f:
            json.dump(runs, f, indent=1)


if __name__ == "__main__":
    main()
