"""Speed of ``--subdivide``: a 5K-quad character refined two levels.

    python benchmarks/subdivision.py [--repeat 5]

The character is the Blender corpus' control cage (tests/data/blender/shot.json: the
body and the arm, quads and two pentagons, plus the arm mirrored to the other side)
refined by stylekit's Catmull–Clark itself to ~5K quads (body 3 levels, arms 4): 5344
quads.  Timed, median of ``--repeat`` runs, side
by side in one run:

- stylekit Catmull–Clark, 2 levels on the quads (``stylekit.geometry.subdivision``);
- stylekit Loop, 2 levels on the same cage fan-triangulated (10432 triangles);
- baseline: ``trimesh.remesh.subdivide_loop``, 2 levels on the same triangles;
- baseline: pymeshlab's ``meshing_surface_subdivision_catmull_clark``, 2 levels on the
  same triangles (pymeshlab keeps no quads: it refines the triangulated cage);
- the whole ``--subdivide 2`` render path's loading share: ``load_mesh`` of the cage as
  an OBJ of quads with and without ``subdivide=2``.
"""
from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import ROOT, median, table  # noqa: E402


def character():
    """(points, counts, indices) of the ~5K-quad character."""
    from stylekit.geometry.subdivision import catmull_clark
    shot = json.loads((ROOT / "tests/data/blender/shot.json").read_text())
    parts = []
    for name, levels, frame_key in (("Body", 3, "Body"), ("Arm", 4, "Arm")):
        src = shot[name]
        m = np.asarray(shot["frames"][0][frame_key])
        p = np.asarray(src["points"]) @ m[:3, :3].T + m[:3, 3]
        r = catmull_clark(p, src["counts"], src["indices"], levels)
        parts.append((r.points, r.faces))
        if name == "Arm":  # the other arm: mirrored through the body's x, wound back
            cx = np.asarray(shot["frames"][0]["Body"])[0, 3]
            parts.append((r.points * [-1, 1, 1] + [2 * cx, 0, 0], r.faces[:, ::-1]))
    v0, pts, quads = 0, [], []
    for p, q in parts:
        pts.append(p)
        quads.append(q + v0)
        v0 += len(p)
    quads = np.concatenate(quads)
    return np.concatenate(pts), np.full(len(quads), 4), quads.ravel()


class quiet_stdout:
    """Silence file descriptor 1 (C++ libraries print there) for a ``with`` block."""

    def __enter__(self):
        import os
        sys.stdout.flush()
        self.saved = os.dup(1)
        self.null = os.open(os.devnull, os.O_WRONLY)
        os.dup2(self.null, 1)

    def __exit__(self, *exc):
        import os
        os.dup2(self.saved, 1)
        os.close(self.null)
        os.close(self.saved)


def timed(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return median(times)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    import pymeshlab
    import trimesh

    from stylekit.geometry.subdivision import catmull_clark, loop, triangulate
    from stylekit.io.meshes import load_mesh
    pts, counts, idx = character()
    tris, _ = triangulate(counts, idx)
    rows = []
    cc = catmull_clark(pts, counts, idx, 2)
    rows.append(("stylekit Catmull-Clark (quads)", f"{len(counts)} quads", f"{len(cc.faces)} quads",
                 timed(lambda: catmull_clark(pts, counts, idx, 2), args.repeat)))
    lp = loop(pts, tris, 2)
    rows.append(("stylekit Loop (triangles)", f"{len(tris)} tris", f"{len(lp.faces)} tris",
                 timed(lambda: loop(pts, tris, 2), args.repeat)))
    tv, tf = trimesh.remesh.subdivide_loop(pts, tris, iterations=2)
    rows.append(("trimesh subdivide_loop (baseline)", f"{len(tris)} tris", f"{len(tf)} tris",
                 timed(lambda: trimesh.remesh.subdivide_loop(pts, tris, iterations=2),
                       args.repeat)))

    def meshlab(which):
        def run():
            with quiet_stdout():  # its C++ side prints a line per step
                ms = pymeshlab.MeshSet()
                ms.add_mesh(pymeshlab.Mesh(pts, tris))
                if which == "cc":
                    ms.meshing_surface_subdivision_catmull_clark(iterations=2)
                else:
                    ms.meshing_surface_subdivision_loop(
                        iterations=2, threshold=pymeshlab.PercentageValue(0.0))
                return ms.current_mesh().face_number()
        return run
    rows.append(("pymeshlab Catmull-Clark (baseline)", f"{len(tris)} tris",
                 f"{meshlab('cc')()} tris", timed(meshlab("cc"), args.repeat)))
    rows.append(("pymeshlab Loop (baseline)", f"{len(tris)} tris",
                 f"{meshlab('loop')()} tris", timed(meshlab("loop"), args.repeat)))
    with tempfile.TemporaryDirectory() as tmp:
        obj = Path(tmp) / "character.obj"
        q = idx.reshape(-1, 4) + 1
        obj.write_text("\n".join([f"v {float(x)!r} {float(y)!r} {float(z)!r}"
                                  for x, y, z in pts]
                                 + [f"f {a} {b} {c} {d}" for a, b, c, d in q]) + "\n")
        n0 = len(load_mesh(obj).meshes[0].faces)
        n2 = len(load_mesh(obj, subdivide=2).meshes[0].faces)
        rows.append(("load_mesh OBJ", f"{len(counts)} quads", f"{n0} tris",
                     timed(lambda: load_mesh(obj), args.repeat)))
        rows.append(("load_mesh OBJ, subdivide=2", f"{len(counts)} quads", f"{n2} tris",
                     timed(lambda: load_mesh(obj, subdivide=2), args.repeat)))
    print(table(["what", "in", "out", "median s"],
                [(a, b, c, f"{t:.4f}") for a, b, c, t in rows]))


if __name__ == "__main__":
    main()
