"""--format svg|png|pdf and --scale, for stylekit render and batch (CairoSVG)."""
from __future__ import annotations

import io
import json
import re
import shutil
import struct
import sys

import pytest
from helpers import DATA

from stylekit import formats
from stylekit.batching import batch
from stylekit.cli import main
from stylekit.errors import BackendUnavailable, UsageError

COW = str(DATA / "cow.obj")


def png_size(data: bytes) -> tuple:
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    return struct.unpack(">II", data[16:24])


def pdf_page(data: bytes) -> tuple:
    """The first page's MediaBox width and height, pt."""
    m = re.search(rb"/MediaBox\s*\[\s*([-\d.]+)\s+([-\d.]+)\s+([-\d.]+)\s+([-\d.]+)", data)
    x0, y0, x1, y1 = (float(v) for v in m.groups())
    return x1 - x0, y1 - y0


@pytest.fixture(scope="module")
def svg_bytes(tmp_path_factory):
    out = tmp_path_factory.mktemp("svg") / "cow.svg"
    assert main(["render", COW, "--size", "320x240", "-o", str(out), "-q"]) == 0
    return out.read_bytes()


def test_svg_is_unchanged_by_format_svg(tmp_path, svg_bytes):
    out = tmp_path / "a.svg"
    assert main(["render", COW, "--size", "320x240", "--format", "svg", "-o", str(out),
                 "-q"]) == 0
    assert out.read_bytes() == svg_bytes
    assert formats.convert(svg_bytes.decode(), "svg") == svg_bytes.decode()


@pytest.mark.parametrize("scale", [1.0, 2.0, 0.5])
def test_png_is_scale_times_the_canvas(tmp_path, scale, svg_bytes):
    out = tmp_path / "cow.png"  # the extension chooses the format
    assert main(["render", COW, "--size", "320x240", "--scale", str(scale), "-o", str(out),
                 "-q"]) == 0
    assert png_size(out.read_bytes()) == (round(320 * scale), round(240 * scale))
    assert [p.name for p in tmp_path.iterdir()] == ["cow.png"]  # no temporary file left
    # a drawing, not an empty canvas: many pixels are not transparent
    from PIL import Image
    img = Image.open(io.BytesIO(out.read_bytes())).convert("RGBA")
    import numpy as np
    alpha = np.asarray(img.getchannel("A"))
    assert (alpha > 0).mean() > 0.005


def test_pdf_starts_with_pdf_and_has_the_scaled_page(tmp_path):
    out = tmp_path / "cow.out"  # not a known extension: --format decides
    assert main(["render", COW, "--size", "320x240", "--format", "pdf", "--scale", "1.5",
                 "-o", str(out), "-q"]) == 0
    data = out.read_bytes()
    assert data.startswith(b"%PDF-") and data.rstrip().endswith(b"%%EOF")
    w, h = pdf_page(data)
    # 480x360 CSS px at 96 px per inch: 360x270 pt
    assert (w, h) == pytest.approx((480 * 0.75, 360 * 0.75), abs=0.5)


def test_default_output_name_follows_the_format(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["render", COW, "--size", "64x48", "--format", "png", "-q"]) == 0
    assert png_size((tmp_path / "cow.png").read_bytes()) == (64, 48)


def test_png_to_stdout_is_the_bytes(capfdbinary):
    assert main(["render", COW, "--size", "64x48", "--format", "png", "-o", "-", "-q"]) == 0
    assert png_size(capfdbinary.readouterr().out) == (64, 48)


def test_a_failed_render_leaves_an_existing_png_as_it_was(tmp_path):
    out = tmp_path / "keep.png"
    out.write_bytes(b"old")
    bad = tmp_path / "bad.off"
    bad.write_text("garbage\n")
    assert main(["render", str(bad), "-o", str(out), "-q"]) == 3  # INPUT_ERROR
    assert out.read_bytes() == b"old" and sorted(p.name for p in tmp_path.iterdir()) == \
        ["bad.off", "keep.png"]
    # a folder that does not exist fails before the render, with its name
    assert main(["render", COW, "-o", str(tmp_path / "no" / "x.png"), "-q"]) == 7


def test_bad_format_arguments(tmp_path):
    assert main(["render", COW, "--scale", "2", "-o", str(tmp_path / "a.svg")]) == 2
    assert main(["render", COW, "--scale", "0", "-o", str(tmp_path / "a.png")]) == 2
    assert main(["render", COW, "--scale", "nan", "-o", str(tmp_path / "a.png")]) == 2
    assert main(["render", COW, "--format", "gif"]) == 2  # argparse's choices
    with pytest.raises(UsageError, match="unknown format"):
        formats.check("tiff", None)
    assert not list(tmp_path.iterdir())


def test_missing_cairosvg_is_a_clear_error(monkeypatch, tmp_path, capsys):
    monkeypatch.setitem(sys.modules, "cairosvg", None)  # import now raises ImportError
    with pytest.raises(BackendUnavailable, match=r"stylekit\[formats\]"):
        formats.available("png")
    assert main(["render", COW, "-o", str(tmp_path / "a.pdf")]) == 1
    assert "pip install 'stylekit[formats]'" in capsys.readouterr().err
    formats.available("svg")  # svg needs nothing
    assert not list(tmp_path.iterdir())


def test_batch_png_and_pdf(tmp_path):
    lib = tmp_path / "lib"
    lib.mkdir()
    shutil.copy(DATA / "cow.obj", lib / "cow.obj")
    shutil.copy(DATA / "fandisk.off", lib / "fandisk.off")
    (lib / "cow.obj.stylekit.toml").write_text("size = [200, 100]\n")
    out = tmp_path / "png"
    report = batch(lib, "ink", out, jobs=1, format="png", scale=2)
    assert report.count("ok") == 2
    assert png_size((out / "cow.obj.png").read_bytes()) == (400, 200)  # sidecar size x 2
    assert png_size((out / "fandisk.off.png").read_bytes()) == (2048, 1536)
    doc = json.loads((out / "manifest.json").read_text())
    assert [m["output"] for m in doc["models"]] == ["cow.obj.png", "fandisk.off.png"]
    assert 'src="cow.obj.png"' in (out / "index.html").read_text()
    # the same batch again skips; another scale renders again
    assert batch(lib, "ink", out, jobs=1, format="png", scale=2).count("skipped") == 2
    assert batch(lib, "ink", out, jobs=1, format="png", scale=1).count("ok") == 2
    assert png_size((out / "cow.obj.png").read_bytes()) == (200, 100)

    pdf = tmp_path / "pdf"
    assert main(["batch", str(lib), "-s", "ink", "-o", str(pdf), "--format", "pdf",
                 "--jobs", "2", "-q"]) == 0
    assert (pdf / "cow.obj.pdf").read_bytes().startswith(b"%PDF-")
    assert pdf_page((pdf / "fandisk.off.pdf").read_bytes()) == pytest.approx((768, 576),
                                                                             abs=0.5)
    assert 'href="cow.obj.pdf"' in (pdf / "index.html").read_text()
    assert not list(tmp_path.rglob("*.tmp"))


def test_png_and_pdf_warn_when_they_leave_out_a_blur_filter(tmp_path, capsys):
    style = tmp_path / "soft.style"
    style.write_text('style "soft"\nregions { bands 0.5\n'
                     '  fill lit-1 #f0e0c0 pattern blur(radius = 3px)\n'
                     '  fill lit-0 #c0a080\n  fill shaded #806040 }\n'
                     'layer ink { select kind in {silhouette} stroke width 1px }\n')
    args = ["render", COW, "--size", "160x120", "--style", str(style)]
    assert main(args + ["-o", str(tmp_path / "a.svg")]) == 0
    assert "leaves out" not in capsys.readouterr().err  # SVG keeps its filters
    for fmt in ("png", "pdf"):
        assert main(args + ["-o", str(tmp_path / f"a.{fmt}")]) == 0
        err = capsys.readouterr().err
        assert f"--format {fmt} leaves out the SVG filters" in err and "feGaussianBlur" in err
    # feathered blur draws with CairoSVG: nothing to warn about
    style.write_text(style.read_text().replace("radius = 3px", "radius = 3px, feather = 6"))
    assert main(args + ["-o", str(tmp_path / "b.png")]) == 0
    assert "leaves out" not in capsys.readouterr().err
