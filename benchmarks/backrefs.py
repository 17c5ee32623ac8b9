"""Share of curve points whose back-references are wrong, after every stage.

    python benchmarks/backrefs.py [--model bunny00.off] [--style FILE]

Default: bunny00 with ``contours: silhouette, smooth_silhouette, crease, border``,
``visibility: voting``, ``cleanup: pixar`` (issue 9's measurement).  A point is wrong
when it breaks the invariant of :mod:`stylekit.geometry.surface` (not on its ``face`` at
its ``bary``, not on ``face2``, not on ``edge`` at ``t``, not at ``vertex``); the worst
``face`` error is reported as a fraction of the bounding-box diagonal.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from common import MODELS, UP  # noqa: E402

STYLE = """style "backrefs"
pipeline {
  contours: silhouette, smooth_silhouette, crease, border
  visibility: voting
  cleanup: pixar
  chaining: chain
}
layer ink { stroke color black width 1px }
"""
AXES = {"x": (1.0, 0.0, 0.0), "y": (0.0, 1.0, 0.0), "z": (0.0, 0.0, 1.0)}


def main():
    from stylekit.model.camera import frame_sphere
    from stylekit.model.curves import Curves
    from stylekit.dsl.load import load_style, load_style_text
    from stylekit.geometry.surface import back_reference_errors
    from stylekit.io.meshes import load_mesh
    from stylekit.manager import load_manager
    from stylekit.pipeline import render_frame
    from stylekit.plugins.observers import StageObserver
    from stylekit.model.scene import Scene

    ap = argparse.ArgumentParser()
    ap.add_argument("--model", default="bunny00.off")
    ap.add_argument("--style", help="a .style file or built-in name (default: issue 9's)")
    a = ap.parse_args()

    rows = []

    class Check(StageObserver):
        def observe(self, stage, choices, seconds, result):
            if isinstance(result, Curves) and result.n_points:
                rows.append((stage, result))

    mgr = load_manager(autoload=False, extra_objects=[Check()])
    style = load_style(a.style, mgr.registry) if a.style else \
        load_style_text(STYLE, mgr.registry)
    meshes = load_mesh(MODELS / a.model).meshes
    probe = Scene(meshes, None)
    c, r = probe.bounding_sphere()
    scene = Scene(meshes, frame_sphere(c, r, up=AXES[UP[a.model]], size=(1024, 1024)))
    render_frame(scene, style, mgr)
    diag = float(np.linalg.norm(np.diff(scene.bounds(), axis=0)))
    print("| stage | points | wrong face/bary | wrong face2 | wrong edge/t | wrong vertex | "
          "any wrong | worst face error (of diagonal) | no face (-1) |")
    print("|---|---|---|---|---|---|---|---|---|")
    for stage, cur in rows:
        err = back_reference_errors(cur, scene)
        anyw = np.zeros(cur.n_points, bool)
        for v in err.values():
            anyw |= v
        worst = 0.0
        f = cur.attrs.get("face")
        if f is not None and err.get("face", np.zeros(0)).any():
            i = np.flatnonzero(err["face"] & (f >= 0))
            # how far the point is from where its face + bary put it
            V, F = scene.vertices, scene.faces
            b = cur.attrs["bary"][i]
            q = np.einsum("mk,mkj->mj", np.nan_to_num(b), V[F[f[i]]])
            worst = float(np.max(np.linalg.norm(q - cur.points[i], axis=1))) / diag
        pct = {k: f"{100 * v.mean():.1f} %" for k, v in err.items()}
        print(f"| {stage} | {cur.n_points} | {pct.get('face', '-')} | {pct.get('face2', '-')} "
              f"| {pct.get('edge', '-')} | {pct.get('vertex', '-')} | "
              f"{100 * anyw.mean():.1f} % | {worst:.2e} | "
              f"{100 * np.mean(cur.attrs.get('face', np.zeros(1)) < 0):.1f} % |")


if __name__ == "__main__":
    main()
