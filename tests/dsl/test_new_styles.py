"""The object's screen size as a style attribute, and the built-in styles that use the
second round's features (technical-pen, brush, lit-ink)."""
from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np
import trimesh
from conftest import make_scene

from stylekit.dsl.load import load_style, load_style_text
from stylekit.pipeline import render_frame

NS = "{http://www.w3.org/2000/svg}"


def _render(manager, style, meshes, **kw):
    scene = make_scene(meshes, kw.pop("eye", (0, -8, 3)), (0, 0, 0), size=(600, 400), **kw)
    return render_frame(scene, style, manager), scene


def test_screen_size_is_the_projected_box_diagonal_of_each_object(manager):
    small = trimesh.creation.box(extents=(1, 1, 1))
    big = trimesh.creation.box(extents=(3, 3, 3))
    big.apply_translation((4, 0, 0))
    small.apply_translation((-3, 0, 0))
    st = load_style_text('style "s"\nlayer a { stroke width screen_size / 100 cap butt }',
                         manager.registry)
    frame, scene = _render(manager, st, [("small", small), ("big", big)])
    widths = sorted({float(p.get("stroke-width"))
                     for p in ET.fromstring(frame.text).iter(f"{NS}path")})
    assert len(widths) == 2  # one per object
    for (name, m), w in zip(sorted([("small", small), ("big", big)],
                                   key=lambda nm: nm[1].extents[0]), widths):
        s, _ = scene.camera.project(np.asarray(m.vertices))
        diag = float(np.linalg.norm(s.max(axis=0) - s.min(axis=0)))
        assert abs(w - diag / 100) < 1e-3, (name, w, diag)


def test_technical_pen_dashes_hidden_lines_in_its_pattern(manager):
    st = load_style("technical-pen", manager.registry)
    frame, _ = _render(manager, st, [("b", trimesh.creation.box())], eye=(2.6, -3.4, 2.2))
    paths = list(ET.fromstring(frame.text).iter(f"{NS}path"))
    dashed = [p for p in paths if p.get("stroke-dasharray")]
    assert dashed and {p.get("stroke-dasharray") for p in dashed} == {"6 2 1 2"}
    solid = [float(p.get("stroke-width")) for p in paths if not p.get("stroke-dasharray")
             and p.get("data-kind") == "silhouette"]
    assert solid and min(solid) > max(float(p.get("stroke-width")) for p in dashed)


def test_brush_is_wider_near_the_camera(manager):
    import shapely
    st = load_style("brush", manager.registry)
    near = trimesh.creation.icosphere(subdivisions=3)
    far = trimesh.creation.icosphere(subdivisions=3)
    far.apply_translation((5, 14, 0))
    frame, scene = _render(manager, st, [("near", near), ("far", far)], eye=(0, -6, 0),
                           up=(0, 0, 1))
    outlines = []
    for p in ET.fromstring(frame.text).iter(f"{NS}path"):
        xy = np.array([[float(v) for v in t.split(",")] for t in
                       p.get("d").replace("M", "").replace(" Z", "").split(" L")])
        outlines.append(shapely.Polygon(xy).buffer(0))
    # mean stroke width of an outline ~ 2 area / perimeter; the near sphere's is on the left
    cx = scene.camera.project(np.array([[0.0, 0.0, 0.0], [5.0, 14.0, 0.0]]))[0][:, 0]
    near_w = [2 * o.area / o.length for o in outlines
              if abs(o.centroid.x - cx[0]) < abs(o.centroid.x - cx[1])]
    far_w = [2 * o.area / o.length for o in outlines
             if abs(o.centroid.x - cx[0]) >= abs(o.centroid.x - cx[1])]
    assert near_w and far_w
    assert max(near_w) > 1.5 * max(far_w), (near_w, far_w)


def test_lit_ink_is_lit_from_the_style_without_a_scene_light(manager):
    st = load_style("lit-ink", manager.registry)
    assert st.lights and st.lights[0][0] == "camera"
    frame, _ = _render(manager, st, [("s", trimesh.creation.icosphere(subdivisions=4))])
    kinds = {p.get("data-kind") for p in ET.fromstring(frame.text).iter(f"{NS}path")}
    assert "isophote" in kinds or "shadow-boundary" in kinds
