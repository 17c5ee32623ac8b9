"""Contours that are level sets of a per-vertex field (stage 1).

A field f is given at every vertex; its zero set is traced face by face
(:mod:`stylekit.geometry.levelsets`).  The generators here differ only in the field:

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
from stylekit.errors import StyleError
from stylekit.geometry.edgecurves import EDGE_ATTRS, edge_curves
from stylekit.geometry.levelsets import corner_level_set, level_set, shading_level_set
from stylekit.geometry.topology import (corner_fans, corner_normals, edges, face_normals,
                                        sharp_edges, vertex_normals)
from stylekit.model.curves import Curves
from stylekit.registry import Algorithm, Param


def light_direction(ctx, name) -> np.ndarray:
    """(3,) unit direction towards the scene's first light; StyleError naming contour
    generator ``name`` when the scene has none."""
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


def isophote(ctx, _data, value: float, normals: str = "creased", crease_angle: float = 134.0):
    """Where Phong shading n . l equals ``value``
    (:func:`~stylekit.geometry.levelsets.shading_level_set`), with the vertex normals
    blended across every edge (``smooth``) or split at edges whose dihedral angle is
    below ``crease_angle`` degrees (``creased``: no curve sweeps across a box's flat
    face)."""
    scene = ctx.scene
    split = normals == "creased" and len(sharp_edges(scene, crease_angle)) > 0
    return shading_level_set(scene, light_direction(ctx, "isophote"), value, "isophote",
                             normals=corner_normals(scene, crease_angle) if split else None)


def adjusted_normal_dot(scene, light: np.ndarray) -> np.ndarray:
    """(V,) min over each vertex's faces of n_face . l (Eisemann et al. 3.2)."""
    nl = face_normals(scene) @ light
    out = np.full(len(scene.vertices), np.inf)
    for k in range(3):
        np.minimum.at(out, scene.faces[:, k], nl)
    return np.where(np.isfinite(out), out, 0.0)


def shadow_boundary(ctx, _data, normals: str = "creased", crease_angle: float = 134.0):
    """Zero set of n'.l with the adjusted vertex normals: encloses the real self-shadow.

    ``creased``: the adjustment takes the least-lit face of the corner's fan only (faces
    round the vertex up to a sharp edge, dihedral below ``crease_angle`` degrees), and
    the sharp edges between a lit and an unlit face are the boundary there: a box's
    self-shadow boundary is its terminator edges, not a loop across its lit top.
    ``smooth``: over all faces round the vertex, as the paper."""
    scene = ctx.scene
    light = light_direction(ctx, "shadow_boundary")
    if normals != "creased" or len(sharp_edges(scene, crease_angle)) == 0:
        return level_set(scene, adjusted_normal_dot(scene, light), "shadow-boundary")
    nl = face_normals(scene) @ light
    fan = corner_fans(scene, crease_angle)
    least = np.full(int(fan.max()) + 1, np.inf)
    np.minimum.at(least, fan.ravel(), np.repeat(nl, 3))
    inside = corner_level_set(scene, least[fan], "shadow-boundary")
    et = edges(scene)
    sharp = sharp_edges(scene, crease_angle)
    sharp = sharp[et.face_count[sharp] == 2]
    turn = sharp[(nl[et.face0[sharp]] > 0) != (nl[et.face1[sharp]] > 0)]
    return Curves.concat([inside, edge_curves(scene, turn, "shadow-boundary")])


_ATTRS = EDGE_ATTRS  # level-set points lie on mesh edges, like edge curves' points


@hookimpl
def stylekit_register_algorithms():
    return [
        Algorithm("contours", "smooth_silhouette", smooth_silhouette, (),
                  "Zero set of interpolated n.v (Hertzmann-Zorin): smooth contours that cross "
                  "faces; for looks, since it does not bound the projected mesh.",
                  _ATTRS + ("smooth",),
                  concurrent=True, emits=("silhouette",)),
        Algorithm("contours", "isophote", isophote, (
            Param("value", "float", 0.5, "", -1.0, 1.0, "the N.L value the curve follows"),
            Param("normals", "choice", "creased", "", doc="smooth (vertex normals blended "
                  "across every edge) or creased (split at sharp edges)",
                  choices=("smooth", "creased")),
            Param("crease_angle", "float", 134.0, "deg", 0.0, 180.0,
                  "with normals = creased, an edge splits the normals when its dihedral "
                  "angle is below this (180 = flat)"),
        ), "Lambertian isophote N.L = value with interpolated normals (needs --light).",
            _ATTRS, concurrent=True, needs_light=True,
            emits=("isophote",)),
        Algorithm("contours", "shadow_boundary", shadow_boundary, (
            Param("normals", "choice", "creased", "", doc="smooth (adjusted over all the "
                  "faces round a vertex, as the paper) or creased (only up to sharp edges, "
                  "and the sharp edges where the light turns)", choices=("smooth", "creased")),
            Param("crease_angle", "float", 134.0, "deg", 0.0, 180.0,
                  "with normals = creased, an edge is sharp when its dihedral angle is below "
                  "this (180 = flat)"),
        ),
                  "N.L = 0 with Eisemann's adjusted vertex normals, so the curve encloses the "
                  "mesh's real jagged self-shadow (needs --light).", _ATTRS, concurrent=True,
                  needs_light=True, emits=("shadow-boundary",)),
    ]


