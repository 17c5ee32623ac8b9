"""Mesh loading, step by step, at production scale: how fast ``load_mesh`` reads big files.

Models: bunny00 Loop-subdivided once (301,632 faces) and twice (1,206,528 faces) with
``trimesh.remesh.subdivide_loop`` (deterministic: same input, same mesh), written as binary
PLY, binary STL, OBJ and OFF and cached under ``benchmarks/out/`` (:func:`subdivided_bunny`
rebuilds a file when it is missing).  Each step of :func:`stylekit.io.meshes.load_mesh` is
timed on its own (read the bytes, parse, weld, degenerate/duplicate faces, winding check)
and the whole call; medians of ``--repeat`` runs, one core, in process.  A numpy
``frombuffer`` + ``copy`` of the same bytes is the memory-speed yardstick.

    python benchmarks/load.py [--repeat 5] [--levels 1,2] [--formats ply,stl,obj,off]
                              [--before PYTHON]
"""
from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from common import MODELS, ROOT, median, table  # noqa: E402

from stylekit.io import meshes as mio  # noqa: E402

OUT = ROOT / "benchmarks" / "out"


def subdivided_bunny(levels: int, fmt: str = "ply") -> Path:
    """bunny00 Loop-subdivided ``levels`` times, cached as ``benchmarks/out/bunny00_subN.FMT``
    (binary PLY/STL, text OBJ/OFF).  Returns the path."""
    OUT.mkdir(parents=True, exist_ok=True)
    path = OUT / f"bunny00_sub{levels}.{fmt}"
    if path.exists():
        return path
    import trimesh
    from trimesh.remesh import subdivide_loop

    m = mio.load_mesh(MODELS / "bunny00.off").meshes[0]
    v, f = subdivide_loop(m.vertices, m.faces, iterations=levels)
    mesh = trimesh.Trimesh(v, f, process=False)
    data = mesh.export(file_type=fmt, **({"encoding": "binary"} if fmt == "ply" else {}))
    tmp = path.with_suffix(".tmp")
    tmp.write_bytes(data if isinstance(data, bytes) else data.encode())
    os.replace(tmp, path)
    return path


def steps(path: Path) -> dict:
    """Seconds of each loading step on ``path`` (one run)."""
    out = {}
    t0 = time.perf_counter()
    data = path.read_bytes()
    t1 = time.perf_counter()
    raw = {".ply": mio._read_ply, ".stl": mio._read_stl, ".obj": mio._read_obj,
           ".off": mio._read_off}[path.suffix](path, data)[0]
    t2 = time.perf_counter()
    v = np.asarray(raw.vertices, np.float64).reshape(-1, 3)
    f = np.asarray(raw.faces, np.int64).reshape(-1, 3)
    v, f, _ = mio._weld(v, f, None)
    t3 = time.perf_counter()
    drop_deg, drop_dup, et = mio._bad_faces(v, f)  # builds the edge table too
    drop = drop_deg | drop_dup
    if drop.any():
        f, et = f[~drop], None
    t4 = time.perf_counter()
    mio._check_winding(path, "", v, f, True, [], et)
    t5 = time.perf_counter()
    out.update(read=t1 - t0, parse=t2 - t1, weld=t3 - t2, bad_faces=t4 - t3, winding=t5 - t4)
    t0, c0 = time.perf_counter(), time.process_time()
    loaded = mio.load_mesh(path)
    out["load_mesh"] = time.perf_counter() - t0
    # CPU seconds too: on a machine shared with other jobs the wall time also counts the
    # time this process waited for a core (one thread: CPU = wall on an idle machine)
    out["load_mesh_cpu"] = time.process_time() - c0
    out["faces"] = sum(len(m.faces) for m in loaded.meshes)
    t0 = time.perf_counter()
    np.frombuffer(data, np.uint8).copy()
    out["memcpy"] = time.perf_counter() - t0
    return out


#: Runs in a child (``--before``): median seconds of ``load_mesh`` on each file given.
CHILD = r"""
import json, statistics, sys, time
from stylekit.io.meshes import load_mesh
out = {}
for path in sys.argv[2:]:
    ts, cs = [], []
    for _ in range(int(sys.argv[1])):
        t0, c0 = time.perf_counter(), time.process_time()
        load_mesh(path)
        ts.append(time.perf_counter() - t0)
        cs.append(time.process_time() - c0)
    out[path] = (statistics.median(ts), statistics.median(cs))
print(json.dumps(out))
"""


def before_times(python: str, paths: list, repeat: int) -> dict:
    """Median ``load_mesh`` (wall, CPU) seconds per file with another interpreter's
    stylekit."""
    import json
    import subprocess
    r = subprocess.run([python, "-c", CHILD, str(repeat), *map(str, paths)],
                       capture_output=True, text=True, check=True, cwd=OUT)
    return json.loads(r.stdout.strip().splitlines()[-1])


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--levels", default="1,2")
    ap.add_argument("--formats", default="ply,stl,obj,off")
    ap.add_argument("--before", help="the Python of a venv with an earlier stylekit: its "
                                     "load_mesh is timed on the same files, file by file "
                                     "right after this one's")
    a = ap.parse_args()
    cols = ["read", "parse", "weld", "bad_faces", "winding", "load_mesh", "load_mesh_cpu",
            "memcpy"]
    rows = []
    for lv in (int(x) for x in a.levels.split(",")):
        for fmt in a.formats.split(","):
            path = subdivided_bunny(lv, fmt)
            runs = [steps(path) for _ in range(a.repeat)]
            med = {c: median([r[c] for r in runs]) for c in cols}
            faces = runs[0]["faces"]
            old = before_times(a.before, [path], a.repeat)[str(path)] if a.before else None
            rows.append([path.name, f"{faces:,}", f"{path.stat().st_size / 1e6:.0f}"]
                        + [f"{med[c]:.3f}" for c in cols]
                        + [f"{faces / med['load_mesh_cpu'] / 1e6:.1f}"]
                        + ([f"{old[0]:.3f}", f"{old[1]:.3f}"] if a.before else []))
            print(rows[-1], file=sys.stderr)
    print(f"Loading, medians of {a.repeat} runs, seconds, one core, load average "
          f"{os.getloadavg()[0]:.2f} (numpy {np.__version__}):\n")
    print(table(["file", "faces", "MB", *cols, "M faces/CPU s"]
                + (["load_mesh before", "load_mesh CPU before"] if a.before else []), rows))


if __name__ == "__main__":
    main()
