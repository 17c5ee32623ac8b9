"""stylekit animate --format svg-anim (issue 25): one SVG that plays in a browser (SMIL),
screenshots of it in headless chromium at three times matching those frames' SVGs, frame
0 without SMIL, the file saying what it animates; and the flip-book (issue 22) counting
frames from 1 and linking the one-file outputs."""
from __future__ import annotations

import re
import subprocess
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from helpers import SVG_NS
from test_lottie import close_share, on_white, svg_pixels

from stylekit.animation import animate

SIZE = (200, 150)
FPS = 4.0


def _shot(browser, tmp_path, url, name, size, *extra) -> np.ndarray:
    from PIL import Image
    png = tmp_path / f"{name}.png"
    r = subprocess.run([browser, "--headless", "--no-sandbox", "--disable-gpu",
                        "--hide-scrollbars", f"--user-data-dir={tmp_path / 'profile'}",
                        f"--screenshot={png}", f"--window-size={size[0]},{size[1]}", *extra,
                        url], capture_output=True, text=True, timeout=60, cwd=tmp_path)
    assert r.returncode == 0, r.stderr[-2000:]
    return on_white(Image.open(png))


def _at_time(svg_text: str, seconds: float) -> str:
    """A page with the animated SVG inline, its SMIL clock paused at ``seconds``."""
    body = svg_text.split("?>", 1)[1]
    return ("<!DOCTYPE html><html><head><style>html,body{margin:0;background:#fff}"
            "svg{display:block}</style></head><body>" + body +
            "<script>const s = document.querySelector('svg'); s.pauseAnimations();"
            f"s.setCurrentTime({seconds!r});</script></body></html>")


@pytest.mark.browser
@pytest.mark.parametrize("style", [None, "clipart-toon"])
def test_the_animated_svg_plays_in_chromium_as_its_frames(tmp_path, browser, style):
    res = animate(demo=True, out_dir=tmp_path / "a", style=style, frames=8, fps=FPS,
                  size=SIZE, svg_anim=True)
    text = res.svg_anim.read_text()
    for k in (0, 3, 7):  # the middle of frame k's time
        page = tmp_path / f"t{k}.html"
        page.write_text(_at_time(text, (k + 0.5) / FPS))
        shot = _shot(browser, tmp_path, page.as_uri(), f"t{k}", SIZE)
        assert close_share(shot, svg_pixels(res.frames[k], SIZE)) >= 0.99, k
    # and it plays by itself: its SMIL clock runs from the page's load, unpaused
    page = tmp_path / "run.html"
    page.write_text(_at_time(text, 0.0).replace(
        "s.pauseAnimations();s.setCurrentTime(0.0);",
        "addEventListener('load', () => { const t0 = s.getCurrentTime(); setInterval(() => "
        "{ document.title = 'clock ' + (s.getCurrentTime() - t0); }, 250); });"))
    # how far the clock has run since the page's load, read every 0.25 s until the
    # budget ends: the SMIL clock moves when a frame is drawn, and a busy machine can
    # starve headless Chromium of frames for a while (a clock read once, a second after
    # load, stood at 0 in CI on the heavier clip-art page); three tries, each with a
    # longer budget -- a paused SVG reads 0 in every one
    clocks = []
    for budget in (4000, 8000, 16000):
        r = subprocess.run([browser, "--headless", "--no-sandbox", "--disable-gpu",
                            f"--user-data-dir={tmp_path / f'profile{budget}'}",
                            f"--virtual-time-budget={budget}", "--dump-dom", page.as_uri()],
                           capture_output=True, text=True, timeout=90, cwd=tmp_path)
        clocks.append(float(re.search(r"<title>clock ([\d.]+)</title>", r.stdout).group(1)))
        if clocks[-1] >= 0.9:
            break
    assert clocks[-1] >= 0.9, clocks  # seconds of animation time: it runs


def test_without_smil_it_shows_frame_0_and_says_what_it_animates(tmp_path):
    res = animate(demo=True, out_dir=tmp_path / "a", style="clipart-toon", frames=6,
                  fps=FPS, size=SIZE, svg_anim=True)
    text = res.svg_anim.read_text()
    assert close_share(svg_pixels(res.svg_anim, SIZE), svg_pixels(res.frames[0], SIZE)) \
        >= 0.995
    root = ET.fromstring(text)
    desc = root.find(f"{SVG_NS}desc").text
    shapes, runs = map(int, re.search(r"(\d+) shapes with a chain identity.*?(\d+) runs",
                                      desc).groups())
    animated_d = root.findall(f".//{SVG_NS}path/{SVG_NS}animate[@attributeName='d']")
    tagged = root.findall(f".//{SVG_NS}path[@data-chain]")
    assert len(tagged) == shapes and 0 < len(animated_d) <= shapes
    switched = [g for g in root.iter(f"{SVG_NS}g") if g.find(f"{SVG_NS}path") is not None
                and not g.get("id", "").startswith("layer-")]
    assert len(switched) == runs > 0  # the region fills, per run of identical frames
    for a in animated_d:
        assert a.get("calcMode") == "discrete" and a.get("dur") == "1.5s"
        assert a.get("repeatCount") == "indefinite"
        assert len(a.get("values").split(";")) == len(a.get("keyTimes").split(";"))
    # coordinates at 0.01 px
    ds = " ".join(p.get("d") for p in root.iter(f"{SVG_NS}path"))
    assert max(len(m) for m in re.findall(r"\.(\d+)", ds)) <= 2
    # the layers are the frames' (Inkscape layers, in order)
    labels = re.findall(r'inkscape:label="([^"]+)"', text)
    assert labels == re.findall(r'inkscape:label="([^"]+)"', res.frames[0].read_text())


def test_the_flipbook_counts_frames_from_1_and_links_the_one_file_outputs(tmp_path):
    res = animate(demo=True, out_dir=tmp_path / "a", frames=3, size=(64, 48), lottie=True,
                  svg_anim=True)
    page = res.index.read_text()
    assert 'id="label">frame 1 / 3<' in page and 'alt="frame 1"' in page
    assert '"frame " + (current + 1) + " / " + frames.length' in page
    assert "loads the frame files beside it" in page
    assert 'href="animation.json"' in page and 'href="animation.svg"' in page
    assert res.files == res.frames + [res.index, res.lottie, res.svg_anim]
    plain = animate(demo=True, out_dir=tmp_path / "b", frames=2, size=(64, 48))
    assert "animation.json" not in plain.index.read_text()
    assert plain.lottie is None and plain.svg_anim is None
