"""Ribbon trimming (stage 6): medial axis, depth, T-junctions, and their composition."""
from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from stylekit.curves import Curves
from stylekit.style import Choice, Style

REACH = 16.0  # DEFAULT_REACH: the style draws no ribbons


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
    from stylekit.plugins.trimming import mitred_pairs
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
    one = [shapely.Polygon(r) for r, _, _ in _strip(a, a + w * na, np.zeros((len(a), 4)),
                                                   np.ones(len(a)))]
    two = [shapely.Polygon(r) for r, _, _ in _strip(b, b + w * nb, np.zeros((len(b), 4)),
                                                   np.ones(len(b)))]
    ra, rb = shapely.union_all(one), shapely.union_all(two)
    assert ra.intersection(rb).area < 1e-6
    # no notch: the two strips share the whole mitred edge at the junction
    assert ra.intersection(rb).length == pytest.approx(w, rel=1e-6)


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
    from stylekit.plugins.trimming import groups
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
