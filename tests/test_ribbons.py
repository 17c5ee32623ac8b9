"""Ribbons (stylize): one-sided, trimmed strips as valid polygons on the correct side."""
from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

import stylekit

DATA = Path(__file__).parent / "data"
TRIMS = "trimming: medial_axis, depth, tjunction"


def _style(tmp_path, body: str, contours: str = "silhouette", name: str = "rib") -> Path:
    p = tmp_path / f"{name}.style"
    # chained as the ribbon styles chain (split at sharp corners, ribbons paper 3.1; the
    # default line style does not split)
    p.write_text(f'style "{name}"\npipeline {{\n  contours: {contours}\n  cleanup: pixar\n'
                 f'  chaining: chain(split_angle = 100deg)\n'
                 f'  orientation: projected\n  {TRIMS}\n}}\nlayer r {{\n{body}\n}}\n')
    return p


def _polygons(drawing, kind):
    import shapely
    return [shapely.Polygon(it.points, it.holes or None) for layer in drawing.layers
            for it in layer.items if it.kind == kind]


def _overlap(polys) -> float:
    """Area covered by more than one polygon, as a fraction of their total area."""
    import shapely
    arr = np.array(polys, dtype=object)
    total = float(shapely.area(arr).sum())
    return (total - float(shapely.union_all(arr).area)) / total


@pytest.fixture(scope="module")
def sphere():
    import trimesh
    return trimesh.creation.icosphere(subdivisions=4)


@pytest.mark.parametrize("side", ["outside", "inside"])
def test_sphere_ribbon_lies_on_its_side_of_the_disc(tmp_path, sphere, side):
    import shapely
    width = 6.0
    res = stylekit.render(sphere, _style(tmp_path, f"  ribbon {side} width {width}px"),
                          size=(400, 400))
    polys = _polygons(res.frame.drawing, f"ribbon-{side}")
    assert polys and all(p.is_valid for p in polys)
    curves = res.frame.curves
    assert curves.n_curves == 1  # one loop (opened at a point by chaining)
    disc = shapely.Polygon(curves.attrs["screen"])  # the silhouette's projected disc
    ribbon = shapely.union_all(polys)
    if side == "outside":
        assert ribbon.intersection(disc).area < 0.5
        assert disc.buffer(width + 0.5).contains(ribbon)
        ring = disc.buffer(width).area - disc.area
    else:
        assert ribbon.difference(disc).area < 0.5
        assert ribbon.intersection(disc.buffer(-width - 0.5)).area < 0.5
        ring = disc.area - disc.buffer(-width).area
    assert ribbon.area == pytest.approx(ring, rel=0.05)
    assert _overlap(polys) < 1e-3


def test_ribbons_are_tagged_in_their_layer_and_deterministic(tmp_path):
    style = _style(tmp_path, "  select kind in {silhouette}\n"
                             "  ribbon both width 4px color #aa0000\n"
                             "  stroke width 1px", contours="silhouette, crease")
    a = stylekit.render(DATA / "cow.obj", style, size=(512, 512))
    b = stylekit.render(DATA / "cow.obj", style, size=(512, 512))
    assert a.svg == b.svg
    layer = re.search(r'<g[^>]*id="layer-r"[^>]*>(.*?)</g>', a.svg, re.S).group(1)
    kinds = re.findall(r'data-kind="([^"]+)"', layer)
    assert {"ribbon-outside", "ribbon-inside", "silhouette"} <= set(kinds)
    # the ribbons come first (below the stroke) and name their source curve's kind
    assert kinds.index("silhouette") > kinds.index("ribbon-inside")
    ribbons = re.findall(r"<path[^>]*ribbon-[^>]*>", layer)
    assert ribbons and all('data-source-kind="silhouette"' in r for r in ribbons)


@pytest.mark.parametrize("width", [6, 16])
def test_trimmed_ribbons_are_valid_and_barely_overlap_on_a_real_model(tmp_path, width):
    """The cow: every ribbon polygon valid; ribbons on one side overlap by at most 0.5 %
    of their area, and far less than the same ribbons untrimmed (wide ones too, 16 px:
    fold-overs at concave turns are trimmed away; benchmarks/ribbon_overlap.py measures
    every model)."""
    from stylekit.plugins.stylize.layers import layers
    style = _style(tmp_path, f"  select kind in {{silhouette, intersection}}\n"
                             f"  ribbon outside width {width}px\n"
                             f"  ribbon inside width {width / 2}px",
                   contours="silhouette, crease, border, intersection")
    res = stylekit.render(DATA / "cow.obj", style, size=(1024, 1024))
    curves = res.frame.stages["trimming"]
    lifted = type(curves)(curves.points, curves.offsets, dict(curves.attrs),
                          dict(curves.curve_attrs))
    for name in ("ribbon_outside", "ribbon_inside"):
        lifted.attrs[name] = np.full(curves.n_points, 1e4)
    ctx = _ctx(res, style)
    untrimmed = layers(ctx, lifted)
    for side in ("outside", "inside"):
        polys = _polygons(res.frame.drawing, f"ribbon-{side}")
        assert len(polys) > 10 and all(p.is_valid for p in polys)
        trimmed, raw = _overlap(polys), _overlap(_polygons(untrimmed, f"ribbon-{side}"))
        assert trimmed < 0.005 and trimmed < raw / 5, (side, trimmed, raw)


def _ctx(res, style):
    from stylekit.api import resolve_style
    from stylekit.build import build_scene
    from stylekit.manager import load_manager
    from stylekit.pipeline import FrameContext
    manager = load_manager()
    scene, _ = build_scene(DATA / "cow.obj", res.camera, None)
    return FrameContext(scene, resolve_style(str(style), manager.registry), manager.registry)


def test_colour_along_the_ribbon_gives_valid_pieces(tmp_path, sphere):
    res = stylekit.render(sphere, _style(tmp_path, "  ribbon outside width 5px "
                                                   "color mix(#ff0000, #0000ff, u) "
                                                   "opacity 0.5"), size=(300, 300))
    items = [it for layer in res.frame.drawing.layers for it in layer.items]
    rgb = np.array(sorted({tuple(int(it.paint["fill"][k:k + 2], 16) for k in (1, 3, 5))
                           for it in items}))
    assert len(items) > 10 and len(rgb) > 5
    # from red at the start of the loop to blue at its end
    assert ((rgb[:, 0] > 230) & (rgb[:, 2] < 25)).any()
    assert ((rgb[:, 2] > 230) & (rgb[:, 0] < 25)).any()
    import shapely
    assert all(shapely.Polygon(it.points, it.holes or None).is_valid for it in items)
    assert all(it.paint.get("fill-opacity") == 0.5 for it in items)


def test_builtin_ribbon_styles_check_and_render(tmp_path):
    from stylekit.dsl.load import check_renderable, load_style
    from stylekit.manager import load_manager
    reg = load_manager().registry
    for name in ("outside-ribbon", "inside-outside"):
        st = load_style(name, reg)
        assert [c.name for c in st.choices("trimming")] == ["medial_axis", "depth",
                                                            "tjunction"]
        assert check_renderable(st, reg) == []
    svg = stylekit.render(DATA / "elephant.off", "outside-ribbon", size=(300, 300),
                          up=(1, 0, 0)).svg
    assert 'data-kind="ribbon-outside"' in svg


@pytest.mark.parametrize("side", ["outside", "inside"])
def test_a_closed_outlines_ribbon_is_one_strip_round_its_hole(tmp_path, sphere, side):
    # inside-outside chains the outline as one closed loop: its ribbon is one path of
    # two rings filled even-odd (not pieces cut across the strip by straight seams),
    # and the disc inside stays unpainted
    import io

    import cairosvg
    from PIL import Image
    res = stylekit.render(sphere, "inside-outside", size=(400, 400))
    items = [it for layer in res.frame.drawing.layers for it in layer.items
             if it.kind == f"ribbon-{side}"]
    assert len(items) == 1 and len(items[0].holes) == 1
    assert items[0].paint["fill-rule"] == "evenodd"
    assert len(re.findall(rf'<path d="M[^"]*Z M[^"]*Z"[^>]*data-kind="ribbon-{side}"',
                          res.svg)) == 1
    im = np.asarray(Image.open(io.BytesIO(cairosvg.svg2png(
        bytestring=res.svg.encode(), background_color="white"))).convert("L"))
    ring = np.asarray(items[0].points)
    c = ring.mean(axis=0)
    assert im[int(c[1]), int(c[0])] > 250  # the middle of the disc: not filled
    r_out, r_in = (np.median(np.linalg.norm(np.asarray(g) - c, axis=1))
                   for g in (ring, items[0].holes[0]))
    assert 2 < r_out - r_in < 7  # a strip of the ribbon's width (6 px, inside half)
    assert im[int(c[1]), int(c[0] + (r_out + r_in) / 2)] < 200  # on the strip: painted


def test_the_cows_outline_ribbon_is_one_strip_through_its_t_junctions():
    # where an inner silhouette starts on the outline (the belly's edge over the front
    # leg, the horns and ears) its ribbon gives way to the outline's, which goes on:
    # one outside strip along the whole outline (it was cut into 4 there)
    import shapely

    from stylekit.model.camera import Camera
    cam = Camera.look_at((-3.04603, 1.44568, 1.90656), (0.0044775, -0.079573, 0.0),
                         (0, 1, 0), fov=35, size=(1024, 768))
    res = stylekit.render(DATA / "cow.obj", "inside-outside", camera=cam)
    chains = res.frame.stages["chaining"]
    length = chains.screen_lengths()
    loop = int(np.argmax(np.where(chains.curve_attrs["outline"], length, 0)))
    assert length[loop] > 1500 and chains.curve_attrs["closed"][loop]
    pts = chains.attrs["screen"][chains.offsets[loop]:chains.offsets[loop + 1]]
    strips = _polygons(res.frame.drawing, "ribbon-outside")
    biggest = max(strips, key=lambda p: p.area)
    near = shapely.distance(biggest, shapely.points(pts)) < 1.0
    assert near.mean() > 0.97, near.mean()


def test_a_ribbon_piece_shorter_than_two_widths_between_pinches_is_not_drawn():
    # trimming pinches a strip to width 0 at two points 5 px apart: what is left between
    # them is all cap, a stray dash, and is left out; a longer piece is drawn
    from types import SimpleNamespace

    from stylekit.plugins.stylize.ribbons import _without_stubs
    x = np.arange(0.0, 60.0)
    fr = SimpleNamespace(screen=np.c_[x, np.zeros_like(x)])
    w = np.full(len(x), 6.0)
    w[[20, 26, 45]] = 0.0  # pieces: 0-19 (to the run's start), 21-25, 27-44, 46-59
    out = _without_stubs(w, fr, [(np.arange(len(x)), False, (True, True))])
    assert np.all(out[21:26] == 0)  # 6 px between its pinches < 2 x 6 px
    assert np.all(out[27:45] == 6) and np.all(out[:20] == 6) and np.all(out[46:] == 6)
    whole = _without_stubs(np.full(8, 6.0), fr, [(np.arange(8), False, (True, True))])
    assert np.all(whole == 6)  # a whole ribbon, short or not, is the style's to select
    # trimmed to a hairline all along (a gap narrower than the ribbon): not a ribbon
    thin = np.full(len(x), 6.0)
    thin[20:40] = 0.8
    thin[[19, 40]] = 0.0
    out = _without_stubs(thin, fr, [(np.arange(len(x)), False, (True, True))])
    assert np.all(out[20:40] == 0) and np.all(out[:19] == 6) and np.all(out[41:] == 6)
    hair = _without_stubs(np.full(8, 0.8), fr, [(np.arange(8), False, (True, True))])
    assert np.all(hair == 0)


@pytest.mark.parametrize("style", ["inside-outside", "outside-ribbon", "camera-glow", "wave"])
def test_builtin_ribbon_styles_give_a_dash_no_flag(style):
    """A stray dash with a ribbon of full width read as a flag (wave's black trapezoid on
    bunny00's paw, camera-glow's fans on the cow's face): every built-in ribbon style
    ribbons no curve shorter than 12 px and none wider than an eighth of its length.  A
    sphere far away (a silhouette 11 px round) gets none; nearer (45 px round), its ribbons
    reach at most an eighth of its outline (5.6 px) from it."""
    import trimesh
    import shapely

    sphere = trimesh.creation.icosphere(subdivisions=3)
    def view(z):
        return stylekit.Camera.look_at((0, 0, z), (0, 0, 0), fov=35, size=(200, 200))
    far = stylekit.render(sphere, style, camera=view(175))
    assert not _polygons(far.frame.drawing, "ribbon-outside") + \
        _polygons(far.frame.drawing, "ribbon-inside")
    near = stylekit.render(sphere, style, camera=view(40))
    polys = _polygons(near.frame.drawing, "ribbon-outside") + \
        _polygons(near.frame.drawing, "ribbon-inside")
    assert polys
    curves = near.frame.curves
    k = int(np.argmax(curves.screen_lengths()))
    loop = float(curves.screen_lengths()[k])
    assert loop < 50  # a silhouette short enough for the eighth to bind
    line = shapely.LinearRing(curves.attrs["screen"][curves.offsets[k]:curves.offsets[k + 1]])
    assert line.buffer(0.125 * loop + 0.5).contains(shapely.union_all(polys))
