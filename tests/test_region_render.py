"""Region SVGs draw the same in two independent renderers (issue 11's acceptance):
CairoSVG and Debian's headless chromium, pixel agreement >= 99 % outside a 1 px band
around the colour edges of the CairoSVG image (where antialiasing legitimately differs).

Chromium is required, not optional: ``.ci/run`` installs it, so a machine without it
fails here instead of silently skipping the check.
"""
from __future__ import annotations

import subprocess

import numpy as np
import pytest
from helpers import DATA
from PIL import Image
from scipy import ndimage

import stylekit

SIZE = (640, 480)
LIGHT = (-1.0, 1.0, 1.0)
#: two colours "agree" within this much per 8-bit channel (gamma and rounding differ)
TOLERANCE = 8


def with_chromium(browser, svg_path, out_png, tmp_path) -> np.ndarray:
    """(H, W, 3) RGB of the SVG drawn by headless chromium (the executable ``browser``) at
    1 px per SVG unit, on white."""
    page = svg_path.with_suffix(".html")
    # an <img> in a page without margins: the screenshot's origin is the SVG's
    page.write_text("<!DOCTYPE html><html><head><style>html,body{margin:0;padding:0;"
                    "background:#fff}img{display:block}</style></head><body>"
                    f'<img src="{svg_path.name}"></body></html>')
    r = subprocess.run([browser, "--headless", "--no-sandbox", "--disable-gpu",
                        "--hide-scrollbars", "--force-device-scale-factor=1",
                        f"--user-data-dir={tmp_path / 'profile'}", f"--screenshot={out_png}",
                        f"--window-size={SIZE[0]},{SIZE[1]}", page.as_uri()],
                       capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert r.returncode == 0 and out_png.is_file(), r.stderr[-2000:]
    return np.asarray(Image.open(out_png).convert("RGB"), dtype=np.int16)


def with_cairo(svg_path, out_png) -> np.ndarray:
    import cairosvg
    cairosvg.svg2png(url=str(svg_path), write_to=str(out_png), background_color="white")
    return np.asarray(Image.open(out_png).convert("RGB"), dtype=np.int16)


def edge_band(img: np.ndarray) -> np.ndarray:
    """(H, W) bool: pixels within 1 px of a colour edge of ``img``."""
    edge = np.zeros(img.shape[:2], bool)
    dx = np.abs(np.diff(img, axis=1)).max(-1) > TOLERANCE
    dy = np.abs(np.diff(img, axis=0)).max(-1) > TOLERANCE
    edge[:, 1:] |= dx
    edge[:, :-1] |= dx
    edge[1:] |= dy
    edge[:-1] |= dy
    return ndimage.binary_dilation(edge, iterations=1)


@pytest.mark.parametrize("style", ["clipart-toon", "sketchy", "vague-shading"])
def test_region_svg_draws_the_same_in_cairosvg_and_chromium(tmp_path, browser, style):
    res = stylekit.render(str(DATA / "cow.obj"), style=style, lights=[LIGHT], size=SIZE)
    assert 'data-kind="region"' in res.svg
    svg = tmp_path / f"{style}.svg"
    res.save(svg)
    cairo = with_cairo(svg, tmp_path / "cairo.png")
    chrome = with_chromium(browser, svg, tmp_path / "chromium.png", tmp_path)
    assert cairo.shape == chrome.shape == (SIZE[1], SIZE[0], 3)
    same = np.abs(cairo - chrome).max(-1) <= TOLERANCE
    judged = ~edge_band(cairo)
    # the model's pixels: not white in either image (a blank render must not pass)
    model = judged & ((cairo.min(-1) < 250) | (chrome.min(-1) < 250))
    assert model.sum() > 0.05 * same.size, "the drawing covers a good part of the image"
    overall, on_model = same[judged].mean(), same[model].mean()
    assert overall >= 0.99 and on_model >= 0.99, \
        f"{style}: {overall:.4%} of the pixels, {on_model:.4%} of the model's agree"
