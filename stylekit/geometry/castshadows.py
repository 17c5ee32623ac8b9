"""Cast shadows of a directional light: where the light's silhouette edges of a mesh,
projected along the light, land on other surfaces.

The shadow boundary as seen from a directional light is the set of mesh edges between a
face turned towards the light and one turned away (face normals), and on an open mesh its
border edges.  Each such edge is sampled about every ``spacing`` px on screen and every
sample casts a ray away from the light; where it lands on another surface is a point of
the cast-shadow contour.  Where a grazing light stretches the shadow, the samples are
refined until consecutive landings are at most ``spacing`` px apart (or
:data:`REFINE_LEVELS` halvings).  Consecutive samples of one edge that land close together
(within ``join`` px on screen) are joined; a landing point knows the face it lies on.
Samples whose ray stays on the edge's own faces, or escapes, cast nothing; nor do
landings on the side of a face the eye does not see (the inside of an open tube seen
from outside).  Shared by the ``cast_shadow`` contour generator and the filled regions'
boundaries (which cast with their own light, the runs joined).
"""
from __future__ import annotations

import numpy as np

from stylekit.geometry.raycast import caster
from stylekit.geometry.topology import edges, face_normals, point_barycentric
from stylekit.model.curves import Curves, kind_curve_attrs

#: how many times a stretched landing step may be halved (2**6: 64 times denser)
REFINE_LEVELS = 6
#: default screen spacing of the samples along the casting edges, px
SPACING_PX = 1.0
#: default: consecutive landing points further apart than this on screen are not joined, px
JOIN_PX = 4.0


def cast_shadow_segments(scene, light: np.ndarray, spacing: float = SPACING_PX,
                         join: float = JOIN_PX, runs: bool = False) -> Curves:
    """The cast-shadow contours of ``scene`` lit from ``light`` ((3,) unit, towards the
    light): two-point ``cast-shadow`` curves with every back-reference (see the module
    docstring; ``spacing`` and ``join`` px).

    :param runs: join every run of consecutive segments of one caster edge that land on
        one face into one segment: on a face the shadow of a straight edge is straight
        (the face's plane meets the plane through the edge along the light), so the inner
        landings add no shape.  Only the run ends are then put exactly on their faces
        (the filled regions' boundaries: knot2's 27K segments become 5K).
    """
    sel, nl = _casting_edges(scene, light)
    if len(sel) == 0:
        return Curves.empty()
    rays = _Rays(scene, light, sel, nl)
    seg, t = _samples(scene.camera, rays.a, rays.b, spacing)
    hit, ok, ql, sq = rays.land(seg, t)
    seg, t, hit, ok, ql, sq = _refined(rays, spacing, seg, t, hit, ok, ql, sq)
    i, j = _joined(seg, ok, sq, hit, join, runs)
    if len(i) == 0:
        return Curves.empty()
    return _landing_curves(scene, rays, seg, t, hit, ql, i, j)


def _casting_edges(scene, light):
    """(edge ids, (F,) n . l of the face normals): the mesh edges between a face turned
    towards the light and one turned away, and the open borders."""
    et = edges(scene)
    man = np.flatnonzero(et.face_count == 2)
    nl = face_normals(scene) @ light
    f0, f1 = et.face0[man], et.face1[man]
    # an open border always bounds the shadow its surface throws (lit two-sided, one
    # side of the surface faces the light), so it casts like a terminator edge
    sel = np.sort(np.r_[man[(nl[f0] > 0) != (nl[f1] > 0)],
                        np.flatnonzero(et.face_count == 1)])
    return sel, nl


def _samples(cam, a, b, spacing: float):
    """(edge index, parameter) of the samples along the caster edges ``a`` -> ``b``
    ((E, 3) world): about one every ``spacing`` px on screen, both ends included."""
    sa, _ = cam.project(a)
    sb, _ = cam.project(b)
    length = np.nan_to_num(np.linalg.norm(sb - sa, axis=1), nan=0.0, posinf=0.0)
    n = np.clip(np.ceil(length / spacing), 1, 4096).astype(np.int64) + 1
    seg = np.repeat(np.arange(len(a)), n)
    start = np.r_[0, np.cumsum(n)[:-1]]
    k = np.arange(len(seg)) - np.repeat(start, n)
    return seg, k / (n[seg] - 1)


class _Rays:
    """The shadow rays of the caster edges ``sel`` and where they land.

    Points are relative to the caster's origin (``rc.local``): far from the world origin
    a world coordinate has no digits left for the 1e-6 step off the surface."""

    def __init__(self, scene, light, sel, nl):
        self.scene, self.light, self.nl = scene, light, nl
        et = edges(scene)
        V = scene.vertices
        self.a, self.b = V[et.vertices[sel, 0]], V[et.vertices[sel, 1]]
        radius = scene.bounding_sphere()[1]
        self.radius = radius if radius > 0 else 1.0
        self.rc = caster(scene)
        self.al, self.bl = self.rc.local(self.a), self.rc.local(self.b)
        self.own_faces = (et.face0[sel], et.face1[sel])
        self.fn = face_normals(scene)

    def rays(self, seg, t):
        """(origin, target) of the rays of samples (edge index, parameter), local."""
        pts = self.al[seg] + t[:, None] * (self.bl[seg] - self.al[seg])
        # just off the surface, on the shadow side
        origin = pts - 1e-6 * self.radius * self.light
        return origin, origin - 4.0 * self.radius * self.light

    def land(self, seg, t):
        """``(hit face, lands, local landing point, screen px)`` of the samples."""
        # the landing point from Embree's float32 hit distance decides the refinement
        # and the joins (it is ~1e-7 of the scene off); only the points kept are put
        # exactly on their faces, at the end
        rc, cam, nl = self.rc, self.scene.camera, self.nl
        origin, target = self.rays(seg, t)
        hit, tt = rc.first_hit_local(origin, target, tmax=1.0)
        own = (hit == self.own_faces[0][seg]) | (hit == self.own_faces[1][seg])
        ql = origin + tt[:, None] * (target - origin)
        q = ql + rc.origin
        # the shadow darkens the side of the face the light reaches; on an open surface
        # (a tube's wall) the eye may see the other side, which is in shade anyway, so
        # the contour is not drawn there (on a closed mesh both sides agree where seen)
        h = np.maximum(hit, 0)
        seen = (nl[h] > 0) == (cam.facing(q, self.fn[h]) > 0)
        return hit, (hit >= 0) & ~own & seen, ql, cam.project(q)[0]


def _gaps(spacing, ok0, sq0, ok1, sq1):
    """Where a step between two samples needs a split: both land more than ``spacing``
    px apart, or only one lands."""
    return (ok0 & ok1 & (np.linalg.norm(sq1 - sq0, axis=1) > spacing)) | (ok0 != ok1)


def _refined(rays, spacing, seg, t, hit, ok, ql, sq):
    """The samples with stretched steps halved, sorted by edge and parameter.

    A grazing light stretches the shadow far beyond the caster's screen length: halve the
    parameter step where consecutive landings on one edge are more than ``spacing`` apart,
    so a stretched contour is not cut into pieces by ``join``; also where a ray stops
    landing (it escapes past the receiver's light silhouette): the contour then ends
    close to that silhouette, where the regions' map joins it.  Only the two halves of a
    split step can need a split at the next level, so each level tests those alone, and
    the samples are sorted once at the end."""
    i = np.flatnonzero((seg[1:] == seg[:-1]) &
                       _gaps(spacing, ok[:-1], sq[:-1], ok[1:], sq[1:]))
    left = (seg[i], t[i], ok[i], sq[i])
    right = (t[i + 1], ok[i + 1], sq[i + 1])
    new = []
    for _ in range(REFINE_LEVELS):
        s_new = left[0]
        if len(s_new) == 0:
            break
        t_new = (left[1] + right[0]) / 2.0
        h2, ok2, ql2, sq2 = rays.land(s_new, t_new)
        new.append((s_new, t_new, h2, ok2, ql2, sq2))
        a = _gaps(spacing, left[2], left[3], ok2, sq2)  # the left half still stretched
        b = _gaps(spacing, ok2, sq2, right[1], right[2])  # the right half
        left = (np.r_[s_new[a], s_new[b]], np.r_[left[1][a], t_new[b]],
                np.r_[left[2][a], ok2[b]], np.concatenate([left[3][a], sq2[b]]))
        right = (np.r_[t_new[a], right[0][b]], np.r_[ok2[a], right[1][b]],
                 np.concatenate([sq2[a], right[2][b]]))
    if new:
        seg, t, hit, ok, ql, sq = (np.concatenate([x, *(n[k] for n in new)])
                                   for k, x in enumerate((seg, t, hit, ok, ql, sq)))
        order = np.lexsort((t, seg))
        seg, t, hit, ok, ql, sq = (x[order] for x in (seg, t, hit, ok, ql, sq))
    return seg, t, hit, ok, ql, sq


def _joined(seg, ok, sq, hit, join: float, runs: bool):
    """(i, j): each segment runs from landing i to landing j (consecutive landings of one
    edge within ``join`` px on screen; with ``runs``, each run on one face as one)."""
    same = (seg[1:] == seg[:-1]) & ok[1:] & ok[:-1]
    same &= np.linalg.norm(sq[1:] - sq[:-1], axis=1) <= join
    i = np.flatnonzero(same)
    j = i + 1
    if runs and len(i):  # segment k + 1 continues segment k on the same face and edge
        cont = (i[1:] == j[:-1]) & (hit[i[1:]] == hit[i[:-1]]) & (hit[j[1:]] == hit[i[:-1]])
        first = np.flatnonzero(np.r_[True, ~cont])
        last = np.r_[first[1:] - 1, len(i) - 1]
        i, j = i[first], j[last]
    return i, j


def _landing_curves(scene, rays, seg, t, hit, ql, i, j) -> Curves:
    """The segments from landing ``i`` to landing ``j``, their ends put exactly on their
    hit faces, with every back-reference."""
    rc = rays.rc
    m = len(i)
    bary = np.zeros((len(ql), 3))
    used = np.zeros(len(ql), bool)
    used[i] = used[j] = True
    used = np.flatnonzero(used)
    origin, target = rays.rays(seg[used], t[used])
    ql[used] = _on_hit_face(scene, rc, hit[used], origin, target, ql[used])
    q = ql + rc.origin
    bary[used] = point_barycentric(rc.local(scene.vertices), scene.faces, hit[used],
                                   ql[used])
    ends = []
    for x in (i, j):
        ends.append({"face": hit[x], "face2": np.full(m, -1), "edge": np.full(m, -1),
                     "t": np.full(m, np.nan), "vertex": np.full(m, -1), "bary": bary[x]})
    curve_attrs = kind_curve_attrs("cast-shadow", scene.face_mesh[hit[i]])
    return Curves.from_segments(q[i], q[j], ends[0], ends[1], curve_attrs)


def _on_hit_face(scene, rc, hit, origin, target, q):
    """The landing points exactly on their hit faces: Embree's hit distance is float32,
    so the ray is met with the face's plane again in float64, and a point that falls a
    float32 rounding outside the triangle is pulled onto its nearest side (back-references
    must hold to 1e-9 of the scene size; the shift is ~1e-7 of it, far below a pixel).
    Points, rays and the result are relative to the caster's origin (``rc.local``)."""
    idx = np.flatnonzero(hit >= 0)
    if len(idx) == 0:
        return q
    V, F = rc.local(scene.vertices), scene.faces
    f = hit[idx]
    n = face_normals(scene)[f]
    d = target[idx] - origin[idx]
    den = np.einsum("ij,ij->i", n, d)
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.einsum("ij,ij->i", n, V[F[f, 0]] - origin[idx]) / den
    p = np.where(np.isfinite(s)[:, None] & (np.abs(den) > 0)[:, None],
                 origin[idx] + s[:, None] * d, q[idx])
    b = point_barycentric(V, F, f, p)
    outside = np.flatnonzero(np.any(b < 0, axis=1))
    if len(outside):
        bo = np.clip(b[outside], 0.0, None)
        bo /= np.maximum(bo.sum(axis=1, keepdims=True), 1e-300)
        p[outside] = np.einsum("mk,mkj->mj", bo, V[F[f[outside]]])
    out = q.copy()
    out[idx] = p
    return out
