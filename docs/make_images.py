"""Regenerate the README's pictures: ``python docs/make_images.py`` (needs CairoSVG)."""
from __future__ import annotations

import subprocess
import sys
import tempfile
from pathlib import Path

import cairosvg

HERE = Path(__file__).parent


def main():
    with tempfile.TemporaryDirectory() as tmp:
        svg = Path(tmp) / "demo.svg"
        subprocess.run([sys.executable, "-m", "stylekit.cli", "render", "--demo", "-o", str(svg)],
                       check=True)
        cairosvg.svg2png(url=str(svg), write_to=str(HERE / "demo.png"), background_color="white")


if __name__ == "__main__":
    main()
