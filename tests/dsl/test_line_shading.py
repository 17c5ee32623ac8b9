"""Curves know the light: ``ndotl`` at every curve point, so line weight can follow the
shading ("lines thicker in darker areas") with the regions' own light."""
from __future__ import annotations

import xml.etree.ElementTree as ET
from types import SimpleNamespace

import numpy as np
import shapely
import trimesh
from helpers import make_scene

from stylekit.dsl.load import load_style_text
from stylekit.pipeline import render_frame

NS = "{http://www.w3.org/2000/svg}"
STYLE = """style "shade-weight"
light world 1, 0, 0
layer rim { select kind in {silhouette} stroke width 0.5px + 5px * (1 - max(ndotl, 0)) }
"""


def _ink(text):
    """The union of the drawn polygons (a variable-width stroke is filled outlines)."""
    polys = []
    for el in ET.fromstring(text).iter(f"{NS}path"):
        nums = np.array([float(v) for v in el.get("d").replace("M", " ").replace("L", " ")
                         .replace("Z", " ").replace(",", " ").split()]).reshape(-1, 2)
        polys.append(shapely.Polygon(nums).buffer(0))
    return shapely.union_all(polys)


def test_a_sphere_lit_from_the_right_is_outlined_thick_on_its_dark_left(manager):
    st = load_style_text(STYLE, manager.registry)
    sphere = trimesh.creation.icosphere(subdivisions=4)
    # looking down -z: screen right is world +x, towards the light
    scene = make_scene([("ball", sphere)], (0, 0, 6), (0, 0, 0), up=(0, 1, 0),
                       size=(400, 400))
    ink = _ink(render_frame(scene, st, manager).text)
    cx = 200.0
    left = ink.intersection(shapely.box(0, 0, cx - 20, 400)).area
    right = ink.intersection(shapely.box(cx + 20, 0, 400, 400)).area
    # at the rim n . l = cos(angle from +x): the dark left half is 5.5 px wide all round,
    # the lit right half 0.5 + 5 (1 - cos) px, 2.3 px on average
    assert left > 2 * right, (left, right)
    # the lit extreme is drawn at the lit weight: the rightmost sliver is thin
    tip = ink.intersection(shapely.box(cx + 75, 180, 400, 220))
    assert 0 < tip.bounds[2] - tip.bounds[0] < 3.0


def test_ndotl_at_curve_points_matches_the_normal_towards_the_light(manager):
    from stylekit.dsl.env import point_attrs

    st = load_style_text(STYLE, manager.registry)
    sphere = trimesh.creation.icosphere(subdivisions=4)
    scene = make_scene([("ball", sphere)], (0, 0, 6), (0, 0, 0), up=(0, 1, 0),
                       size=(400, 400), lights=[(1, 0, 0)])
    frame = render_frame(scene, st, manager)
    curves = frame.curves  # what the stylize stage drew from
    ctx = SimpleNamespace(scene=scene, style=st)
    v = point_attrs(ctx, curves)["ndotl"]()
    # on a unit sphere the normal is the position: n . l = x
    x = curves.points[:, 0] / np.linalg.norm(curves.points, axis=1)
    assert np.all(np.isfinite(v))
    assert np.abs(v - x).max() < 0.05
