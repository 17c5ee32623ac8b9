"""How each stage's cost grows with the face count: 10K, 100K, 300K and 1.3M faces.

Scenes: unions of overlapping icospheres (as ``stage_times.py``: full of intersection
curves) of 10,240 (levels 4, 4), 102,400 (6, 5), 327,680 (6, 6, 6, 6) and 1,310,720
(7, 7, 7, 7) faces, 1024x1024, a light from the upper left.  Three styles: lines (the
default), ribbons (``benchmarks/ribbons-voting-mrf.style``) and regions
(``clipart-toon``).  Each repetition renders on a fresh Scene (caches rebuilt), in
process; medians of ``--repeat``.  The exponent of a stage is the least-squares slope of
log(time) against log(faces) over the four sizes (1 = linear).

    python benchmarks/scaling.py [--repeat 3] [--styles lines,ribbons,regions]
"""
from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from common import ROOT, table  # noqa: E402
import stage_times  # noqa: E402

from stylekit.manager import load_manager  # noqa: E402
from stylekit.model.camera import frame_sphere  # noqa: E402
from stylekit.model.scene import Light, Scene  # noqa: E402

SIZES = (("10K", (4, 4)), ("100K", (6, 5)), ("300K", (6, 6, 6, 6)), ("1.3M", (7, 7, 7, 7)))
STYLES = {"lines": None, "ribbons": str(ROOT / "benchmarks" / "ribbons-voting-mrf.style"),
          "regions": "clipart-toon"}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--styles", default=",".join(STYLES))
    a = ap.parse_args()
    for style_name in a.styles.split(","):
        spec = STYLES[style_name]
        from stylekit.dsl.check import check_style
        from stylekit.dsl.load import load_style
        from stylekit.model.style import default_style
        registry = load_manager().registry
        style = load_style(spec, registry) if spec else check_style(default_style(), registry)
        stages = stage_times.shown_stages(style)  # the columns measure() writes
        rows, per_size, faces = [], [], []
        loads = []
        for label, levels in SIZES:
            meshes = stage_times.icospheres(levels)
            c, r = Scene(meshes, None).bounding_sphere()
            cam = frame_sphere(c, r, up=(0, 0, 1), size=(1024, 1024))
            stage_times.measure.per.clear()
            loads.append(os.getloadavg()[0])
            row = stage_times.measure(label, meshes, cam, a.repeat, style_spec=spec,
                                      lights=[Light((0.4, -0.6, 1.0))])
            rows.append(row)
            per = stage_times.measure.per[label]
            per_size.append({s: float(np.median([p.get(s, 0.0) for p in per]))
                             for s in stages})
            per_size[-1]["total"] = float(row[-1].strip("*"))
            faces.append(sum(len(m.faces) for m in meshes))
            print(style_name, row, file=sys.stderr)
        logf = np.log(faces)
        expo = ["exponent", "", ""]
        for s in (*stages, "total"):
            t = np.array([p[s] for p in per_size])
            if np.all(t > 0):
                expo.append(f"{np.polyfit(logf, np.log(t), 1)[0]:.2f}")
            else:
                expo.append("")
        print(f"\n{style_name} ({spec or 'default style'}), per-stage medians of {a.repeat} runs, "
              f"seconds, 1024x1024, load average {', '.join(f'{x:.2f}' for x in loads)}:\n")
        print(table(["scene", "faces", "load", *stages, "contours→SVG"], rows + [expo]))


if __name__ == "__main__":
    main()
