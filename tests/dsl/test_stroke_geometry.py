"""Stroke geometry statements (smooth, polygonize, stretch, chord), applied in order."""
from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np
import pytest
import shapely
import trimesh
from helpers import make_scene

from stylekit.dsl.load import load_style_text
from stylekit.errors import StyleError
from stylekit.pipeline import render_frame

NS = "{http://www.w3.org/2000/svg}"


def _strokes(manager, body, mesh=None, open_only=False):
    st = load_style_text(f'style "g"\nlayer a {{ {body} }}\n', manager.registry, "g.style")
    mesh = mesh if mesh is not None else trimesh.creation.box()
    scene = make_scene([("m", mesh)], (2.6, -3.4, 2.2), (0, 0, 0), size=(640, 480))
    out = []
    for p in ET.fromstring(render_frame(scene, st, manager).text).iter(f"{NS}path"):
        if open_only and p.get("d").rstrip().endswith("Z"):
            continue
        xy = p.get("d").replace("M", "").replace(" Z", "").split(" L")
        out.append(np.array([[float(v) for v in t.split(",")] for t in xy]))
    return out


def _length(p):
    return float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum())


def test_chord_makes_every_stroke_its_straight_chord(manager):
    ico = trimesh.creation.icosphere(2)
    # half of the closed outline: an open stroke (a closed one keeps its shape)
    plain = _strokes(manager, "select u < 0.5 stroke width 1px", ico)
    chords = _strokes(manager, "select u < 0.5 chord stroke width 1px", ico)
    loops = _strokes(manager, "chord stroke width 1px", ico)
    whole = _strokes(manager, "stroke width 1px", ico)
    assert len(loops) == len(whole) and all(
        shapely.LineString(a).hausdorff_distance(shapely.LineString(b)) < 1e-3
        for a, b in zip(loops, whole))
    assert len(plain) == len(chords)
    for a, b in zip(plain, chords):
        assert np.allclose(b[0], a[0], atol=1e-3) and np.allclose(b[-1], a[-1], atol=1e-3)
        d = b[-1] - b[0]
        rel = b - b[0]
        off = np.abs(d[0] * rel[:, 1] - d[1] * rel[:, 0]) / max(np.linalg.norm(d), 1e-9)
        assert off.max() < 1e-2  # straight


def test_stretch_lengthens_and_shortens_straight_strokes_by_twice_the_amount(manager):
    # open strokes (a closed loop, the box's outline drawn whole, has no ends to stretch)
    plain = _strokes(manager, "stroke width 1px", open_only=True)
    longer = _strokes(manager, "stretch 5px stroke width 1px", open_only=True)
    shorter = _strokes(manager, "stretch -5px stroke width 1px", open_only=True)
    assert plain
    for a, b, c in zip(plain, longer, shorter):
        if _length(a) > 30:
            assert _length(b) == pytest.approx(_length(a) + 10, abs=0.05)
            assert _length(c) == pytest.approx(_length(a) - 10, abs=0.05)


def test_smooth_stays_within_its_tolerance_and_rounds_the_facets(manager):
    mesh = trimesh.creation.icosphere(1)  # a faceted outline
    plain = _strokes(manager, "stroke width 1px", mesh)
    smooth = _strokes(manager, "smooth 1.5px stroke width 1px", mesh)
    for a, b in zip(plain, smooth):
        la, lb = shapely.LineString(a), shapely.LineString(b)
        assert la.hausdorff_distance(lb) <= 1.5 + 0.5
        assert len(b) >= len(a)  # sampled curves


def test_polygonize_keeps_few_vertices_within_its_tolerance(manager):
    mesh = trimesh.creation.icosphere(4)
    plain = _strokes(manager, "stroke width 1px", mesh)
    poly = _strokes(manager, "polygonize 4px stroke width 1px", mesh)
    assert sum(map(len, poly)) < 0.5 * sum(map(len, plain))
    for a, b in zip(plain, poly):
        assert shapely.LineString(a).hausdorff_distance(shapely.LineString(b)) <= 4.0 + 1e-6


def test_order_matters(manager):
    mesh = trimesh.creation.icosphere(3)  # half of its outline: one open, curved stroke
    a = _strokes(manager, "select u < 0.5 chord stretch 6px stroke width 1px", mesh)
    b = _strokes(manager, "select u < 0.5 stretch 6px chord stroke width 1px", mesh)
    assert [len(x) for x in a] and any(abs(_length(x) - _length(y)) > 1e-3
                                       for x, y in zip(a, b))


@pytest.mark.parametrize("body,message", [
    ("chord 2px stroke width 1px", "chord takes no value"),
    ("smooth stroke width 1px", "smooth takes a length in px"),
    ("polygonize 0px stroke width 1px", "polygonize takes a tolerance in (0, 1000] px"),
])
def test_bad_geometry_statements_are_refused(manager, body, message):
    with pytest.raises(StyleError) as e:
        load_style_text(f'style "g"\nlayer a {{ {body} }}\n', manager.registry, "g.style")
    assert e.value.message.startswith(message) and e.value.loc.line == 2


def test_offset_takes_its_place_among_the_geometry_statements(manager):
    # chord then offset: a straight line moved sideways (stays straight); offset then
    # chord: the offset curve's chord (also straight, but between the moved ends)
    mesh = trimesh.creation.icosphere(3)
    pre = "select u < 0.5"
    body = "stroke width 1px"
    plain = _strokes(manager, f"{pre} chord {body}", mesh)
    moved = _strokes(manager, f"{pre} chord offset along normal by 5px {body}", mesh)
    for a, b in zip(plain, moved):
        # every point of the moved chord is 5 px from the plain chord's line
        d = a[-1] - a[0]
        rel = b - a[0]
        off = np.abs(d[0] * rel[:, 1] - d[1] * rel[:, 0]) / np.linalg.norm(d)
        assert np.allclose(off, 5.0, atol=0.05)
