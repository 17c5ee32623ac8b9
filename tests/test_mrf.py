"""The ``mrf`` orientation (ribbons paper section 3.2) and the coherence measures."""
from __future__ import annotations

import itertools
from dataclasses import replace

import numpy as np
import pytest
import trimesh
from helpers import DATA, pipeline_style

import stylekit
from stylekit.build import build_scene
from stylekit.model.camera import Camera
from stylekit.manager import load_manager
from stylekit.pipeline import FrameResult, render_frame
from stylekit.plugins.orientation.coherence import (far_side_fraction, of_kinds,
                                                    side_flip_fraction, side_flips,
                                                    tangents)
from stylekit.geometry.binary_mrf import solve_binary_mrf
from stylekit.model.scene import Mesh, Scene
from stylekit.model.style import Choice

MRF_MODULE = "stylekit.plugins.orientation.mrf"


@pytest.fixture(scope="module")
def mgr():
    """A manager with ``mrf`` (loaded as a plugin module until it is a built-in)."""
    m = load_manager()
    if "mrf" not in m.registry.stage("orientation"):
        m = load_manager(plugins=(MRF_MODULE,))
        m.extra = (MRF_MODULE,)
    return m


def _plugins(mgr) -> tuple:
    """What ``stylekit.render`` must load to have ``mrf``."""
    return getattr(mgr, "extra", ())


def _style(mgr, name="mrf", voting=False, **params):
    """The default line style with the given orientation algorithm; ``voting``: with the
    ribbons paper's visibility voting and clean-up (curves sampled every pixel).  Chained
    without outline chains: these tests measure the MRF's own sides along chains that
    end at junctions and changes of kind (an outline chain's outside is the outline
    test's, and its corners turn past 90 degrees, where neighbouring normals differ)."""
    extra = {"visibility": "voting", "cleanup": "pixar"} if voting else {}
    return pipeline_style(mgr, orientation=Choice(name, params),
                          chaining=Choice("chain", {"outline": False}), **extra)


def _oriented(result) -> object:
    return result.frame.stages["orientation"]


def _along_disagreement(curves) -> tuple[int, int]:
    """(pairs of consecutive curve points whose normals disagree (dot < 0), pairs)."""
    n = curves.attrs["normal"]
    cid = curves.curve_of_point()
    a = np.flatnonzero(cid[:-1] == cid[1:])
    return int(np.sum(np.einsum("ij,ij->i", n[a], n[a + 1]) < 0)), len(a)


def _junction_disagreement(curves) -> tuple[int, int]:
    """(junctions of two curve ends of one kind, sharing a node, that turn by less than
    90 degrees and whose normals are on different sides of the path through them
    (dot < 0), all such junctions)."""
    n, node = curves.attrs["normal"], curves.attrs["node"]
    kind = curves.curve_attrs["kind"][curves.curve_of_point()]
    starts, ends = curves.offsets[:-1], curves.offsets[1:] - 1
    open_ = ~curves.curve_attrs["closed"]
    pts = np.r_[starts[open_], ends[open_]]
    last = np.r_[np.zeros(open_.sum(), bool), np.ones(open_.sum(), bool)]
    t = tangents(curves.attrs["screen"], curves.offsets, curves.curve_attrs["closed"])
    bad = total = 0
    nodes, counts = np.unique(node[pts], return_counts=True)
    for nd in nodes[(counts == 2) & (nodes >= 0)]:
        a, b = np.flatnonzero(node[pts] == nd)
        pa, pb = pts[a], pts[b]
        if kind[pa] != kind[pb]:
            continue
        # directions of travel through the junction: in along a, out along b
        din = t[pa] if last[a] else -t[pa]
        dout = -t[pb] if last[b] else t[pb]
        if din @ dout <= 0:  # a hairpin: a spike keeps the side, a fold swaps it
            continue
        total += 1
        bad += bool(n[pa] @ n[pb] < 0)
    return bad, total


def test_registered_with_the_paper_parameters(mgr):
    algo = mgr.registry.get("orientation", "mrf")
    p = {q.name: q.default for q in algo.params}
    assert (p["samples"], p["radius"], p["threshold"]) == (20, 0.25, 0.9)  # Table 1
    assert set(algo.adds) == {"normal", "normal_probability"}


def test_sphere_silhouette_normals_point_outward(mgr):
    sphere = trimesh.creation.icosphere(subdivisions=4, radius=1.0)
    cam = Camera((0.4, -3.5, 1.2), (0, 0, 0), (0, 0, 1), 40.0, 512, 512)
    res = stylekit.render(sphere, _style(mgr), camera=cam, plugins=_plugins(mgr))
    c = _oriented(res)
    sil = np.array([k == "silhouette" for k in c.kinds()])[c.curve_of_point()]
    assert sil.sum() > 100
    centre = cam.project(np.zeros((1, 3)))[0][0]
    n, s = c.attrs["normal"][sil], c.attrs["screen"][sil]
    assert np.allclose(np.linalg.norm(c.attrs["normal"], axis=1), 1.0)
    assert np.mean(np.einsum("ij,ij->i", n, s - centre) > 0) >= 0.99
    assert np.mean(c.attrs["normal_probability"][sil] == 1.0) >= 0.99
    assert far_side_fraction(build_scene(sphere, camera=cam)[0], c) >= 0.99


def _inside_out_cup():
    """An open hemisphere whose faces all point inwards (an inside-out part, as game models
    have: the loader's repair keeps an open part's majority orientation)."""
    sphere = trimesh.creation.icosphere(subdivisions=4, radius=1.0)
    keep = sphere.triangles_center[:, 2] > -0.2
    return trimesh.Trimesh(sphere.vertices, sphere.faces[keep][:, ::-1], process=False)


def test_an_inside_out_part_gets_its_outside_from_the_empty_side(mgr):
    # The normals all lie, so only occupancy (the side whose samples find no surface) can
    # put a silhouette's outside on the background; without it, the measure fails.
    cup = _inside_out_cup()
    cam = Camera((0.3, -3.5, 0.4), (0, 0, 0), (0, 0, 1), 40.0, 512, 512)
    scene = build_scene(cup, camera=cam)[0]
    far = {}
    for occupancy in (True, False):
        c = _oriented(stylekit.render(cup, _style(mgr, occupancy=occupancy), camera=cam,
                                      plugins=_plugins(mgr)))
        far[occupancy] = {k: far_side_fraction(scene, c, kinds=(k,))
                          for k in ("silhouette", "border")}
    assert far[True]["silhouette"] >= 0.99 and far[False]["silhouette"] <= 0.1, far
    # a border's outside is the side where the surface ends, where one side is empty (on
    # the rim seen edge-on both are near and the side stays a guess)
    assert far[True]["border"] >= far[False]["border"] + 0.3, far


def _plate(half: float, y: float) -> trimesh.Trimesh:
    """A square of side 2 ``half`` in the plane at ``y``, facing -y (the camera)."""
    v = [[-half, y, -half], [half, y, -half], [half, y, half], [-half, y, half]]
    return trimesh.Trimesh(v, [[0, 2, 1], [0, 3, 2]], process=False)


@pytest.mark.parametrize("farther", [True, False])
def test_a_plate_over_a_backdrop_has_its_outside_on_the_backdrop(mgr, monkeypatch, farther):
    # a small plate 0.06 in front of a large one (within the samples' reach, so no side
    # of its border is empty): the plate's own normals, turned to the camera, say
    # nothing about the side, so only the backdrop being farther puts the outside on it
    if not farther:  # without the depth rule the sides are a guess: the test can fail
        monkeypatch.setattr(MRF_MODULE + ".FARTHER", np.inf)
    mesh = trimesh.util.concatenate([_plate(0.5, 0.0), _plate(1.5, 0.06)])
    cam = Camera((0.0, -4.0, 0.0), (0, 0, 0), (0, 0, 1), 40.0, 512, 512)
    scene = build_scene(mesh, camera=cam)[0]
    c = _oriented(stylekit.render(mesh, _style(mgr, voting=True), camera=cam,
                                  plugins=_plugins(mgr)))
    # the small plate's border: the curves within its square on screen (the backdrop's
    # border lies far outside it)
    small = np.abs(cam.project(np.array([[0.5, 0.0, 0.5]]))[0][0] - 256.0)
    inside = np.all(np.abs(c.attrs["screen"] - 256.0) <= small + 2.0, axis=1)
    keep = np.zeros(c.n_curves, bool)
    np.logical_or.at(keep, c.curve_of_point(), inside)
    plate = c.select_curves(keep)
    assert of_kinds(plate, ("border",)).sum() > 200
    far = far_side_fraction(scene, plate, kinds=("border",))
    assert (far >= 0.99) if farther else (far < 0.9), far


@pytest.mark.parametrize("model", ["elephant.off", "cow.obj", "fandisk.off"])
def test_neighbouring_normals_agree_within_curve_groups(mgr, model):
    size = (1024, 1024)
    res = stylekit.render(DATA / model, _style(mgr), size=size, plugins=_plugins(mgr))
    c = _oriented(res)
    bad, pairs = _along_disagreement(c)
    assert pairs > 300 and bad / pairs < 0.001, (bad, pairs)
    # the baseline, on the same curves, does disagree: the measure can fail
    base = _oriented(stylekit.render(DATA / model, _style(mgr, "projected"), size=size))
    assert _along_disagreement(base)[0] > 10 * max(bad, 1)
    # across junctions mrf may change sides (cheaply, at sharp corners, where the
    # evidence asks for it), yet not more often than the baseline
    assert _junction_disagreement(c)[0] <= _junction_disagreement(base)[0]


def _turntable(path, frames, size):
    """Scenes of the mesh turned 2 degrees per frame about the up axis (y) through its
    centre, seen by one fixed camera (the default framing of the first frame)."""
    scene0, _ = build_scene(path, size=size)
    m0, centre = scene0.meshes[0], scene0.bounding_sphere()[0]
    for k in range(frames):
        a = np.radians(2.0 * k)
        rot = np.array([[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]])
        yield Scene([Mesh(m0.name, (m0.vertices - centre) @ rot.T + centre, m0.faces)],
                    scene0.camera)


def _sequence(mgr, style, path, frames=10, size=(768, 768)):
    """[(scene, FrameResult)] of a turntable, each frame given the previous one."""
    out, prev = [], None
    for scene in _turntable(path, frames, size):
        prev = render_frame(scene, style, mgr, previous=prev)
        out.append((scene, prev))
    return out


def test_rotating_sequence_keeps_sides(mgr):
    """The cow turning 2 degrees per frame, with the paper's voting and clean-up (measured
    here: mrf at most 0.37 % of the matched points per frame, projected 1.2 % on
    average, mrf without the previous frame 2 %)."""
    path = DATA / "cow.obj"
    fractions = {}
    totals = {}
    for name, params in (("mrf", {}), ("projected", {}), ("alone", {"temporal": False})):
        seq = _sequence(mgr, _style(mgr, "projected" if name == "projected" else "mrf",
                                    voting=True, **params), path)
        counts = [side_flips(a, b, scene) for (_, a), (scene, b) in zip(seq, seq[1:])]
        assert all(m > 1000 for _, m in counts)  # the frames do correspond
        fractions[name] = [f / m for f, m in counts]
        totals[name] = sum(f for f, _ in counts) / sum(m for _, m in counts)
    assert max(fractions["mrf"]) <= 0.005, fractions["mrf"]
    assert totals["mrf"] * 4 <= totals["projected"], totals
    # the temporal step does the work: without the previous frame mrf flips far more
    assert totals["alone"] > 4 * totals["mrf"], totals


def test_previous_sides_are_copied(mgr):
    """A frame given a previous frame with every normal flipped takes those sides where
    the points match when the previous side outweighs the estimate; with the previous
    side weaker than a certain estimate, only the ambiguous points take it."""
    scene, _ = build_scene(DATA / "fandisk.off", size=(512, 512))
    first = render_frame(scene, _style(mgr), mgr)
    c = first.stages["orientation"]
    flipped = replace(c, attrs=dict(c.attrs, normal=-c.attrs["normal"]))
    fake = FrameResult("", flipped, None, None, [], {"orientation": flipped})
    again = render_frame(scene, _style(mgr, temporal_weight=100.0), mgr,
                         previous=fake).stages["orientation"]
    agree = np.einsum("ij,ij->i", again.attrs["normal"], c.attrs["normal"])
    assert np.mean(agree < 0) >= 0.99
    assert np.mean(again.attrs["normal_probability"][agree < 0] == 1.0) >= 0.99
    assert side_flip_fraction(first, FrameResult("", again, None, None, [],
                                                 {"orientation": again}), scene) >= 0.99
    assert side_flip_fraction(first, first, scene) == 0.0
    weak = render_frame(scene, _style(mgr, temporal_weight=0.5), mgr,
                        previous=fake).stages["orientation"]
    certain = c.attrs["normal_probability"] == 1.0
    same = np.einsum("ij,ij->i", weak.attrs["normal"], c.attrs["normal"]) > 0
    assert certain.sum() > 100 and np.mean(same[certain]) >= 0.95
    assert np.mean(same[~certain]) <= 0.05
    # the defaults: a certain silhouette estimate outweighs the previous side, the
    # samples' guess on a crease does not
    default = render_frame(scene, _style(mgr), mgr, previous=fake).stages["orientation"]
    same = np.einsum("ij,ij->i", default.attrs["normal"], c.attrs["normal"]) > 0
    sil = np.array([k == "silhouette" for k in c.kinds()])[c.curve_of_point()]
    assert (certain & sil).sum() > 100 and np.mean(same[certain & sil]) >= 0.95
    assert (~sil).sum() > 50 and np.mean(same[~sil]) <= 0.05


def test_painted_fallback_normals_force_ambiguous_sides(mgr):
    path = DATA / "fandisk.off"
    scene, _ = build_scene(path, size=(512, 512))
    plain = render_frame(scene, _style(mgr), mgr).stages["orientation"]
    ambiguous = plain.attrs["normal_probability"] < 1.0
    assert ambiguous.sum() > 20  # the crease lines of fandisk are ambiguous
    for paint in (np.array([1.0, 0.0, 0.0]), np.array([-1.0, 0.0, 0.0])):
        m = scene.meshes[0]
        painted = Scene([replace(m, fallback_normals=np.tile(paint, (len(m.vertices), 1)))],
                        scene.camera)
        c = render_frame(painted, _style(mgr), mgr).stages["orientation"]
        assert np.array_equal(c.attrs["screen"], plain.attrs["screen"])
        # the painted direction on screen, at each point
        tip = painted.camera.project(c.points + 1e-3 * paint)[0] - c.attrs["screen"]
        toward = np.einsum("ij,ij->i", c.attrs["normal"], tip)
        clear = ambiguous & (np.abs(toward) > 0.2 * np.linalg.norm(tip, axis=1))
        assert clear.sum() > 10 and np.mean(toward[clear] > 0) >= 0.95


def test_far_side_fraction_sees_a_wrong_side(mgr):
    scene, _ = build_scene(DATA / "elephant.off", size=(512, 512))
    c = render_frame(scene, _style(mgr), mgr).stages["orientation"]
    good = far_side_fraction(scene, c)
    wrong = far_side_fraction(scene, replace(c, attrs=dict(c.attrs, normal=-c.attrs["normal"])))
    assert good >= 0.97 and wrong <= 0.03
    assert far_side_fraction(scene, c, decided_only=True) >= good


def test_deterministic(mgr):
    style = _style(mgr)
    runs = []
    for _ in range(2):
        seq = _sequence(mgr, style, DATA / "fandisk.off", frames=3, size=(384, 384))
        runs.append([(r.text, r.stages["orientation"].attrs["normal"].tobytes(),
                      r.stages["orientation"].attrs["normal_probability"].tobytes())
                     for _, r in seq])
    assert runs[0] == runs[1]


def _energy(cost, i, j, w, x):
    differ = x[i] != x[j]
    return cost[x == 1].sum() + np.where(w > 0, w * differ, -w * ~differ).sum()


def _brute_force(cost, i, j, w):
    n = len(cost)
    best = min(_energy(cost, i, j, w, np.array(x)) for x in itertools.product((0, 1), repeat=n))
    optima = [np.array(x) for x in itertools.product((0, 1), repeat=n)
              if _energy(cost, i, j, w, np.array(x)) <= best + 1e-6]
    return best, optima


def test_solver_is_exact_when_submodular_up_to_flips():
    rng = np.random.default_rng(7)
    for _ in range(30):
        n = 9
        i, j = np.triu_indices(n, 1)
        keep = rng.random(len(i)) < 0.35
        i, j = i[keep], j[keep]
        flip = rng.integers(0, 2, n)
        # positive couplings, then variables flipped: mixed signs, no frustrated cycle
        w = rng.random(len(i)) * np.where(flip[i] == flip[j], 1.0, -1.0)
        cost = rng.normal(size=n)
        x = solve_binary_mrf(cost, i, j, w)
        best, _ = _brute_force(cost, i, j, w)
        assert _energy(cost, i, j, w, x) == pytest.approx(best, abs=1e-4)


def test_solver_labels_frustrated_problems_persistently():
    """On frustrated problems some optimum agrees with every point the roof dual decides
    (weak persistency); the solver keeps those and leaves the rest at a local minimum."""
    from stylekit.geometry.binary_mrf import roof_dual
    rng = np.random.default_rng(11)
    for _ in range(30):
        n = 8
        i, j = np.triu_indices(n, 1)
        keep = rng.random(len(i)) < 0.4
        i, j = i[keep], j[keep]
        w = rng.normal(size=len(i))
        cost = rng.normal(size=n) * 0.5
        part = roof_dual(cost, i, j, w)
        best, optima = _brute_force(cost, i, j, w)
        known = part >= 0
        assert any(np.array_equal(o[known], part[known]) for o in optima)
        x = solve_binary_mrf(cost, i, j, w)
        assert np.array_equal(x[known], part[known])
        e = _energy(cost, i, j, w, x)
        for k in np.flatnonzero(~known):  # no change of an undecided point lowers it
            y = x.copy()
            y[k] ^= 1
            assert _energy(cost, i, j, w, y) >= e - 1e-4


def test_keeps_the_algorithm_contract(mgr):
    """stylekit.testing's contract suite: odd scenes (offscreen, inside a box, a lone
    triangle, ...), shapes, back-references, determinism, no numpy warnings."""
    from stylekit.testing import check_algorithm
    assert check_algorithm(mgr.registry.get("orientation", "mrf"), mgr) == []
