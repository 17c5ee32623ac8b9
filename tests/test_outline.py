"""Outline chains: the boundary of what the object covers in the image is drawn as the closed
curve it is, one chain per loop, across kinds and T-junctions."""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import trimesh
from helpers import make_scene, render, svg_paths

from stylekit.dsl.check import check_style
from stylekit.dsl.load import load_style_text
from stylekit.model.curves import KIND_CODE
from stylekit.model.style import Choice, default_style
from stylekit.pipeline import render_frame


def _outline_style():
    """The default style with the outline chained (``chain(outline = on)``)."""
    st = default_style()
    return replace(st, pipeline=dict(st.pipeline, chaining=(Choice("chain", {"outline": True}),)))


def _chains(scene, manager, style=None):
    st = check_style(style or _outline_style(), manager.registry)
    return render_frame(scene, st, manager).stages["chaining"]


def _outline(c):
    return np.flatnonzero(c.curve_attrs["outline"])


def test_a_sphere_outline_is_one_closed_chain_on_its_image_circle(manager):
    sphere = trimesh.creation.icosphere(4, radius=1.0)
    eye = np.array([0.0, -5.0, 0.0])
    scene = make_scene([("s", sphere)], eye, (0, 0, 0), fov=40, size=(640, 480))
    c = _chains(scene, manager)
    out = _outline(c)
    assert len(out) == 1 and c.curve_attrs["closed"][out[0]]
    pts = c.attrs["screen"][c.offsets[out[0]]:c.offsets[out[0] + 1]]
    f = 240 / np.tan(np.radians(20))
    radius = f * 1.0 / np.sqrt(25.0 - 1.0)  # the tangent cone's image circle
    r = np.linalg.norm(pts - [320, 240], axis=1)
    assert np.all(np.abs(r - radius) < 1.5), (r.min(), r.max(), radius)
    # the whole circle, not an arc of it
    assert c.screen_lengths()[out[0]] > 0.97 * 2 * np.pi * radius


def test_a_torus_from_above_has_two_loops_its_rim_and_its_hole(manager):
    torus = trimesh.creation.torus(1.0, 0.35, major_sections=64, minor_sections=24)
    scene = make_scene([("t", torus)], (0, 0.01, 6.0), (0, 0, 0), up=(0, 1, 0))
    c = _chains(scene, manager)
    out = _outline(c)
    assert len(out) == 2 and c.curve_attrs["closed"][out].all()
    radii = sorted(np.linalg.norm(c.attrs["screen"][c.offsets[k]:c.offsets[k + 1]]
                                  - [320, 240], axis=1).mean() for k in out)
    assert radii[0] < 0.6 * radii[1]  # the hole and the rim


def test_two_overlapping_spheres_make_one_loop_through_both_t_junctions(manager):
    near = trimesh.creation.icosphere(4, radius=1.0)
    far = trimesh.creation.icosphere(4, radius=1.0)
    far.apply_translation((1.3, 2.5, 0.2))
    scene = make_scene([("near", near), ("far", far)], (0, -6, 0), (0.6, 0, 0))
    c = _chains(scene, manager)
    out = _outline(c)
    assert len(out) == 1 and c.curve_attrs["closed"][out[0]]
    a, b = c.offsets[out[0]], c.offsets[out[0] + 1]
    mesh_of_face = scene.face_mesh[c.attrs["face"][a:b]]
    assert set(mesh_of_face.tolist()) == {0, 1}  # the loop crosses from one to the other
    # every other visible curve is an inner one: the front sphere's silhouette over the far
    assert c.n_curves <= 2


def test_an_open_tube_outline_crosses_kinds_and_each_point_keeps_its_own(manager):
    tube = trimesh.creation.cylinder(0.6, 2.0, sections=48)
    keep = np.abs(tube.face_normals[:, 2]) < 0.5  # the side only: two border rims
    tube = trimesh.Trimesh(tube.vertices, tube.faces[keep])
    scene = make_scene([("tube", tube)], (3.0, -3.5, 2.5), (0, 0, 0))
    c = _chains(scene, manager)
    out = _outline(c)
    assert len(out) == 1 and c.curve_attrs["closed"][out[0]]
    kinds = set(c.attrs["point_kind"][c.offsets[out[0]]:c.offsets[out[0] + 1]].tolist())
    assert kinds == {KIND_CODE["silhouette"], KIND_CODE["border"]}


def test_a_style_can_select_the_outline_alone(manager):
    box = trimesh.creation.box()
    sphere = trimesh.creation.icosphere(3, radius=0.3)
    sphere.apply_translation((0.9, -0.9, 0.9))  # in front of the box's corner
    scene = make_scene([("b", box), ("s", sphere)], (2.6, -3.4, 2.2), (0, 0, 0))
    st = load_style_text('style "o"\npipeline {\n  chaining: chain(outline = on)\n}\n'
                         'layer o {\n  select outline\n  stroke width 2px\n}\n',
                         manager.registry, "o.style")
    paths = svg_paths(render(scene, manager, st))
    assert len(paths) == 1 and paths[0][2]  # one closed path: the outline of both
    everything = svg_paths(render(scene, manager, _outline_style()))
    assert len(everything) > 3  # creases and the inner part of the sphere's silhouette too


def test_chain_chains_the_outline_by_default_and_the_default_style_does_not(manager):
    sphere = trimesh.creation.icosphere(4, radius=1.0)
    scene = make_scene([("s", sphere)], (0, -5, 0), (0, 0, 0))
    st = default_style()
    on = _chains(scene, manager, replace(st, pipeline=dict(st.pipeline, chaining=(
        Choice("chain"),))))  # chain's own default: outline = on
    assert on.n_curves == 1 and on.curve_attrs["outline"][0] and on.curve_attrs["closed"][0]
    c = _chains(scene, manager, st)  # the default style: outline = off (accuracy first)
    assert not c.curve_attrs.get("outline", np.zeros(c.n_curves, bool)).any()


def _model_scene(name, eye, target, up):
    from helpers import DATA
    from stylekit.build import build_scene
    from stylekit.model.camera import Camera
    scene, _ = build_scene([DATA / name], Camera(eye, target, up, 35.0, 1024, 768))
    return scene


def test_the_cows_and_elephants_outlines_are_closed_loops_with_nothing_doubling_them(manager):
    """Two silhouettes on one image line are one outline, and a run that overshoots the
    start of the next (they overlap along the outline, their ends 9 px apart) joins it:
    before, the cow's view drew its outline in 7 chains, 6 of them open (2-12 px stubs
    doubling the long ones, whose ribbons the stubs cut)."""
    views = [("cow.obj", (-3.04603, 1.44568, 1.90656), (0.0044775, -0.079573, 0), (0, 1, 0)),
             ("elephant.off", (0.979634, 1.22454, -1.95927), (0, 0, 0), (1, 0, 0)),
             ("elephant.off", (0.979634, -1.22454, 1.95927), (0, 0, 0), (1, 0, 0))]
    for name, eye, target, up in views:
        c = _chains(_model_scene(name, eye, target, up), manager)
        out = _outline(c)
        assert len(out) >= 1 and c.curve_attrs["closed"][out].all(), name
        # no short chain runs along a longer one (a tiny closed loop is a pinhole)
        from scipy.spatial import cKDTree
        lengths = c.screen_lengths()[out]
        s = c.attrs["screen"]
        for k in out[lengths < 20.0]:
            others = np.concatenate([s[c.offsets[j]:c.offsets[j + 1]] for j in out if j != k])
            d, _ = cKDTree(others).query(s[c.offsets[k]:c.offsets[k + 1]])
            assert d.max() > 3.0, (name, k, lengths)


def test_a_part_thinner_than_the_probe_still_has_its_outline(manager):
    """A rod 1.2 px wide in the image: the probes 1.5 px either side of its edges both
    miss it, so the test looks again closer; its outline is one closed loop round it."""
    rod = trimesh.creation.cylinder(0.0045, 2.0, sections=16)
    rod.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, (0, 1, 0)))
    scene = make_scene([("rod", rod)], (0, -5, 0), (0, 0, 0))
    c = _chains(scene, manager)
    out = _outline(c)
    assert len(out) == 1 and c.curve_attrs["closed"][out[0]]
    assert c.screen_lengths()[out[0]] > 2 * 0.9 * 2.0 * 240 / np.tan(np.radians(20)) / 5


def test_a_leftover_lying_on_the_outline_goes_however_short():
    # a curve cut at a T-junction where the outline runs on along it leaves a stretch on
    # the outline itself (2.7 px here, under the 3 px run a near duplicate needs): it
    # drew the outline's line twice and zeroed the outline ribbon's width there
    from stylekit.model.curves import Curves
    from stylekit.plugins.chaining.outline import without_duplicates
    square = np.array([[0, 0], [50, 0], [52.7, 0], [100, 0], [100, 100], [0, 100]], float)
    spur = np.array([[50, 0], [52.7, 0], [52.7, 20], [52.7, 40]], float)
    pts = np.r_[square, spur]
    curves = Curves(np.c_[pts, np.zeros(len(pts))], np.array([0, 6, 10]),
                    {"screen": pts.copy()},
                    {"outline": np.array([True, False]), "closed": np.array([True, False])})
    out = without_duplicates(curves, 1.5, 3.0)
    assert out.n_curves == 2
    kept = out.attrs["screen"][out.offsets[1]:out.offsets[2]]
    assert np.allclose(kept, spur[1:])  # the spur from the outline inward, all of it
    assert np.allclose(out.attrs["screen"][:6], square)  # the outline untouched


def _linked_runs(curves, runs, gap=8.0):
    """Outline chaining's linking of ``runs`` (copies dropped first), as the chains'
    sequences of curve indices and whether each is closed."""
    from stylekit.plugins.chaining.outline import _linked, _without_copies
    kept = _without_copies(curves.attrs["screen"], runs, gap)
    return [([kept[r][0] for r in path], closed) for path, closed in _linked(curves, kept, gap)]


def _runs_of(*polylines):
    """Curves with one curve per polyline (screen px) and each as one open outline run."""
    from stylekit.model.curves import Curves
    pts = np.concatenate(polylines)
    offsets = np.r_[0, np.cumsum([len(p) for p in polylines])]
    curves = Curves(np.c_[pts, np.zeros(len(pts))], offsets, {"screen": pts.copy()},
                    {"closed": np.zeros(len(polylines), bool)})
    return curves, [(k, np.arange(offsets[k], offsets[k + 1]), False)
                    for k in range(len(polylines))]


def test_a_zigzag_fold_back_does_not_close_a_loop_on_the_run_before_it():
    """A scan's silhouette folds back 0.7 px where it turns: the run before the fold ends
    where the fold-back's one segment ends.  That run's end lies on the fold's start
    region and the fold's end on the run's, so the two linked into a closed 10 px loop and
    the outline was cut in two there (bunny00: 12 outline strokes, now one closed loop)."""
    x = np.linspace(0.0, 10.0, 11)
    before = np.c_[np.linspace(-30.0, 0.5, 31), np.r_[np.zeros(30), 0.2]]  # 0.5 px over
    run = np.c_[x, np.zeros(11)][[0, 1, 2, 3, 4, 5, 6, 7, 8, 10]]
    fold = np.array([[9.32, -0.05], [10.0, 0.0]])
    after = np.c_[np.r_[9.32, np.linspace(11.3, 40.0, 30)], np.r_[-0.05, np.zeros(30)]]
    chains = _linked_runs(*_runs_of(before, run, fold, after))
    assert not any(closed for _, closed in chains)
    (path,) = [p for p, _ in chains if 1 in p]
    assert path == [0, 1, 3]  # before, the run, after (the fold a copy of the run)


def test_a_short_duplicate_beside_a_run_does_not_take_its_continuation():
    """The same silhouette found twice on a fold: a 0.6 px copy of a stretch of a run,
    0.1 px beside it, lay within the overlap reach of the run's tail and took the link the
    run's true continuation, 0.2 px past its end, needed."""
    run = np.c_[np.linspace(0.0, 30.0, 31), np.zeros(31)]
    copy = np.array([[26.0, 0.1], [26.6, 0.1]])
    on = np.c_[np.linspace(30.2, 60.0, 30), np.zeros(30)]
    chains = _linked_runs(*_runs_of(run, copy, on))
    (path,) = [p for p, _ in chains if 0 in p]
    assert path == [0, 2]


def _chained_doubles(*polylines, tol=1.5, gap=8.0):
    """The chains (point arrays, screen px) that outline chaining makes of these open
    runs, with the stretches doubling a longer run cut first (chain's ``duplicate``)."""
    from stylekit.plugins.chaining.outline import _chain_points, _linked, _without_doubled
    curves, runs = _runs_of(*polylines)
    s = curves.attrs["screen"]
    kept = _without_doubled(s, runs, tol, 2 * tol, gap)
    return [s[_chain_points(s, [kept[r][1] for r in path], closed, gap)]
            for path, closed in _linked(curves, kept, gap)]


def test_an_outline_found_twice_for_a_stretch_is_one_chain():
    """face000's rim: the scan's border runs along its silhouette 0.5 px apart for 30 px,
    both with background beside them, so each was an outline chain.  The medial axis
    between the two copies cut both ribbons to nothing there (bare outline), and the
    border ended where the silhouette went on: two chains, a pinch at the fork.  Now the
    shorter copy's stretch is cut and the outline is one chain, drawn once."""
    border = np.c_[np.linspace(0.0, 100.0, 101), np.zeros(101)]
    rim = np.r_[np.c_[np.linspace(70.0, 100.0, 31), np.full(31, 0.5)],
                np.c_[np.linspace(101.0, 140.0, 40), np.linspace(1.0, 40.0, 40)]]
    (chain,) = _chained_doubles(border, rim)
    length = np.linalg.norm(np.diff(chain, axis=0), axis=1).sum()
    assert abs(length - (100.0 + 40.0 * np.sqrt(2.0))) < 2.0  # no stretch drawn twice
    step = np.diff(chain, axis=0)
    assert np.all(step[:, 0] >= 0)  # it never turns back,
    assert np.all((step[:, 0] > 0) | (np.abs(step[:, 1]) <= 0.5 + 1e-9))  # crosses once


def test_the_two_sides_of_a_narrow_gap_are_both_outline():
    """Two parts 1 px apart: the outline runs along each side of the gap, the two runs
    1 px apart but running opposite ways (the background between them); neither is cut."""
    from stylekit.plugins.chaining.outline import _without_doubled
    upper = np.c_[np.linspace(0.0, 60.0, 61), np.zeros(61)]
    lower = np.c_[np.linspace(70.0, -10.0, 81), np.ones(81)]
    curves, runs = _runs_of(upper, lower)
    kept = _without_doubled(curves.attrs["screen"], runs, 1.5, 3.0, 8.0)
    assert [(c, list(p)) for c, p, _ in kept] == [(c, list(p)) for c, p, _ in runs]


def _inner_curves(*polylines, kinds):
    """Curves off the outline, one per polyline (screen px), of the given kinds."""
    from stylekit.model.curves import KIND_CODE, Curves
    pts = np.concatenate(polylines)
    offsets = np.r_[0, np.cumsum([len(p) for p in polylines])]
    n = len(polylines)
    return Curves(np.c_[pts, np.zeros(len(pts))], offsets, {"screen": pts.copy()},
                  {"closed": np.zeros(n, bool), "outline": np.zeros(n, bool),
                   "kind": np.array([KIND_CODE[k] for k in kinds], np.int8)})


def test_a_second_silhouette_a_pixel_beside_another_is_cut_where_it_doubles_it():
    """bunny00's paw: two silhouettes of one fold 1 px apart for 13 px, each with a
    ribbon the medial axis between them squeezed to a bare line and a wedge.  The
    shorter one loses the stretch beside the longer (its ends, off it, stay)."""
    from stylekit.plugins.chaining.outline import without_inner_doubles
    long = np.c_[np.linspace(0.0, 60.0, 61), np.zeros(61)]
    fold = np.r_[np.c_[np.linspace(10.0, 20.0, 11), np.linspace(-10.0, -1.0, 11)],
                 np.c_[np.linspace(21.0, 40.0, 20), np.full(20, -1.0)],
                 np.c_[np.linspace(41.0, 50.0, 10), np.linspace(-2.0, -11.0, 10)]]
    out = without_inner_doubles(_inner_curves(long, fold, kinds=("silhouette",) * 2),
                                1.5, 3.0)
    s = out.attrs["screen"]
    pieces = [s[out.offsets[k]:out.offsets[k + 1]] for k in range(out.n_curves)]
    assert np.array_equal(pieces[0], long)  # the longer one whole
    rest = np.concatenate(pieces[1:])
    assert not np.any((rest[:, 0] > 22) & (rest[:, 0] < 39))  # the doubled stretch gone
    assert rest[:, 1].min() < -9  # both arms off the long one kept


def test_a_crease_beside_a_silhouette_is_not_a_copy_of_it():
    """A crease a pixel beside a silhouette is another line, not a second copy: the
    ribbon styles ribbon the silhouette and draw the crease; both are kept whole."""
    from stylekit.plugins.chaining.outline import without_inner_doubles
    crease = np.c_[np.linspace(0.0, 60.0, 61), np.zeros(61)]
    sil = np.c_[np.linspace(10.0, 40.0, 31), np.ones(31)]
    curves = _inner_curves(crease, sil, kinds=("crease", "silhouette"))
    out = without_inner_doubles(curves, 1.5, 3.0)
    assert out.n_curves == 2 and np.array_equal(out.attrs["screen"], curves.attrs["screen"])
