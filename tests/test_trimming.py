"""Ribbon trimming (stage 6): medial axis, depth, T-junctions, and their composition."""
from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from stylekit.model.curves import Curves
from stylekit.model.style import Choice, Style

REACH = 16.0  # DEFAULT_REACH: the style draws no ribbons
DATA = Path(__file__).parent / "data"


@pytest.fixture(scope="module")
def registry():
    from stylekit.manager import load_manager
    return load_manager().registry


def _ctx(registry):
    scene = SimpleNamespace(bounding_sphere=lambda: (np.zeros(3), 10.0))
    return SimpleNamespace(style=Style("t"), registry=registry, scene=scene, warnings=[])


def _curves(polys, normals, depths=None):
    """Curves from screen polylines (px), their per-point normals, per-curve depth."""
    pts = np.vstack(polys).astype(float)
    off = np.r_[0, np.cumsum([len(p) for p in polys])].astype(np.int64)
    depths = depths or [1.0] * len(polys)
    z = np.concatenate([np.full(len(p), d) for p, d in zip(polys, depths)])
    n = len(polys)
    return Curves(np.c_[pts, z], off,
                  {"screen": pts, "normal": np.vstack(normals).astype(float), "depth": z},
                  {"closed": np.zeros(n, bool), "nature": np.ones(n, np.int32),
                   "kind": np.zeros(n, np.int8)})


def _line(p0, p1, step=1.0):
    p0, p1 = np.asarray(p0, float), np.asarray(p1, float)
    k = int(round(np.linalg.norm(p1 - p0) / step))
    return p0 + np.linspace(0, 1, k + 1)[:, None] * (p1 - p0)


def _run(registry, curves, *names, **params):
    from stylekit.dispatch import stylekit_run_trimming
    choices = [Choice(n, registry.get("trimming", n).resolve(dict(params.get(n, {})), n))
               for n in names]
    return stylekit_run_trimming(ctx=_ctx(registry), curves=curves, choices=choices)


def _u_shape(gap=6.0):
    """One curve: down the left arm, along the bottom, up the right arm (arms ``gap`` px
    apart), normals pointing into the U (its concave side) = outside ribbon inward."""
    left = _line((0, 0), (0, 40))
    bottom = _line((0, 40), (gap, 40), 0.5)[1:]
    right = _line((gap, 40), (gap, 0))[1:]
    pts = np.vstack([left, bottom, right])
    n = np.zeros_like(pts)
    n[: len(left)] = (1, 0)
    n[len(left): len(left) + len(bottom)] = (0, -1)
    n[len(left) + len(bottom):] = (-1, 0)
    return _curves([pts], [n])


def test_medial_axis_stops_width_edges_half_way_across_a_gap(registry):
    c = _u_shape(6.0)
    out = _run(registry, c, "medial_axis")
    y = c.attrs["screen"][:, 1]
    arms = (y > 5) & (y < 30)
    # the medial axis of two arms 6 px apart runs 3 px from each
    assert np.allclose(out.attrs["ribbon_outside"][arms], 3.0, atol=0.1)
    # nothing on the convex side: untrimmed (the reach)
    assert np.allclose(out.attrs["ribbon_inside"][arms], REACH)


def test_medial_axis_trims_the_concave_side_of_a_junction_only(registry):
    """Three curves from one point: A along +x, B turning 21.8 deg off it towards +y,
    and a spur C going up (-y).  A's and B's ends are cut to 0 on the side where the
    other leaves at less than 180 deg, and grow away from the junction."""
    a = _line((50, 0), (0, 0), 2.0)[::-1]  # ends at the junction (50, 0)
    d = np.array([50.0, 20.0]) / np.hypot(50, 20)
    b = _line((50, 0), (100, 20), 2.0)
    spur = _line((50, 0), (50, -30), 2.0)
    na = np.tile([0.0, 1.0], (len(a), 1))  # +y: the side B turns towards (concave)
    nb = np.tile([-d[1], d[0]], (len(b), 1))
    ns = np.tile([1.0, 0.0], (len(spur), 1))
    c = _curves([a, b, spur], [na, nb, ns])
    out = _run(registry, c, "medial_axis")
    lim_o, lim_i = out.attrs["ribbon_outside"], out.attrs["ribbon_inside"]
    j_a, j_b = len(a) - 1, len(a)  # the shared point, as A's end and B's start
    assert lim_o[j_a] == 0 and lim_o[j_b] == 0
    # on the other side the spur leaves A (and B) at less than 180 deg too
    assert lim_i[j_a] == 0 and lim_i[j_b] == 0
    # a point 10 px before the junction: its edge meets the A-B bisector (10.9 deg off
    # the normal) at 10 / tan(10.9 deg) ~ 52 px: beyond the reach
    assert lim_o[j_a - 5] == REACH
    # 2 px before: 2 / tan(10.9 deg) ~ 10.4 px
    assert lim_o[j_a - 1] == pytest.approx(2 / np.tan(np.arctan2(20, 50) / 2), abs=0.3)
    # on A's inside (towards the spur, at 90 deg) 2 px before: the 45 deg bisector, 2 px
    assert lim_i[j_a - 1] == pytest.approx(2.0, abs=0.2)


def test_two_curves_continuing_each_other_share_a_mitred_normal(registry, tmp_path):
    """Two ends meeting alone, normals on one side: no cut at the junction, and their
    ribbons (drawn with the mean normal there) neither overlap nor leave a notch."""
    import shapely

    from stylekit.plugins.stylize.ribbons import _strip
    from stylekit.geometry.segments import mitred_pairs
    a = _line((0, 0), (50, 0), 2.0)
    d = np.array([50.0, 20.0]) / np.hypot(50, 20)
    b = _line((50, 0), (100, 20), 2.0)
    na = np.tile([0.0, 1.0], (len(a), 1))
    nb = np.tile([-d[1], d[0]], (len(b), 1))
    c = _curves([a, b], [na, nb])
    ma, mb = mitred_pairs(c)
    assert sorted(ma.tolist() + mb.tolist()) == [len(a) - 1, len(a)]
    out = _run(registry, c, "medial_axis")
    assert out.attrs["ribbon_outside"][len(a) - 1] > 4
    m = (na[-1] + nb[0]) / np.linalg.norm(na[-1] + nb[0])
    na[-1] = nb[0] = m
    w = 4.0
    one = [shapely.Polygon(*r) for r, _, _ in _strip(a, a + w * na, np.zeros((len(a), 4)),
                                                   np.ones(len(a)))]
    two = [shapely.Polygon(*r) for r, _, _ in _strip(b, b + w * nb, np.zeros((len(b), 4)),
                                                   np.ones(len(b)))]
    ra, rb = shapely.union_all(one), shapely.union_all(two)
    assert ra.intersection(rb).area < 1e-6
    # no notch: the two strips share the whole mitred edge at the junction
    assert ra.intersection(rb).length == pytest.approx(w, rel=1e-6)


def test_a_chamfered_concave_corner_keeps_its_width_to_the_next_branch(registry):
    """An L bent through a 3.3 px chamfer (the cow's front-leg crotch): the ribbon on the
    concave side of each chamfer point runs along its bisector, which is the medial
    axis's own branch there; it must end where the next branch starts (4.5 px out),
    not where the sampled branch zig-zags across it (1.6 px: a white wedge)."""
    arm = _line((0, 40), (0, 2.35))
    top = _line((2.35, 0), (40, 0))
    pts = np.vstack([arm, top])
    n = np.zeros_like(pts)
    n[: len(arm)] = (1, 0)
    n[len(arm):] = (0, 1)
    for i in (len(arm) - 1, len(arm)):  # the chamfer's points: the bisector normals
        d_in, d_out = pts[i] - pts[i - 1], pts[i + 1] - pts[i]
        b = -d_in / np.linalg.norm(d_in) + d_out / np.linalg.norm(d_out)
        n[i] = b / np.linalg.norm(b)
    c = _curves([pts], [n])
    lim = _run(registry, c, "medial_axis").attrs["ribbon_outside"]
    # the free width: from a chamfer end along its bisector (67.5 deg off the chamfer) to
    # where it meets the other end's bisector, (L / 2) / cos(67.5 deg) for a chamfer L long
    chamfer = np.linalg.norm(pts[len(arm)] - pts[len(arm) - 1])
    free = chamfer / 2 / np.cos(np.radians(67.5))
    for i in (len(arm) - 1, len(arm)):
        assert lim[i] == pytest.approx(free, abs=0.25)
    # and the arm still stops at the corner's bisector (y = x): as far out as it is down
    i = len(arm) - 11
    assert lim[i] == pytest.approx(pts[i, 1], abs=0.1)


def _two_lines(z_top, z_bottom, gap=6.0):
    top = _line((0, 0), (40, 0))
    bottom = _line((0, gap), (40, gap))
    return _curves([top, bottom], [np.tile([0.0, 1.0], (len(top), 1)),
                                   np.tile([0.0, -1.0], (len(bottom), 1))],
                   [z_top, z_bottom])


def test_depth_trims_at_curves_in_front_and_passes_over_curves_behind(registry):
    c = _two_lines(1.0, 5.0)  # the top curve is nearer (threshold 0.02 x 10 = 0.2)
    out = _run(registry, c, "depth")
    top = np.arange(41)
    lim = out.attrs["ribbon_outside"]
    assert np.allclose(lim[top], REACH)  # in front: passes over the far curve
    assert np.allclose(lim[41:], 6.0)  # behind: stops at the near curve
    # within the threshold: the two share the gap, each stopping half way
    same = _run(registry, _two_lines(1.0, 1.1), "depth")
    assert np.allclose(same.attrs["ribbon_outside"], 3.0)
    # two unconnected curves far apart in depth are different groups: the medial axis
    # leaves them alone; at about the same depth they share one, half way between
    alone = _run(registry, c, "medial_axis")
    assert np.allclose(alone.attrs["ribbon_outside"], REACH)
    shared = _run(registry, _two_lines(1.0, 1.1), "medial_axis")
    inner = np.r_[3:38, 44:79]  # away from the free ends
    assert np.allclose(shared.attrs["ribbon_outside"][inner], 3.0, atol=0.05)
    paper = _run(registry, _two_lines(1.0, 1.1), "medial_axis",
                 medial_axis={"depth": 0.0})  # connected groups only
    assert np.allclose(paper.attrs["ribbon_outside"], REACH)


def _t_junction():
    """A bar along y = 0 (normal +y) and a stem nearer the camera coming up obliquely from
    below, ending on the bar at (20, 0), its normal (outside) facing down-right, away
    from the bar."""
    bar = _line((0, 0), (40, 0))
    stem = _line((10, 20), (20, 0))
    d = np.array([10.0, -20.0]) / np.hypot(10, 20)
    return _curves([bar, stem], [np.tile([0.0, 1.0], (len(bar), 1)),
                                 np.tile([-d[1], d[0]], (len(stem), 1))], [1.0, 0.5])


def test_tjunction_trims_like_the_nearest_trimmed_point_and_order_matters(registry):
    c = _t_junction()
    stem_end = c.n_points - 1
    run = [stem_end - 2, stem_end - 1, stem_end]
    after = _run(registry, c, "depth", "tjunction")
    before = _run(registry, c, "tjunction", "depth")
    depth_only = _run(registry, c, "depth")
    # depth alone: the stem's outside edges point away from the bar, its end is untrimmed
    assert np.all(depth_only.attrs["ribbon_outside"][run] == REACH)
    # the bar's edges (down) are cut at the stem in front: 1 px left of the junction, 2 px
    bar = depth_only.attrs["ribbon_outside"][:41]
    assert bar[19] == pytest.approx(2.0) and bar[21] == REACH
    # tjunction after depth: the stem's last 3 points take the nearest trimmed limit
    assert np.allclose(after.attrs["ribbon_outside"][run], 2.0)
    assert after.attrs["ribbon_outside"][stem_end - 3] == REACH
    # before depth nothing is trimmed yet, so it changes nothing
    assert np.array_equal(before.attrs["ribbon_outside"], depth_only.attrs["ribbon_outside"])


def test_composition_narrows_and_is_deterministic(registry):
    c = _u_shape(6.0)
    m = _run(registry, c, "medial_axis").attrs["ribbon_outside"]
    d = _run(registry, c, "depth").attrs["ribbon_outside"]
    both = _run(registry, c, "medial_axis", "depth").attrs["ribbon_outside"]
    assert np.array_equal(both, np.minimum(m, d))
    again = _run(registry, c, "medial_axis", "depth").attrs["ribbon_outside"]
    assert np.array_equal(both, again)


def test_a_trimming_stage_with_several_algorithms_checks(registry, tmp_path):
    from stylekit.dsl.load import check_renderable, load_style
    from stylekit.errors import StyleError
    ok = tmp_path / "ok.style"
    ok.write_text('style "ok"\npipeline {\n  trimming: medial_axis, depth(threshold = 0.05), '
                  'tjunction\n}\nlayer r {\n  ribbon outside width 3px\n}\n')
    st = load_style(ok, registry)
    assert [c.name for c in st.choices("trimming")] == ["medial_axis", "depth", "tjunction"]
    assert check_renderable(st, registry) == []
    bare = tmp_path / "bare.style"
    bare.write_text('style "bare"\nlayer r {\n  ribbon outside width 3px\n}\n')
    with pytest.raises(StyleError, match="ribbons need the trimming stage"):
        check_renderable(load_style(bare, registry), registry)


def test_an_end_overshooting_a_t_junction_is_trimmed(registry):
    """A stem poking 1 px past the bar it meets: the crossing joins the two into one
    group, so the medial axis narrows the overshoot, whatever the order of the trims."""
    bar = _line((0, 0), (40, 0))
    stem = _line((20, 20), (20, -1))
    c = _curves([bar, stem], [np.tile([0.0, 1.0], (len(bar), 1)),
                              np.tile([1.0, 0.0], (len(stem), 1))])
    from stylekit.geometry.segments import groups
    assert groups(c, 0.5).tolist() == [0, 0]
    for order in (("medial_axis", "depth", "tjunction"), ("tjunction", "depth",
                                                           "medial_axis")):
        out = _run(registry, c, *order)
        tip = c.n_points - 1  # (20, -1), 1 px past the bar
        assert out.attrs["ribbon_outside"][tip] < 1.5
        assert out.attrs["ribbon_inside"][tip] < 1.5
        # the bar is narrowed beside the stem, on the stem's side only
        assert out.attrs["ribbon_outside"][19] < 2.0
        # inside, only the 1 px overshoot is near: the axis between the bar and the stub's
        # tip lies 1 px down (to within the sampling)
        assert out.attrs["ribbon_inside"][19] > 0.99


def _spacings(xy, curve, c):
    """Distances between consecutive samples of curve ``c`` (px)."""
    p = xy[curve == c]
    return np.linalg.norm(np.diff(p, axis=0), axis=1)


def test_samples_are_fine_only_near_other_curves_and_corners():
    """The Voronoi samples: the coarse grid along a lone straight stretch, the fine one
    where another curve comes close and round a sharp corner; every curve end kept."""
    from stylekit.plugins.trimming.medial_axis import _samples
    lone = _line((0, 100), (100, 100), 5.0)  # nothing within 50 px
    pair_a = _line((0, 0), (100, 0), 5.0)
    pair_b = _line((0, 0.5), (20, 0.5), 5.0)  # 0.5 px from pair_a over its first 20 px
    corner = np.vstack([_line((0, 200), (50, 200), 5.0), _line((50, 200), (50, 250), 5.0)[1:]])
    c = _curves([lone, pair_a, pair_b, corner], [np.tile([0.0, 1.0], (len(p), 1))
                                                 for p in (lone, pair_a, pair_b, corner)])
    xy, curve, s, length = _samples(c, 0.1, 0.8, 0.25, 1.0)
    fine = _samples(c, 0.1)[0]
    assert len(xy) < 0.35 * len(fine)
    assert np.allclose(_spacings(xy, curve, 0), 0.8)  # lone: 8 grid steps everywhere
    gaps_a = _spacings(xy, curve, 1)
    x_a = xy[curve == 1][:-1, 0]
    # beside pair_b (0.5 px away): at most a quarter of that distance, measured from
    # the coarse samples (to within half their spacing)
    assert np.all(gaps_a[x_a < 19] <= 0.25 * (0.5 + 0.4) + 1e-9)
    assert np.allclose(gaps_a[x_a > 40], 0.8)  # 20 px past its end: coarse again
    # and widening (by powers of two) away from pair_b's end
    assert np.all(gaps_a <= 0.8 + 1e-9) and np.all(np.diff(gaps_a[x_a > 21]) >= -1e-9)
    assert set(np.round(gaps_a[(x_a > 21) & (x_a < 40)], 6)) >= {0.2, 0.4, 0.8}
    near_corner = np.linalg.norm(xy[curve == 3][:-1] - (50, 200), axis=1) < 0.3
    assert near_corner.any() and np.allclose(_spacings(xy, curve, 3)[near_corner], 0.1)
    for k, p in enumerate((lone, pair_a, pair_b, corner)):  # the ends are samples
        assert np.allclose(xy[curve == k][[0, -1]], p[[0, -1]])
    assert np.allclose(length, [100, 100, 20, 100])


def test_graded_sampling_trims_like_the_fine_grid(registry):
    """Fewer samples where nothing is close, the same widths: on the U (arms 6 px and
    1 px apart), the junction of three curves and a stem overshooting a bar."""
    a = _line((50, 0), (0, 0), 2.0)[::-1]
    d = np.array([50.0, 20.0]) / np.hypot(50, 20)
    b = _line((50, 0), (100, 20), 2.0)
    spur = _line((50, 0), (50, -30), 2.0)
    junction = _curves([a, b, spur], [np.tile([0.0, 1.0], (len(a), 1)),
                                      np.tile([-d[1], d[0]], (len(b), 1)),
                                      np.tile([1.0, 0.0], (len(spur), 1))])
    bar, stem = _line((0, 0), (40, 0)), _line((20, 20), (20, -1))
    overshoot = _curves([bar, stem], [np.tile([0.0, 1.0], (len(bar), 1)),
                                      np.tile([1.0, 0.0], (len(stem), 1))])
    for c in (_u_shape(6.0), _u_shape(1.0), junction, overshoot):
        fine = _run(registry, c, "medial_axis", medial_axis={"coarse": 0.0})
        graded = _run(registry, c, "medial_axis")
        for name in ("ribbon_outside", "ribbon_inside"):
            assert np.allclose(graded.attrs[name], fine.attrs[name], atol=0.05), name


def test_graded_sampling_keeps_elephant_ribbons_apart(tmp_path):
    """On a real mesh the graded samples give the fine grid's widths at all but a few
    points (curve ends, where the junction cut is a near tie), and ribbons that overlap
    no more: every polygon valid, overlap within 0.05 % of the fine grid's."""
    import shapely

    import stylekit
    fine = tmp_path / "fine.style"
    fine.write_text('style "fine"\nextends "inside-outside"\npipeline {\n'
                    '  trimming: medial_axis(coarse = 0px), depth, tjunction\n}\n')
    from stylekit.dsl.load import load_style
    from stylekit.manager import load_manager
    choice = load_style(fine, load_manager().registry).choices("trimming")[0]
    assert choice.name == "medial_axis" and dict(choice.params)["coarse"] == 0
    out = {}
    for name, style in (("fine", fine), ("graded", "inside-outside")):
        res = stylekit.render(DATA / "elephant.off", style, size=(1024, 1024), up=(1, 0, 0))
        out[name] = res.frame
    a, b = out["fine"].curves, out["graded"].curves
    assert np.array_equal(a.attrs["screen"], b.attrs["screen"])
    for name, width in (("ribbon_outside", 6.0), ("ribbon_inside", 3.0)):
        differ = np.abs(np.minimum(a.attrs[name], width) - np.minimum(b.attrs[name], width))
        assert np.mean(differ > 0.05) < 0.01, name
    for side in ("outside", "inside"):
        over = {}
        for name, frame in out.items():
            polys = np.array([shapely.Polygon(it.points, it.holes or None)
                              for layer in frame.drawing.layers
                              for it in layer.items if it.kind == f"ribbon-{side}"])
            assert len(polys) and shapely.is_valid(polys).all()
            total = shapely.area(polys).sum()
            over[name] = (total - shapely.union_all(polys).area) / total
        assert over["graded"] <= over["fine"] + 5e-4, (side, over)
        assert over["graded"] < 5e-3


def test_a_strip_is_one_outline_where_its_quads_tile_it():
    """A ribbon strip is drawn as the union of its quads; runs of convex quads turning
    one way are joined as one outline (no union of hundreds of quads), and the result
    is the same region: here a strip with a fold (two width edges crossing), a point of
    width 0 in the middle, and a run bending round so that it would overlap itself."""
    import shapely

    from stylekit.plugins.stylize.ribbons import _strip
    x = np.arange(0.0, 30.0)
    p = np.c_[x, np.zeros_like(x)]
    w = np.full(len(x), 4.0)
    w[15] = 0.0  # pinched
    q = p + np.c_[np.zeros_like(x), w]
    q[5], q[6] = q[6] + (0.5, 0), q[5] - (0.5, 0)  # a fold: edges 5 and 6 cross
    t = np.linspace(0, 2.3 * np.pi, 48)  # and a strip winding past a full turn
    p2 = np.c_[10 * np.cos(t), 10 * np.sin(t)]
    q2 = p2 * 1.8  # 8 px wide: every quad convex, but the outline crosses itself
    for p_, q_ in ((p, q), (p2, q2)):
        quads = np.stack([p_[:-1], p_[1:], q_[1:], q_[:-1]], axis=1)
        want = shapely.union_all(shapely.make_valid(shapely.polygons(quads)))
        got = _strip(p_, q_, np.tile([0, 0, 0, 1.0], (len(p_), 1)), np.ones(len(p_)))
        polys = [shapely.Polygon(*r) for r, _, _ in got]
        assert polys and all(g.is_valid for g in polys)
        union = shapely.union_all(polys)
        assert union.symmetric_difference(want).area < 1e-6 * want.area
        # pieces do not overlap one another
        assert sum(g.area for g in polys) == pytest.approx(union.area, rel=1e-9)
