"""Render every shared model with the default style and every built-in style that renders,
into one folder, so two versions of the code can be compared byte for byte.

    python benchmarks/outputs.py OUT_DIR            # render (one SVG per model x style)
    python benchmarks/outputs.py --compare A B      # which outputs differ, and how much

The camera is the default framing (as ``stylekit render`` without --eye) with each model's
up axis; styles that need a light get one from the camera's upper left.  A style that
cannot render (it needs a stage no plugin provides yet) is listed as skipped.
"""
from __future__ import annotations

import argparse
import hashlib
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from common import MODELS, UP  # noqa: E402

AXES = {"x": (1.0, 0.0, 0.0), "y": (0.0, 1.0, 0.0), "z": (0.0, 0.0, 1.0)}


def _imports():
    # the library's public API where it has one, else the internal modules
    try:
        from stylekit.io.meshes import load_mesh
    except ImportError:
        from stylekit.io.meshes import load_mesh
    return load_mesh


def render_all(out: Path, only=None) -> None:
    from stylekit.model.camera import frame_sphere
    from stylekit.dsl.load import builtin_styles, load_style
    from stylekit.errors import StylekitError
    from stylekit.manager import load_manager
    from stylekit.pipeline import render_frame
    from stylekit.model.scene import Light, Scene
    from stylekit.model.style import default_style
    from stylekit.dsl.check import check_style

    load_mesh = _imports()
    out.mkdir(parents=True, exist_ok=True)
    mgr = load_manager(autoload=False)
    styles = {"default": check_style(default_style(), mgr.registry)}
    for name in builtin_styles():
        styles[name] = load_style(name, mgr.registry)
    for model, up in UP.items():
        if only and model not in only:
            continue
        meshes = load_mesh(MODELS / model).meshes
        probe = Scene(meshes, None)
        c, r = probe.bounding_sphere()
        cam = frame_sphere(c, r, up=AXES[up], size=(1024, 768))
        light = cam.true_up - 0.6 * cam.right - 0.5 * cam.forward
        for sname, style in styles.items():
            scene = Scene(meshes, cam, [Light(tuple(light / np.linalg.norm(light)))])
            target = out / f"{Path(model).stem}__{sname}.svg"
            try:
                text = render_frame(scene, style, mgr).text
            except StylekitError as e:
                print(f"skip {model} {sname}: {str(e).splitlines()[0]}", flush=True)
                continue
            target.write_text(text)
            print(f"{target.name} {hashlib.sha256(text.encode()).hexdigest()[:12]}", flush=True)


def compare(a: Path, b: Path) -> int:
    names = sorted({p.name for p in a.glob("*.svg")} | {p.name for p in b.glob("*.svg")})
    same = differ = 0
    for n in names:
        pa, pb = a / n, b / n
        if not pa.exists() or not pb.exists():
            print(f"{n}: only in {'B' if not pa.exists() else 'A'}")
            differ += 1
            continue
        ta, tb = pa.read_text(), pb.read_text()
        if ta == tb:
            same += 1
            continue
        differ += 1
        pa_, pb_ = ta.count("<path"), tb.count("<path")
        print(f"{n}: differs ({pa_} -> {pb_} paths, {len(ta)} -> {len(tb)} bytes)")
    print(f"{same} identical, {differ} different")
    return 0


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("out", nargs="?", type=Path)
    ap.add_argument("--compare", nargs=2, type=Path, metavar=("A", "B"))
    ap.add_argument("--only", nargs="*", help="model file names")
    a = ap.parse_args()
    if a.compare:
        return compare(*a.compare)
    render_all(a.out, a.only)
    return 0


if __name__ == "__main__":
    sys.exit(main())
