"""Level sets of per-vertex and per-corner fields on a triangle mesh, and the Phong
isophote n(p) . l = value of the normalised blend of vertex normals.

On each face whose corners do not all have the same sign, the zero set of a field is the
segment between the points where it crosses zero on two of the face's edges (linear
interpolation).  Crossings are computed from each edge's vertices in a fixed order, so the
faces on both sides of an edge produce the same point and chaining joins them.  Shared by
the level-set contour generators and the filled regions' boundaries (which trace
isophotes with their own light and thresholds).
"""
from __future__ import annotations

import numpy as np

from stylekit.geometry.topology import (edge_corners, edges, face_edges, row_norms,
                                        take_rows, vertex_normals)
from stylekit.model.curves import Curves, kind_curve_attrs


def level_set(scene, f: np.ndarray, kind: str) -> Curves:
    """Two-point curves along the zero set of the vertex field ``f`` (V,)."""
    if len(scene.faces) == 0:
        return Curves.empty()
    return corner_level_set(scene, f[scene.faces], kind, f)


def corner_level_set(scene, fc: np.ndarray, kind: str, f: np.ndarray | None = None) -> Curves:
    """Two-point curves along the zero set of the per-corner field ``fc`` (F, 3): a
    vertex's value may differ between faces (normals split at sharp edges); across an
    edge whose two faces agree at both its vertices the crossing is the same point.
    ``f``: the (V,) field when ``fc`` is ``f[faces]`` (a faster lookup)."""
    F, V = scene.faces, scene.vertices
    if len(F) == 0:
        return Curves.empty()
    pos = fc > 0  # a zero counts as positive, so a crossing is never degenerate
    fe = face_edges(scene)
    et = edges(scene)
    cross = np.stack([pos[:, 0] != pos[:, 1], pos[:, 1] != pos[:, 2],
                      pos[:, 2] != pos[:, 0]], axis=1)
    faces = np.flatnonzero(cross.sum(axis=1) == 2)
    if len(faces) == 0:
        return Curves.empty()
    c = cross[faces]
    # the two crossed local edges of each face, in a fixed order
    first = np.argmax(c, axis=1)
    second = 2 - np.argmax(c[:, ::-1], axis=1)
    ends = []
    corners = F[faces]
    for local in (first, second):
        e = fe[faces, local]
        a, b = et.vertices[e, 0], et.vertices[e, 1]  # a < b: canonical
        if f is not None:
            fa, fb = f[a], f[b]
        else:
            fa = fc[faces, np.argmax(corners == a[:, None], axis=1)]
            fb = fc[faces, np.argmax(corners == b[:, None], axis=1)]
        t = fa / (fa - fb)
        p = V[a] + t[:, None] * (V[b] - V[a])
        other = np.where(et.face0[e] == faces, et.face1[e], et.face0[e])
        bary = (corners == a[:, None]) * (1 - t)[:, None] + (corners == b[:, None]) * t[:, None]
        ends.append((p, {"face": faces, "face2": other, "edge": e, "t": t,
                         "vertex": np.full(len(faces), -1), "bary": bary}))
    curve_attrs = kind_curve_attrs(kind, scene.face_mesh[faces])
    keep = np.any(ends[0][0] != ends[1][0], axis=1)
    out = Curves.from_segments(ends[0][0], ends[1][0], ends[0][1], ends[1][1], curve_attrs)
    return out.select_curves(keep)


def shading_level_set(scene, direction: np.ndarray, value: float, kind: str,
                      inner: int = 2, normals: np.ndarray | None = None) -> Curves:
    """The curve where Phong shading equals ``value``: n(p) . l = value with n(p) the
    *normalised* barycentric blend of the vertex normals (what a renderer shades with).

    The vertex signs are those of the linear field (unit vertex normals), so the same
    faces are crossed; each edge crossing solves the quadratic (n(s).l)^2 = value^2
    |n(s)|^2 on that edge (from the edge's canonical end, so both faces get the same
    bits), and ``inner`` points per face are Newton-projected onto the conic between them.

    :param normals: (F, 3, 3) unit normals per face corner (e.g.
        :func:`~stylekit.geometry.topology.corner_normals`, split at sharp edges: the
        curve then stops at them); None: the vertex normals.
    """
    F = scene.faces
    # without split normals every lookup goes through the (V, 3) vertex normals: the
    # (F, 3, 3) corner array costs a copy and slower gathers on large meshes
    if normals is None:
        vn = vertex_normals(scene)
        base = level_set(scene, vn @ direction - value, kind)
    else:
        vn = None
        base = corner_level_set(scene, normals @ direction - value, kind)
    if base.n_curves == 0 or value == 0.0:
        return base  # n.l = 0 is linear: the blend's length does not change its sign
    et = edges(scene)
    V = scene.vertices
    P, at = base.points.copy(), {k: v.copy() for k, v in base.attrs.items()}
    e = at["edge"]
    a, b = et.vertices[e, 0], et.vertices[e, 1]
    if normals is None:
        na, nb = vn[a], vn[b]
    else:
        own = F[at["face"]]
        na = normals[at["face"], np.argmax(own == a[:, None], axis=1)]
        nb = normals[at["face"], np.argmax(own == b[:, None], axis=1)]
    dn = nb - na
    al0, al1 = na @ direction, dn @ direction
    beta = np.einsum("ij,ij->i", na, dn)
    gam = np.einsum("ij,ij->i", dn, dn)
    qa, qb, qc = al1 ** 2 - value ** 2 * gam, 2 * (al0 * al1 - value ** 2 * beta), \
        al0 ** 2 - value ** 2
    t_lin = at["t"]
    with np.errstate(invalid="ignore", divide="ignore"):
        disc = np.sqrt(np.maximum(qb * qb - 4 * qa * qc, 0.0))
        roots = np.stack([(-qb - disc) / (2 * qa), (-qb + disc) / (2 * qa)], axis=1)
        linear = np.abs(qa) < 1e-14
        roots[linear] = (-qc[linear] / qb[linear])[:, None]
    ok = (roots >= 0) & (roots <= 1) & (np.sign(al0[:, None] + al1[:, None] * roots)
                                        == np.sign(value))
    # the valid root nearest the linear estimate (there is one where the sign flips)
    pick = np.where(ok, np.abs(roots - t_lin[:, None]), np.inf)
    best = np.argmin(pick, axis=1)
    has = np.isfinite(pick[np.arange(len(best)), best])
    t = np.where(has, roots[np.arange(len(best)), best], t_lin)
    P = V[a] + t[:, None] * (V[b] - V[a])
    face = at["face"]
    corners = F[face]
    at["t"] = t
    at["bary"] = (corners == a[:, None]) * (1 - t)[:, None] + (corners == b[:, None]) * t[:, None]
    ends = Curves(P, base.offsets.copy(), at, dict(base.curve_attrs))
    N = vn if normals is None else normals  # (V, 3) or (F, 3, 3): both helpers take either
    if inner > 0:
        ends = _inner_points(ends, N, direction, value, inner, scene)
    return Curves.concat([ends, _edge_islands(scene, N, direction, value, kind)])


def _island_roots_where_possible(na, nb, direction, value: float):
    """:func:`_island_roots` over all edges, solved only where an island can be (the
    others get ``ok`` False): the normalised blend runs along the great-circle arc from
    ``na`` to ``nb``, whose length is at most pi/2 times the chord, and ``n . l`` changes
    by at most ``|l|`` per unit of arc, so crossing a level L twice needs an arc of at
    least ``(|na.l - L| + |nb.l - L|) / |l|`` (L = +-value: the squared equation's two
    branches); a margin covers rounding, and non-unit normals are always solved.  Row by
    row the same arithmetic as solving all edges, so the same bits."""
    n = len(na)
    ok, lo, hi = np.zeros(n, bool), np.zeros(n), np.zeros(n)
    if n == 0:
        return ok, lo, hi
    a, b = na @ direction, nb @ direction
    reach = np.pi / 2 * row_norms(nb - na) * float(np.linalg.norm(direction)) + 1e-6
    need = np.minimum(np.abs(a - value) + np.abs(b - value), np.abs(a + value) + np.abs(b + value))
    unit = (np.abs(row_norms(na) - 1.0) < 1e-6) & (np.abs(row_norms(nb) - 1.0) < 1e-6)
    cand = np.flatnonzero((reach >= need) | ~unit)
    ok[cand], lo[cand], hi[cand] = _island_roots(na[cand], nb[cand], direction, value)
    return ok, lo, hi


def _island_roots(na, nb, direction, value: float):
    """``(ok, lo, hi)``: where the normalised blend of ``na`` -> ``nb`` (K, 3) crosses
    ``value`` twice inside the edge while both ends are on one side, and the two edge
    parameters."""
    fa, fb = na @ direction - value, nb @ direction - value
    dn = nb - na
    al0, al1 = na @ direction, dn @ direction
    beta, gam = np.einsum("ij,ij->i", na, dn), np.einsum("ij,ij->i", dn, dn)
    qa, qb, qc = al1 ** 2 - value ** 2 * gam, 2 * (al0 * al1 - value ** 2 * beta), \
        al0 ** 2 - value ** 2
    disc = qb * qb - 4 * qa * qc
    with np.errstate(invalid="ignore", divide="ignore"):
        r0 = (-qb - np.sqrt(disc)) / (2 * qa)
        r1 = (-qb + np.sqrt(disc)) / (2 * qa)
    lo, hi = np.minimum(r0, r1), np.maximum(r0, r1)
    ok = ((fa > 0) == (fb > 0)) & (disc > 0) & (np.abs(qa) > 1e-14) & (lo > 0) & \
        (hi < 1) & (hi - lo > 1e-9)
    mid = (lo + hi) / 2
    ok &= np.sign(al0 + al1 * mid) == np.sign(value)  # the right branch of the conic
    return ok, lo, hi


def _edge_islands(scene, N, direction, value: float, kind: str, inner: int = 3) -> Curves:
    """Where Phong shading crosses ``value`` twice along one edge whose two vertices are
    on the same side (the normalised blend of two differing normals can exceed both: a
    highlight island straddling the edge), a curve in each face of the edge from one
    crossing to the other, its ``inner`` points found by bisection from the edge towards
    the face's third corner (which is on the vertices' side).  ``N``: (V, 3) vertex
    normals, or (F, 3, 3) corner normals, which may differ between an edge's faces: each
    face then solves with its own."""
    et = edges(scene)
    V, F = scene.vertices, scene.faces
    man, ia0, ib0, ia1, ib1 = edge_corners(scene)
    f0, f1 = et.face0[man], et.face1[man]
    sides = [(f0, ia0, ib0), (f1, ia1, ib1)]
    split = N.ndim == 3
    if split:  # corner rows of the (3F, 3) corner normals
        Nc = N.reshape(-1, 3)
        na, nb = take_rows(Nc, 3 * f0 + ia0), take_rows(Nc, 3 * f0 + ib0)
    else:
        na, nb = take_rows(N, et.vertices[man, 0]), take_rows(N, et.vertices[man, 1])
    roots0 = _island_roots_where_possible(na, nb, direction, value)
    roots1 = roots0
    if split:  # the second face's corners differ only across sharp edges
        differ = np.flatnonzero(np.any(take_rows(Nc, 3 * f1 + ia1) != na, axis=1) |
                                np.any(take_rows(Nc, 3 * f1 + ib1) != nb, axis=1))
        if len(differ):
            roots1 = tuple(x.copy() for x in roots0)
            sub = _island_roots(N[f1[differ], ia1[differ]], N[f1[differ], ib1[differ]],
                                direction, value)
            for whole, part in zip(roots1, sub):
                whole[differ] = part
    parts = []
    for (own_all, ia_all, ib_all), other_all, (ok, lo, hi) in (
            (sides[0], f1, roots0), (sides[1], f0, roots1)):
        if not ok.any():
            continue
        e, lo, hi = man[ok], lo[ok], hi[ok]
        own, other, ia, ib = own_all[ok], other_all[ok], ia_all[ok], ib_all[ok]
        corners = F[own]
        ic = 3 - ia - ib
        rows = np.arange(len(e))
        ts = np.concatenate([lo[:, None], lo[:, None] + (hi - lo)[:, None] *
                             (np.arange(1, inner + 1) / (inner + 1))[None, :], hi[:, None]],
                            axis=1)  # (E, inner + 2) along the edge
        B0 = np.zeros(ts.shape + (3,))
        B0[rows[:, None], np.arange(ts.shape[1])[None, :], ia[:, None]] = 1 - ts
        B0[rows[:, None], np.arange(ts.shape[1])[None, :], ib[:, None]] = ts
        apex = np.zeros((len(e), 3))
        apex[rows, ic] = 1.0
        fn = N[own] if split else N[corners]
        A = fn @ direction
        G = np.einsum("cik,cjk->cij", fn, fn)

        def g(B, A=A, G=G):
            return np.einsum("cj,ckj->ck", A, B) - value * np.sqrt(np.maximum(
                np.einsum("ckj,cij,cki->ck", B, G, B), 0.0))
        # bisection on u in [0, 1] along B0 -> apex for the inner points (g > 0 at u = 0)
        u0, u1 = np.zeros(B0.shape[:2]), np.ones(B0.shape[:2])
        for _ in range(40):
            um = (u0 + u1) / 2
            pos = g(B0 + um[..., None] * (apex[:, None] - B0)) > 0
            u0, u1 = np.where(pos, um, u0), np.where(pos, u1, um)
        u = (u0 + u1) / 2
        u[:, 0] = u[:, -1] = 0.0  # the ends stay on the edge
        B = B0 + u[..., None] * (apex[:, None] - B0)
        P = np.einsum("ckj,cjd->ckd", B, V[corners])
        n = ts.shape[1]
        on_edge = np.zeros(B.shape[:2], bool)
        on_edge[:, [0, -1]] = True
        at = {"face": np.repeat(own, n), "face2": np.where(on_edge, other[:, None], -1).ravel(),
              "edge": np.where(on_edge, e[:, None], -1).ravel(),
              "t": np.where(on_edge, ts, 0.0).ravel(), "vertex": np.full(len(e) * n, -1),
              "bary": B.reshape(-1, 3)}
        parts.append(Curves(P.reshape(-1, 3), np.arange(len(e) + 1, dtype=np.int64) * n, at,
                            kind_curve_attrs(kind, scene.face_mesh[own])))
    return Curves.concat(parts) if parts else Curves.empty()


#: a level-set segment gets inner points where they leave its chord by more than this, px
BEND_PX = 0.02


def _inner_points(curves: Curves, N, direction, value, inner: int, scene) -> Curves:
    """Two-point level-set curves with ``inner`` points between their ends, each moved
    onto the normalised-shading conic of its face (Newton steps in barycentric space)."""
    V, F = scene.vertices, scene.faces
    s0, s1 = curves.offsets[:-1], curves.offsets[:-1] + 1
    face = curves.attrs["face"][s0]
    b0, b1 = curves.attrs["bary"][s0], curves.attrs["bary"][s1]
    fn = N[face] if N.ndim == 3 else N[F[face]]  # (C, 3 corners, 3)
    C = len(face)
    k = np.arange(1, inner + 1) / (inner + 1)
    B = b0[:, None, :] * (1 - k)[None, :, None] + b1[:, None, :] * k[None, :, None]
    A = fn @ direction  # (C, 3): corner n.l
    G = np.einsum("cik,cjk->cij", fn, fn)  # Gram matrix of the corner normals
    # move across the chord, within the face's plane (barycentric sum stays 1)
    chord = b1 - b0
    perp = np.cross(chord, np.ones(3))
    perp /= np.maximum(np.linalg.norm(perp, axis=1, keepdims=True), 1e-300)
    for _ in range(6):
        a_ = np.einsum("cj,ckj->ck", A, B)
        q = np.einsum("ckj,cij,cki->ck", B, G, B)
        g = a_ ** 2 - value ** 2 * q
        grad = 2 * a_[..., None] * A[:, None, :] - 2 * value ** 2 * np.einsum("cij,ckj->cki", G, B)
        slope = np.einsum("cki,ci->ck", grad, perp)
        with np.errstate(divide="ignore", invalid="ignore"):
            step = np.where(np.abs(slope) > 1e-300, g / slope, 0.0)
        B = B - step[..., None] * perp[:, None, :]
    B = np.clip(B, 0.0, 1.0)
    B /= B.sum(axis=2, keepdims=True)
    bad = ~np.all(np.isfinite(B), axis=2)
    lin = b0[:, None, :] * (1 - k)[None, :, None] + b1[:, None, :] * k[None, :, None]
    B[bad] = lin[bad]
    tri = V[F[face]]
    inner_p = np.einsum("ckj,cjd->ckd", B, tri)
    # inner points only where the conic leaves the chord by more than BEND_PX on screen
    # (most faces: a straight segment is within a hundredth of a pixel)
    s0p, _ = scene.camera.project(curves.points[s0])
    s1p, _ = scene.camera.project(curves.points[s1])
    sip, _ = scene.camera.project(inner_p.reshape(-1, 3))
    chord2 = s1p - s0p
    rel = sip.reshape(C, inner, 2) - s0p[:, None]
    cross = np.abs(chord2[:, None, 0] * rel[..., 1] - chord2[:, None, 1] * rel[..., 0])
    dev = cross / np.maximum(np.linalg.norm(chord2, axis=1), 1e-300)[:, None]
    bent = np.nan_to_num(dev, nan=0.0).max(axis=1) > BEND_PX
    straight = curves.select_curves(~bent)
    face, B, inner_p, s0, s1 = face[bent], B[bent], inner_p[bent], s0[bent], s1[bent]
    C = len(face)
    n = inner + 2
    P = np.concatenate([curves.points[s0][:, None], inner_p, curves.points[s1][:, None]],
                       axis=1).reshape(-1, 3)
    at = {}
    for key, v in curves.attrs.items():
        mid_shape = (C, inner) + v.shape[1:]
        if key == "bary":
            mid = B
        elif key == "face":
            mid = np.broadcast_to(face[:, None], mid_shape)
        elif key in ("face2", "edge", "vertex"):
            mid = np.full(mid_shape, -1, v.dtype)
        elif key == "t":
            mid = np.zeros(mid_shape)
        else:
            continue
        at[key] = np.concatenate([v[s0][:, None], mid, v[s1][:, None]], axis=1) \
            .reshape((C * n,) + v.shape[1:])
    cattrs = {k: v[bent] for k, v in curves.curve_attrs.items()}
    return Curves.concat([straight, Curves(P, np.arange(C + 1, dtype=np.int64) * n, at,
                                           cattrs)])
