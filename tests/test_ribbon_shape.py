"""The shape of a ribbon (issue 21): caps at open ends, v across it, no specks, a wave of
one wavelength in px, u and s along the whole chain."""
from __future__ import annotations

import numpy as np
import pytest

import stylekit

PIPE = ("pipeline {\n  contours: silhouette\n  cleanup: pixar\n  orientation: projected\n"
        "  trimming: medial_axis, depth, tjunction\n}\n")


def _style(tmp_path, body: str) -> str:
    p = tmp_path / "shape.style"
    p.write_text(f'style "shape"\n{PIPE}layer r {{\n{body}\n}}\n')
    return str(p)


def _items(res, kind):
    return [it for layer in res.frame.drawing.layers for it in layer.items if it.kind == kind]


def _union(items):
    import shapely
    return shapely.union_all([shapely.Polygon(it.points, it.holes or None) for it in items])


@pytest.fixture(scope="module")
def sphere():
    import trimesh
    return trimesh.creation.icosphere(subdivisions=4)


def _loop(res):
    """The sphere's silhouette: its screen points (M, 2 px), arc length from its start
    (M, px), the disc's centre and radius (px)."""
    curves = res.frame.curves
    assert curves.n_curves == 1
    pts = curves.attrs["screen"]
    s = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))]
    centre = pts.mean(axis=0)
    return pts, s, centre, float(np.linalg.norm(pts - centre, axis=1).mean())


def _thickness(ribbon, centre, point, reach=30.0) -> float:
    """The ribbon's extent along the ray from the disc's centre through ``point``, px."""
    from shapely.geometry import LineString
    d = (point - centre) / np.linalg.norm(point - centre)
    ray = LineString([point - reach * d, point + reach * d])
    return float(ray.intersection(ribbon).length)


def test_a_tapered_ribbon_is_0_wide_at_its_ends_and_full_width_mid_way(tmp_path, sphere):
    """An open arc (a part of the sphere's silhouette, by select): the default cap
    tapers the 6 px ribbon to nothing at both ends, over 2 x 6 px, and leaves it whole
    in between; cap butt keeps it whole to its ends."""
    body = "  select u > 0.1 and u < 0.6\n  ribbon outside width 6px color #000000"
    res = stylekit.render(sphere, _style(tmp_path, body), size=(400, 400))
    pts, s, centre, _ = _loop(res)
    ribbon = _union(_items(res, "ribbon-outside"))
    u = s / s[-1]
    sel = np.flatnonzero((u > 0.1) & (u < 0.6))
    a, b = sel[0], sel[-1]
    assert _thickness(ribbon, centre, pts[a]) < 0.6
    assert _thickness(ribbon, centre, pts[b]) < 0.6
    mid = sel[len(sel) // 2]
    assert _thickness(ribbon, centre, pts[mid]) == pytest.approx(6.0, abs=0.3)
    inside = sel[(s[sel] > s[a] + 13) & (s[sel] < s[b] - 13)]
    assert min(_thickness(ribbon, centre, pts[k]) for k in inside) > 5.7
    # the taper is gradual: about half the width a taper length's half in
    half = sel[np.argmin(np.abs(s[sel] - (s[a] + 6.0)))]
    mid = _thickness(ribbon, centre, pts[half])
    assert mid > 1.5 and mid < 4.5, mid
    butt = stylekit.render(sphere, _style(tmp_path, body + " cap butt"), size=(400, 400))
    ribbon = _union(_items(butt, "ribbon-outside"))
    assert _thickness(ribbon, centre, pts[a + 1]) > 5.5  # square from the first point
    rnd = stylekit.render(sphere, _style(tmp_path, body + " cap round"), size=(400, 400))
    assert _union(_items(rnd, "ribbon-outside")).area > ribbon.area + 20  # two caps


def test_v_fades_opacity_from_the_curve_to_the_edge(tmp_path, sphere):
    """`opacity 1 - v` on a 12 px ribbon: bands across it, opaque next to the curve and
    clear at its outer edge, opacity falling with the distance from the curve; together
    the bands cover the same ring as one ribbon without v."""
    res = stylekit.render(sphere, _style(tmp_path, "  ribbon outside width 12px "
                                                   "color #ff8800 opacity 1 - v"),
                          size=(400, 400))
    _, _, centre, radius = _loop(res)
    items = _items(res, "ribbon-outside")
    dist = np.array([np.linalg.norm(it.points - centre, axis=1).mean() - radius
                     for it in items])  # how far out the band lies
    op = np.array([it.paint.get("fill-opacity", 1.0) for it in items])
    assert len(set(op.round(3))) >= 6
    assert op[dist < 2].min() > 0.8 and op[dist > 9.5].max() < 0.2
    assert np.corrcoef(dist, op)[0, 1] < -0.95
    plain = stylekit.render(sphere, _style(tmp_path, "  ribbon outside width 12px "
                                                     "color #ff8800 opacity 0.5"),
                            size=(400, 400))
    one = _items(plain, "ribbon-outside")
    assert len(one) < len(items) / 4  # no v, no bands
    assert _union(items).symmetric_difference(_union(one)).area < 0.01 * _union(one).area


def test_v_is_only_for_a_ribbons_paint(manager):
    from stylekit.dsl.load import load_style_text
    from stylekit.errors import StyleError
    for body in ("stroke opacity 1 - v", "ribbon outside width 4px * v", "select v < 0.5"):
        with pytest.raises(StyleError, match="across a ribbon"):
            load_style_text(f"{PIPE}layer l {{\n  {body}\n}}\n", manager.registry, "t.style")
    with pytest.raises(StyleError, match="taper, round, butt"):
        load_style_text(f"{PIPE}layer l {{\n  ribbon outside cap square\n}}\n",
                        manager.registry, "t.style")


def test_no_ribbon_polygon_under_4px2_on_the_bunny(shared):
    import shapely
    res = stylekit.render(shared / "models" / "bunny00.off", "inside-outside")
    items = _items(res, "ribbon-outside") + _items(res, "ribbon-inside")
    areas = np.array([shapely.Polygon(it.points, it.holes or None).area for it in items])
    assert len(items) > 20 and areas.min() >= 4.0, np.sort(areas)[:5]
    assert all(shapely.Polygon(it.points, it.holes or None).is_valid for it in items)


def _wavelengths(res):
    """Per silhouette loop of the scene: its length (px) and the wavelength (px) of the
    wave its inside ribbon's width makes (the strongest frequency of the width sampled
    every 0.5 px along the loop, away from its seam)."""
    import shapely
    from shapely.geometry import LineString
    curves = res.frame.curves
    ribbon = _union(_items(res, "ribbon-inside"))
    out = []
    for c in range(curves.n_curves):
        pts = curves.attrs["screen"][curves.offsets[c]:curves.offsets[c + 1]]
        ring = shapely.LinearRing(pts)
        step = np.arange(0.0, ring.length, 0.5)
        width = []
        for d in step:
            p = np.asarray(ring.interpolate(d).coords[0])
            t = np.asarray(ring.interpolate(d + 0.5).coords[0]) - p
            nrm = np.array([-t[1], t[0]]) / max(np.linalg.norm(t), 1e-9)
            ray = LineString([p - 12 * nrm, p + 12 * nrm])
            width.append(ray.intersection(ribbon).length)
        width = np.asarray(width)[len(step) // 10: len(step) - len(step) // 10]
        # the strongest frequency of the width along the loop, away from its seam
        power = np.abs(np.fft.rfft((width - width.mean()) * np.hanning(len(width))))
        freq = np.fft.rfftfreq(len(width), d=0.5)  # cycles per px
        k = int(np.argmax(power[1:])) + 1
        out.append((ring.length, 1.0 / freq[k]))
    return out


def test_the_wave_has_one_wavelength_in_px_on_a_long_and_a_short_chain():
    """The built-in wave style on two spheres, one twice the other's size: both
    silhouettes carry waves of the style's wavelength (px), whatever their length."""
    import trimesh
    big = trimesh.creation.icosphere(subdivisions=4, radius=1.0)
    small = trimesh.creation.icosphere(subdivisions=4, radius=0.5)
    small.apply_translation((2.8, 0, 0))  # apart on screen: two outline loops
    res = stylekit.render([big, small], "wave", overrides={"wavelength": "40px"},
                          size=(800, 500))
    got = _wavelengths(res)
    assert len(got) == 2
    lengths = sorted(g[0] for g in got)
    assert lengths[1] > 1.6 * lengths[0]
    for length, wave in got:
        assert wave == pytest.approx(40.0, rel=0.12), (length, wave)


def test_u_and_s_run_along_the_whole_chain_not_the_selected_piece(tmp_path, sphere):
    """s is the arc length from the curve's start: a run that select cuts out starts at
    its s there, not at 0 (the colour along it is that of its place on the chain)."""
    body = ("  select u > 0.5\n  ribbon outside width 6px cap butt "
            "color mix(#000000, #ff0000, u)")
    res = stylekit.render(sphere, _style(tmp_path, body), size=(400, 400))
    reds = [int(it.paint["fill"][1:3], 16) for it in _items(res, "ribbon-outside")]
    assert min(reds) >= 120 and max(reds) >= 240


def test_a_lone_dip_in_a_ribbons_width_is_filled_but_a_pinch_stays():
    """A short silhouette ending 1.5 px beside the man's outline limited one width edge
    of the outline's ribbon to 1.7 px between two of 6 px: a white slit across the strip.
    A dip one or two points wide rises to the narrower width beside it; a pinch to 0 (the
    ribbon cut on purpose) and the widths leading to it stay."""
    from types import SimpleNamespace

    from stylekit.plugins.stylize.ribbons import _undip
    n = 9
    fr = SimpleNamespace(prev=np.r_[0, np.arange(n - 1)], next=np.r_[np.arange(1, n), n - 1])
    w = np.array([6, 6, 1.7, 6, 6, 2, 2.5, 6, 6.0])
    assert _undip(w, fr).tolist() == [6.0] * 9
    pinch = np.array([6, 6, 3, 0, 6, 6, 6, 6, 6.0])
    assert _undip(pinch, fr).tolist() == pinch.tolist()


def test_a_trimmed_fade_is_cut_off_not_squeezed():
    """``v`` runs across a ribbon's own width: where trimming leaves half of it, the fade
    stops half way (its outer edge at v 0.5, opacity 0.5) instead of fading out over the
    half that is left.  Squeezed, two glows meeting at a concave corner each faded to 0 on
    the bisector between them: a white seam across the glow (the man's neck)."""
    from types import SimpleNamespace

    from stylekit.plugins.stylize.ribbons import _ribbon

    class Fade:  # opacity 1 - v, black
        uses_v = True

        def at(self, v):
            return np.zeros((20, 4)) + [0, 0, 0, 1], np.full(20, 1.0 - v)

    x = np.linspace(0.0, 95.0, 20)
    fr = SimpleNamespace(screen=np.c_[x, np.zeros(20)], normal=np.tile([0.0, -1.0], (20, 1)))
    pts = np.arange(20)
    w = np.full(20, 10.0)
    whole = _ribbon(fr, pts, w, 1.0, "butt", (False, False), Fade())
    half = _ribbon(fr, pts, w / 2, 1.0, "butt", (False, False), Fade(), np.full(20, 0.5))

    def reach(items):  # how far from the curve the drawn bands go, and their opacities
        import shapely
        return (max(max(abs(shapely.Polygon(p).bounds[1]), abs(shapely.Polygon(p).bounds[3]))
                    for (p, _), _, _ in items),
                sorted(float(np.mean(o)) for _, _, o in items))
    (far_whole, ops_whole), (far_half, ops_half) = reach(whole), reach(half)
    assert far_half <= 5.0 + 1e-6 < 9.9 < far_whole  # the untrimmed ribbon's full 10 px
    assert min(ops_whole) < 0.2 and min(ops_half) > 0.4  # cut off at v 0.5, not faded out
    assert max(ops_half) == max(ops_whole)  # the same fade from the curve outwards


def _turns(P):
    """(M-2,) turning angles, degrees, at the inner points of the polyline P (M, 2)."""
    a, b = np.diff(P, axis=0)[:-1], np.diff(P, axis=0)[1:]
    cos = np.einsum("ij,ij->i", a, b) / (np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1))
    return np.degrees(np.arccos(np.clip(cos, -1, 1)))


def _bisector_normals(P):
    """Unit normals (M, 2) of the polyline P: the bisector of each point's two segments
    (the orientation stage's rule), turned to +y on the whole."""
    t = np.gradient(P, axis=0)
    t /= np.linalg.norm(t, axis=1, keepdims=True)
    return np.c_[-t[:, 1], t[:, 0]]


def test_a_ribbon_along_a_zig_zag_has_a_smooth_outer_edge_at_its_width():
    """A scan's border zig-zags 1 px either side every 3 px; its normals swing by 70
    degrees from point to point, and the outer edge of a 6 px ribbon laid off along them
    stepped out and back by the width, a row of blocks (face000's outline).  The edge is
    smoothed at the width's scale: no corner on it, and it keeps the width from the
    curve's mean line; the inner edge stays on the curve."""
    from stylekit.plugins.stylize.ribbonedge import smoothed_edge

    x = np.arange(0.0, 120.0, 1.5)
    P = np.c_[x, np.where(np.arange(len(x)) % 2, 1.0, -1.0)]
    N = _bisector_normals(P)
    W = np.full(len(x), 6.0)
    raw = P + 6.0 * N
    assert _turns(raw).max() > 90  # the blocks
    edge = smoothed_edge(P, N, W, 1.0, False)
    mid = slice(10, -10)  # away from the two ends, which stay where they are
    assert _turns(edge[mid]).max() < 20
    assert np.all(np.abs(edge[mid, 1] - 6.0) < 1.0)
    assert np.array_equal(edge[[0, -1]], raw[[0, -1]])


def test_a_smooth_curves_ribbon_edge_does_not_move():
    """On a circle of radius 50 px (a curve smooth at the ribbon's scale) the smoothed
    edge is the offset circle to within 0.1 px, the loop closed where it started."""
    from stylekit.plugins.stylize.ribbonedge import smoothed_edge

    a = np.linspace(0, 2 * np.pi, 201)
    P = 50.0 * np.c_[np.cos(a), np.sin(a)]
    P[-1] = P[0]
    N = P / 50.0
    edge = smoothed_edge(P, N, np.full(201, 6.0), 1.0, True)
    assert np.abs(np.linalg.norm(edge, axis=1) - 56.0).max() < 0.1
    assert np.array_equal(edge[0], edge[-1])


def test_a_pinch_in_a_smoothed_ribbon_stays_on_the_curve_and_widths_are_not_averaged():
    """A point of width 0 (trimming's pinch) keeps its edge on the curve, and a width that
    varies on purpose (wave's, from ``s``) is laid off in full, not averaged away."""
    from stylekit.plugins.stylize.ribbonedge import smoothed_edge

    x = np.arange(0.0, 100.0, 1.0)
    P = np.c_[x, np.zeros(len(x))]
    N = np.tile([0.0, 1.0], (len(x), 1))
    W = 3.0 + 3.0 * np.sin(2 * np.pi * x / 12.0)  # a 12 px wave, from 0 to 6 px
    W[50] = 0.0
    edge = smoothed_edge(P, N, W, -1.0, False)
    assert np.array_equal(edge[50], P[50])
    assert np.abs(edge[:, 1] + W).max() < 1e-9  # a straight curve: exactly its widths


def test_a_ribbon_edge_meeting_the_other_arm_of_a_tight_bend_stays_on_the_axis():
    """Inside a tight U-bend (face000's chin) trimming puts both arms' edges on the axis
    between them; smoothed each on its own, they left a white keyhole between them.  An
    edge point in contact with an edge farther along the curve than its window is an
    anchor and stays put; a lone straight curve has no contacts."""
    from stylekit.plugins.stylize.ribbonedge import contacts, smoothed_edge

    arm = np.arange(30.0, 0.0, -1.0)
    a = np.linspace(np.pi, 2 * np.pi, 17)
    P = np.r_[np.c_[np.zeros(30), arm], np.c_[5 + 5 * np.cos(a), 5 * np.sin(a)][1:-1],
              np.c_[np.full(30, 10.0), arm[::-1]]]
    N = np.r_[np.tile([1.0, 0.0], (30, 1)),
              -np.c_[np.cos(a), np.sin(a)][1:-1], np.tile([-1.0, 0.0], (30, 1))]
    W = np.full(len(P), 5.0)  # trimmed to the axis x = 5
    touch = contacts(P, N, W, 1.0, np.zeros(len(P), int), np.array([False]),
                     np.array([0, len(P)]))
    assert touch[:30].all() and touch[-30:].all()
    edge = smoothed_edge(P, N, W, 1.0, False, touch)
    assert np.abs(edge[touch][:, 0] - 5.0).max() < 1e-9  # on the axis: no keyhole
    line = np.c_[np.arange(50.0), np.zeros(50)]
    alone = contacts(line, np.tile([0.0, 1.0], (50, 1)), np.full(50, 6.0), 1.0,
                     np.zeros(50, int), np.array([False]), np.array([0, 50]))
    assert not alone.any()


def _frame_of_four(gap: float):
    """Four ribbon pieces round a hole of 10 x ``gap`` px: (items, hole's box)."""
    from stylekit.model.drawing import Polygon

    def box(x0, y0, x1, y1):
        return Polygon(np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]], float),
                       "ribbon-outside", {"fill": "#000000"})
    return [box(0, 0, 10, 4), box(0, 4 + gap, 10, 8 + gap), box(-2, 0, 0, 8 + gap),
            box(10, 0, 12, 8 + gap)]


def test_a_narrow_gap_between_ribbons_on_the_object_is_filled_a_line_through_it_shows():
    """Between a cow's tail and its leg trimming left a white star among the ribbons.  A
    hole narrower than 1.5 ribbon widths is filled when the object covers it; a line
    drawn through it keeps 0.5 px either side open (it is drawn below the ribbons); a
    hole where the background shows, or a small loop's inside (its border on the
    curve), stays."""
    import shapely

    from stylekit.plugins.stylize.ribbongaps import filled_gaps

    def union(items):
        return shapely.union_all([shapely.Polygon(i.points, list(i.holes) or None)
                                  for i in items])

    far = np.array([[100.0, 100.0]])
    out = filled_gaps(_frame_of_four(3.0), 6.0, far, lambda xy: np.ones(len(xy), bool))
    assert len(union(out).interiors) == 0  # the 10 x 3 px gap is filled
    assert union(out).area == pytest.approx(14 * 11, abs=0.2)
    line = np.c_[np.linspace(0.0, 10.0, 41), np.full(41, 5.5)]  # along the gap's middle
    out = filled_gaps(_frame_of_four(3.0), 6.0, line, lambda xy: np.ones(len(xy), bool))
    u = union(out)
    assert u.area == pytest.approx(14 * 11 - 10, abs=1.0)  # a 1 px channel left open
    assert not u.contains(shapely.Point(5.0, 5.5))
    out = filled_gaps(_frame_of_four(3.0), 6.0, far, lambda xy: np.zeros(len(xy), bool))
    assert len(union(out).interiors) == 1  # the background shows there: kept
    rim = np.array(shapely.Polygon([(0, 4), (10, 4), (10, 7), (0, 7)]).exterior
                   .segmentize(0.25).coords)
    out = filled_gaps(_frame_of_four(3.0), 6.0, rim, lambda xy: np.ones(len(xy), bool))
    assert len(union(out).interiors) == 1  # a loop's inside: kept
    out = filled_gaps(_frame_of_four(10.0), 6.0, far, lambda xy: np.ones(len(xy), bool))
    assert len(union(out).interiors) == 1  # 10 px across: wider than 1.5 widths, kept


def test_a_filled_gap_is_shared_by_the_ribbons_round_it_half_way():
    """A gap between two ribbons is filled by both, each up to the line half way between
    them (as trimming means two facing ribbons to meet), not all by one: which colour
    fills where then follows the ribbons from frame to frame instead of flipping to
    whichever borders the gap a little longer (the demo torus's gap)."""
    import shapely

    from stylekit.plugins.stylize.ribbongaps import filled_gaps

    items = _frame_of_four(3.0)
    before = [shapely.Polygon(i.points).area for i in items]
    out = filled_gaps(items, 6.0, np.array([[100.0, 100.0]]),
                      lambda xy: np.ones(len(xy), bool))
    after = [shapely.Polygon(i.points, list(i.holes) or None) for i in out]
    gain = [a.area - b for a, b in zip(after, before)]
    assert shapely.union_all(after).area == pytest.approx(14 * 11, abs=0.3)  # no gap left
    assert gain[0] == pytest.approx(gain[1], rel=0.05) and gain[0] > 10  # top and bottom
    # each half way, and a quarter pixel over the other's share: no hairline seam
    assert after[0].bounds[3] == pytest.approx(5.5 + 0.25, abs=0.05)
