"""Objects by name: every item of a scene of several objects carries ``data-object`` (its
mesh's name: an OBJ object, a glTF node, a USD prim path), and styles select by it."""
from __future__ import annotations

import xml.etree.ElementTree as ET

import pytest
import trimesh
from helpers import make_scene

from stylekit.dsl.load import load_style_text
from stylekit.errors import StyleError
from stylekit.pipeline import render_frame

NS = "{http://www.w3.org/2000/svg}"


def _scene(*names):
    meshes = []
    for k, name in enumerate(names):
        m = trimesh.creation.box()
        m.apply_translation((2.0 * k, 0, 0))
        meshes.append((name, m))
    return make_scene(meshes, (1, -8, 3), (1, 0, 0))


def _objects(manager, scene, text):
    st = load_style_text(text, manager.registry)
    root = ET.fromstring(render_frame(scene, st, manager).text)
    return [el.get("data-object") for el in root.iter(f"{NS}path")]


def test_items_name_their_object_and_a_style_selects_by_it(manager):
    scene = _scene("/World/Left", "/World/Right")
    every = _objects(manager, scene, 'style "a"\nlayer ink { stroke width 1px }')
    assert every and set(every) == {"/World/Left", "/World/Right"}
    right = _objects(manager, scene, 'style "r"\nlayer ink { select object == "/World/Right"'
                                     ' stroke width 1px }')
    assert right and set(right) == {"/World/Right"}
    left = _objects(manager, scene, 'style "l"\nlayer ink { select object != "/World/Right"'
                                    ' and kind in {silhouette} stroke width 1px }')
    assert left and set(left) == {"/World/Left"}


def test_a_single_object_scene_is_not_tagged(manager):
    assert set(_objects(manager, _scene("only"), 'style "a"\nlayer ink { stroke width 1px }'
                        )) == {None}


def test_object_compares_with_strings_only(manager):
    with pytest.raises(StyleError) as e:
        load_style_text('style "a"\nlayer ink { select object == 3 stroke width 1px }',
                        manager.registry)
    assert "works on numbers" in e.value.message or "string" in e.value.message
