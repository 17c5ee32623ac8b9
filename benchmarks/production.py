"""Production scale and every contour kind, against Blender Freestyle, side by side in one run.

Two tables (issue 23), every figure a median of ``--repeat`` interleaved runs (stylekit,
then the Freestyle harness, then stylekit ...), so machine load hits both alike; the load
average (``os.getloadavg``) is printed with each.  The stylekit runs of a round start one
later each round: the run right after the harness (which frees 1.6 GB) is slower on this
machine, so it must not always be the same one (use a ``--repeat`` that the number of runs
per round divides: 4 for the production table with ``--before``, 2 or 4 for the other).

1. **Production scale**: bunny00 Loop-subdivided twice (1,206,528 faces, binary PLY,
   reproducible: :func:`load.subdivided_bunny`), camera from the harness's ``autocam.py``
   (up y, fov 35), 1024x1024.  Whole ``stylekit render`` process (wall, peak resident
   memory of the child from ``wait4``, its ``--profile`` load row) for the default style
   and ``benchmarks/ribbons-voting-mrf.style``, against the whole Freestyle harness run on
   the same file and camera.
2. **Every kind + voting**: ``benchmarks/all-contours-voting.style`` on bunny00 and
   face000 (1024x768, as ``vs_freestyle.py``; the light of ``stage_times.py`` for the
   isophotes and shadows): stylekit's line time (``--profile`` total minus load) against
   Freestyle's own ``fs_lines_to_svg_s`` (its silhouettes, borders and creases only).

Both stylekits' bytecode is written first (:func:`common.compile_package`).  Needs
Blender (never in CI).  Writes SVGs and the JSON summary under ``benchmarks/out/``.

    python benchmarks/production.py [--repeat 3] [--skip-production] [--skip-kinds]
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
from common import MODELS, ROOT, SHARED, autocam, compile_package, median, table  # noqa: E402
from load import subdivided_bunny  # noqa: E402

HARNESS = SHARED / "peers" / "freestyle" / "run_freestyle.sh"
OUT = ROOT / "benchmarks" / "out"


def timed(cmd, env=None) -> tuple[float, float, str]:
    """Run ``cmd``; (wall seconds, peak RSS MiB of the child and its children, stderr)."""
    t0 = time.perf_counter()
    # cwd: never a checkout, whose stylekit/ would shadow the interpreter's (python -m
    # puts the working directory first on sys.path)
    p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                         env=env, cwd=OUT)
    err = p.stderr.read()
    _, status, usage = os.wait4(p.pid, 0)
    wall = time.perf_counter() - t0
    p.returncode = os.waitstatus_to_exitcode(status)
    if p.returncode != 0:
        raise RuntimeError(f"{cmd[0]} failed ({p.returncode}): {err[-800:]}")
    return wall, usage.ru_maxrss / 1024, err


def stylekit_cmd(model, cam, size, out, style=None, python=None):
    cmd = [python or sys.executable, "-m", "stylekit", "render", str(model), *cam, "--size",
           size, "-o", str(out), "--profile", "-q"]
    return cmd + (["--style", str(style)] if style else [])


def profile_rows(stderr: str) -> dict:
    return {k: float(v) for k, v in re.findall(r"^(\w+)\s.*?(\d+\.\d+)", stderr, re.M)}


def freestyle(model, cam, size, prefix):
    wall, peak, _ = timed(["bash", str(HARNESS), str(model), str(prefix), *cam,
                           "--size", size])
    lines = json.loads(Path(f"{prefix}.timing.json").read_text())["fs_lines_to_svg_s"]
    return wall, peak, lines


def rotated(items, k: int) -> list:
    """``items`` starting at index ``k`` (mod len), wrapping round."""
    items = list(items)
    k %= max(len(items), 1)
    return items[k:] + items[:k]


def production(repeat, env, before=None):
    model = subdivided_bunny(2, "ply")
    cam = autocam(model, "y")
    size = "1024x1024"
    styles = {"default": None, "ribbons-voting-mrf": ROOT / "benchmarks" /
              "ribbons-voting-mrf.style"}
    pythons = {"": None} if not before else {"": None, " (before)": before}
    runs = {name + tag: [] for name in styles for tag in pythons}
    fs_runs, loads = [], []
    variants = [(name, style, tag, py) for name, style in styles.items()
                for tag, py in pythons.items()]
    for k in range(repeat):
        loads.append(os.getloadavg()[0])
        # the run right after the harness's (1.6 GB freed) pays for the kernel's reclaim:
        # each round starts with the next variant, so no variant always takes that slot
        for name, style, tag, py in rotated(variants, k):
            wall, peak, err = timed(stylekit_cmd(model, cam, size,
                                                 OUT / f"prod_{name}{tag.strip()}.svg",
                                                 style, py), env)
            runs[name + tag].append((wall, peak, profile_rows(err)))
        fs_runs.append(freestyle(model, cam, size, OUT / "prod_freestyle"))
        print("round", runs, fs_runs[-1], file=sys.stderr)
    fs_wall = median([r[0] for r in fs_runs])
    rows, summary = [], {"faces": 1206528, "load_average": loads,
                         "freestyle": {"wall_s": fs_wall,
                                       "peak_mib": median([r[1] for r in fs_runs]),
                                       "lines_s": median([r[2] for r in fs_runs])}}
    for name, rs in runs.items():
        wall = median([r[0] for r in rs])
        peak = median([r[1] for r in rs])
        load = median([r[2]["load"] for r in rs])
        contours = median([r[2].get("contours", 0.0) for r in rs])
        summary[name] = {"wall_s": wall, "peak_mib": peak, "load_s": load,
                         "contours_s": contours, "ratio": wall / fs_wall}
        rows.append([f"stylekit, {name}", f"{wall:.2f}", f"{load:.3f}", f"{contours:.2f}",
                     f"{peak:.0f}", f"{wall / fs_wall:.2f}"])
    rows.append(["Freestyle harness", f"{fs_wall:.2f}", "", "",
                 f"{summary['freestyle']['peak_mib']:.0f}", "1.00"])
    print(f"\nbunny00 Loop-subdivided twice (1,206,528 faces, binary PLY), {size}, medians of "
          f"{repeat} interleaved runs, load average at each round "
          f"{', '.join(f'{x:.2f}' for x in loads)}:\n")
    print(table(["run", "whole process s", "load s", "contours s", "peak MiB",
                 "ratio to Freestyle"], rows))
    print(f"\n(Freestyle's own line time fs_lines_to_svg_s: "
          f"{summary['freestyle']['lines_s']:.2f} s)")
    return summary


def kinds(repeat, env, before=None):
    style = ROOT / "benchmarks" / "all-contours-voting.style"
    size = "1024x768"
    rows, summary = [], {}
    for model, up in (("bunny00.off", "y"), ("face000.ply", "y")):
        path = MODELS / model
        cam = autocam(path, up)
        ours, old, theirs, loads = [], [], [], []
        for k in range(repeat):
            loads.append(os.getloadavg()[0])
            for py, into in rotated(((sys.executable, ours), (before, old)), k):
                if py is None:
                    continue
                # isophotes and shadows need a light: stage_times.py's (Freestyle draws
                # neither)
                _, _, err = timed(stylekit_cmd(path, cam, size,
                                               OUT / f"kinds_{path.stem}.svg", style, py)
                                  + ["--light", "0.4,-0.6,1.0"], env)
                prof = profile_rows(err)
                into.append(prof["total"] - prof["load"])
            theirs.append(freestyle(path, cam, size, OUT / f"kinds_{path.stem}.freestyle")[2])
        o, t = median(ours), median(theirs)
        b = median(old) if old else float("nan")
        summary[model] = {"stylekit_lines_s": o, "fs_lines_to_svg_s": t, "ratio": o / t,
                          "before_lines_s": b, "before_ratio": b / t, "load_average": loads}
        rows.append([model, f"{b:.3f} ({b / t:.2f})", f"{o:.3f}", f"{t:.3f}", f"{o / t:.2f}",
                     ", ".join(f"{x:.2f}" for x in loads)])
        print(model, summary[model], file=sys.stderr)
    print(f"\nEvery contour kind + voting(20) against Freestyle's own line time, {size}, "
          f"medians of {repeat} interleaved runs:\n")
    print(table(["model", "before s (ratio)", "stylekit lines→SVG s (all kinds + voting)",
                 "Freestyle fs_lines_to_svg_s", "ratio", "load average"], rows))
    return summary


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--skip-production", action="store_true")
    ap.add_argument("--skip-kinds", action="store_true")
    ap.add_argument("--before", help="the Python of a venv with an earlier stylekit, run "
                                     "beside this one in the same rounds")
    a = ap.parse_args()
    OUT.mkdir(parents=True, exist_ok=True)
    env = dict(os.environ, STYLEKIT_DISABLE_PLUGIN_AUTOLOAD="1")
    before = a.before
    for python in (None, before) if before else (None,):
        compile_package(python)  # timed as a user's install runs: bytecode cached
    out = {}
    if not a.skip_production:
        out["production"] = production(a.repeat, env, before)
    if not a.skip_kinds:
        out["kinds"] = kinds(a.repeat, env, before)
    (OUT / "production.json").write_text(json.dumps(out, indent=2, sort_keys=True))


if __name__ == "__main__":
    main()
