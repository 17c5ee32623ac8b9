"""Animated vector output (issue 25): bytes per frame of the one-file outputs (Lottie JSON,
animated SVG) beside the folder of frame SVGs, how much of each frame continues as the
shapes of the frame before, and how well rlottie's frames match the frame SVGs.

Runs (each a turntable of 360 degrees in 48 frames at 24 fps unless said):

- ``demo``: ``stylekit animate --demo`` as it is (1024x768, the default style);
- ``demo-ribbons``: the demo with ``inside-outside``;
- ``100k``: ``shared/models/cow.obj`` (welded, then trimesh's Loop subdivision twice:
  92,864 faces, the same every run) at 1920x1080 with ``inside-outside``, its up +y;
- ``faerie``: the shared six-frame MD2 run (``--no-weld``, up +z), ``inside-outside``,
  960x960, 6 fps.

Measures per run:

- bytes per frame: ``animation.json``, ``animation.svg`` and the frame SVGs' total, each
  divided by the frame count;
- identity: for each frame after the first, the share of its outline length (px) drawn
  by shapes that were drawn in the frame before (the same chain key in the same style
  layer, :func:`stylekit.animation.tracks.continued_shares`): min, median, mean;
- pixel match: rlottie's frame k against frame k's SVG rasterised by CairoSVG at the same
  size, both over white: the share of pixels whose channels differ by at most 32/255
  (every ``--match-every``-th frame; min and mean).

    python benchmarks/animated_output.py [--runs demo,demo-ribbons,100k,faerie]
        [--frames 48] [--match-every 4]

Writes ``benchmarks/out/animated_output.json`` and prints a Markdown table.
"""
from __future__ import annotations

import argparse
import io
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import MODELS, ROOT, table  # noqa: E402

OUT = ROOT / "benchmarks" / "out"


def cow_100k(folder: Path) -> Path:
    """cow.obj welded and Loop-subdivided twice (92,864 faces), written as PLY."""
    import trimesh
    path = folder / "cow-loop2.ply"
    if not path.exists():
        m = trimesh.load(MODELS / "cow.obj", force="mesh", process=False)
        m.merge_vertices()
        v, f = trimesh.remesh.subdivide_loop(m.vertices, m.faces, iterations=2)
        trimesh.Trimesh(v, f, process=False).export(path)
    return path


def runs(folder: Path, frames: int) -> dict:
    """Keyword arguments of :func:`stylekit.animate` of every run."""
    from stylekit.animation import Turntable
    seq = sorted((MODELS / "sequences" / "faerie_run").glob("*.obj"))
    return {
        "demo": dict(demo=True, frames=frames),
        "demo-ribbons": dict(demo=True, frames=frames, style="inside-outside"),
        "100k": dict(frames_or_model=cow_100k(folder), motion=Turntable(360), frames=frames,
                     size=(1920, 1080), style="inside-outside", up=(0, 1, 0)),
        "faerie": dict(frames_or_model=seq, weld=False, up=(0, 0, 1), size=(960, 960),
                       fps=6, style="inside-outside"),
    }


def pixel_match(result, every: int) -> list:
    """rlottie frame k vs CairoSVG of frame k: share of pixels within 32/255."""
    import cairosvg
    from PIL import Image
    from rlottie_python import LottieAnimation
    anim = LottieAnimation.from_file(str(result.lottie))
    w, h = anim.lottie_animation_get_size()

    def white(im):
        bg = Image.new("RGBA", im.size, (255, 255, 255, 255))
        bg.alpha_composite(im.convert("RGBA"))
        return np.asarray(bg.convert("RGB")).astype(int)

    def player_white(im):  # rlottie's pixels are premultiplied
        rgba = np.asarray(im.convert("RGBA")).astype(int)
        return np.clip(rgba[..., :3] + (255 - rgba[..., 3:4]), 0, 255)

    out = []
    for k in range(0, len(result.frames), every):
        a = player_white(anim.render_pillow_frame(frame_num=k))
        png = cairosvg.svg2png(url=str(result.frames[k]), output_width=w, output_height=h)
        b = white(Image.open(io.BytesIO(png)))
        out.append(float((np.abs(a - b).max(axis=2) <= 32).mean()))
    return out


def measure(name: str, kwargs: dict, folder: Path, every: int) -> dict:
    from stylekit.animation import animate
    from stylekit.animation.tracks import continued_shares, result_items
    items = []
    t0 = time.perf_counter()
    res = animate(out_dir=folder / name, lottie=True, svg_anim=True,
                  on_frame=lambda i, s, r: items.append(result_items(r)[0]),
                  **kwargs)
    seconds = time.perf_counter() - t0
    n = len(res.frames)
    shares = continued_shares(items)
    match = pixel_match(res, every)
    return {"run": name, "frames": n, "size": list(res.cameras[0].size),
            "seconds": round(seconds, 2),
            "lottie_bytes_per_frame": round(res.lottie.stat().st_size / n),
            "svg_anim_bytes_per_frame": round(res.svg_anim.stat().st_size / n),
            "svg_folder_bytes_per_frame": round(sum(p.stat().st_size for p in res.frames) / n),
            "identity_min": round(float(shares.min()), 4),
            "identity_median": round(float(np.median(shares)), 4),
            "identity_mean": round(float(shares.mean()), 4),
            "pixel_match_min": round(min(match), 5), "pixel_match_mean":
                round(float(np.mean(match)), 5), "matched_frames": len(match)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", default="demo,demo-ribbons,100k,faerie")
    ap.add_argument("--frames", type=int, default=48)
    ap.add_argument("--match-every", type=int, default=4)
    args = ap.parse_args(argv)
    folder = OUT / "animated_output"
    folder.mkdir(parents=True, exist_ok=True)
    every = runs(folder, args.frames)
    rows = []
    print(f"load average before: {os.getloadavg()[0]:.2f}", file=sys.stderr)
    for name in args.runs.split(","):
        r = measure(name, every[name], folder, args.match_every)
        print(json.dumps(r), file=sys.stderr)
        rows.append(r)
    print(f"load average after: {os.getloadavg()[0]:.2f}", file=sys.stderr)
    (OUT / "animated_output.json").write_text(json.dumps(rows, indent=1) + "\n")
    print(table(["run", "frames", "size", "Lottie B/frame", "animated SVG B/frame",
                 "frame SVGs B/frame", "identity min / median / mean",
                 "rlottie vs SVG match min / mean"],
                [(r["run"], r["frames"], "x".join(map(str, r["size"])),
                  f"{r['lottie_bytes_per_frame']:,}", f"{r['svg_anim_bytes_per_frame']:,}",
                  f"{r['svg_folder_bytes_per_frame']:,}",
                  f"{r['identity_min']:.3f} / {r['identity_median']:.3f} / "
                  f"{r['identity_mean']:.3f}",
                  f"{100 * r['pixel_match_min']:.2f} % / {100 * r['pixel_match_mean']:.2f} %")
                 for r in rows]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
