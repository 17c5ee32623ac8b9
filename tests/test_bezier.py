"""Cubic Bézier fitting of screen-space polylines (stylekit.geometry.bezier): accuracy
against the input points (measured independently: dense sampling, then Newton on the
nearest sample), corners kept as joints, G1 elsewhere, exact closure, SVG path data."""
from __future__ import annotations

import io
import re
import time
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial import cKDTree

from stylekit.geometry.bezier import (corners, fit_polyline, fit_shared, path_data,
                                      rings_path_data, sample_cubic)

DATA = Path(__file__).parent / "data"


def _bez(c, t):
    """Points and first/second derivatives of cubics c (K, 4, 2) at t (K,)."""
    s = 1.0 - t
    b = np.stack([s ** 3, 3 * t * s * s, 3 * t * t * s, t ** 3], axis=1)
    d1 = 3 * (s * s)[:, None] * (c[:, 1] - c[:, 0]) + 6 * (s * t)[:, None] * \
        (c[:, 2] - c[:, 1]) + 3 * (t * t)[:, None] * (c[:, 3] - c[:, 2])
    d2 = 6 * s[:, None] * (c[:, 2] - 2 * c[:, 1] + c[:, 0]) + \
        6 * t[:, None] * (c[:, 3] - 2 * c[:, 2] + c[:, 1])
    return np.einsum("kj,kjd->kd", b, c), d1, d2


def distances(points, segs):
    """(N,) px distance of each point to the curves: the nearest of samples every
    <= 0.05 px, refined by Newton steps on that segment (a refinement is kept only
    where it comes closer)."""
    poly = np.linalg.norm(np.diff(segs, axis=1), axis=2).sum(axis=1)  # >= arc length
    n = int(np.ceil(poly.max() / 0.05)) + 2
    t = np.linspace(0.0, 1.0, n)
    m = np.repeat(np.arange(len(segs)), n)
    tt = np.tile(t, len(segs))
    samples = _bez(segs[m], tt)[0]
    best, j = cKDTree(samples).query(points)
    c, u = segs[m[j]], tt[j]
    for _ in range(20):
        q, d1, d2 = _bez(c, u)
        r = q - points
        den = np.einsum("ij,ij->i", d1, d1) + np.einsum("ij,ij->i", r, d2)
        num = np.einsum("ij,ij->i", r, d1)
        u = np.clip(u - np.divide(num, den, out=np.zeros_like(num), where=den > 1e-12),
                    0, 1)
    return np.minimum(best, np.linalg.norm(_bez(c, u)[0] - points, axis=1))


def off_polyline(segs, pts, closed):
    """(K,) px distance of dense curve samples from the input polyline."""
    import shapely

    line = shapely.LinearRing(pts) if closed else shapely.LineString(pts)
    return shapely.distance(shapely.points(sample_cubic(segs, 100)), line)


def circle(n=200, r=50.0, centre=(120.0, 90.0)):
    a = np.linspace(0, 2 * np.pi, n, endpoint=False)
    return np.c_[np.cos(a), np.sin(a)] * r + centre


def square(side=100.0, step=1.0, angle_deg=30.0):
    """Closed, sampled every ``step`` px, rotated; returns points and the vertex indices."""
    x = np.arange(0.0, side, step)
    z = np.zeros_like(x)
    pts = np.concatenate([np.c_[x, z], np.c_[z + side, x], np.c_[side - x, z + side],
                          np.c_[z, side - x]])
    a = np.radians(angle_deg)
    rot = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    return pts @ rot.T + 200.0, np.arange(4) * len(x)


def smooth_curve(rng, n=300):
    """A random smooth (possibly self-crossing) curve of a few hundred px, sampled
    unevenly."""
    t = np.sort(rng.uniform(0, 1, n))
    f = np.arange(1, 5)
    amp, phase = rng.normal(0, 1, (2, 4)) / f, rng.uniform(0, 2 * np.pi, (2, 4))
    return 100 * np.stack([np.sin(2 * np.pi * f * t[:, None] + phase[d]) @ amp[d]
                           for d in range(2)], axis=1)


def assert_chain(segs, closed):
    """Consecutive segments share end points exactly; a closed chain closes exactly."""
    assert np.array_equal(segs[1:, 0], segs[:-1, 3])
    if closed:
        assert np.array_equal(segs[-1, 3], segs[0, 0])


def smooth_joints(segs, closed, corner_points):
    """Sine of the angle between the incoming and outgoing tangent at every joint that
    is not one of ``corner_points`` (and whether they point the same way)."""
    pairs = [(k, k + 1) for k in range(len(segs) - 1)] + ([(len(segs) - 1, 0)] if closed
                                                          else [])
    out = []
    for a, b in pairs:
        p = segs[b, 0]
        if any(np.array_equal(p, c) for c in corner_points):
            continue
        t_in, t_out = segs[a, 3] - segs[a, 2], segs[b, 1] - segs[b, 0]
        t_in, t_out = t_in / np.linalg.norm(t_in), t_out / np.linalg.norm(t_out)
        out.append((abs(t_in[0] * t_out[1] - t_in[1] * t_out[0]), float(t_in @ t_out)))
    return out


def test_circle_fits_within_half_pixel_with_few_segments_and_no_corner():
    pts = circle()
    assert corners(pts, True, 60.0).size == 0
    segs = fit_polyline(pts, closed=True, tolerance=0.5)
    assert segs.shape[1:] == (4, 2) and 2 <= len(segs) <= 8
    assert distances(pts, segs).max() <= 0.5
    assert_chain(segs, True)
    joints = smooth_joints(segs, True, [])
    assert len(joints) == len(segs)  # the ring's start is a smooth joint too
    assert all(sin < 1e-9 and cos > 0 for sin, cos in joints)
    # the fitted curve stays on the circle between the input points as well
    r = np.linalg.norm(sample_cubic(segs, 50) - (120.0, 90.0), axis=1)
    assert np.abs(r - 50.0).max() < 0.5


def test_square_keeps_its_corners_as_joints_and_its_sides_straight():
    pts, vertices = square()
    assert corners(pts, True, 60.0).tolist() == vertices.tolist()
    segs = fit_polyline(pts, closed=True, tolerance=0.5)
    assert_chain(segs, True)
    joints = segs[:, 0]
    for v in pts[vertices]:
        assert any(np.array_equal(v, j) for j in joints)
    for p0, c1, c2, p3 in segs:
        d = (p3 - p0) / np.linalg.norm(p3 - p0)
        for c in (c1, c2):
            assert abs(d[0] * (c - p0)[1] - d[1] * (c - p0)[0]) < 1e-6
    assert len(segs) == 4
    assert distances(pts, segs).max() <= 0.5


def test_sparse_polygon_corners_and_open_ends():
    tri = np.array([[0.0, 0.0], [80.0, 0.0], [40.0, 60.0]])
    assert corners(tri, True, 60.0).tolist() == [0, 1, 2]
    # an open polyline: ends always, plus one sharp turn, not the gentle ones
    x = np.linspace(0, 40, 41)
    bend = np.r_[np.c_[x, 0.05 * x], np.c_[40 - 0.5 * x[1:], 2 + x[1:]]]
    assert corners(bend, False, 60.0).tolist() == [0, 40, len(bend) - 1]
    assert corners(bend, False, 120.0).tolist() == [0, len(bend) - 1]


@pytest.mark.parametrize("n", [200, 1000])
def test_noisy_circle_has_no_corners(n):
    rng = np.random.default_rng(7)
    pts = circle(n) + rng.normal(0.0, 0.1, (n, 2))
    assert corners(pts, True, 60.0).size == 0
    segs = fit_polyline(pts, closed=True, tolerance=0.5)
    assert distances(pts, segs).max() <= 0.5
    assert len(segs) <= 12
    assert all(sin < 1e-9 and cos > 0 for sin, cos in smooth_joints(segs, True, []))


@pytest.mark.parametrize("closed", [False, True])
@pytest.mark.parametrize("tolerance", [0.5, 0.2])
def test_random_smooth_curves_within_tolerance(closed, tolerance):
    rng = np.random.default_rng(11)
    for _ in range(6):
        pts = smooth_curve(rng)
        segs = fit_polyline(pts, closed=closed, tolerance=tolerance)
        assert distances(pts, segs).max() <= tolerance
        assert_chain(segs, closed)
        c = pts[corners(pts, closed, 60.0)]
        assert np.array_equal(segs[0, 0], pts[0] if not closed or len(c) == 0 else c[0])
        if not closed:
            assert np.array_equal(segs[-1, 3], pts[-1])
        for p in c:  # every corner is a joint
            assert np.any(np.all(segs[:, 0] == p, axis=1)) or np.array_equal(p, pts[-1])
        assert all(sin < 1e-6 and cos > 0 for sin, cos in smooth_joints(segs, closed, c))
        # no excursions between the points either (a span between two adjacent points
        # that the fit cannot split may bulge a little to follow its end tangents)
        assert off_polyline(segs, pts, closed).max() <= max(2 * tolerance, 0.5)


def test_tighter_tolerance_gives_more_segments():
    rng = np.random.default_rng(3)
    pts = circle(400) + rng.normal(0.0, 0.1, (400, 2))
    counts = [len(fit_polyline(pts, True, tol)) for tol in (2.0, 0.5, 0.2, 0.1)]
    assert counts == sorted(counts) and counts[0] < counts[-1]
    curve = smooth_curve(rng)
    counts = [len(fit_polyline(curve, False, tol)) for tol in (4.0, 1.0, 0.25, 0.05)]
    assert counts == sorted(counts) and counts[0] < counts[-1]


def test_degenerate_input():
    two = fit_polyline(np.array([[1.0, 2.0], [4.0, 6.0]]))
    assert np.allclose(two, [[[1, 2], [2, 10 / 3], [3, 14 / 3], [4, 6]]])
    # repeated points change nothing
    rep = fit_polyline(np.array([[1.0, 2.0], [1.0, 2.0], [4.0, 6.0], [4.0, 6.0]]))
    assert np.array_equal(rep, two)
    point = fit_polyline(np.array([[3.0, 3.0], [3.0, 3.0]]), closed=True)
    assert point.shape == (1, 4, 2) and np.all(point == 3.0)
    assert np.all(fit_polyline(np.array([[3.0, 3.0]])) == 3.0)
    there_and_back = fit_polyline(np.array([[0.0, 0.0], [5.0, 0.0]]), closed=True)
    assert len(there_and_back) == 2 and np.all(there_and_back[:, :, 1] == 0)
    assert_chain(there_and_back, True)
    # a ring given with its closing point repeated is the same ring
    pts = circle()
    assert np.array_equal(fit_polyline(np.r_[pts, pts[:1]], True), fit_polyline(pts, True))
    tri = np.array([[0.0, 0.0], [4.0, 0.0], [0.0, 3.0]])
    assert np.array_equal(fit_polyline(np.r_[tri, tri[:1], tri[:1]], True),
                          fit_polyline(tri, True))
    # collinear points: one straight segment
    line = np.c_[np.linspace(0, 30, 31), np.linspace(0, 15, 31)]
    seg = fit_polyline(line, tolerance=0.01)
    assert len(seg) == 1 and distances(line, seg).max() < 1e-9
    with pytest.raises(ValueError):
        fit_polyline(np.zeros((0, 2)))
    with pytest.raises(ValueError):
        fit_polyline(np.array([[0.0, np.nan], [1.0, 1.0]]))


NUM = r"(-?\d+\.\d{3}),(-?\d+\.\d{3})"


def parse(d):
    """Segments (M, 4, 2) and closedness from ``Mx,y Cx,y x,y x,y ... [Z]``."""
    m = re.fullmatch(rf"M{NUM}(?P<rest>(?: C{NUM} {NUM} {NUM})*)(?P<z> Z)?", d)
    assert m, d
    start = [float(m.group(1)), float(m.group(2))]
    rest = np.array(re.findall(NUM, m.group("rest")), float).reshape(-1, 3, 2)
    starts = np.r_[[start], rest[:-1, 2]]
    return np.concatenate([starts[:, None], rest], axis=1), m.group("z") is not None


def test_path_data_round_trips():
    rng = np.random.default_rng(5)
    for closed in (False, True):
        segs = fit_polyline(smooth_curve(rng), closed)
        d = path_data(segs, closed)
        back, was_closed = parse(d)
        assert was_closed == closed
        assert np.abs(back - segs).max() <= 0.0005 + 1e-9
        assert np.array_equal(back, np.round(segs, 3) + 0.0)
    assert path_data(np.array([[[0, -1e-4], [1, 0], [2, 1], [3, 1]]]), False) == \
        "M0.000,0.000 C1.000,0.000 2.000,1.000 3.000,1.000"  # no "-0.000"
    assert path_data(np.zeros((0, 4, 2)), True) == ""


def elephant_outline():
    """The elephant's top-view silhouette region (px): the union of its projected
    triangles, an exterior ring and a hole (between trunk and tusk); the union's sliver
    holes (< 1 px^2, float noise) are left out."""
    import shapely
    import trimesh

    mesh = trimesh.load(DATA / "elephant.off", force="mesh")
    v = mesh.vertices[:, [0, 2]]
    v = (v - v.min(axis=0)) / np.ptp(v, axis=0).max() * 380 + 10
    shape = shapely.union_all(shapely.polygons(v[mesh.faces]))
    holes = [r for r in shape.interiors if shapely.Polygon(r).area > 1.0]
    assert shape.geom_type == "Polygon" and len(holes) >= 1
    shape = shapely.Polygon(shape.exterior, holes)
    return shape, [np.asarray(r.coords)[:-1] for r in [shape.exterior] + holes]


def test_region_boundary_fits_and_fills_like_the_polygon():
    import cairosvg
    from PIL import Image

    from stylekit.io.svg import path_data as polyline_path_data

    shape, rings = elephant_outline()
    fitted = fit_shared(rings, [True] * len(rings), tolerance=0.5, corner_angle=60.0)
    for pts, segs in zip(rings, fitted):
        assert distances(pts, segs).max() <= 0.5
        assert_chain(segs, True)
        assert len(segs) < len(pts) / 2  # a real simplification
        # and the curves stay near the boundary between its points as well
        assert off_polyline(segs, pts, True).max() <= 2 * 0.5
    d = rings_path_data([(s, True) for s in fitted])
    assert d.count("M") == len(rings) and d.count("Z") == len(rings)

    def raster(path):
        svg = ('<svg xmlns="http://www.w3.org/2000/svg" width="400" height="400">'
               f'<path fill-rule="evenodd" fill="black" d="{path}"/></svg>')
        png = cairosvg.svg2png(bytestring=svg.encode())
        return np.asarray(Image.open(io.BytesIO(png)))[..., 3] > 127

    poly = raster(" ".join(polyline_path_data(r, True) for r in rings))
    curve = raster(d)
    assert poly.sum() > 0.9 * shape.area  # the reference raster is the region
    # the filled curves cover the polygon but for a thin band along the boundary
    # (a quarter of a pixel on average)
    assert (poly ^ curve).sum() < 0.25 * shape.length


def test_deterministic_and_shared_equals_single():
    rng = np.random.default_rng(9)
    lines = [smooth_curve(rng) for _ in range(4)] + [circle(), square()[0]]
    flags = [False, True, False, True, True, True]
    a = fit_shared(lines, flags, 0.3, 50.0)
    b = fit_shared([x.copy() for x in lines], flags, 0.3, 50.0)
    assert [s.tobytes() for s in a] == [s.tobytes() for s in b]
    for x, f, s in zip(lines, flags, a):
        assert fit_polyline(x, f, 0.3, 50.0).tobytes() == s.tobytes()
    assert rings_path_data(list(zip(a, flags))) == rings_path_data(list(zip(b, flags)))


def test_sample_cubic_is_one_continuous_polyline():
    segs = fit_polyline(circle(), True)
    s = sample_cubic(segs, 10)
    assert s.shape == (10 * len(segs) + 1, 2)
    assert np.array_equal(s[0], s[-1]) and np.array_equal(s[10], segs[1, 0])
    assert np.linalg.norm(np.diff(s, axis=0), axis=1).max() < 2 * np.pi * 50 / len(s) * 2


def test_ten_thousand_points_fit_quickly():
    rng = np.random.default_rng(2)
    rings = [circle(100, 20 + k % 30, (k, k)) + rng.normal(0, 0.1, (100, 2))
             for k in range(100)]
    fit_shared(rings, [True] * 100)  # warm-up (imports, caches)
    t0 = time.perf_counter()
    out = fit_shared(rings, [True] * 100, 0.5, 60.0)
    elapsed = time.perf_counter() - t0
    assert max(distances(p, s).max() for p, s in zip(rings, out)) <= 0.5
    assert elapsed < 1.0  # ~0.05 s measured; generous for a shared machine
