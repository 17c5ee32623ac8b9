"""Temporal coherence and speed of ribbon orientation: ``mrf`` against ``projected``.

Sequences (issue 10): the shared faerie run (6 frames, played forth and back: 12), the
elephant twisting and bending 60 frames each (procedural, eased), and a knot2 turntable (60
frames).  Both orientations render the same frames side by side in one run with
``voting`` visibility and the three trims; per sequence:

- flips: of the contour points matched between consecutive frames through the mesh
  motion (face + barycentric back-references), the fraction whose side flips, per frame
  (mean and worst frame);
- far side: of the silhouette points, the fraction whose outside (+normal) lies on the
  background or a farther surface (ray cast 2 px out); "decidable": of the points where
  one side at least does (where a leg presses on the body, neither side is far);
- disagree: within each connected curve group, the fraction of neighbouring points whose
  normals disagree (dot < 0);
- seconds per frame (median), frame 1 and later frames, and per stage (mrf only).

Usage: python benchmarks/coherence.py [--frames 60] [--size 1024x1024] [--sequences ...]
"""
from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import MODELS, ROOT, table  # noqa: E402

#: the measured setup, fixed: chain's defaults have changed (issue 21: the outline chained,
#: pieces snapped); the table compares orientations on the chaining it always had
STYLE = """style "coherence-{orientation}"
pipeline {{
  contours: silhouette, border, intersection
  visibility: voting
  chaining: chain(outline = off, snap = 0px, junction_angle = 180deg)
  orientation: {orientation}
  trimming: medial_axis, depth, tjunction
}}
layer ribbons {{
  select kind in {{silhouette, intersection}}
  ribbon outside width 4px color #222222
}}
"""


def sequences(n: int) -> dict:
    """name -> keyword arguments of stylekit.animate."""
    from stylekit.animation.motion import Bend, Turntable, Twist
    return {
        "faerie": {"frames_or_model": faerie_frames(), "up": (0, 0, 1)},  # MANIFEST: z
        "elephant-twist": {"frames_or_model": str(MODELS / "elephant.off"),
                           "motion": Twist(90), "frames": n, "up": (0, 0, 1)},
        "elephant-bend": {"frames_or_model": str(MODELS / "elephant.off"),
                          "motion": Bend(60), "frames": n, "up": (0, 0, 1)},
        "knot2-turntable": {"frames_or_model": str(MODELS / "knot2.off"),
                            "motion": Turntable(360), "frames": n, "up": (0, 1, 0)},
        # issue 24: the Blender corpus' USD stage, 12 time codes through its own camera,
        # the character refined two levels (not in the default list: 12 frames, no n)
        "blender-usd": {"frames_or_model": str(ROOT / "tests/data/blender/shot.usda"),
                        "subdivide": 2},
    }


def faerie_frames() -> list:
    """The faerie's six run keyframes played forth and back (0 1 .. 5 5 .. 1 0), as
    in-memory frames (each a list of meshes, read as the loader reads files: not welded).
    A list of file paths would be put in the order of the numbers in their names
    (``stylekit.animate``'s documented order), which plays every keyframe twice in a row
    (0 0 1 1 ..) instead of the loop."""
    from stylekit.io.meshes import load_mesh
    files = sorted((MODELS / "sequences" / "faerie_run").glob("faerie_*.obj"))
    frames = [list(load_mesh(f, weld=False).meshes) for f in files]
    return frames + frames[::-1]


def neighbour_disagreement(curves) -> float:
    """Fraction of consecutive point pairs along curves whose normals point apart."""
    if curves is None or curves.n_points < 2 or "normal" not in curves.attrs:
        return float("nan")
    cid = curves.curve_of_point()
    a = np.flatnonzero(cid[1:] == cid[:-1])
    n = curves.attrs["normal"]
    dots = np.einsum("ij,ij->i", n[a], n[a + 1])
    return float(np.mean(dots < 0)) if len(a) else float("nan")


def run_one(name: str, kw: dict, orientation: str, size, tmp: Path) -> dict:
    import stylekit
    from stylekit.plugins.orientation.coherence import far_side_fraction, side_flip_fraction
    style = tmp / f"{orientation}.style"
    style.write_text(STYLE.format(orientation=orientation))
    prev = {"result": None}
    flips, far, decided, disagree = [], [], [], []

    def on_frame(i, scene, frame):
        if prev["result"] is not None:
            flips.append(side_flip_fraction(prev["result"], frame, scene))
        oriented = frame.stages.get("orientation")
        far.append(far_side_fraction(scene, oriented))
        decided.append(far_side_fraction(scene, oriented, decided_only=True))
        disagree.append(neighbour_disagreement(oriented))
        prev["result"] = frame

    res = stylekit.animate(out_dir=tmp / f"{name}-{orientation}", style=str(style),
                           lights=[(-1, 1, 1)], size=size, on_frame=on_frame, **kw)
    times = list(res.frame_seconds)
    return {"flips_mean": float(np.nanmean(flips)) if flips else float("nan"),
            "flips_max": float(np.nanmax(flips)) if flips else float("nan"),
            "far_side": float(np.nanmean(far)), "far_decided": float(np.nanmean(decided)),
            "disagree": float(np.nanmean(disagree)),
            "first_frame": times[0], "later_frames": statistics.median(times[1:]),
            "frames": len(times)}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=60)
    ap.add_argument("--size", default="1024x1024")
    ap.add_argument("--sequences", default="faerie,elephant-twist,elephant-bend,knot2-turntable")
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "out" / "coherence"))
    a = ap.parse_args()
    size = tuple(int(v) for v in a.size.split("x"))
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp())
    seqs = sequences(a.frames)
    rows, results = [], {}
    for name in a.sequences.split(","):
        cell = {o: run_one(name, seqs[name], o, size, tmp) for o in ("mrf", "projected")}
        results[name] = cell
        m, p = cell["mrf"], cell["projected"]
        rows.append([name, m["frames"],
                     f"{100 * m['flips_mean']:.3f} % (max {100 * m['flips_max']:.2f})",
                     f"{100 * p['flips_mean']:.3f} % (max {100 * p['flips_max']:.2f})",
                     f"{100 * m['far_side']:.2f} %", f"{100 * p['far_side']:.2f} %",
                     f"{100 * m['far_decided']:.2f} %", f"{100 * p['far_decided']:.2f} %",
                     f"{100 * m['disagree']:.3f} %", f"{m['first_frame']:.3f}",
                     f"{m['later_frames']:.3f}", f"{p['later_frames']:.3f}"])
        print(name, json.dumps(cell), file=sys.stderr)
    (out / "coherence.json").write_text(json.dumps(results, indent=2, sort_keys=True))
    print(f"Ribbon side coherence ({a.size}, voting + trims, light upper left):\n")
    print(table(["sequence", "frames", "flips mrf", "flips projected", "far side mrf",
                 "far side projected", "decidable far side mrf",
                 "decidable far side projected", "neighbours disagree (mrf)", "frame 1 s (mrf)",
                 "later frames s (mrf)", "later frames s (projected)"], rows))


if __name__ == "__main__":
    main()
