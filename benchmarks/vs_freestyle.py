"""stylekit against Blender Freestyle, side by side in one run: line fidelity and speed.

For each model: the camera comes from the Freestyle harness's autocam.py (``--fov 35``,
up axis from shared/models/MANIFEST.md, 1024x768); stylekit (default style) and the
Freestyle harness render it; the oracle's ``reference.py`` makes the ground truth and
``score.py`` scores both SVGs at 1.5 px and at 0.5 px on the fine grid
(``--hires --tol 0.5``).  Scores are given for each tool's own default stroke width
(both 1 px now; stylekit's was 1.5 px) and rescored at ``--stroke-width 1``, which
isolates line geometry from how wide strokes merge when the scorer thins them.

Speed: wall time of the whole ``stylekit render`` process against the whole harness run
(medians of ``--repeat`` runs), and stylekit's line computation (its ``--profile`` total
minus loading) against Freestyle's ``fs_lines_to_svg_s``.

Needs Blender (``apt-get install -y blender``, never in CI) and the oracle's Python
packages.  Writes SVGs, references and a JSON summary under ``benchmarks/out/``.

    python benchmarks/vs_freestyle.py [--models fandisk.off,...] [--repeat 3] [--dir X,Y,Z]
"""
from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from common import MODELS, ROOT, SHARED, UP, autocam, median, table  # noqa: E402

ORACLE = SHARED / "oracle"
HARNESS = SHARED / "peers" / "freestyle" / "run_freestyle.sh"
SIZE = "1024x768"


def run(cmd, **kw):
    t0 = time.perf_counter()
    r = subprocess.run(cmd, capture_output=True, text=True, **kw)
    if r.returncode != 0:
        raise RuntimeError(f"{cmd[0]} failed ({r.returncode}): {r.stderr[-800:]}")
    return time.perf_counter() - t0, r


def score(ref, svg, out_json, *extra):
    run([sys.executable, str(ORACLE / "score.py"), "--ref", str(ref), "--svg", str(svg),
         "--lines-only", "--out", str(out_json), *extra])
    return json.loads(Path(out_json).read_text())["lines"]


def scores(ref, svg, tag):
    """F1 at 1.5 px and hires F1 at 0.5 px, at the drawing's own width and at 1 px."""
    out = {}
    for width_tag, extra in (("own", []), ("w1", ["--stroke-width", "1"])):
        a = score(ref, svg, f"{tag}_{width_tag}.json", *extra)
        h = score(ref, svg, f"{tag}_{width_tag}_hires.json", "--hires", *extra)
        out[width_tag] = {"P": a["precision"], "R": a["recall"], "F1": a["f1"],
                          "hires_F1_0.5": h["tolerance_sweep"]["0.5"]["f1"],
                          "per_class": {k: v.get("recall") for k, v in a["per_class"].items()
                                        if v.get("reference_px")}}
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--models", default=",".join(UP), help="comma-separated model files")
    ap.add_argument("--repeat", type=int, default=3, help="timing runs per tool")
    ap.add_argument("--dir", default=None, help="autocam view direction (default: its own)")
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "out"))
    a = ap.parse_args()
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    env = dict(os.environ, STYLEKIT_DISABLE_PLUGIN_AUTOLOAD="1")
    results = {}
    for model in a.models.split(","):
        path = MODELS / model
        name = path.stem + ("" if a.dir is None else "_dir")
        cam = autocam(path, UP[model], a.dir)
        base = out / name
        ours_t, fs_t, ours_lines, fs_lines = [], [], [], []
        for _ in range(a.repeat):  # interleaved, so machine load hits both alike
            t, r = run(["stylekit", "render", str(path), *cam, "--size", SIZE, "-o",
                        f"{base}.stylekit.svg", "--profile", "-q"], env=env)
            ours_t.append(t)
            rows = dict(re.findall(r"^(\w+)\s.*?(\d+\.\d+)", r.stderr, re.M))
            ours_lines.append(float(rows["total"]) - float(rows["load"]))
            t, _ = run(["bash", str(HARNESS), str(path), f"{base}.freestyle", *cam,
                        "--size", SIZE])
            fs_t.append(t)
            fs_lines.append(json.loads(Path(f"{base}.freestyle.timing.json").read_text())
                            ["fs_lines_to_svg_s"])
        ref = out / f"ref_{name}"
        run([sys.executable, str(ORACLE / "reference.py"), str(path), *cam, "--size", SIZE,
             "--out", str(ref)])
        results[name] = {
            "camera": cam, "faces_file": model,
            "stylekit": {"wall_s": median(ours_t), "lines_s": median(ours_lines),
                         "scores": scores(ref, f"{base}.stylekit.svg", f"{base}.sk")},
            "freestyle": {"wall_s": median(fs_t), "lines_s": median(fs_lines),
                          "scores": scores(ref, f"{base}.freestyle.svg", f"{base}.fs")},
        }
        print(name, json.dumps(results[name]), file=sys.stderr)
    (out / "vs_freestyle.json").write_text(json.dumps(results, indent=2, sort_keys=True))

    def f(x):
        return f"{x:.4f}"
    fid = []
    for name, r in results.items():
        s, fs = r["stylekit"]["scores"], r["freestyle"]["scores"]
        fid.append([name, f(s["own"]["F1"]), f(fs["own"]["F1"]), f(s["own"]["hires_F1_0.5"]),
                    f(fs["own"]["hires_F1_0.5"]), f(s["w1"]["F1"]), f(s["w1"]["hires_F1_0.5"]),
                    f(fs["w1"]["hires_F1_0.5"])])
    print("Line fidelity (oracle F1; both at their default 1 px strokes; "
          "'1 px' columns rescore both at --stroke-width 1):\n")
    print(table(["model", "stylekit F1 @1.5px", "Freestyle F1 @1.5px", "stylekit hires F1 @0.5px",
                 "Freestyle hires F1 @0.5px", "stylekit 1 px F1 @1.5px",
                 "stylekit 1 px hires @0.5px", "Freestyle 1 px hires @0.5px"], fid))
    spd = []
    for name, r in results.items():
        s, fs = r["stylekit"], r["freestyle"]
        spd.append([name, f"{s['wall_s']:.2f}", f"{fs['wall_s']:.2f}",
                    f"{s['wall_s'] / fs['wall_s']:.2f}", f"{s['lines_s']:.3f}",
                    f"{fs['lines_s']:.3f}", f"{s['lines_s'] / fs['lines_s']:.2f}"])
    print(f"\nSpeed, medians of {a.repeat} interleaved runs, seconds, {SIZE}:\n")
    print(table(["model", "stylekit render wall", "Freestyle harness wall", "ratio",
                 "stylekit lines→SVG", "Freestyle fs_lines_to_svg_s", "ratio"], spd))


if __name__ == "__main__":
    main()
