"""Filled-region accuracy against ../shared/oracle, and a timing table like the paper's.

For each model (the issue's six by default) the camera is the Freestyle harness's
autocam framing, the light comes from the viewer's upper left (L = -right + up - forward
of that camera, a world vector passed to both sides), and the bands are clipart-toon's
(0.35, 0.75).  The oracle's reference uses ``--smooth-normals`` (stylekit's region
boundaries are smooth isophotes; ``--normals flat`` compares the flat variant with the
face-normal reference instead; ``--normals creased``, the regions' default, is compared
with the smooth reference, which does not split normals at sharp edges: the difference
is where the two shadings differ, near creases).  Scores: per-class IoU (``lit`` = all
bands merged, and each band), pixel agreement outside a 1 px band around reference class
boundaries, and coverage (reference object pixels the regions cover, outside the 1 px
band) and overlap (sum of region areas over their union, minus one) of the regions.

Usage: python benchmarks/regions.py [--models a.off,b.off] [--size 1024x1024]
       [--normals smooth|flat|creased] [--algorithm raycast|raster] [--out DIR]
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import shapely

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import MODELS, ROOT, SHARED, UP, autocam, table  # noqa: E402

ORACLE = SHARED / "oracle"
DEFAULT_MODELS = "fandisk.off,elephant.off,cow.obj,knot2.off,bunny00.off,man.off"
BANDS = (0.35, 0.75)
STYLE = """style "bench-regions"
pipeline {{ contours: silhouette, border  visibility: ray  regions: {algo}(normals = {normals}) }}
regions {{
  bands 0.35, 0.75
  fill lit-2 #ffffff
  fill lit-1 #dddddd
  fill lit-0 #bbbbbb
  fill shaded #777777
  fill shadow #333333
}}
"""


def light_of(cam_args: list) -> np.ndarray:
    """The upper-left light of an autocam camera (world vector)."""
    kv = dict(a.lstrip("-").split("=", 1) for a in cam_args)
    eye, target, up = (np.array([float(x) for x in kv[k].split(",")]) for k in
                       ("eye", "target", "up"))
    f = (target - eye) / np.linalg.norm(target - eye)
    r = np.cross(f, up)
    r /= np.linalg.norm(r)
    u = np.cross(r, f)
    light = -r + u - f
    return light / np.linalg.norm(light)


def run(cmd, **kw):
    return subprocess.run(cmd, check=True, capture_output=True, text=True, **kw)


def regions_svg_stats(svg: Path) -> dict:
    """Coverage is measured by the oracle; here: how many regions the SVG holds."""
    return {"regions": svg.read_text().count('data-kind="region"')}


def time_regions(path: Path, cam: list, size: str, light, style: Path, repeats: int) -> dict:
    """Median seconds per step of the regions stage, and of the whole render, in-process
    (the library, not the CLI's start-up); the run with the median whole render."""
    import stylekit
    from stylekit.build import build_scene
    kv = dict(a.lstrip("-").split("=", 1) for a in cam)
    w, h = (int(x) for x in size.split("x"))
    camera = stylekit.Camera.look_at(*(tuple(float(x) for x in kv[k].split(","))
                                       for k in ("eye", "target", "up")),
                                     fov=float(kv["fov"]), size=(w, h))
    runs = []
    for _ in range(repeats):
        scene, _ = build_scene(str(path), camera, [tuple(light)])
        t0 = time.perf_counter()
        res = stylekit.api.render_scene(scene, str(style))
        total = time.perf_counter() - t0
        reg = res.frame.regions
        st = dict(reg.stats)
        fg = reg.polygons[reg.region_class != "background"]
        union = shapely.union_all(fg).area if len(fg) else 0.0
        st["overlap"] = (float(shapely.area(fg).sum()) - union) / max(union, 1e-300)
        runs.append((total, st))
    totals = [r[0] for r in runs]
    best = runs[int(np.argsort(totals)[len(totals) // 2])][1]
    return {"total": statistics.median(totals), **best}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--models", default=DEFAULT_MODELS)
    ap.add_argument("--size", default="1024x1024")
    ap.add_argument("--normals", default="smooth", choices=("smooth", "flat", "creased"))
    ap.add_argument("--algorithm", default="raycast", choices=("raycast", "raster"))
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "out" / "regions"))
    a = ap.parse_args()
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    env = dict(os.environ, STYLEKIT_DISABLE_PLUGIN_AUTOLOAD="1")
    style = Path(tempfile.mkdtemp()) / "bench-regions.style"
    style.write_text(STYLE.format(algo=a.algorithm, normals=a.normals))
    acc_rows, time_rows, results = [], [], {}
    for model in a.models.split(","):
        path = MODELS / model
        cam = autocam(path, UP[model])
        light = light_of(cam)
        lv = ",".join(f"{x:.6f}" for x in light)
        smooth_ref = a.normals != "flat"
        ref = out / f"ref_{path.stem}_{'smooth' if smooth_ref else 'flat'}"
        if not (ref / "meta.json").exists():
            run([sys.executable, str(ORACLE / "reference.py"), str(path), *cam, "--size",
                 a.size, f"--light={lv}", "--bands", ",".join(map(str, BANDS)), "--out",
                 str(ref)] + (["--smooth-normals"] if smooth_ref else []))
        svg = out / f"{path.stem}_{a.normals}_{a.algorithm}.svg"
        run([sys.executable, "-m", "stylekit", "render", str(path), *cam, "--size", a.size,
             f"--light={lv}", "--style", str(style), "-o", str(svg), "-q"], env=env)
        scores = {}
        for merge in ((), ("--merge", "lit-0=lit", "--merge", "lit-1=lit",
                           "--merge", "lit-2=lit")):
            js = out / f"{path.stem}_{a.normals}_{a.algorithm}{'_merged' if merge else ''}.json"
            run([sys.executable, str(ORACLE / "score.py"), "--ref", str(ref), "--svg",
                 str(svg), "--regions-only", *merge, "--out", str(js)])
            scores["merged" if merge else "bands"] = json.loads(js.read_text())
        t = time_regions(path, cam, a.size, light, style, a.repeats)
        results[model] = {"scores": scores, "timing": t}
        rb, rm = scores["bands"]["regions"], scores["merged"]["regions"]
        iou = {k: v["iou"] for k, v in rb["per_class"].items()}
        lit = next(v["iou"] for k, v in rm["per_class"].items() if k.startswith("lit"))
        conf = rb["confusion"]
        cols = conf["cols"]
        counts = np.asarray(conf["counts"])
        obj = counts[1:].sum()  # reference rows after background
        coverage = 1.0 - counts[1:, cols.index("background")].sum() / max(obj, 1)
        acc_rows.append([model, f"{lit:.4f}",
                         f"{iou.get('shaded', float('nan')):.4f}",
                         f"{iou.get('shadow', float('nan')):.4f}",
                         " / ".join(f"{iou.get(f'lit-{k}', float('nan')):.3f}" for k in range(3)),
                         f"{rb['pixel_agreement']:.4f}", f"{rb['foreground_agreement']:.4f}",
                         f"{100 * coverage:.2f} %", f"{100 * t['overlap']:.4f} %"])
        stage_sum = sum(t[k] for k in ("seconds_contours", "seconds_visibility",
                                       "seconds_planar_map", "seconds_classification"))
        time_rows.append([model, t["mesh_faces"], t["candidate_segments"], t["segments"],
                          t["edges"], t["regions"], f"{t['seconds_contours']:.3f}",
                          f"{t['seconds_visibility']:.3f}", f"{t['seconds_planar_map']:.3f}",
                          f"{t['seconds_classification']:.3f}", f"{stage_sum:.3f}",
                          f"{t['total']:.3f}"])
        print(model, json.dumps({"iou": iou, "agree": rb["pixel_agreement"],
                                 "time": t["total"]}), file=sys.stderr)
    (out / f"results_{a.normals}_{a.algorithm}.json").write_text(
        json.dumps(results, indent=2, sort_keys=True, default=float))
    print(f"Region accuracy ({a.algorithm}, {a.normals} normals, {a.size}):\n")
    print(table(["model", "IoU lit", "IoU shaded", "IoU shadow", "IoU lit-0/1/2",
                 "pixel agreement", "foreground agreement", "coverage", "overlap"], acc_rows))
    print("\nTiming (median of %d, seconds):\n" % a.repeats)
    print(table(["model", "faces", "segments", "visible segments", "noded edges", "regions",
                 "contours", "visibility", "planar map", "classification", "regions total",
                 "whole render"], time_rows))


if __name__ == "__main__":
    main()
