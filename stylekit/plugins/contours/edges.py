"""Contour generators (stage 1): curves that lie on mesh edges.

A generator is ``fn(ctx, None, **params) -> Curves``.  Each curve here is one mesh edge
(two points, the edge's vertices), tagged with its kind; chaining joins them later.  The
point attributes ``face``/``face2`` (the edge's faces), ``edge``, ``t`` (0 and 1),
``vertex`` and ``bary`` let later stages go back to the mesh.

The curves are made by :func:`stylekit.geometry.edgecurves.edge_curves`.  This module is
also the template for a third-party generator: register an
:class:`~stylekit.registry.Algorithm` with stage "contours" and return Curves.
"""
from __future__ import annotations

import numpy as np

from stylekit import hookimpl
from stylekit.registry import Algorithm, Param
from stylekit.geometry.edgecurves import EDGE_ATTRS, edge_curves
from stylekit.model.curves import Curves
from stylekit.geometry.topology import edge_chains, edges, face_normals, ranges, take_rows


#: ``crease``'s default ``min_length``: fraction of the bounding-box diagonal.
MIN_LENGTH = 0.004
#: ``crease``'s default ``sharp``: degrees of dihedral angle.
SHARP = 100.0


def _facing(scene) -> np.ndarray:
    """(F,) +1 front-facing, -1 back-facing, 0 edge-on, for a perspective camera."""
    n = face_normals(scene)
    p = take_rows(scene.vertices, scene.faces[:, 0])
    return np.sign(scene.camera.facing(p, n))


def silhouette(ctx, _data):
    """Face-normal visual contour: edges between a front- and a back-facing face."""
    scene = ctx.scene
    et = edges(scene)
    if len(et.face_count) == 0:
        return Curves.empty()
    facing = _facing(scene)
    # a manifold edge is a silhouette when its two faces face opposite ways; an edge of
    # more faces when any faces front and any back (the few such edges, through their
    # incidence lists)
    s0, s1 = facing[et.face0], facing[np.maximum(et.face1, 0)]
    two = et.face_count == 2
    hit = two & (np.maximum(s0, s1) > 0) & (np.minimum(s0, s1) < 0)
    many = np.flatnonzero(et.face_count > 2)
    if len(many):
        lo, cnt = et.incidence_offsets[many], np.diff(et.incidence_offsets)[many]
        inc = facing[et.incidence_faces[ranges(lo, cnt)]]
        starts = np.cumsum(cnt) - cnt
        hit[many] = (np.maximum.reduceat(inc, starts) > 0) & \
            (np.minimum.reduceat(inc, starts) < 0)
    sel = np.flatnonzero(hit)
    # Say the curve lies on its front face: that is the face a viewer sees it on.
    f0, f1 = et.face0[sel], et.face1[sel]
    swap = facing[f0] < 0
    face = np.where(swap, f1, f0)
    face2 = np.where(swap, f0, f1)
    return edge_curves(scene, sel, "silhouette", face, face2)


def _normal_cos(scene, man: np.ndarray) -> np.ndarray:
    """(M,) cosine of the angle between the face normals of the manifold edges ``man``
    (the dihedral angle is 180 degrees minus that angle)."""
    et = edges(scene)
    n = face_normals(scene)
    return np.clip(np.einsum("ij,ij->i", take_rows(n, et.face0[man]), take_rows(n, et.face1[man])),
                   -1.0, 1.0)


def _convex(scene, man: np.ndarray) -> np.ndarray:
    """(M,) bool: the manifold edges ``man`` that are convex (face1's far corner lies
    behind or on face0's plane)."""
    et = edges(scene)
    f1 = scene.faces[et.face1[man]]
    ev = et.vertices[man]
    far = np.where((f1 != ev[:, :1]) & (f1 != ev[:, 1:]), f1, -1).max(axis=1)
    n0 = face_normals(scene)[et.face0[man]]
    side = np.einsum("ij,ij->i", scene.vertices[far] - scene.vertices[ev[:, 0]], n0)
    return side <= 0


def significant(scene, sel: np.ndarray, dihedral: np.ndarray, min_length: float,
                sharp: float) -> np.ndarray:
    """(len(sel),) bool: the crease edges ``sel`` (EdgeTable rows, with their dihedral
    angles in degrees) that lie on a significant crease.  The edges are joined into
    chains (connected through shared vertices, junctions included); a chain is kept when
    its size (the diagonal of its bounding box, world units) is at least ``min_length``
    times the scene's bounding-box diagonal (a fraction: the rule depends neither on the
    model's scale nor on the camera), or when its length-weighted mean dihedral angle is
    below ``sharp`` degrees (a short but clearly folded edge).  Scan noise makes short
    chains and small tangles of them, just sharper than the crease angle.
    ``min_length`` 0 keeps every edge."""
    if min_length <= 0 or len(sel) == 0:
        return np.ones(len(sel), bool)
    ev = edges(scene).vertices[sel]
    chain, length, size = edge_chains(scene.vertices, ev)
    lo, hi = scene.bounds()
    diag = float(np.linalg.norm(hi - lo))
    seg = np.linalg.norm(scene.vertices[ev[:, 1]] - scene.vertices[ev[:, 0]], axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = np.bincount(chain, seg * dihedral, len(length)) / length
    keep = (size >= min_length * diag) | (mean < sharp)
    return keep[chain]


def crease(ctx, _data, angle: float, which: str, min_length: float, sharp: float):
    """Edges whose dihedral angle is below ``angle`` degrees (180 = flat): face normals
    more than 180 - angle degrees apart (Blender's default crease angle is 134 degrees),
    ``which`` convex, concave or both; of those, the edges of significant chains
    (:func:`significant`: ``min_length`` a fraction of the bounding-box diagonal,
    ``sharp`` degrees)."""
    scene = ctx.scene
    et = edges(scene)
    man = np.flatnonzero(et.face_count == 2)
    if len(man) == 0:
        return Curves.empty()
    cos = _normal_cos(scene, man)
    sel = cos < np.cos(np.radians(180.0 - angle))
    if which != "both":
        sel &= _convex(scene, man) == (which == "convex")
    sel = np.flatnonzero(sel)
    dihedral = 180.0 - np.degrees(np.arccos(cos[sel]))
    keep = significant(scene, man[sel], dihedral, min_length, sharp)
    return edge_curves(scene, man[sel[keep]], "crease")


def border(ctx, _data):
    """Open boundary edges: edges used by exactly one face."""
    et = edges(ctx.scene)
    return edge_curves(ctx.scene, np.flatnonzero(et.face_count == 1), "border")


def material(ctx, _data):
    """Edges between faces of different materials (or different objects sharing an edge)."""
    scene = ctx.scene
    et = edges(scene)
    man = np.flatnonzero(et.face_count == 2)
    mat = scene.face_material
    differ = mat[et.face0[man]] != mat[et.face1[man]]
    return edge_curves(scene, man[differ], "material")




@hookimpl
def stylekit_register_algorithms():
    return [
        Algorithm("contours", "silhouette", silhouette, (),
                  "Face-normal visual contour (Eisemann et al. 3.1): mesh edges between a "
                  "front- and a back-facing face. Exact for the polyhedral mesh and closes "
                  "regions; jagged on coarse meshes.", EDGE_ATTRS, concurrent=True,
                  emits=("silhouette",)),
        Algorithm("contours", "crease", crease, (
            Param("angle", "float", 134.0, "deg", 0.0, 180.0,
                  "an edge is a crease when its dihedral angle is below this (180 = flat)"),
            Param("which", "choice", "both", "", doc="convex, concave or both creases",
                  choices=("both", "convex", "concave")),
            Param("min_length", "float", MIN_LENGTH, "fraction", 0.0, 10.0,
                  "a chain of connected crease edges whose size (its bounding box's "
                  "diagonal) is below this fraction of the model's bounding-box diagonal "
                  "is dropped as scan noise, unless sharper than sharp; 0 keeps every "
                  "crease edge"),
            Param("sharp", "float", SHARP, "deg", 0.0, 180.0,
                  "a chain smaller than min_length is kept when its mean dihedral angle "
                  "is below this (a small but clearly folded detail; 0: never)"),
        ), "Sharp mesh edges by dihedral angle, as Blender's crease angle, in chains of "
           "significant size (the short, just-sharp chains of scan noise dropped).", EDGE_ATTRS,
           concurrent=True, emits=("crease",)),
        Algorithm("contours", "border", border, (),
                  "Open boundary edges (used by one face).", EDGE_ATTRS, concurrent=True,
                  emits=("border",)),
        Algorithm("contours", "material", material, (),
                  "Edges where the material changes between the two faces (OBJ usemtl, "
                  "glTF materials; objects are materials of their own).", EDGE_ATTRS,
                  concurrent=True, emits=("material",)),
    ]
