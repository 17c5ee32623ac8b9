"""The docs site builds with every warning an error, and every internal link of the built
pages resolves: the file exists and, for ``page.html#anchor``, the anchor does."""
from __future__ import annotations

import subprocess
import sys
from html.parser import HTMLParser
from pathlib import Path
from urllib.parse import unquote, urlsplit

import pytest

# sphinx builds the whole site once (the module fixture): on one worker
pytestmark = [pytest.mark.slow, pytest.mark.xdist_group("docs_site")]

ROOT = Path(__file__).resolve().parents[1]


class _Links(HTMLParser):
    """The ids and the href/src targets of one HTML page."""

    def __init__(self):
        super().__init__()
        self.ids, self.links = set(), []

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if a.get("id"):
            self.ids.add(a["id"])
        if tag == "a" and a.get("name"):
            self.ids.add(a["name"])
        for key in ("href", "src"):
            if a.get(key):
                self.links.append(a[key])


def _parse(path: Path) -> _Links:
    p = _Links()
    p.feed(path.read_text(encoding="utf-8"))
    return p


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    out = tmp_path_factory.mktemp("site")
    cmd = [sys.executable, "-m", "sphinx", "-W", "--keep-going", "-n", "-q", "-b", "html",
           "-d", str(out / "doctrees"), str(ROOT / "docs"), str(out / "html")]
    run = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)
    assert run.returncode == 0, f"docs build failed:\n{run.stderr[-4000:]}"
    return out / "html"


def test_every_page_is_built(site):
    pages = {p.stem for p in (ROOT / "docs").glob("*.md")}
    built = {p.stem for p in site.glob("*.html")}
    assert pages <= built, pages - built
    assert "Python API" in (site / "python-api.html").read_text()
    # the API reference really comes from the docstrings
    assert "Render meshes" in (site / "python-api.html").read_text() or \
        "render(" in (site / "python-api.html").read_text()


def test_every_internal_link_and_anchor_resolves(site):
    parsed = {p: _parse(p) for p in site.rglob("*.html")}
    broken = []
    for page, links in parsed.items():
        for link in links.links:
            parts = urlsplit(link)
            if parts.scheme or parts.netloc or link.startswith(("mailto:", "data:")):
                continue
            target = (page.parent / unquote(parts.path)).resolve() if parts.path else page
            if target.is_dir():
                target = target / "index.html"
            if not target.exists():
                broken.append(f"{page.name}: {link} (no file)")
                continue
            if parts.fragment and target.suffix == ".html":
                ids = parsed[target].ids if target in parsed else _parse(target).ids
                if unquote(parts.fragment) not in ids:
                    broken.append(f"{page.name}: {link} (no anchor)")
    assert not broken, "\n".join(broken[:30])


def test_the_gallery_page_shows_pictures_and_sources(site):
    html = (site / "gallery.html").read_text()
    assert html.count("<img") >= 18
    assert "layer ink" in html  # a style's source, included from the package
