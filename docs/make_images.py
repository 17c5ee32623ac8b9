"""Regenerate the docs' pictures (demo, gallery thumbnails): ``python docs/make_images.py``
(needs CairoSVG).

``docs/demo.png`` is the default render of the demo scene; ``docs/styles/NAME.png`` is
every built-in style on the demo scene, cropped to the drawing.  A style with a regions
block (the filled-region looks of the vector-art paper) is shown instead as one strip of
three panels: cow, elephant and fandisk from ``tests/data``, each framed by
``Camera.framing`` with a light from the viewer's upper left.  SVG filters (blur) are
rasterised with headless Chromium when it is installed (CairoSVG ignores
feGaussianBlur), else with CairoSVG and a note.

``python docs/make_images.py --styles clipart-toon,sketchy`` remakes only those styles'
thumbnails (not the demo picture).
"""
from __future__ import annotations

import argparse
import io
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import cairosvg
from PIL import Image

HERE = Path(__file__).parent


def render_png(args, out: Path, crop: bool):
    with tempfile.TemporaryDirectory() as tmp:
        svg = Path(tmp) / "x.svg"
        subprocess.run([sys.executable, "-m", "stylekit.cli", "render", "--demo", *args, "-o",
                        str(svg)], check=True)
        png = cairosvg.svg2png(url=str(svg), background_color="white")
    im = Image.open(io.BytesIO(png)).convert("RGB")
    if crop:
        box = Image.eval(im, lambda v: 255 - v).getbbox()
        im = im.crop((box[0] - 12, box[1] - 12, box[2] + 12, box[3] + 12))
        im.thumbnail((360, 360), Image.LANCZOS)
    out.parent.mkdir(parents=True, exist_ok=True)
    im.save(out, optimize=True)


#: the region thumbnails' models (in the repository, so the script needs nothing else)
#: and their up axes
REGION_MODELS = (("cow.obj", (0, 1, 0)), ("elephant.off", (0, 0, 1)),
                 ("fandisk.off", (0, 0, 1)))
PANEL = (480, 400)  # px, each model's render before cropping
STRIP_HEIGHT = 220  # px, the thumbnail's height


def rasterise(svg_text: str) -> Image.Image:
    """The SVG as an RGB image on white: Chromium when the SVG uses filters and it is
    installed, else CairoSVG."""
    chrome = shutil.which("chromium") or shutil.which("chromium-browser")
    if "<filter" in svg_text and chrome:
        with tempfile.TemporaryDirectory() as tmp:
            src, out = Path(tmp) / "x.svg", Path(tmp) / "x.png"
            src.write_text(svg_text)
            w, h = PANEL
            subprocess.run([chrome, "--headless", "--no-sandbox", "--disable-gpu",
                            "--hide-scrollbars", f"--window-size={w},{h}",
                            f"--screenshot={out}", src.as_uri()],
                           check=True, capture_output=True, timeout=120)
            return Image.open(out).convert("RGB")
    if "<filter" in svg_text:
        print("note: no chromium: CairoSVG draws this style's blur filters unblurred")
    png = cairosvg.svg2png(bytestring=svg_text.encode(), background_color="white")
    return Image.open(io.BytesIO(png)).convert("RGB")


def upper_left_light(cam) -> tuple:
    """World direction towards a light at the viewer's upper left, in front."""
    import numpy as np
    d = -np.asarray(cam.right) + np.asarray(cam.true_up) - np.asarray(cam.forward)
    return tuple((d / np.linalg.norm(d)).tolist())


def region_strip(name: str, out: Path):
    """Style ``name`` on the three REGION_MODELS side by side, cropped, as one PNG."""
    import stylekit
    from stylekit.model.camera import Camera
    data = HERE.parent / "tests" / "data"
    panels = []
    for model, up in REGION_MODELS:
        cam = Camera.framing(stylekit.load(str(data / model)), up=up, size=PANEL)
        res = stylekit.render(str(data / model), style=name, camera=cam,
                              lights=[upper_left_light(cam)])
        im = rasterise(res.svg)
        box = Image.eval(im, lambda v: 255 - v).getbbox()
        im = im.crop((box[0] - 8, box[1] - 8, box[2] + 8, box[3] + 8))
        panels.append(im.resize((round(im.width * STRIP_HEIGHT / im.height), STRIP_HEIGHT),
                                Image.LANCZOS))
    strip = Image.new("RGB", (sum(p.width for p in panels), STRIP_HEIGHT), "white")
    x = 0
    for p in panels:
        strip.paste(p, (x, 0))
        x += p.width
    out.parent.mkdir(parents=True, exist_ok=True)
    strip.save(out, optimize=True)


def has_regions(path) -> bool:
    """Whether a style file declares a regions block (a filled-region look)."""
    import re
    return re.search(r"^\s*regions\s*\{", Path(path).read_text(), re.M) is not None


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--styles", help="comma-separated built-in styles to remake (default: "
                                     "the demo picture and every style)")
    a = ap.parse_args(argv)
    from stylekit.dsl.load import builtin_styles
    styles = builtin_styles()
    only = a.styles.split(",") if a.styles else None
    unknown = sorted(set(only or ()) - set(styles))
    if unknown:
        ap.error(f"unknown built-in styles: {', '.join(unknown)}")
    if only is None:
        render_png([], HERE / "demo.png", crop=False)
    for name, path in styles.items():
        if only is not None and name not in only:
            continue
        if needs(path):  # its stages do not exist yet: nothing honest to show
            continue
        out = HERE / "styles" / f"{name}.png"
        if has_regions(path):
            region_strip(name, out)
        else:
            render_png(["--style", name], out, crop=True)


def needs(path) -> list:
    """Stages a built-in style says it needs (its header's ``// needs:`` line)."""
    import re
    m = re.search(r"^// needs: (.*)$", Path(path).read_text(), re.M)
    return re.findall(r"\b(orientation|trimming|regions)\b", m.group(1)) if m else []


if __name__ == "__main__":
    main()
