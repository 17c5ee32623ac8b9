"""The object's screen size as a style attribute, and the built-in styles that use the
second round's features (technical-pen, brush, lit-ink)."""
from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np
import trimesh
from helpers import make_scene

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


def _cube(manager, text):
    st = load_style_text(text, manager.registry, "t.style")
    return _render(manager, st, [("b", trimesh.creation.box())], eye=(2.6, -3.4, 2.2))[0]


def test_repeat_draws_the_stroke_once_per_pass_each_with_its_own_noise(manager):
    one = _cube(manager, 'style "a"\npipeline { orientation: projected }\nlayer a {\n'
                         '  offset along normal by 2px * noise(s / 20px)\n'
                         '  stroke width 1px\n}\n')
    three = _cube(manager, 'style "a"\npipeline { orientation: projected }\nlayer a {\n'
                           '  repeat 3\n  offset along normal by 2px * noise(s / 20px)\n'
                           '  stroke width 1px\n}\n')
    d1 = [p.get("d") for p in ET.fromstring(one.text).iter(f"{NS}path")]
    d3 = [p.get("d") for p in ET.fromstring(three.text).iter(f"{NS}path")]
    assert len(d3) == 3 * len(d1)
    n = len(d1)
    assert d3[:n] == d1  # pass 0 is the plain layer
    assert d3[n:2 * n] != d1 and d3[2 * n:] != d3[n:2 * n]  # the others wander
    again = _cube(manager, 'style "a"\npipeline { orientation: projected }\nlayer a {\n'
                           '  repeat 3\n  offset along normal by 2px * noise(s / 20px)\n'
                           '  stroke width 1px\n}\n')
    assert again.text == three.text


def test_pass_counts_the_passes(manager):
    res = _cube(manager, 'style "a"\nlayer a { repeat 2 stroke width 1px + pass * 1px }')
    widths = {p.get("stroke-width") for p in ET.fromstring(res.text).iter(f"{NS}path")}
    assert widths == {"1", "2"}


def test_bad_repeats_are_refused_at_their_position(manager):
    from stylekit.errors import StyleError
    for text, col in (("layer a { repeat 0 stroke width 1px }", 18),
                      ("layer a { repeat 2.5 stroke width 1px }", 18),
                      ("layer a { repeat 99 stroke width 1px }", 18),
                      ("layer a { repeat 3px stroke width 1px }", 18)):
        try:
            load_style_text(text, manager.registry, "t.style")
        except StyleError as e:
            assert "repeat" in e.message and e.loc.col == col, (text, e.message, e.loc)
        else:
            raise AssertionError(f"accepted: {text}")
