"""Skeletal strokes on line layers: ``stroke shape "file.svg"`` bends a user's stroke
shape along every drawn stroke (one copy along the whole stroke, or one per ``period``),
as wide as the stroke's ``width`` there."""
from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
import trimesh
from helpers import make_scene

from stylekit.dsl.load import load_style_text
from stylekit.errors import StyleError
from stylekit.pipeline import render_frame

NS = "{http://www.w3.org/2000/svg}"
BRUSH = Path(__file__).resolve().parents[2] / "stylekit" / "styles" / "shapes" / "brush.svg"
#: a lens: x 0..100 along, y -5..5 across, widest (10) at x = 50, pointed at both ends
LENS = '<svg xmlns="http://www.w3.org/2000/svg"><path d="M0,0 Q50,-10 100,0 Q50,10 0,0 Z"/></svg>'


def _sphere_frame(manager, tmp_path, stroke):
    (tmp_path / "lens.svg").write_text(LENS)
    style = tmp_path / "s.style"
    style.write_text(f'style "s"\nlayer rim {{ select kind in {{silhouette}}\n'
                     f'  stroke {stroke} }}\n')
    st = load_style_text(style.read_text(), manager.registry, str(style))
    scene = make_scene([("ball", trimesh.creation.icosphere(subdivisions=4))], (0, 0, 6),
                       (0, 0, 0), up=(0, 1, 0), size=(400, 400))
    return render_frame(scene, st, manager), scene


def _polygons(text):
    out = []
    for el in ET.fromstring(text).iter(f"{NS}path"):
        assert el.get("fill") not in (None, "none") and el.get("stroke") in (None, "none")
        nums = [float(v) for v in el.get("d").replace("M", " ").replace("L", " ")
                .replace("Z", " ").replace(",", " ").split()]
        out.append(np.array(nums).reshape(-1, 2))
    return out


def test_one_shape_runs_round_the_whole_silhouette_at_its_width(manager, tmp_path):
    frame, scene = _sphere_frame(manager, tmp_path, 'shape "lens.svg" width 8px')
    polys = _polygons(frame.text)
    assert len(polys) == 1  # the closed silhouette is one stroke, so one copy
    pts = polys[0]
    r = np.linalg.norm(pts - 200.0, axis=1)
    radius = np.median(np.linalg.norm(frame.curves.attrs["screen"] - 200.0, axis=1))
    # the lens bent round the circle: its outer and inner edges at most 4 px off it
    assert np.abs(r - radius).max() < 4.0 + 0.5
    # and it is 8 px thick half way round, pointed where it starts and ends
    assert r.max() - r.min() > 7.0


def test_period_repeats_the_shape_a_whole_number_of_times(manager, tmp_path):
    frame, _ = _sphere_frame(manager, tmp_path, 'shape "lens.svg" width 6px period 40px')
    polys = _polygons(frame.text)
    screen = frame.curves.attrs["screen"]
    length = np.linalg.norm(np.diff(np.vstack([screen, screen[:1]]), axis=0), axis=1).sum()
    assert len(polys) == round(length / 40.0)


def test_a_shape_follows_a_varying_width(manager, tmp_path):
    frame, _ = _sphere_frame(manager, tmp_path,
                             'shape "lens.svg" width 2px + 10px * u period 30px')
    polys = _polygons(frame.text)
    spans = [np.ptp(np.linalg.norm(p - 200.0, axis=1)) for p in polys]
    # the copies at the stroke's end are five times as wide as those at its start
    assert max(spans[-3:]) > 3 * max(spans[:3])


def test_a_missing_shape_file_and_a_period_without_a_shape_are_errors_at_their_place(
        manager, tmp_path):
    with pytest.raises(StyleError) as e:
        load_style_text('style "s"\nlayer a { stroke width 2px\n  shape "nope.svg" }',
                        manager.registry, str(tmp_path / "a.style"))
    assert (e.value.loc.line, e.value.loc.col) == (3, 9)
    assert "nope.svg" in e.value.message
    with pytest.raises(StyleError) as e:
        load_style_text('style "s"\nlayer a { stroke width 2px period 9px }',
                        manager.registry, str(tmp_path / "a.style"))
    assert (e.value.loc.line, e.value.loc.col) == (2, 35)
    assert "shape" in e.value.message


def test_the_built_in_brush_shape_draws_filled_strokes_on_a_box(manager):
    from helpers import CUBE_EYE
    st = load_style_text(f'style "s"\nlayer a {{ select kind in {{silhouette, crease}}\n'
                         f'  stroke shape "{BRUSH}" width 5px color #333333 }}',
                         manager.registry)
    scene = make_scene([("c", trimesh.creation.box())], CUBE_EYE, (0, 0, 0))
    polys = _polygons(render_frame(scene, st, manager).text)
    assert len(polys) >= 3  # a brush mark per drawn stroke
    assert all(np.all(np.isfinite(p)) for p in polys)
