"""Ribbon trimming quality and speed: overlap between ribbons on the same side, trimmed
(``trimming: medial_axis, depth, tjunction``) against untrimmed, on every model, and the
time of the trimming stage.

Each model is rendered at 1024x1024 (default framing, up axis from MANIFEST.md) with the
built-in ``inside-outside`` style (outside ribbons 6 px, inside 3 px; other widths with
``--width``).  The overlap of one side is the area covered by more than one
of its polygons: sum of the polygon areas minus the area of their union, as a fraction
of that sum.  "untrimmed" draws the same ribbons from the same curves with the trimming
limits lifted.  Every polygon is checked with shapely's ``is_valid``.

    python benchmarks/ribbon_overlap.py [--only NAME] [--width 6]
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from common import MODELS, ROOT, UP, table  # noqa: E402

AXES = {"x": (1, 0, 0), "y": (0, 1, 0), "z": (0, 0, 1)}


def overlap(drawing, kind: str) -> tuple[float, float, int, int]:
    """(overlap area px^2, total area px^2, polygons, invalid polygons) of ``kind``."""
    import shapely
    polys = [shapely.Polygon(it.points, it.holes or None) for layer in drawing.layers
             for it in layer.items if it.kind == kind]
    if not polys:
        return 0.0, 0.0, 0, 0
    arr = np.array(polys, dtype=object)
    bad = int((~shapely.is_valid(arr)).sum())
    total = float(shapely.area(arr).sum())
    union = float(shapely.union_all(shapely.make_valid(arr)).area)
    return total - union, total, len(polys), bad


def measure(path: Path, width: float) -> dict:
    import stylekit
    from stylekit.pipeline import FrameContext
    from stylekit.plugins.stylize.layers import layers

    up = AXES[UP.get(path.name, "y")]
    res = stylekit.render(path, "inside-outside", size=(1024, 1024), up=up,
                          overrides={"ribbon_width": f"{width}px"})
    frame = res.frame
    out = {"model": path.name}
    for side in ("outside", "inside"):
        o, t, n, bad = overlap(frame.drawing, f"ribbon-{side}")
        out[side] = (o, t, n, bad)
    # the same curves, limits lifted: what the ribbons would be without trimming
    curves = frame.stages["trimming"]
    lifted = type(curves)(curves.points, curves.offsets, dict(curves.attrs),
                          dict(curves.curve_attrs))
    for name in ("ribbon_outside", "ribbon_inside"):
        lifted.attrs[name] = np.full(curves.n_points, 1e4)
    from stylekit.api import resolve_style
    from stylekit.manager import load_manager
    manager = load_manager()
    style = resolve_style("inside-outside", manager.registry, {"ribbon_width": f"{width}px"})
    scene = _scene(path, up, res.camera)
    ctx = FrameContext(scene, style, manager.registry)
    drawing = layers(ctx, lifted)
    for side in ("outside", "inside"):
        out["raw-" + side] = overlap(drawing, f"ribbon-{side}")
    # trimming time: the three algorithms on the orientation stage's curves, median of 5
    before = frame.stages["orientation"]
    times = []
    for _ in range(5):
        t0 = time.perf_counter()
        c = before
        for choice in style.choices("trimming"):
            algo = manager.registry.get("trimming", choice.name)
            c = algo.fn(ctx, c, **choice.params)
        times.append(time.perf_counter() - t0)
    out["trim_s"] = float(np.median(times))
    out["points"] = before.n_points
    return out


def _scene(path, up, camera):
    from stylekit.build import build_scene
    scene, _ = build_scene(path, camera, None)
    return scene


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", help="one model file name")
    ap.add_argument("--width", type=float, default=6.0, help="outside ribbon width, px")
    args = ap.parse_args(argv)
    paths = sorted((ROOT / "tests" / "data").glob("*.*")) + sorted(
        p for p in MODELS.glob("*.*") if p.suffix in (".off", ".obj", ".ply", ".stl"))
    if args.only:
        paths = [p for p in paths if p.name == args.only]
    rows = []
    for p in paths:
        m = measure(p, args.width)

        def pct(v):
            return f"{100 * v[0] / v[1]:.3f} %" if v[1] > 0 else "-"
        rows.append([f"{p.parent.name}/{p.name}", m["points"],
                     pct(m["outside"]), pct(m["raw-outside"]),
                     pct(m["inside"]), pct(m["raw-inside"]),
                     m["outside"][2] + m["inside"][2], m["outside"][3] + m["inside"][3],
                     f"{m['trim_s']:.3f}"])
        print(rows[-1], flush=True)
    print(table(["model", "points", "outside overlap", "untrimmed", "inside overlap",
                 "untrimmed", "polygons", "invalid", "trim s"], rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
