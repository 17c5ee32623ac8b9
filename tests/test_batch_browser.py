"""OUT/index.html of stylekit batch, opened in a real headless browser (Debian's chromium):
the contact sheet shows the thumbnails and lists every model with its status."""
from __future__ import annotations

import shutil
import subprocess
from html.parser import HTMLParser

import numpy as np
import pytest
from helpers import DATA

from stylekit.batching import batch

UNICODE = "sub/ü ber elephant.off"


@pytest.fixture
def sheet(tmp_path):
    lib = tmp_path / "lib"
    (lib / "sub").mkdir(parents=True)
    shutil.copy(DATA / "cow.obj", lib / "cow.obj")
    shutil.copy(DATA / "fandisk.off", lib / "fandisk.off")
    shutil.copy(DATA / "elephant.off", lib / UNICODE)
    (lib / "broken.obj").write_text("junk\n")
    out = tmp_path / "out"
    report = batch(lib, "ink", out, jobs=1)
    assert report.count("ok") == 3 and report.count("failed") == 1
    return out, report


class Cards(HTMLParser):
    """The contact sheet's figures: status class, caption text, img src."""

    def __init__(self):
        super().__init__()
        self.cards, self.depth = [], 0

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "figure":
            self.cards.append({"status": a.get("class"), "text": "", "img": None})
        elif tag == "img" and self.cards:
            self.cards[-1]["img"] = a.get("src")
        elif tag == "figcaption":
            self.depth += 1

    def handle_endtag(self, tag):
        if tag == "figcaption":
            self.depth -= 1

    def handle_data(self, data):
        if self.depth and self.cards:
            self.cards[-1]["text"] += data


def run(exe, tmp_path, url, *args) -> str:
    cmd = [exe, "--headless", "--no-sandbox", "--disable-gpu",
           f"--user-data-dir={tmp_path / 'profile'}", "--virtual-time-budget=3000",
           *args, url]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert r.returncode == 0, r.stderr[-2000:]
    return r.stdout


def shot(exe, tmp_path, url, name) -> np.ndarray:
    from PIL import Image
    png = tmp_path / name
    run(exe, tmp_path, url, f"--screenshot={png}", "--window-size=1200,900")
    return np.asarray(Image.open(png).convert("L"), float)


def test_the_contact_sheet_in_a_headless_browser(browser, sheet, tmp_path):
    out, report = sheet
    url = (out / "index.html").as_uri()

    # the DOM the browser built lists every model, in order, with its status
    dom = run(browser, tmp_path, url, "--dump-dom")
    parser = Cards()
    parser.feed(dom)
    cards = parser.cards
    assert [c["status"] for c in cards] == [r.status for r in report.results] == \
        ["failed", "ok", "ok", "ok"]
    for card, r in zip(cards, report.results):
        assert card["text"].startswith(r.model), card
        assert r.status in card["text"]
        if r.status == "ok":  # a relative link the browser resolves to the SVG written
            from urllib.parse import unquote
            assert unquote(card["img"]) == r.output and (out / r.output).is_file()
            assert f"{r.seconds:.2f} s" in card["text"]
        else:
            assert card["img"] is None and "empty mesh" in card["text"]
    assert "4 models: 3 ok, 0 skipped, 1 failed" in dom

    # the screenshot shows the drawings: strokes (darker pixels) that are gone once each
    # SVG is replaced by a blank one of the same size (the same layout, nothing drawn)
    with_svgs = shot(browser, tmp_path, url, "sheet.png")
    assert with_svgs.std() > 5  # not a blank page
    for r in report.results:
        if r.output:
            (out / r.output).write_text(
                '<svg xmlns="http://www.w3.org/2000/svg" width="1024" height="768"/>\n')
    blank = shot(browser, tmp_path, url, "blank.png")
    # (thin strokes scaled down to 220 px are grey, not black: a difference of 25 levels)
    drawn = with_svgs < blank - 25
    assert drawn.sum() > 800, drawn.sum()
    # in three thumbnails side by side: three separate runs of drawn columns, within
    # the thumbnails' rows
    cols = np.flatnonzero(drawn.any(axis=0))
    groups = np.split(cols, np.flatnonzero(np.diff(cols) > 20) + 1)
    assert len(groups) == 3, [(g[0], g[-1]) for g in groups]
    rows = np.flatnonzero(drawn.any(axis=1))
    assert rows[-1] - rows[0] < 200  # one row of 165 px thumbnails
