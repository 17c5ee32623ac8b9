"""Orientation (stage 5): ``mrf``, 2D normals consistent along curves and across frames.

The ribbons paper's section 3.2 (parameters from its Table 1):

1. **Unoriented normals.** Each point's normal line is the 2D angle bisector of its two
   segments (perpendicular to the one segment at an open curve's ends).  It is turned
   to the left of the curve's direction, so the bisectors of a curve agree with each
   other; curves meeting at a junction (ends with the same ``node``, or within
   ``junction`` px on screen) are then turned to agree where they can (a spanning forest
   of the junction graph, strongest couplings first), which leaves the problem
   submodular unless junction cycles frustrate it.
2. **Estimate and probability.** ``samples`` points lie in two rectangles of half-width
   ``radius`` px across the curve, one along each half-edge at the point (the paper's
   cylinders seen through the pixel: a camera ray covers every depth).  A camera ray
   through each sample finds the first surface; a hit votes only within ``reach`` x the
   scene's bounding radius of the curve's depth (a surface far behind a silhouette says
   nothing about its side), with that surface's normal (``normals``: the hit face's,
   the default, or the vertex normals interpolated at the hit) projected to the canvas
   (the projection's Jacobian at the hit).  The point takes the side of the majority,
   with probability 1 where it exceeds ``threshold``, else 0.5.  Face normals are the
   default because on a crease the faces of the two sides vote against each other
   (probability 0.5, the MRF decides); smooth normals average them into one certain
   vote whose side turns along the crease.

   On silhouettes and borders (``occupancy``, on by default) the samples' hits decide
   first, whatever the normals say: where those on one side of the point find no surface
   within ``reach`` (at most 10 %) and those on the other do (at least 90 %), the empty
   side is the outside, with probability 1.  Where both sides are near (a contour over
   another part of the model, a thin or overlapping part), single rays 0.5, 1, 2 and 4 px
   out on both sides look for the nearest empty side, and where none is, for the side
   whose surface lies farther behind the point (by more than ``FARTHER``, 0.5 % of the
   scene's radius: the body behind a leg pressed on it); that evidence scores 1, not
   ``silhouette_weight``, so the previous frame outvotes it.  Normals lie on inside-out
   and open parts, where the hits do not.
3. **Fallback and temporal evidence.** A point still at 0.5 takes the side of the
   scene's painted fallback normals (``Scene.fallback_normals``, the paper's section 5)
   where its face has some, with probability 1.  From the second frame on
   (``ctx.previous``, ``temporal`` on), the previous frame's oriented curves are carried
   by the mesh motion and matched to the current points (within ``match_distance`` px,
   tangents within ``match_angle`` degrees, same curve kind, not hidden;
   :mod:`stylekit.plugins.orientation.coherence`).  A matched point scores
   ``temporal_weight`` (1.5) for the previous side, on top of its estimate's score: so
   an ambiguous point takes the previous side, as in the paper; a certain estimate on a
   crease or another line whose side the samples only guess (score 1) does not flip
   the point when it changes sides; and a certain silhouette estimate (score
   ``silhouette_weight``, 2: the surface turns away on one side only, so its samples
   are reliable) still wins, so a wrong side carried over from a frame where the curves
   changed (a fold appearing) does not last.
4. **MRF.** One binary variable per point: keep or flip its bisector.  Scores as in the
   paper: a point scores its probability for its estimated side and 1 - probability for
   the other; neighbours score the dot product of their normals, times ``smoothness``
   (4 by default, where the paper's scores are 1: with 1, a curve sampled every pixel
   changes sides wherever its estimates disagree for 2 px, which on creases they do).
   Neighbours are consecutive points of a curve, and ends of curves of one kind at one
   junction (their coupling times ``junction_weight``, shared among the ends there, so
   a change of side that the evidence forces falls at a junction rather than inside a
   curve; a crease ending on a silhouette says nothing about the silhouette's side).
   The dot is taken with both normals on the same side of the path through them: the
   cos of the turn between them; a hairpin (turn over 90 degrees) couples nothing,
   since it may be a spike (the side keeps) or a fold (the side swaps), and the
   evidence decides.  A point at 0.5 also scores 0.01 x its vote margin, so a group
   without a certain point follows its votes instead of a tie.

   It is solved as in the paper by its LP relaxation: roof duality, exact where the
   energy is submodular up to flips (:func:`stylekit.geometry.binary_mrf.solve_binary_mrf`).

``normal`` is the bisector on the chosen side; ``normal_probability`` is 1 where that is
the side of a certain estimate or of the matched previous normal, else 0.5.
"""
from __future__ import annotations

import numpy as np

from stylekit import hookimpl
from stylekit.model.curves import Curves
from stylekit.geometry.binary_mrf import solve_binary_mrf
from stylekit.geometry.polyline import perpendicular
from stylekit.geometry.raycast import caster
from stylekit.geometry.topology import face_normals, point_barycentric, vertex_normals
from stylekit.model.camera import pixel_targets
from stylekit.plugins.orientation.coherence import (of_kinds, neighbours, oriented_curves,
                                                    outline_sides, point_kinds,
                                                    previous_sides, tangents)
from stylekit.plugins.orientation.projected import oriented_copy
from stylekit.registry import Algorithm, Param

#: Score per unit of vote margin of a point at probability 0.5 (breaks ties only).
TIE_BREAK = 0.01
#: A side of a silhouette point is empty where at most the first fraction of its samples
#: find a surface within ``reach`` and the other side's at least the second.
EMPTY_SIDE = (0.1, 0.9)
#: Kinds whose outside is the side without surface: a silhouette (the surface turns
#: away) and a border (the surface ends).
OCCUPANCY_KINDS = ("silhouette", "border")
#: Distances, px, at which a silhouette point with surfaces near on both sides looks for
#: the nearest empty side.
EMPTY_STEPS = (0.5, 1.0, 2.0, 4.0)
#: Where no step finds an empty side, the side whose surface lies farther behind the
#: point by more than this fraction of the scene's bounding radius is the outside (the
#: near side is the silhouette's own surface, at about its depth).
FARTHER = 0.005
#: score of an outline point's known side (the background): it outweighs every vote
OUTLINE_WEIGHT = 8.0


def mrf(ctx, curves: Curves, samples: int, radius: float, threshold: float, normals: str,
        reach: float, smoothness: float, junction: float, junction_weight: float,
        silhouette_weight: float, temporal: bool, temporal_weight: float,
        match_distance: float, match_angle: float, occupancy: bool) -> Curves:
    """``normal`` (N, 2) unit, screen space (y down), and ``normal_probability`` (N,), by
    the ribbons paper's MRF (see the module docstring)."""
    out = oriented_copy(curves)
    n = curves.n_points
    if n == 0:
        return out
    screen = curves.attrs["screen"]
    closed = curves.curve_attrs.get("closed", np.zeros(curves.n_curves, bool))
    tangent = tangents(screen, curves.offsets, closed)
    base = perpendicular(tangent)
    base[~np.any(base != 0, axis=1)] = (0.0, -1.0)  # a curve of one repeated point
    i, j, w, pair_curves = _neighbour_pairs(curves, base, closed, junction, junction_weight)
    flip = _curve_flips(curves.n_curves, pair_curves, w)
    if (flip < 0).any():
        base *= flip[curves.curve_of_point()][:, None]
        jn = pair_curves[:, 0] >= 0  # along a curve both points flip together
        w[jn] *= flip[pair_curves[jn, 0]] * flip[pair_curves[jn, 1]]
    prv, nxt = neighbours(curves.offsets, closed, n)
    plus, empty = _sample_votes(ctx, screen, curves.attrs["depth"], base, prv, nxt, samples,
                                radius, reach, normals)
    wide = np.zeros(0, int)
    if occupancy:  # a silhouette's outside is where its samples find no surface
        sil = of_kinds(curves, OCCUPANCY_KINDS)
        wide = np.flatnonzero(sil & (empty == 0))
        empty[wide] = _empty_side_farther(ctx, screen[wide], curves.attrs["depth"][wide],
                                          base[wide], reach)
        use = sil & (empty != 0)
        plus[use] = (empty[use] > 0).astype(float)
    side = np.where(plus >= 0.5, 1.0, -1.0)  # estimated side, relative to ``base``
    known = outline_sides(curves, base)  # an outline's outside is the background: certain
    side = np.where(known != 0, known, side)
    margin = np.abs(2.0 * plus - 1.0)  # 0 (split) .. 1 (unanimous); 0 without votes
    prob = np.where((np.maximum(plus, 1.0 - plus) > threshold) & (margin > 0), 1.0, 0.5)
    prob[known != 0] = 1.0
    painted = _painted_sides(ctx.scene, curves, base)
    use = (prob < 1.0) & (painted != 0)
    side[use], prob[use] = painted[use], 1.0
    # cost of flipping the bisector (label 1) over keeping it (label 0)
    cost = side * np.where(prob >= 1.0, 2.0 * prob - 1.0, TIE_BREAK * margin)
    # a silhouette's samples see the surface turn away on one side only: reliable evidence
    # (not where only the wider probes found the empty side: that evidence, beside
    # another part of the model, changes with the view and must not outvote the previous
    # frame)
    strong = of_kinds(curves, ("silhouette",)) & (prob >= 1.0)
    strong[wide[empty[wide] != 0]] = False
    cost[strong] *= silhouette_weight
    cost[known != 0] = known[known != 0] * OUTLINE_WEIGHT
    prev = np.zeros(n)
    if temporal and ctx.previous is not None:
        prev = previous_sides(oriented_curves(ctx.previous), ctx.scene, screen, tangent, base,
                              match_distance, match_angle, point_kinds(curves))
        cost += temporal_weight * prev
    labels = solve_binary_mrf(cost, i, j, 2.0 * smoothness * w)
    final = np.where(labels == 1, -1.0, 1.0)
    out.attrs["normal"] = base * final[:, None]
    # certain: the side of a certain estimate, or of the matched previous normal
    sure = ((final == side) & (prob >= 1.0)) | (final == prev)
    out.attrs["normal_probability"] = np.where(sure, 1.0, 0.5)
    return out


# -- neighbours ---------------------------------------------------------------------------

def _neighbour_pairs(curves: Curves, base: np.ndarray, closed: np.ndarray, junction: float,
                     junction_weight: float):
    """MRF neighbour pairs ``(i, j, J, curves)``: point indices (K,), coupling J (K,) (> 0:
    prefer the same side of the bisectors ``base``), and (K, 2) the two curves of a
    junction pair (-1, -1 for pairs along a curve)."""
    cid = curves.curve_of_point()
    a = np.flatnonzero(cid[:-1] == cid[1:])
    starts, ends = curves.offsets[:-1], curves.offsets[1:] - 1
    loop = closed & (ends - starts >= 2)
    i_al = np.r_[a, ends[loop]]
    j_al = np.r_[a + 1, starts[loop]]
    # the paper's dot product of neighbouring bisectors, all on the left of the curve's
    # direction: cos of the turn between them; a hairpin (< 0) couples nothing, since it
    # may be a spike (the side keeps) or a fold (the side swaps), and evidence decides
    j_al_w = np.maximum(np.einsum("ij,ij->i", base[i_al], base[j_al]), 0.0)
    # curve ends: (point, is-last) of every open curve
    opened = np.flatnonzero(~closed)
    end_pt = np.r_[starts[opened], ends[opened]]
    is_last = np.r_[np.zeros(len(opened), bool), np.ones(len(opened), bool)]
    pa, pb = _junction_pairs(curves, end_pt, junction)
    # one line continues through a junction: ends of curves of one kind (a crease ending
    # on a silhouette says nothing about the silhouette's side), not a one-point curve's
    kind = curves.curve_attrs.get("kind", np.zeros(curves.n_curves, np.int8))[cid[end_pt]]
    same = (kind[pa] == kind[pb]) & (end_pt[pa] != end_pt[pb])
    pa, pb = pa[same], pb[same]
    partners = np.bincount(np.r_[pa, pb], minlength=len(end_pt))
    # across a junction the path arrives along one curve and leaves along the other: the
    # bisectors are on the same side of it where one end is a curve's last point and the
    # other a first one.  The coupling is the cos of the turn there, as along a curve
    # (none at a hairpin), shared among the ends of the junction; so where the evidence
    # forces a cut it falls at a sharp corner rather than inside a curve
    sign = np.where(is_last[pa] != is_last[pb], 1.0, -1.0)
    turn = sign * np.einsum("ij,ij->i", base[end_pt[pa]], base[end_pt[pb]])
    j_w = sign * junction_weight * np.maximum(turn, 0.0) / \
        np.maximum(np.maximum(partners[pa], partners[pb]), 1)
    i = np.r_[i_al, end_pt[pa]].astype(np.int64)
    j = np.r_[j_al, end_pt[pb]].astype(np.int64)
    pair_curves = np.r_[np.full((len(i_al), 2), -1),
                        np.stack([cid[end_pt[pa]], cid[end_pt[pb]]], axis=1)
                        .reshape(-1, 2)].astype(np.int64)
    return i, j, np.r_[j_al_w, j_w], pair_curves


def _junction_pairs(curves: Curves, end_pt: np.ndarray, junction: float):
    """Pairs (a, b), a < b, of curve ends (indices into ``end_pt``) at one junction: the
    same ``node``, or within ``junction`` px on screen; sorted, unique."""
    from scipy.spatial import cKDTree  # imported when used: scipy.spatial costs 0.2 s
    if len(end_pt) < 2:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    pairs = []
    node = curves.attrs.get("node")
    if node is not None:
        nd = node[end_pt]
        have = np.flatnonzero(nd >= 0)
        order = have[np.argsort(nd[have], kind="stable")]
        grp = nd[order]
        # every pair within a run of equal nodes (junctions have few ends)
        brk = np.flatnonzero(np.r_[True, grp[1:] != grp[:-1], True])
        for lo, hi in zip(brk[:-1], brk[1:]):
            if hi - lo > 1:
                m = order[lo:hi]
                x, y = np.triu_indices(len(m), 1)
                pairs.append(np.stack([m[x], m[y]], axis=1))
    if junction > 0:
        near = cKDTree(curves.attrs["screen"][end_pt]).query_pairs(junction, output_type="ndarray")
        pairs.append(near.reshape(-1, 2))
    if not pairs:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    p = np.sort(np.concatenate(pairs).astype(np.int64), axis=1)
    p = np.unique(p, axis=0)
    return p[:, 0], p[:, 1]


def _curve_flips(n_curves: int, pair_curves: np.ndarray, w: np.ndarray) -> np.ndarray:
    """(C,) +-1 per curve so that as many junction couplings as possible become positive
    (submodular): a spanning forest of the junction graph, strongest couplings first
    (Kruskal, union-find with parity).  Couplings closing a frustrated cycle stay
    negative."""
    flip = np.ones(n_curves)
    jn = np.flatnonzero(pair_curves[:, 0] >= 0)
    if len(jn) == 0:
        return flip
    ca, cb, wj = pair_curves[jn, 0], pair_curves[jn, 1], w[jn]
    order = np.lexsort((jn, -np.abs(wj)))  # strongest first; ties by pair order
    parent = np.arange(n_curves)
    parity = np.zeros(n_curves, np.int8)  # flip of a curve relative to its root

    def find(x):
        p = 0
        while parent[x] != x:
            p ^= parity[x]
            x = parent[x]
        return x, p

    for k in order:
        a, b = int(ca[k]), int(cb[k])
        if a == b or wj[k] == 0:
            continue
        (ra, pa), (rb, pb) = find(a), find(b)
        if ra == rb:
            continue
        parent[rb] = ra
        # relative flip a/b wanted: 0 when the coupling is positive
        parity[rb] = pa ^ pb ^ (1 if wj[k] < 0 else 0)
    for c in range(n_curves):
        flip[c] = -1.0 if find(c)[1] else 1.0
    return flip


# -- evidence -----------------------------------------------------------------------------

def _pattern(samples: int, radius: float) -> np.ndarray:
    """(samples, 2) fixed sample offsets (along, across): ``along`` in -0.5..0.5 of the
    half-edge (the sign picks the next or previous one, halves alternating), ``across``
    in -radius..radius px; stratified along, golden-ratio sequence across."""
    k = np.arange(samples)
    half = (samples + 1) // 2
    along = ((k // 2) + 0.5) / half * 0.5
    across = radius * (2.0 * ((k * 0.6180339887498949) % 1.0) - 1.0)
    return np.stack([np.where(k % 2 == 0, along, -along), across], axis=1)


def _sample_votes(ctx, screen, depth, base, prv, nxt, samples, radius, reach, normals):
    """``(plus, empty)``: (N,) fraction of each point's votes for the side of ``base``
    (0.5 where no sample hit a surface that votes), and (N,) the side (+-1 relative to
    ``base``, 0: neither) whose samples find no surface within ``reach`` while the other
    side's do (see :data:`EMPTY_SIDE`)."""
    scene, cam = ctx.scene, ctx.scene.camera
    n = len(screen)
    pat = _pattern(samples, radius)
    m = len(pat) * n
    pt = np.repeat(np.arange(n), len(pat))
    along = np.tile(pat[:, 0], n)
    nb = np.where(along >= 0, nxt[pt], prv[pt])
    a = np.abs(along)
    s = screen[pt] + a[:, None] * (screen[nb] - screen[pt]) + \
        np.tile(pat[:, 1], n)[:, None] * base[pt]
    z = depth[pt] + a * (depth[nb] - depth[pt])
    good = np.isfinite(z) & (z > 0) & np.all(np.isfinite(s), axis=1)
    votes = np.zeros(m)
    idx = np.flatnonzero(good)
    target = pixel_targets(cam, s[idx], z[idx])
    face, t = caster(scene).first_hit(cam.eye, target, tmax=np.inf)
    hit = face >= 0
    if reach > 0:
        hit &= np.abs(t * z[idx] - z[idx]) <= reach * scene.bounding_sphere()[1]
    near = np.zeros(m, bool)
    near[idx[hit]] = True
    empty = _empty_side(pt, np.tile(pat[:, 1], n), good, near, n)
    idx, face, t, target = idx[hit], face[hit], t[hit], target[hit]
    if len(idx):
        p = cam.eye_array + t[:, None] * (target - cam.eye_array)
        if normals == "face":
            nrm = face_normals(scene)[face]
        else:
            bary = point_barycentric(scene.vertices, scene.faces, face, p)
            nrm = np.einsum("nk,nkj->nj", bary, vertex_normals(scene)[scene.faces[face]])
        lean = _screen_direction(cam, p, nrm)
        votes[idx] = np.sign(np.einsum("ij,ij->i", lean, base[pt[idx]]))
    cast = np.bincount(pt, weights=np.abs(votes), minlength=n)
    pro = np.bincount(pt, weights=(votes > 0).astype(float), minlength=n)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(cast > 0, pro / np.maximum(cast, 1), 0.5), empty


def _empty_side(pt, across, good, near, n) -> np.ndarray:
    """(N,) +1 where the samples on the ``+base`` side of a point find no surface near
    its depth and those on the other side do (fractions below / above
    :data:`EMPTY_SIDE`), -1 the other way round, 0 otherwise."""
    def share(on_side):
        cast = np.bincount(pt[good & on_side], minlength=n)
        found = np.bincount(pt[near & on_side], minlength=n)
        return np.where(cast > 0, found / np.maximum(cast, 1), np.nan)
    plus, minus = share(across > 0), share(across < 0)
    lo, hi = EMPTY_SIDE
    with np.errstate(invalid="ignore"):
        return np.where((plus <= lo) & (minus >= hi), 1.0,
                        np.where((minus <= lo) & (plus >= hi), -1.0, 0.0))


def _empty_side_farther(ctx, screen, depth, base, reach) -> np.ndarray:
    """(K,) for silhouette points whose near samples find surfaces on both sides (a
    contour over another part of the model, a thin or overlapping part): the side, +-1
    relative to ``base``, that is empty at the smallest of :data:`EMPTY_STEPS` px where
    exactly one side is; else the side whose surface is farther behind the point, by
    more than :data:`FARTHER` of the scene's radius, at the smallest step where one is (a
    leg pressed on the body: the body behind); 0 where neither is."""
    out = np.zeros(len(screen))
    if len(screen) == 0:
        return out
    scene, cam = ctx.scene, ctx.scene.camera
    radius = scene.bounding_sphere()[1]
    limit = reach * radius
    undecided = np.ones(len(screen), bool)
    farther = np.zeros(len(screen))  # the farther side at the smallest step with one
    for step in EMPTY_STEPS:
        k = np.flatnonzero(undecided)
        if len(k) == 0:
            break
        probes = np.concatenate([screen[k] + step * base[k], screen[k] - step * base[k]])
        z = np.concatenate([depth[k], depth[k]])
        face, t = caster(scene).first_hit(cam.eye, pixel_targets(cam, probes, z), tmax=np.inf)
        behind = np.where(face >= 0, t * z - z, np.inf)
        near = (face >= 0) & (np.abs(behind) <= limit if limit > 0 else True)
        plus, minus = near[:len(k)], near[len(k):]
        one = plus != minus
        out[k[one]] = np.where(minus[one], 1.0, -1.0)
        undecided[k[one]] = False
        dp, dm = behind[:len(k)], behind[len(k):]
        with np.errstate(invalid="ignore"):  # inf - inf: both sides empty, no side
            gap = np.nan_to_num(dp - dm, nan=0.0)
        new = (farther[k] == 0) & (np.abs(gap) > FARTHER * radius)
        farther[k[new]] = np.sign(gap[new])
    last = undecided & (farther != 0)
    out[last] = farther[last]
    return out


def _screen_direction(cam, points: np.ndarray, dirs: np.ndarray) -> np.ndarray:
    """(M, 2) screen direction (px per world unit, y down) of world directions ``dirs``
    (M, 3) at ``points`` (M, 3): the projection's Jacobian applied to them."""
    c = cam.to_camera(points)
    d = np.stack([dirs @ cam.right, dirs @ cam.true_up, dirs @ cam.forward], axis=1)
    z = c[:, 2]
    dx = cam.focal * (d[:, 0] * z - c[:, 0] * d[:, 2]) / (z * z)
    dy = -cam.focal * (d[:, 1] * z - c[:, 1] * d[:, 2]) / (z * z)
    return np.stack([dx, dy], axis=1)


def _painted_sides(scene, curves: Curves, base: np.ndarray) -> np.ndarray:
    """(N,) side (+-1 relative to ``base``, 0: none) of the scene's painted fallback
    normals at each point, interpolated in its face at ``bary``."""
    painted = getattr(scene, "fallback_normals", None)
    n = curves.n_points
    face, bary = curves.attrs.get("face"), curves.attrs.get("bary")
    if painted is None or face is None or bary is None:
        return np.zeros(n)
    ok = np.flatnonzero((face >= 0) & np.all(np.isfinite(bary), axis=1))
    vec = np.einsum("nk,nkj->nj", bary[ok], painted[scene.faces[face[ok]]])
    out = np.zeros(n)
    has = np.linalg.norm(vec, axis=1) > 0
    ok, vec = ok[has], vec[has]
    d = np.einsum("ij,ij->i", _screen_direction(scene.camera, curves.points[ok], vec),
                  base[ok])
    out[ok] = np.sign(d)
    return out


@hookimpl
def stylekit_register_algorithms():
    return [Algorithm("orientation", "mrf", mrf, (
        Param("samples", "int", 20, "count", 2, 256,
              "samples per curve point, half along each half-edge"),
        Param("radius", "float", 0.25, "px", 0.0, 10.0,
              "half-width of the sample rectangles across the curve"),
        Param("threshold", "float", 0.9, "fraction", 0.5, 1.0,
              "a point's side is certain (probability 1) where more than this fraction of "
              "its votes agree, else 0.5"),
        Param("normals", "choice", "face", "", None, None,
              "surface normal a sample takes at its hit: the face's, or the vertex "
              "normals interpolated there (smooth)", ("face", "smooth")),
        Param("reach", "float", 0.05, "fraction", 0.0, 10.0,
              "a sample votes only with a surface within this fraction of the scene's "
              "bounding radius of the curve's depth (0: any surface)"),
        Param("smoothness", "float", 4.0, "", 0.0, 1000.0,
              "weight of the neighbours' agreement against each point's evidence (the "
              "paper's scores are 1; a change of side inside a curve needs about twice "
              "this many certain points against it on each side)"),
        Param("junction", "float", 0.5, "px", 0.0, 100.0,
              "curve ends this close on screen are neighbours (besides a shared node)"),
        Param("junction_weight", "float", 0.5, "", 0.0, 100.0,
              "coupling across a junction relative to one along a curve (below 1: where "
              "the evidence forces a change of side, it falls at a junction)"),
        Param("silhouette_weight", "float", 2.0, "", 0.0, 1000.0,
              "score of a certain estimate on a silhouette, against 1 on other kinds"),
        Param("temporal", "bool", True, "", None, None,
              "from the second frame on, copy the previous frame's sides carried by the "
              "mesh motion"),
        Param("temporal_weight", "float", 1.5, "", 0.0, 1000.0,
              "score of a matched previous side, against 1 for a certain estimate (large: "
              "the previous side always wins where matched)"),
        Param("match_distance", "float", 2.0, "px", 0.0, 100.0,
              "a carried previous point matches a current one at most this far away"),
        Param("match_angle", "float", 30.0, "deg", 0.0, 90.0,
              "... with tangents at most this angle apart"),
        Param("occupancy", "bool", True, "", None, None,
              "on silhouettes and borders, the side whose samples find no surface near the "
              "curve (the background or one far behind) is the outside, whatever the "
              "normals say (inside-out or open parts)"),
    ), "The ribbons paper's orientation: angle bisectors turned by sampled surface "
       "normals, then made consistent along curves, across junctions and (from the second "
       "frame on) with the previous frame by a binary Markov random field.",
        ("normal", "normal_probability"), reads=("screen", "depth"))]
