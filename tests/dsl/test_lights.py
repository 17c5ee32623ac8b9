"""Lights declared in a style: camera-relative words or a world vector, used when the
scene has none; --light wins."""
from __future__ import annotations

import numpy as np
import shapely
import trimesh
from helpers import make_scene, run_cli

from stylekit.dsl.load import load_style_text
from stylekit.pipeline import render_frame

REGIONS = """style "lit"
{light}
regions {{
  fill lit #ffffff
  fill shaded #444444
}}
"""


def _regions(manager, light_line, lights=()):
    sphere = trimesh.creation.icosphere(subdivisions=4)
    scene = make_scene([("s", sphere)], eye=(0, 0, 6), target=(0, 0, 0), up=(0, 1, 0),
                       size=(400, 400), lights=lights)
    style = load_style_text(REGIONS.format(light=light_line), manager.registry)
    return render_frame(scene, style, manager)


def test_light_from_upper_left_lights_the_upper_left_of_a_sphere(manager):
    frame = _regions(manager, "light from upper-left")
    reg = frame.regions
    lit = shapely.union_all(reg.polygons[reg.region_class == "lit"])
    shaded = shapely.union_all(reg.polygons[reg.region_class == "shaded"])
    c = lit.centroid
    assert c.x < 200 and c.y < 200  # screen y down: upper left of the centre (200, 200)
    assert shaded.area > 0 and shaded.centroid.x > 200 and shaded.centroid.y > 200


def test_world_light_equals_the_same_light_given_on_the_scene(manager):
    a = _regions(manager, "light world 1, 0.5, 2")
    b = _regions(manager, "", lights=[(1, 0.5, 2)])
    assert a.text == b.text


def test_scene_light_wins_over_the_style_light(manager):
    a = _regions(manager, "light from upper-left", lights=[(1, 0.5, 2)])
    b = _regions(manager, "", lights=[(1, 0.5, 2)])
    assert a.text == b.text
    c = _regions(manager, "light from upper-left")
    assert c.text != a.text


def test_unknown_light_word_points_at_it(tmp_path):
    bad = tmp_path / "bad.style"
    bad.write_text('style "x"\n\nlight from upper-lefty\n')
    r = run_cli("check", bad)
    assert r.returncode == 4
    first, src, caret = r.stderr.splitlines()[:3]
    assert first.startswith(f"{bad}:3:12: error: unknown light direction 'lefty'"), first
    assert src.strip() == "light from upper-lefty" and caret.strip().startswith("^")


def test_world_light_must_not_be_zero(manager):
    from stylekit.errors import StyleError
    try:
        load_style_text('style "z"\nlight world 0, 0, 0\n', manager.registry)
    except StyleError as e:
        assert "non-zero" in e.message and e.loc.line == 2
    else:
        raise AssertionError("a zero light was accepted")


def test_extending_style_replaces_the_lights(manager, tmp_path):
    base = tmp_path / "base.style"
    base.write_text('style "base"\nlight from left\nlight from right\n')
    child = tmp_path / "child.style"
    child.write_text('style "child"\nextends "base.style"\nlight from upper-left\n')
    from stylekit.dsl.load import load_style
    st = load_style(str(child), manager.registry)
    assert len(st.lights) == 1 and st.lights[0][0] == "camera"
    assert np.allclose(st.lights[0][1], np.array([-1, 1, -1]) / np.sqrt(3))


def test_a_style_needing_a_light_without_one_is_a_usage_error_at_its_line(tmp_path):
    st = tmp_path / "nl.style"
    st.write_text('style "x"\npipeline {\n  contours: silhouette, isophote(value = 0.5)\n}\n'
                  'layer a { stroke width 1px }\n')
    from pathlib import Path
    cow = Path(__file__).resolve().parents[1] / "data" / "cow.obj"
    out = tmp_path / "o.svg"
    r = run_cli("render", cow, "--style", st, "-o", out)
    assert r.returncode == 2, r.stderr
    first, src, caret = r.stderr.strip().splitlines()[:3]
    assert f"{st}:3:25: error: contours 'isophote' needs a light" in first, first
    assert "isophote(value = 0.5)" in src and caret.strip().startswith("^^^")
    assert not out.exists()  # nothing written
    # with a light in the style (or --light) it renders
    st.write_text(st.read_text().replace('style "x"\n', 'style "x"\nlight from upper-left\n'))
    assert run_cli("render", cow, "--style", st, "-o", out).returncode == 0 and out.exists()
