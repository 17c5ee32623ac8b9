"""Regenerate the README's pictures: ``python docs/make_images.py`` (needs CairoSVG).

``docs/demo.png`` is the default render of the demo scene; ``docs/styles/NAME.png`` is
every built-in style on the demo scene, cropped to the drawing.
"""
from __future__ import annotations

import io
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


def main():
    render_png([], HERE / "demo.png", crop=False)
    from stylekit.dsl.load import builtin_styles
    for name, path in builtin_styles().items():
        if needs(path):  # its stages do not exist yet: nothing honest to show
            continue
        render_png(["--style", name], HERE / "styles" / f"{name}.png", crop=True)


def needs(path) -> list:
    """Stages a built-in style says it needs (its header's ``// needs:`` line)."""
    import re
    m = re.search(r"^// needs: (.*)$", Path(path).read_text(), re.M)
    return re.findall(r"\b(orientation|trimming|regions)\b", m.group(1)) if m else []


if __name__ == "__main__":
    main()
