"""Peak memory of whole ``stylekit render`` runs, per million faces.

Each run is a fresh interpreter (so one run's arrays and caches cannot hide in another's
peak) that calls ``stylekit.cli.main`` -- loading, every stage, writing the SVG -- and
reports its own peak resident set size (``resource.getrusage(RUSAGE_SELF).ru_maxrss``).
Scenes: unions of overlapping icospheres of about 0.25M, 0.5M and 1M faces written as one
binary PLY (the same layout as ``stage_times.py``: full of intersection curves), rendered
with the default style at 1024x768; and face000 at 100000x100000 px with the
``hidden-lines`` style.  The baseline row is the interpreter with stylekit and its
libraries imported and nothing rendered; "per M faces" is the peak above that baseline
divided by the face count in millions.

    python benchmarks/memory.py [--repeat 1] [--no-face000] [--before PYTHON]
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from common import MODELS, compile_package, median, table  # noqa: E402

#: Icosphere subdivision levels of each union (level L has 20 * 4**L faces).
UNIONS = (("icospheres 0.25M", (6, 6, 6)), ("icospheres 0.5M", (7, 6, 6)),
          ("icospheres 1M", (7, 7, 7)))

#: Runs in the child: render (or only import, for the baseline), then print the peak.
CHILD = r"""
import json, resource, sys, time
argv = json.loads(sys.argv[1])
t0 = time.perf_counter()
if argv:
    from stylekit.cli import main
    code = main(argv)
else:  # the baseline: what a render imports before it reads anything
    import numpy, scipy.sparse, embreex.rtcore_scene, stylekit.cli, stylekit.pipeline
    import stylekit.plugins.visibility.ray, stylekit.plugins.contours.intersections
    from stylekit.manager import load_manager
    load_manager()
    code = 0
peak_kib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss  # KiB on Linux
print(json.dumps({"code": code, "peak_mib": peak_kib / 1024,
                  "seconds": time.perf_counter() - t0}))
"""


def icosphere_union(levels, path: Path) -> int:
    """Write overlapping icospheres as one binary PLY; returns the face count."""
    import numpy as np
    import trimesh
    vs, fs, n = [], [], 0
    for i, lv in enumerate(levels):
        m = trimesh.creation.icosphere(subdivisions=lv)
        vs.append(np.asarray(m.vertices) + (0.8 * i, 0.0, 0.0))
        fs.append(np.asarray(m.faces) + n)
        n += len(m.vertices)
    union = trimesh.Trimesh(np.concatenate(vs), np.concatenate(fs), process=False)
    path.write_bytes(union.export(file_type="ply", encoding="binary"))
    return len(union.faces)


def run(argv: list, python: str | None = None) -> dict:
    """One fresh interpreter (``python``, default this one) running ``stylekit ARGV``:
    exit code, peak MiB, seconds.  Run from the temporary folder: ``-c`` puts the working
    directory first on sys.path, and a checkout there would shadow the interpreter's."""
    r = subprocess.run([python or sys.executable, "-c", CHILD, json.dumps(argv)],
                       capture_output=True, text=True, timeout=3600, cwd=tempfile.gettempdir())
    if r.returncode != 0:
        raise RuntimeError(f"stylekit {' '.join(argv)} failed:\n{r.stderr}")
    out = json.loads(r.stdout.strip().splitlines()[-1])
    if out["code"] != 0:
        raise RuntimeError(f"stylekit {' '.join(argv)} exited {out['code']}:\n{r.stderr}")
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=1, help="runs per scene (median)")
    ap.add_argument("--no-face000", action="store_true",
                    help="skip face000 at 100000x100000 px")
    ap.add_argument("--before", help="the Python of a venv with an earlier stylekit: each "
                                     "scene is also run with it, right after this one")
    a = ap.parse_args()
    for python in (None, a.before) if a.before else (None,):
        compile_package(python)  # as a user's install runs: bytecode cached

    def measure(argv, python=None):
        runs = [run(argv, python) for _ in range(a.repeat)]
        return median([r["peak_mib"] for r in runs]), median([r["seconds"] for r in runs])

    base, _ = measure([])
    old_base = measure([], a.before)[0] if a.before else None
    rows = [["baseline (imports only)", "0", f"{base:.0f}", "", ""]
            + ([f"{old_base:.0f}", ""] if a.before else [])]
    print(rows[-1], file=sys.stderr)
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        cases = []
        for name, levels in UNIONS:
            path = tmp / f"{name.split()[-1]}.ply"
            cases.append((name, icosphere_union(levels, path),
                          ["render", str(path), "-o", str(tmp / "out.svg")]))
        face000 = MODELS / "face000.ply"
        if not a.no_face000 and face000.exists():
            from stylekit.io.meshes import load_mesh
            faces = sum(len(m.faces) for m in load_mesh(face000).meshes)
            cases.append(("face000, 100000x100000, hidden-lines", faces,
                          ["render", str(face000), "-o", str(tmp / "out.svg"), "--size",
                           "100000x100000", "--style", "hidden-lines"]))
        for name, faces, argv in cases:
            peak, seconds = measure(argv)
            rows.append([name, f"{faces:,}", f"{peak:.0f}",
                         f"{(peak - base) / (faces / 1e6):.0f}", f"{seconds:.1f}"])
            if a.before:
                old, _ = measure(argv, a.before)
                rows[-1] += [f"{old:.0f}", f"{(old - old_base) / (faces / 1e6):.0f}"]
            print(rows[-1], file=sys.stderr)
    print(f"Peak resident memory of one `stylekit render` process (median of {a.repeat}), "
          f"load average {os.getloadavg()[0]:.2f}:\n")
    print(table(["scene", "faces", "peak MiB", "MiB per M faces above baseline", "wall s"]
                + (["before: peak MiB", "before: per M faces"] if a.before else []), rows))


if __name__ == "__main__":
    main()
