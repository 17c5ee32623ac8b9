"""``stylekit check`` agrees with ``render`` (issue 22): what render refuses or leaves
undrawn is an error or a warning at check time, positioned in the style, or it works."""
from __future__ import annotations

import io

import cairosvg
import numpy as np
import trimesh
from helpers import DATA, run_cli
from PIL import Image

import stylekit
from stylekit.model.camera import Camera


def _write(tmp_path, name, text):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_an_isophote_without_a_light_is_a_warning_at_check_and_an_error_at_render(tmp_path):
    p = _write(tmp_path, "iso.style", 'style "iso"\npipeline {\n'
               '  contours: silhouette, isophote\n}\nlayer ink { stroke width 1px }\n')
    r = run_cli("check", p)
    assert r.returncode == 0
    assert f"{p}:3:25: warning: contours 'isophote' needs a light" in r.stderr, r.stderr
    r = run_cli("render", DATA / "cow.obj", "--style", p, "-o", tmp_path / "o.svg")
    assert r.returncode == 2 and "needs a light" in r.stderr
    r = run_cli("render", DATA / "cow.obj", "--style", p, "--light", "-1,1,1",
                "-o", tmp_path / "o.svg")
    assert r.returncode == 0, r.stderr


def test_a_lit_band_the_thresholds_do_not_make_is_an_error_with_its_caret(tmp_path):
    p = _write(tmp_path, "lit3.style", 'style "lit3"\nregions {\n  bands 0.5\n'
               '  fill lit-1 #ffffff\n  fill lit-3 #ff0000\n}\n')
    r = run_cli("check", p)
    assert r.returncode == 4
    lines = r.stderr.splitlines()
    assert lines[0] == f"{p}:5:8: error: no region class 'lit-3': 1 band threshold makes " \
                       f"lit-0 .. lit-1", r.stderr
    assert lines[-1].strip() == "^^^^^"


def test_a_layer_selecting_a_kind_nothing_makes_is_warned_at_check_and_render(tmp_path):
    p = _write(tmp_path, "sugg.style", 'style "sugg"\nlayer ink {\n'
               '  select kind in {crease, suggestive}\n  stroke width 1px\n}\n')
    want = f"{p}:3:27: warning: layer 'ink' selects kind 'suggestive', which no contour " \
           f"generator of the pipeline makes: add suggestive to `contours:`"
    r = run_cli("check", p)
    assert r.returncode == 0 and want in r.stderr, r.stderr
    r = run_cli("render", DATA / "cow.obj", "--style", p, "-o", tmp_path / "o.svg")
    assert r.returncode == 0 and want in r.stderr, r.stderr
    # the built-in styles select only what their pipelines make
    r = run_cli("check", *sorted((DATA.parent.parent / "stylekit" / "styles").glob("*.style")))
    assert r.returncode == 0 and "warning" not in r.stderr, r.stderr


def test_fill_background_paints_round_the_model_and_through_its_hole(tmp_path):
    p = _write(tmp_path, "bg.style", 'style "bg"\nregions {\n  bands 0.5\n'
               '  fill background #ddeeff\n  fill lit-1 #ffffff\n  fill lit-0 #cccccc\n'
               '  fill shaded #444444\n}\n')
    torus = trimesh.creation.torus(1.0, 0.3, major_sections=48, minor_sections=16)
    cam = Camera((0, 0.01, 6.0), (0, 0, 0), (0, 1, 0), 40.0, 320, 240)
    svg = stylekit.render([torus], style=str(p), camera=cam, lights=[(-1, 1, 1)]).svg
    im = np.asarray(Image.open(io.BytesIO(cairosvg.svg2png(bytestring=svg.encode())))
                    .convert("RGB")).astype(int)
    sky = np.array([0xdd, 0xee, 0xff])
    assert np.abs(im[5, 5] - sky).max() <= 2  # round the model
    assert np.abs(im[120, 160] - sky).max() <= 2  # the hole in the middle
    assert np.abs(im[120, 160 + 70] - sky).max() > 20  # the ring itself is painted
