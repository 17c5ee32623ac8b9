"""Plugin curve kinds: an algorithm declares a new kind (``Algorithm(kinds=...)``, through
the one registration hook ``stylekit_register_algorithms``), styles select it while the
plugin is loaded, its SVG paths carry it as ``data-kind``, faulty declarations mark the
plugin broken, and built-in outputs do not change."""
from __future__ import annotations

import re
import textwrap
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from helpers import DATA, SVG_NS, installed_manager, make_scene, seg_dist, svg_paths

from stylekit import hookimpl
from stylekit.model.curves import BUILTIN_KINDS, KINDS, MAX_KINDS, Kind, use_kinds
from stylekit.dsl.load import load_style, load_style_text
from stylekit.errors import PluginError, StyleError
from stylekit.listing import plugins_json, plugins_text
from stylekit.manager import load_manager
from stylekit.pipeline import render_frame
from stylekit.model.style import Layer, Stroke, Style, default_style
from stylekit.dsl.check import check_style

#: A third-party generator: sharp mesh edges split into convex ``ridge`` and concave
#: ``valley`` curves -- two kinds stylekit does not have.
RIDGES = '''
import numpy as np
from stylekit.plugin import (Algorithm, Curves, Kind, Param, edge_curves, edges,
                             face_normals, hookimpl)

KINDS_ADDED = (Kind("ridge", "convex sharp edges (ridges)"),
               Kind("valley", "concave sharp edges (valleys)"))


def sides(scene, angle):
    """(convex, concave) edge ids among manifold edges sharper than ``angle`` degrees."""
    et = edges(scene)
    man = np.flatnonzero(et.face_count == 2)
    n = face_normals(scene)
    n0, n1 = n[et.face0[man]], n[et.face1[man]]
    sharp = np.einsum("ij,ij->i", n0, n1) < np.cos(np.radians(180.0 - angle))
    f1 = scene.faces[et.face1[man]]
    ev = et.vertices[man]
    far = np.where((f1 != ev[:, :1]) & (f1 != ev[:, 1:]), f1, -1).max(axis=1)
    side = np.einsum("ij,ij->i", scene.vertices[far] - scene.vertices[ev[:, 0]], n0)
    return man[sharp & (side <= 0)], man[sharp & (side > 0)]


def ridges(ctx, _data, angle):
    convex, concave = sides(ctx.scene, angle)
    return Curves.concat([edge_curves(ctx.scene, convex, "ridge"),
                          edge_curves(ctx.scene, concave, "valley")])


@hookimpl
def stylekit_register_algorithms():
    return [Algorithm("contours", "ridges", ridges,
                      (Param("angle", "float", 134.0, "deg", 0.0, 180.0, "sharpness"),),
                      "Sharp edges as convex ridges and concave valleys.",
                      concurrent=True, kinds=KINDS_ADDED)]
'''

#: A plugin whose one kind sorts before the others' (its index must not depend on when
#: it loads).
APEX = '''
import numpy as np
from stylekit.plugin import Algorithm, Kind, edge_curves, edges, hookimpl


def apex(ctx, _data):
    return edge_curves(ctx.scene, np.zeros(0, np.int64), "apex")


@hookimpl
def stylekit_register_algorithms():
    return [Algorithm("contours", "apex", apex, (), "Nothing, tagged apex.",
                      kinds=(Kind("apex", "an empty kind"),))]
'''


def _kind_plugin(name, decl):
    """Plugin source registering one generator that declares the kinds ``decl``."""
    return textwrap.dedent(f'''
        from stylekit.plugin import Algorithm, Curves, Kind, hookimpl

        @hookimpl
        def stylekit_register_algorithms():
            return [Algorithm("contours", "{name}", lambda ctx, data: Curves.empty(), (),
                              "A generator declaring kinds.", kinds={decl})]
        ''')


STYLE = """
style "ridges"
pipeline {
  contours: silhouette, ridges(angle = 120deg)
  visibility: ray
  chaining: chain
}
layer r {
  select kind in {ridge}
  stroke color #aa0000 width 1px
}
layer v {
  select kind in {valley}
  stroke color #0000aa width 1px
}
layer s {
  select kind in {silhouette}
  stroke width 1.5px
}
"""


def _fandisk():
    import trimesh
    m = trimesh.load(DATA / "fandisk.off", process=False)
    c = m.bounds.mean(axis=0)
    r = float(np.linalg.norm(m.extents))
    return make_scene([("fandisk", m)], c + r * np.array([1.1, -1.4, 0.9]), c)


def _module(tmp_path, name, source):
    p = tmp_path / f"{name}.py"
    p.write_text(source)
    return p


@pytest.fixture
def ridged(tmp_path):
    """A manager with the ridges plugin loaded as ``--plugin FILE`` does."""
    return load_manager(plugins=[str(_module(tmp_path, "ridgeplug", RIDGES))])


def _layer_paths(text, layer):
    """[(data-kind, (n, 2) px points)] of the paths in ``<g id="layer-LAYER">``."""
    root = ET.fromstring(text)
    group = next(g for g in root.iter(f"{SVG_NS}g") if g.get("id") == f"layer-{layer}")
    return [(el.get("data-kind"), np.array([float(x) for x in re.findall(
        r"-?\d+(?:\.\d+)?", el.get("d"))]).reshape(-1, 2)) for el in group.iter(f"{SVG_NS}path")]


def _edge_segments(scene, ids):
    """(E, 2, 2) px: the given mesh edges projected."""
    from stylekit.geometry.topology import edges
    ev = edges(scene).vertices[ids]
    screen, _ = scene.camera.project(scene.vertices[ev.reshape(-1)])
    return screen.reshape(-1, 2, 2)


def _near(points, segments, tol=0.05):
    """Whether every point lies within ``tol`` px of one of the segments."""
    d = np.min([seg_dist(points, a, b) for a, b in segments], axis=0)
    return bool(np.all(d <= tol))


def test_plugin_kinds_follow_the_builtins_sorted_by_name(ridged, tmp_path):
    kinds = ridged.registry.kinds
    assert tuple(kinds[:len(BUILTIN_KINDS)]) == BUILTIN_KINDS  # built-ins keep their indices
    assert list(kinds)[len(BUILTIN_KINDS):] == ["ridge", "valley"]
    assert kinds.index("valley") == 12 and "ridge" in kinds and len(kinds) == 13
    assert kinds.plugin_kinds["ridge"].source.startswith("local ")
    # the order is the names', not the load order's
    apex = _module(tmp_path, "apexplug", APEX)
    ridges = tmp_path / "ridgeplug.py"
    one = load_manager(plugins=[str(apex), str(ridges)]).registry.kinds
    two = load_manager(plugins=[str(ridges), str(apex)]).registry.kinds
    assert tuple(one) == tuple(two) == BUILTIN_KINDS + ("apex", "ridge", "valley")
    # each manager has its own kinds; outside a render KINDS is the built-ins
    assert tuple(ridged.registry.kinds)[-2:] == ("ridge", "valley")
    assert tuple(KINDS) == BUILTIN_KINDS and "ridge" not in KINDS


def test_style_selecting_a_plugin_kind_draws_exactly_its_curves(ridged, tmp_path):
    scene = _fandisk()
    only = STYLE.replace("silhouette, ", "")  # the plugin's generator alone
    result = render_frame(scene, load_style_text(only, ridged.registry, "r.style"), ridged)
    kinds = ridged.registry.kinds
    nature = result.stages["trimming"].curve_attrs["nature"]
    convex, concave = _sides(tmp_path, scene)
    assert len(convex) > 50 and len(concave) > 10
    for layer, kind, ids, least in (("r", "ridge", convex, 10), ("v", "valley", concave, 1)):
        paths = _layer_paths(result.text, layer)
        want = int(np.sum((nature & kinds.bit(kind)) != 0))
        assert want >= least and len(paths) == want, (layer, want, len(paths))
        assert {k for k, _ in paths} == {kind}
        # every drawn point lies on a projected mesh edge of that kind
        segs = _edge_segments(scene, ids)
        assert all(_near(pts, segs) for _, pts in paths)
    assert _layer_paths(result.text, "s") == []
    # beside a built-in generator: an edge both find keeps the built-in kind as its tag
    # (built-ins come first in KINDS) and the plugin's bit in its nature
    mixed_style = load_style_text(STYLE, ridged.registry, "m.style")
    mixed = render_frame(scene, mixed_style, ridged)
    final = mixed.stages["trimming"]
    kind, nature = final.curve_attrs["kind"], final.curve_attrs["nature"]
    ridge = (nature & kinds.bit("ridge")) != 0
    tags = [k for k, _ in _layer_paths(mixed.text, "r")]
    assert len(tags) == int(ridge.sum())
    assert tags.count("ridge") == int(np.sum(kind == kinds.index("ridge"))) > 5
    assert tags.count("silhouette") == int(np.sum(ridge & (kind == 0))) > 0
    assert {k for k, _ in _layer_paths(mixed.text, "s")} == {"silhouette"}
    # the Python API's Layer(kinds=...) tags each curve with the first kind it selects
    py = check_style(Style("py", "", dict(mixed_style.pipeline),
                           (Layer("r", ("ridge",), Stroke("#000000", 1.0)),)), ridged.registry)
    text = render_frame(_fandisk(), py, ridged).text
    assert [p[0] for p in svg_paths(text)] == ["ridge"] * len(tags)


def _sides(tmp_path, scene):
    """The ridges plugin's own (convex, concave) split at 120 degrees, from its module."""
    import importlib.util
    spec = importlib.util.spec_from_file_location("ridge_sides", tmp_path / "ridgeplug.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod.sides(scene, 120.0)


def test_a_plugin_kind_needs_its_plugin(ridged, manager):
    with pytest.raises(StyleError) as e:
        load_style_text(STYLE.replace("ridges(angle = 120deg)", "crease"), manager.registry,
                        "ridges.style")
    assert e.value.message == "unknown kind 'ridge'"
    assert (e.value.loc.line, e.value.loc.col) == (9, 19)
    assert "select kind in {ridge}" in str(e.value)
    # with the plugin, a misspelling still gets the nearest name, the plugin's included
    with pytest.raises(StyleError) as e:
        load_style_text(STYLE.replace("{valley}", "{valey}"), ridged.registry, "t.style")
    assert e.value.message == "unknown kind 'valey'" and "'valley'" in e.value.hint
    # as for other errors, each layer's first unknown kind is reported
    with pytest.raises(StyleError) as e:
        load_style_text(STYLE.replace("ridges(angle = 120deg)", "crease"), manager.registry,
                        "t.style")
    assert [(x.message, x.loc.line) for x in (e.value, *e.value.also)] == [
        ("unknown kind 'ridge'", 9), ("unknown kind 'valley'", 13)]
    # and in the same report as the other layers' errors, in source order
    broken = STYLE.replace("ridges(angle = 120deg)", "crease") + \
        "layer late {\n  stroke width 2deg\n}\n"
    with pytest.raises(StyleError) as e:
        load_style_text(broken, manager.registry, "t.style")
    assert [x.message for x in (e.value, *e.value.also)] == [
        "unknown kind 'ridge'", "unknown kind 'valley'",
        "width takes a number in px, got a number in deg"]
    with pytest.raises(StyleError, match="unknown kind 'ridge'"):
        check_style(Style("py", "", default_style().pipeline, (Layer("r", ("ridge",)),)),
                    manager.registry)


def test_builtin_renders_are_byte_identical_with_the_plugin_loaded(ridged, manager):
    import trimesh
    cow = trimesh.load(DATA / "cow.obj", process=False)
    c = cow.bounds.mean(axis=0)
    r = float(np.linalg.norm(cow.extents))
    for scene_of in (_fandisk, lambda: make_scene([("cow", cow)], c + r * np.array(
            [0.2, -1.5, 0.6]), c, up=(0, 1, 0))):
        for style in ("ink", "tapered-ink"):
            texts = [render_frame(scene_of(), load_style(style, m.registry), m).text
                     for m in (manager, ridged)]
            assert texts[0] == texts[1] and 'data-kind="silhouette"' in texts[0], style


def test_faulty_kind_declarations_mark_the_plugin_broken(tmp_path, monkeypatch):
    many = "tuple(Kind(f'k{i}', 'one of many') for i in range(%d))" % (
        MAX_KINDS - len(BUILTIN_KINDS) - 1)
    mgr = installed_manager(
        tmp_path, monkeypatch,
        ("aridges", "aridges_mod", "a_ridges", RIDGES),
        ("bridges", "bridges_mod", "b_ridges", _kind_plugin(
            "again", "(Kind('ridge', 'mine too'),)")),
        ("builtinkind", "builtinkind_mod", "c_builtin", _kind_plugin(
            "creasy", "(Kind('crease', 'a crease'),)")),
        ("badname", "badname_mod", "d_badname", _kind_plugin(
            "badly", "(Kind('Big_Kind', 'shouting'),)")),
        ("toomany", "toomany_mod", "e_toomany", _kind_plugin("many", many)),
        ("nodoc", "nodoc_mod", "f_nodoc", _kind_plugin("undoc", "(Kind('quiet', ''),)")))
    reasons = {b.name: b.reason for b in mgr.broken}
    assert reasons == {
        "b_ridges": "kind 'ridge' is registered twice: by aridges==1.0 (a_ridges) and by "
                    "bridges==1.0 (b_ridges)",
        "c_builtin": "builtinkind==1.0 (c_builtin): algorithm 'creasy': kind 'crease' is a "
                     "built-in kind; choose another name",
        "d_badname": "badname==1.0 (d_badname): algorithm 'badly': kind 'Big_Kind' is not a "
                     "valid kind name (lowercase letters and digits, words joined by single "
                     "hyphens: 'my-kind')",
        "e_toomany": "toomany==1.0 (e_toomany): algorithm 'many': 19 new kind(s) do not fit: "
                     "the int32 nature bitmask holds 31 kinds, 11 built in and 2 from "
                     "plugins already",
        "f_nodoc": "nodoc==1.0 (f_nodoc): algorithm 'undoc': kind 'quiet' has no doc (one "
                   "sentence for listings)",
    }
    # a broken plugin's algorithm is gone with its kinds; the good one works
    kinds = mgr.registry.kinds
    assert tuple(kinds) == BUILTIN_KINDS + ("ridge", "valley")
    assert kinds.plugin_kinds["ridge"].doc == "convex sharp edges (ridges)"
    assert "again" not in mgr.registry.stage("contours")
    text = render_frame(_fandisk(), load_style_text(STYLE, mgr.registry, "r.style"), mgr).text
    assert 'data-kind="ridge"' in text and 'data-kind="silhouette"' in text
    # a kind only a broken plugin might provide: the error says which plugins failed
    with pytest.raises(StyleError) as e:
        load_style_text(STYLE.replace("{valley}", "{quiet}"), mgr.registry, "q.style")
    assert "failed to load" in e.value.hint and "f_nodoc" in e.value.hint
    # the same plugin given explicitly is an error, not a warning
    with pytest.raises(PluginError, match="kind 'crease' is a built-in kind"):
        load_manager(plugins=[str(tmp_path / "builtinkind_mod.py")])


def test_exactly_the_bitmask_fits(tmp_path):
    room = MAX_KINDS - len(BUILTIN_KINDS)
    full = _module(tmp_path, "fullplug", _kind_plugin(
        "full", f"tuple(Kind(f'k{{i:02d}}', 'one of many') for i in range({room}))"))
    mgr = load_manager(plugins=[str(full)])
    assert len(mgr.registry.kinds) == MAX_KINDS and mgr.registry.kinds[-1] == f"k{room - 1}"
    # the last bit is still a positive int32 (the sign bit stays unused)
    assert np.int32(mgr.registry.kinds.bit(f"k{room - 1}")) == 1 << 30
    over = _module(tmp_path, "overplug", _kind_plugin("over", "(Kind('one-more', 'x'),)"))
    with pytest.raises(PluginError, match="do not fit"):
        load_manager(plugins=[str(full), str(over)])


def test_plugins_listing_shows_the_kinds_a_plugin_adds(ridged):
    text = plugins_text(ridged)
    assert "kinds ridge, valley" in text
    head, _, rest = text.partition("kinds:")
    assert "ridge" in rest.split("plugins:")[0] and "convex sharp edges" in rest
    doc = plugins_json(ridged)
    by_name = {k["name"]: k for k in doc["kinds"]}
    assert [k["name"] for k in doc["kinds"]] == list(ridged.registry.kinds)
    assert by_name["valley"]["index"] == 12 and by_name["crease"]["source"] == "built-in"
    assert by_name["ridge"]["doc"] == "convex sharp edges (ridges)"
    plug = next(p for p in doc["plugins"] if p["algorithms"] == ["contours/ridges"])
    assert plug["kinds"] == ["ridge", "valley"]
    # built-in only: no kinds section, plugin entries unchanged
    plain = load_manager(autoload=False)
    assert "kinds:" not in plugins_text(plain)
    assert all("kinds" not in p for p in plugins_json(plain)["plugins"])


def test_dumps_and_the_contract_suite_know_plugin_kinds(ridged, tmp_path):
    from stylekit.plugins.observers import Dumper
    from stylekit.testing import check_algorithm, check_curves
    dumper = Dumper()
    mgr = load_manager(plugins=[str(tmp_path / "ridgeplug.py")], extra_objects=[dumper])
    render_frame(_fandisk(), load_style_text(STYLE, mgr.registry, "r.style"), mgr)
    contours = next(s for s in dumper.stages if s["stage"] == "contours")["curves"]
    assert {"ridge", "valley", "silhouette"} <= set(contours["kinds"])
    algo = ridged.registry.get("contours", "ridges")
    assert check_algorithm(algo, ridged, scenes=("box", "torus")) == []
    # a kind index past the registry's kinds is still caught
    from stylekit.model.curves import Curves
    c = Curves(np.zeros((2, 3)), np.array([0, 2]), {},
               {"kind": np.array([13], np.int8), "nature": np.array([1 << 13], np.int32)})
    assert any("kind outside KINDS (0..12" in m for _, m in
               check_curves(c, kinds=ridged.registry.kinds))
    with use_kinds(ridged.registry.kinds):
        assert len(KINDS) == 13 and KINDS[12] == "valley"
    assert len(KINDS) == len(BUILTIN_KINDS)


def test_kind_records_are_checked():
    with pytest.raises(PluginError, match="which is not a stylekit Kind"):
        load_manager(extra_objects=[_Plugin(kinds=("ridge",))])
    with pytest.raises(PluginError, match="kind 'region' is a built-in kind"):
        load_manager(extra_objects=[_Plugin(kinds=(Kind("region", "the regions' tag"),))])
    # one plugin may declare the same kind on several algorithms
    mgr = load_manager(extra_objects=[_Plugin(kinds=(Kind("dup", "a"),), twice=True)])
    assert mgr.registry.kinds[-1] == "dup" and len(mgr.registry.kinds) == 12
    with pytest.raises(PluginError, match="kind 'dup' is already declared differently"):
        load_manager(extra_objects=[_Plugin(kinds=(Kind("dup", "a"), Kind("dup", "b")))])


class _Plugin:
    """An in-memory plugin whose generator(s) declare ``kinds``."""

    __name__ = "kindplug"

    def __init__(self, kinds, twice=False):
        self.kinds, self.twice = kinds, twice

    @hookimpl
    def stylekit_register_algorithms(self):
        from stylekit.model.curves import Curves
        from stylekit.registry import Algorithm
        names = ("one", "two") if self.twice else ("one",)
        return [Algorithm("contours", n, lambda ctx, data: Curves.empty(), (), "kinds",
                          kinds=self.kinds) for n in names]



def test_kinds_of_a_plugins_curves_outside_its_render_say_what_to_pass(ridged):
    """``run_algorithm``'s output read with ``Curves.kinds()`` after the render: a plugin's
    kind is no bare IndexError, and the registry's table names it."""
    from stylekit.testing import run_algorithm
    out = run_algorithm(ridged.registry.get("contours", "ridges"), _fandisk(), manager=ridged)
    assert out.n_curves
    with pytest.raises(ValueError, match=r"curves.kinds\(manager.registry.kinds\)"):
        out.kinds()
    assert {"ridge", "valley"} & set(out.kinds(ridged.registry.kinds))
