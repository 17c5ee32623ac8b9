"""Surface-intersection contours (stage 1): curves where surfaces cross.

Covers crossings between objects and self-intersections within one mesh.  Candidate
faces come from pymeshlab's ``compute_selection_by_self_intersections_per_face`` (a
spatial grid, run on the combined mesh so objects see each other); candidate pairs are
AABB-overlapping faces among them that share no vertex; each pair's exact segment is the
overlap of the two triangles' cuts by each other's plane (coplanar pairs are skipped).
Every point knows both faces (``face``, ``face2``).  Where a triangle edge crosses the
other triangle's plane the crossing is computed from the edge's vertices in a fixed
order, so neighbouring pairs produce bit-identical end points and chaining joins them.
"""
from __future__ import annotations

import numpy as np

from stylekit import hookimpl
from stylekit.curves import Curves, kind_curve_attrs
from stylekit.registry import Algorithm
from stylekit.topology import face_normals_raw, point_barycentric

#: Pairs are tested in chunks of this many, to bound memory on large candidate sets.
CHUNK = 200_000


def _candidate_faces(scene) -> np.ndarray:
    import pymeshlab  # imported only when intersections are asked for (~0.2 s)

    ms = pymeshlab.MeshSet()
    ms.add_mesh(pymeshlab.Mesh(vertex_matrix=scene.vertices,
                               face_matrix=scene.faces.astype(np.int32)))
    ms.compute_selection_by_self_intersections_per_face()
    return np.flatnonzero(ms.current_mesh().face_selection_array())


def _pairs(scene, cand: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """AABB-overlapping candidate pairs (i < j) that share no vertex."""
    tri = scene.vertices[scene.faces[cand]]
    lo, hi = tri.min(axis=1), tri.max(axis=1)
    order = np.argsort(lo[:, 0], kind="stable")  # sweep and prune along x
    lo, hi, cand = lo[order], hi[order], cand[order]
    n = len(cand)
    ii, jj = [], []
    # for each box, the later boxes whose x-start is before its x-end
    ends = np.searchsorted(lo[:, 0], hi[:, 0], side="right")
    counts = ends - np.arange(n) - 1
    a = np.repeat(np.arange(n), np.maximum(counts, 0))
    b = np.arange(len(a)) - np.repeat(np.cumsum(np.r_[0, counts[:-1]]), np.maximum(counts, 0))
    b = b + a + 1
    ok = np.all((lo[a] <= hi[b]) & (lo[b] <= hi[a]), axis=1)
    a, b = a[ok], b[ok]
    fa, fb = scene.faces[cand[a]], scene.faces[cand[b]]
    share = (fa[:, :, None] == fb[:, None, :]).any(axis=(1, 2))
    ii.append(cand[a][~share])
    jj.append(cand[b][~share])
    return np.concatenate(ii), np.concatenate(jj)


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
    cand = _candidate_faces(scene)
    if len(cand) < 2:
        return Curves.empty()
    fi, fj = _pairs(scene, cand)
    V, F = scene.vertices, scene.faces
    n = face_normals_raw(V, F)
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
                      "(self-intersections); each point knows both faces. Uses pymeshlab's "
                      "self-intersection test to find candidate faces.",
                      ("face", "face2", "bary", "kind", "nature", "mesh"))]  # pymeshlab: serial
