"""Contours that are level sets of a per-vertex field (stage 1).

A field f is given at every vertex; on each face whose corners do not all have the same
sign, the zero set is the segment between the points where f crosses zero on two of its
edges (linear interpolation).  Crossings are computed from each edge's vertices in a fixed
order, so the faces on both sides of an edge produce the same point and chaining joins
them.  The generators here differ only in the field:

* ``smooth_silhouette`` — f = n·(eye − p) with interpolated vertex normals (Hertzmann and
  Zorin): smooth curves that cross faces; use it for looks, not for closed regions (it
  does not bound the projected mesh, Eisemann et al. 3.1).
* ``isophote`` — f = n·l − value: the curve where Lambertian shading equals ``value``.
* ``shadow_boundary`` — f = n'·l with the adjusted vertex normals of Eisemann et al. 3.2:
  each vertex takes the adjacent face normal that faces the light least, so the boundary
  runs through bright-side faces and encloses the mesh's real, jagged self-shadow.
"""
from __future__ import annotations

import numpy as np

from stylekit import hookimpl
from stylekit.curves import Curves, kind_curve_attrs
from stylekit.errors import StyleError
from stylekit.plugins.contours.edges import EDGE_ATTRS
from stylekit.registry import Algorithm, Param
from stylekit.geometry.topology import edges, face_edges, face_normals, vertex_normals


def level_set(scene, f: np.ndarray, kind: str) -> Curves:
    """Two-point curves along the zero set of the vertex field ``f`` (V,)."""
    F, V = scene.faces, scene.vertices
    if len(F) == 0:
        return Curves.empty()
    pos = f[F] > 0  # a zero counts as positive, so a crossing is never degenerate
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
    for local in (first, second):
        e = fe[faces, local]
        a, b = et.vertices[e, 0], et.vertices[e, 1]  # a < b: canonical
        fa, fb = f[a], f[b]
        t = fa / (fa - fb)
        p = V[a] + t[:, None] * (V[b] - V[a])
        other = np.where(et.face0[e] == faces, et.face1[e], et.face0[e])
        corners = F[faces]
        bary = (corners == a[:, None]) * (1 - t)[:, None] + (corners == b[:, None]) * t[:, None]
        ends.append((p, {"face": faces, "face2": other, "edge": e, "t": t,
                         "vertex": np.full(len(faces), -1), "bary": bary}))
    curve_attrs = kind_curve_attrs(kind, scene.face_mesh[faces])
    keep = np.any(ends[0][0] != ends[1][0], axis=1)
    out = Curves.from_segments(ends[0][0], ends[1][0], ends[0][1], ends[1][1], curve_attrs)
    return out.select_curves(keep)


def light_direction(ctx, name) -> np.ndarray:
    if not ctx.scene.lights:
        raise StyleError(f"contours '{name}' needs a light: give --light X,Y,Z")
    d = np.asarray(ctx.scene.lights[0].direction, float)
    return d / np.linalg.norm(d)


def smooth_silhouette(ctx, _data):
    """Zero set of interpolated n . (eye - p)."""
    scene = ctx.scene
    f = np.einsum("ij,ij->i", vertex_normals(scene), scene.camera.eye_array - scene.vertices)
    out = level_set(scene, f, "silhouette")
    out.curve_attrs["smooth"] = np.ones(out.n_curves, bool)  # no depth-step test for it
    return out


def isophote(ctx, _data, value: float):
    """Zero set of interpolated n . l - value (Lambertian isophote)."""
    scene = ctx.scene
    return level_set(scene, vertex_normals(scene) @ light_direction(ctx, "isophote") - value,
                     "isophote")


def adjusted_normal_dot(scene, light: np.ndarray) -> np.ndarray:
    """(V,) min over each vertex's faces of n_face . l (Eisemann et al. 3.2)."""
    nl = face_normals(scene) @ light
    out = np.full(len(scene.vertices), np.inf)
    for k in range(3):
        np.minimum.at(out, scene.faces[:, k], nl)
    return np.where(np.isfinite(out), out, 0.0)


def shadow_boundary(ctx, _data):
    """Zero set of n'.l with the adjusted vertex normals: encloses the real self-shadow."""
    scene = ctx.scene
    return level_set(scene, adjusted_normal_dot(scene, light_direction(ctx, "shadow_boundary")),
                     "shadow-boundary")


_ATTRS = EDGE_ATTRS  # level-set points lie on mesh edges, like edge curves' points


@hookimpl
def stylekit_register_algorithms():
    return [
        Algorithm("contours", "smooth_silhouette", smooth_silhouette, (),
                  "Zero set of interpolated n.v (Hertzmann-Zorin): smooth contours that cross "
                  "faces; for looks, since it does not bound the projected mesh.",
                  _ATTRS + ("smooth",),
                  concurrent=True),
        Algorithm("contours", "isophote", isophote, (
            Param("value", "float", 0.5, "", -1.0, 1.0, "the N.L value the curve follows"),
        ), "Lambertian isophote N.L = value with interpolated normals (needs --light).",
            _ATTRS, concurrent=True),
        Algorithm("contours", "shadow_boundary", shadow_boundary, (),
                  "N.L = 0 with Eisemann's adjusted vertex normals, so the curve encloses the "
                  "mesh's real jagged self-shadow (needs --light).", _ATTRS, concurrent=True),
    ]


