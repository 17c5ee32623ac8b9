"""Suggestive contours with each curvature estimator, compared on every shared model and
against analytic curvature.

    python benchmarks/curvature_compare.py [--out DIR] [--repeat 5] [--only bunny00.off ...]
                                           [--no-analytic]

**Shared models.**  For each model (default framing as ``benchmarks/outputs.py``:
``frame_sphere`` over the bounding sphere, the model's up axis, 1024x768) it renders
suggestive contours only (visibility ``ray``, 1 px strokes) with ``curvature =
rusinkiewicz`` and with ``curvature = pymeshlab``, and scores the first against the
second as reference: both drawings' paths are densified every 0.1 px, a point matches
when a point of the other drawing lies within the tolerance, precision is the matched
share of the rusinkiewicz points, recall that of the pymeshlab points (so both are
length-weighted).

The curvature step is timed alone (the estimator on the front-facing vertices, as the
generator calls it, on a fresh scene each time with the shared data -- edges, vertex
normals, the front mask -- built beforehand), alternating the two estimators, median of
``--repeat``.  pymeshlab's worker pool is warmed up first, so its times are those of a
reused pool (the first call in a process also starts the pool: about 0.5-1 s here).

**Analytic.**  A height field z = f(x, y) (an egg crate plus a tilted long wave,
wavelength 1) meshed at several resolutions (vertices jittered in the plane, optionally
noise along z), seen from above at 50 degrees: suggestive contours from each estimator
are scored against those of the analytic radial curvature, drawn by the same generator
code (``suggestive_lines``) through the same pipeline.  Also the median error of the
radial curvature at the vertices, relative to the field's curvature scale (95th
percentile of |k|).

Prints Markdown tables; ``--out`` also writes the SVGs.
"""
from __future__ import annotations

import argparse
import re
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from common import MODELS, UP, median, table  # noqa: E402

from stylekit import hookimpl  # noqa: E402

AXES = {"x": (1.0, 0.0, 0.0), "y": (0.0, 1.0, 0.0), "z": (0.0, 0.0, 1.0)}
ESTIMATORS = ("rusinkiewicz", "pymeshlab")
STYLE = ('style "suggestive-{0}" pipeline {{ contours: suggestive(curvature = {0}) '
         'visibility: ray }} layer ink {{ stroke width 1px }}')


def svg_points(text: str, step: float = 0.1) -> tuple[np.ndarray, int]:
    """(N, 2) points every ``step`` px along every path of a stylekit SVG (M/L/Z paths),
    and the number of paths."""
    out, n = [np.zeros((0, 2))], 0
    for d in re.findall(r'<path d="([^"]*)"', text):
        n += 1
        p = np.array([float(x) for x in re.findall(r"-?\d+(?:\.\d+)?", d)]).reshape(-1, 2)
        if d.rstrip().endswith("Z"):
            p = np.vstack([p, p[:1]])
        seg = np.diff(p, axis=0)
        k = np.maximum(1, np.ceil(np.linalg.norm(seg, axis=1) / step)).astype(int)
        owner = np.repeat(np.arange(len(seg)), k)
        frac = (np.arange(k.sum()) - np.repeat(np.cumsum(k) - k, k)) / np.repeat(k, k)
        out.append(np.vstack([p[owner] + frac[:, None] * seg[owner], p[-1:]]))
    return np.vstack(out), n


def f1(cand: np.ndarray, ref: np.ndarray, tol: float) -> float:
    """Length-weighted F1 of candidate points against reference points within ``tol``."""
    from scipy.spatial import cKDTree
    if len(cand) == 0 or len(ref) == 0:
        return 1.0 if len(cand) == len(ref) else 0.0
    p = float(np.mean(cKDTree(ref).query(cand, distance_upper_bound=tol)[0] <= tol))
    r = float(np.mean(cKDTree(cand).query(ref, distance_upper_bound=tol)[0] <= tol))
    return 0.0 if p + r == 0 else 2 * p * r / (p + r)


def curvature_seconds(meshes, cam, estimator: str) -> float:
    """Seconds of the curvature step alone on a fresh scene (shared data built first)."""
    from stylekit.geometry.topology import edges, vertex_normals
    from stylekit.plugins.contours.suggestive import _front_vertices, principal_curvatures
    from stylekit.model.scene import Scene
    scene = Scene(meshes, cam)
    wanted = _front_vertices(scene)
    edges(scene)
    vertex_normals(scene)
    t0 = time.perf_counter()
    principal_curvatures(scene, wanted, estimator)
    return time.perf_counter() - t0


def _field(x, y):
    """An egg crate plus a tilted long wave (wavelength 1) and its derivatives:
    f, fx, fy, fxx, fxy, fyy."""
    w = 2 * np.pi
    A, B, a, b = 0.25 / w, 0.15 / w, 0.7 * w, 0.3 * w
    sx, cx, sy, cy = np.sin(w * x), np.cos(w * x), np.sin(w * y), np.cos(w * y)
    sl, cl = np.sin(a * x + b * y), np.cos(a * x + b * y)
    return (A * sx * sy + B * cl, A * w * cx * sy - B * a * sl, A * w * sx * cy - B * b * sl,
            -A * w * w * sx * sy - B * a * a * cl, A * w * w * cx * cy - B * a * b * cl,
            -A * w * w * sx * sy - B * b * b * cl)


def analytic_radial_curvature(points: np.ndarray, eye: np.ndarray) -> np.ndarray:
    """(V,) radial curvature of the height field at points (V, 3) seen from ``eye``, in
    stylekit's sign (positive where the surface bends away from its upward normal)."""
    _, p, q, r, s, t = _field(points[:, 0], points[:, 1])
    W = np.sqrt(1 + p * p + q * q)
    n = np.stack([-p, -q, np.ones_like(p)], 1) / W[:, None]
    first = np.stack([1 + p * p, p * q, p * q, 1 + q * q], 1).reshape(-1, 2, 2)
    second = np.stack([r, s, s, t], 1).reshape(-1, 2, 2) / W[:, None, None]
    # the shape operator's normal curvature along a tangent a (parameter coordinates) is
    # a.II.a / a.I.a: evaluate it at the projected view direction directly
    v = eye - points
    w = v - np.einsum("ij,ij->i", v, n)[:, None] * n
    a = w[:, :2]  # tangent (a0, a1, a0 p + a1 q) -> parameters (a0, a1)
    return -(np.einsum("ni,nij,nj->n", a, second, a) / np.einsum("ni,nij,nj->n", a, first, a))


def _field_mesh(per_wave: int, noise: float, half: float = 4.0, seed: int = 0):
    rng = np.random.default_rng(seed)
    h = 1.0 / per_wave
    n = int(round(2 * half / h)) + 1
    xs = np.linspace(-half, half, n)
    X, Y = np.meshgrid(xs, xs, indexing="ij")
    inner = (np.abs(X) < half - h) & (np.abs(Y) < half - h)
    X = X + 0.5 * h * (rng.random(X.shape) - 0.5) * inner
    Y = Y + 0.5 * h * (rng.random(Y.shape) - 0.5) * inner
    Z = _field(X, Y)[0] + noise * h * rng.standard_normal(X.shape)
    i, j = np.meshgrid(np.arange(n - 1), np.arange(n - 1), indexing="ij")
    a = (i * n + j).ravel()
    alt = ((i + j) % 2 == 0).ravel()[:, None]  # alternate the diagonals: no favoured one
    f1 = np.where(alt, np.stack([a, a + n, a + n + 1], 1), np.stack([a, a + n, a + 1], 1))
    f2 = np.where(alt, np.stack([a, a + n + 1, a + 1], 1),
                  np.stack([a + 1, a + n, a + n + 1], 1))
    return np.stack([X.ravel(), Y.ravel(), Z.ravel()], 1), np.r_[f1, f2]


def _analytic_lines(ctx, _data, min_derivative):
    """The suggestive generator's lines, fed the analytic radial curvature."""
    from stylekit.plugins.contours.suggestive import _front_vertices, suggestive_lines
    scene = ctx.scene
    kr = analytic_radial_curvature(scene.vertices, scene.camera.eye_array)
    return suggestive_lines(scene, np.where(_front_vertices(scene), kr, np.nan),
                            min_derivative)


class _AnalyticPlugin:
    """Registers ``suggestive_analytic`` (contours) for this benchmark's height field."""

    @hookimpl
    def stylekit_register_algorithms(self):
        from stylekit.plugins.contours.edges import EDGE_ATTRS
        from stylekit.registry import Algorithm, Param
        return [Algorithm("contours", "suggestive_analytic", _analytic_lines,
                          (Param("min_derivative", "float", 0.0),),
                          "suggestive contours of the benchmark's analytic height field",
                          EDGE_ATTRS)]


def analytic_rows(out: Path | None) -> list:
    from stylekit.model.camera import Camera
    from stylekit.dsl.load import load_style_text
    from stylekit.manager import load_manager
    from stylekit.pipeline import render_frame
    from stylekit.plugins.contours.suggestive import radial_curvature
    from stylekit.model.scene import Mesh, Scene

    mgr = load_manager(autoload=False, extra_objects=[_AnalyticPlugin()])
    contours = {e: f"suggestive(curvature = {e})" for e in ESTIMATORS}
    contours["analytic"] = "suggestive_analytic"
    styles = {k: load_style_text(f'style "s" pipeline {{ contours: {c} visibility: ray }} '
                                 f'layer ink {{ stroke width 1px }}', mgr.registry, "s.style")
              for k, c in contours.items()}
    cam = Camera((0.0, -2.2, 2.6), (0.0, 0.0, 0.0), (0, 0, 1), 40.0, 1024, 768)
    rows = []
    for per_wave, noise in ((6, 0.0), (12, 0.0), (24, 0.0), (12, 0.02), (12, 0.05)):
        V, F = _field_mesh(per_wave, noise)
        mesh = Mesh("field", V, F)
        pts, paths, kr_err = {}, {}, {}
        for k, st in styles.items():
            text = render_frame(Scene([mesh], cam), st, mgr).text
            pts[k], paths[k] = svg_points(text)
            if out:
                (out / f"field{per_wave}-{noise:g}__{k}.svg").write_text(text)
        truth = analytic_radial_curvature(V, cam.eye_array)
        inner = (np.abs(V[:, 0]) < 3.5) & (np.abs(V[:, 1]) < 3.5)
        scale = np.percentile(np.abs(truth[inner]), 95)
        for e in ESTIMATORS:
            kr = radial_curvature(Scene([mesh], cam), None, e)
            kr_err[e] = np.median(np.abs(kr - truth)[inner]) / scale
        row = [per_wave, f"{noise:g}", f"{len(F):,}", paths["analytic"]]
        row += [paths[e] for e in ESTIMATORS]
        for e in ESTIMATORS:
            row += [f"{f1(pts[e], pts['analytic'], 0.5):.3f}",
                    f"{f1(pts[e], pts['analytic'], 1.5):.3f}"]
        row += [f"{kr_err[e]:.3f}" for e in ESTIMATORS]
        rows.append(row)
        print(f"done field {per_wave} {noise:g}", file=sys.stderr, flush=True)
    return rows


def main() -> int:
    from stylekit.model.camera import frame_sphere
    from stylekit.dsl.load import load_style_text
    from stylekit.io.meshes import load_mesh
    from stylekit.manager import load_manager
    from stylekit.pipeline import render_frame
    from stylekit.model.scene import Scene

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, help="write both SVGs per model here")
    ap.add_argument("--repeat", type=int, default=5, help="timing runs per estimator")
    ap.add_argument("--only", nargs="*", help="model file names")
    ap.add_argument("--no-analytic", action="store_true", help="skip the height fields")
    a = ap.parse_args()
    mgr = load_manager(autoload=False)
    styles = {e: load_style_text(STYLE.format(e), mgr.registry, f"{e}.style")
              for e in ESTIMATORS}
    if a.out:
        a.out.mkdir(parents=True, exist_ok=True)
    warm = False
    rows = []
    for model, up in UP.items():
        if a.only and model not in a.only:
            continue
        meshes = load_mesh(MODELS / model).meshes
        c, r = Scene(meshes, None).bounding_sphere()
        cam = frame_sphere(c, r, up=AXES[up], size=(1024, 768))
        if not warm:  # start pymeshlab's worker pool outside the timings
            curvature_seconds(meshes, cam, "pymeshlab")
            warm = True
        texts, points, paths = {}, {}, {}
        for e in ESTIMATORS:
            texts[e] = render_frame(Scene(meshes, cam), styles[e], mgr).text
            points[e], paths[e] = svg_points(texts[e])
            if a.out:
                (a.out / f"{Path(model).stem}__{e}.svg").write_text(texts[e])
        times = {e: [] for e in ESTIMATORS}
        for _ in range(a.repeat):  # alternating, so machine load hits both alike
            for e in ESTIMATORS:
                times[e].append(curvature_seconds(meshes, cam, e))
        faces = sum(len(m.faces) for m in meshes)
        ref, cand = points["pymeshlab"], points["rusinkiewicz"]
        rows.append([model, f"{faces:,}", paths["rusinkiewicz"], paths["pymeshlab"],
                     f"{f1(cand, ref, 0.5):.3f}", f"{f1(cand, ref, 1.5):.3f}",
                     f"{median(times['rusinkiewicz']) * 1e3:.0f}",
                     f"{median(times['pymeshlab']) * 1e3:.0f}"])
        print(f"done {model}", file=sys.stderr, flush=True)
    print(table(["model", "faces", "strokes rusinkiewicz", "strokes pymeshlab",
                 "F1 @0.5 px", "F1 @1.5 px", "curvature ms rusinkiewicz",
                 "curvature ms pymeshlab"], rows))
    if not a.no_analytic:
        print()
        print(table(["vertices per wavelength", "z noise (x spacing)", "faces",
                     "strokes analytic", "strokes rusinkiewicz", "strokes pymeshlab",
                     "rusinkiewicz F1 @0.5 px", "rusinkiewicz F1 @1.5 px",
                     "pymeshlab F1 @0.5 px", "pymeshlab F1 @1.5 px",
                     "radial curvature error rusinkiewicz", "radial curvature error pymeshlab"],
                    analytic_rows(a.out)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
