"""Surface-intersection contours (stage 1): curves where surfaces cross.

Covers crossings between objects and self-intersections within one mesh.  Candidate
pairs come from casting every edge of the combined mesh as an Embree ray: a face pairs
with every face its edges pass through (and that face's edge neighbours, for crossings
at a border), when the two share no vertex.  Each pair's exact segment is the overlap of
the two triangles' cuts by each other's plane (coplanar pairs are skipped).
Every point knows both faces (``face``, ``face2``).  Where a triangle edge crosses the
other triangle's plane the crossing is computed from the edge's vertices in a fixed
order, so neighbouring pairs produce bit-identical end points and chaining joins them.
"""
from __future__ import annotations

import numpy as np

from stylekit import hookimpl
from stylekit.model.curves import Curves, kind_curve_attrs
from stylekit.geometry.edgecurves import EDGE_ATTRS
from stylekit.registry import Algorithm
from stylekit.geometry.raycast import caster
from stylekit.geometry.topology import (edges, face_edges, face_normals, face_normals_raw,
                                        point_barycentric, ranges)

#: Pairs are tested in chunks of this many, to bound memory on large candidate sets.
CHUNK = 200_000
#: Edge rays are lifted off their own faces by this fraction of the scene radius.
LIFT = 1e-5
#: An edge that pierces more triangles than this is followed no further.
MAX_PIERCED = 16
#: Edges are cast in chunks of this many (bounds the rays' temporaries on big meshes).
RAY_CHUNK = 262_144


def _pierced_pairs(scene) -> tuple[np.ndarray, np.ndarray]:
    """Face pairs (i < j, sharing no vertex) where an edge of one passes through the
    other, found by casting every mesh edge as a ray with Embree.

    Where two triangles cross properly, each end of their common segment is where an
    edge of one meets the other, so every crossing pair is found.  The ray runs along the
    edge, lifted by LIFT x the scene radius along its faces' mean normal, so it does not
    graze the faces it bounds; hits are followed past each other until none is left."""
    et = edges(scene)
    V = scene.vertices
    fn = face_normals(scene)
    radius = scene.bounding_sphere()[1]
    scale = LIFT * (radius if radius > 0 else 1.0)
    rc = caster(scene)
    cols = [np.ascontiguousarray(fn[:, k]) for k in range(3)]
    vcols = [V[:, k] - rc.origin[k] for k in range(3)]
    hit_edge, hit_face = [], []
    # in chunks of edges: each ray's hits are its own, and the temporaries stay small
    for start in range(0, len(et.face0), RAY_CHUNK):
        orig, goal = _edge_rays(et, cols, vcols, scale, start, start + RAY_CHUNK)
        active = np.arange(len(orig))
        for _ in range(MAX_PIERCED):
            if len(active) == 0:
                break
            face, t = rc.first_hit_local(orig[active], goal[active], tmax=1.0)
            hit = face >= 0
            active, face, t = active[hit], face[hit], t[hit]
            hit_edge.append(active + start)
            hit_face.append(face)
            # go on from just past this hit (1e-4 of the rest of the edge: a ray grazing
            # a neighbour would otherwise creep along it), towards the same end
            orig[active] += np.minimum(t + 1e-4, 1.0)[:, None] * (goal[active] - orig[active])
    e = np.concatenate(hit_edge) if hit_edge else np.zeros(0, np.int64)
    h = np.concatenate(hit_face) if hit_face else np.zeros(0, np.int64)
    if len(e) == 0:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    # a pierce close to the hit face's border may belong to the face across it (two
    # edges passing near each other): the hit face's edge neighbours are candidates too
    fe = face_edges(scene)[h]  # (k, 3) edges of each hit face
    across = np.where(et.face0[fe] == h[:, None], et.face1[fe], et.face0[fe])
    e = np.repeat(e, 4)
    h = np.concatenate([h[:, None], across], axis=1).ravel()
    e, h = e[h >= 0], h[h >= 0]
    # every face that owns the edge pairs with the face it pierces
    cnt = np.diff(et.incidence_offsets)[e]
    own = et.incidence_faces[ranges(et.incidence_offsets[e], cnt)]
    other = np.repeat(h, cnt)
    a, b = np.minimum(own, other), np.maximum(own, other)
    F = scene.faces
    share = (F[a][:, :, None] == F[b][:, None, :]).any(axis=(1, 2))
    pairs = np.unique(np.stack([a[~share], b[~share]], axis=1), axis=0)
    return pairs[:, 0], pairs[:, 1]


def _edge_rays(et, cols, vcols, scale, lo, hi):
    """Origins and targets (N, 3) of the rays of edges ``lo:hi``: each edge lifted by
    ``scale`` along its faces' mean unit normal (``cols``: the face normals' columns),
    relative to the ray caster's origin (``vcols``: the vertices' columns there).

    Coordinate by coordinate (1-D gathers: several times faster than (N, 3) rows; the
    same operations, so the same bits).  Relative to the scene's centre: far from the
    world origin, a world coordinate has no digits left for a lift of 1e-5 of the scene."""
    f0, f1 = et.face0[lo:hi], et.face1[lo:hi]
    has1, f1 = f1 >= 0, np.maximum(f1, 0)
    ev0, ev1 = et.vertices[lo:hi, 0], et.vertices[lo:hi, 1]
    lift = [c[f0] + np.where(has1, c[f1], 0.0) for c in cols]
    ln = np.sqrt(lift[0] * lift[0] + lift[1] * lift[1] + lift[2] * lift[2])
    ok, den = ln > 1e-12, np.maximum(ln, 1e-300)
    orig, goal = np.empty((len(f0), 3)), np.empty((len(f0), 3))
    for k in range(3):
        lk = scale * np.where(ok, lift[k] / den, cols[k][f0])
        np.add(vcols[k][ev0], lk, out=orig[:, k])
        np.add(vcols[k][ev1], lk, out=goal[:, k])
    return orig, goal


def _cut(V, F, face, other_n, other_p):
    """Where triangle ``face`` crosses the plane (other_n, other_p): two points per pair.

    :returns: (P, 2, 3) points, (P,) bool valid (the triangle straddles the plane).
    """
    tri_idx = F[face]  # (P, 3)
    d = np.einsum("pkj,pj->pk", V[tri_idx] - other_p[:, None, :], other_n)
    s = np.sign(d)
    valid = ~((s >= 0).all(axis=1) | (s <= 0).all(axis=1)) | \
        ((s == 0).sum(axis=1) == 2)
    pts = np.zeros((len(face), 2, 3))
    filled = np.zeros(len(face), np.int64)
    for e0, e1 in ((0, 1), (1, 2), (2, 0)):
        va, vb = tri_idx[:, e0], tri_idx[:, e1]
        da, db = d[:, e0], d[:, e1]
        # canonical order: from the lower vertex id, so shared edges give identical points
        swap = va > vb
        va, vb = np.where(swap, vb, va), np.where(swap, va, vb)
        da, db = np.where(swap, db, da), np.where(swap, da, db)
        cross = (da * db < 0) | ((da == 0) & (db != 0))
        with np.errstate(divide="ignore", invalid="ignore"):
            t = np.where(cross, da / (da - db), 0.0)
        p = V[va] + t[:, None] * (V[vb] - V[va])
        slot = np.minimum(filled, 1)
        take = cross & (filled < 2)
        pts[take, slot[take]] = p[take]
        filled += take
    valid &= filled == 2
    return pts, valid


def _exact_end(cands, tv, bound):
    """The cut point whose line parameter is the overlap ``bound``: an exact edge crossing,
    so the neighbouring pair that shares it produces the same bits."""
    k = np.argmin(np.abs(tv - bound[:, None]), axis=1)
    return cands[np.arange(len(k)), k]


def intersection(ctx, _data):
    """Curves where surfaces cross (see the module docstring)."""
    scene = ctx.scene
    if len(scene.faces) == 0:
        return Curves.empty()
    fi, fj = _pierced_pairs(scene)
    if len(fi) == 0:
        return Curves.empty()
    V, F = scene.vertices, scene.faces
    # Unnormalised normals are world^2 and their cross products world^4, whose squared
    # length overflows float64 for a scene 1e40 wide: divide by a power of two (exact,
    # so the cuts below keep every bit) that brings the largest normal near 1.
    n = face_normals_raw(V, F)
    n = np.ldexp(n, -int(np.frexp(np.max(np.abs(n), initial=0.0))[1]))
    parts_a, parts_b, faces_a, faces_b = [], [], [], []
    for s in range(0, len(fi), CHUNK):
        a, b = fi[s:s + CHUNK], fj[s:s + CHUNK]
        na, nb = n[a], n[b]
        direction = np.cross(na, nb)
        ok = np.linalg.norm(direction, axis=1) > 1e-12 * (np.linalg.norm(na, axis=1) *
                                                          np.linalg.norm(nb, axis=1))
        pa, va = _cut(V, F, a, nb, V[F[b, 0]])
        pb, vb = _cut(V, F, b, na, V[F[a, 0]])
        ok &= va & vb
        # overlap of the two cuts along the intersection line
        ta, tb = pa @ direction[:, :, None], pb @ direction[:, :, None]
        ta, tb = ta[..., 0], tb[..., 0]
        lo = np.maximum(ta.min(axis=1), tb.min(axis=1))
        hi = np.minimum(ta.max(axis=1), tb.max(axis=1))
        ok &= hi > lo
        idx = np.flatnonzero(ok)
        cands = np.concatenate([pa[idx], pb[idx]], axis=1)  # (k, 4, 3) cut points
        tv = np.concatenate([ta[idx], tb[idx]], axis=1)
        parts_a.append(_exact_end(cands, tv, lo[idx]))
        parts_b.append(_exact_end(cands, tv, hi[idx]))
        faces_a.append(a[idx])
        faces_b.append(b[idx])
    pa, pb = np.concatenate(parts_a), np.concatenate(parts_b)
    fa, fb = np.concatenate(faces_a), np.concatenate(faces_b)
    keep = np.any(pa != pb, axis=1)
    pa, pb, fa, fb = pa[keep], pb[keep], fa[keep], fb[keep]
    m = len(fa)

    ends = [{"face": fa, "face2": fb, "edge": np.full(m, -1), "t": np.full(m, np.nan),
             "vertex": np.full(m, -1), "bary": point_barycentric(V, F, fa, p)}
            for p in (pa, pb)]
    curve_attrs = kind_curve_attrs("intersection", scene.face_mesh[fa])
    return Curves.from_segments(pa, pb, ends[0], ends[1], curve_attrs)


@hookimpl
def stylekit_register_algorithms():
    return [Algorithm("contours", "intersection", intersection, (),
                      "Curves where surfaces cross, between objects and within one mesh "
                      "(self-intersections); each point knows both faces. Candidate pairs "
                      "from Embree rays along every mesh edge.",
                      EDGE_ATTRS, concurrent=True,
                      emits=("intersection",))]
