"""stylekit-example: elevation contour lines, a complete third-party stylekit plugin.

``elevation`` is a contour generator (stage 1): the lines where the surface crosses
evenly spaced heights, as on a topographic map.  Heights are measured along the camera's
up (or a world axis); ``lines`` levels split the model's extent into equal bands, each
level in the middle of its band, so no level passes through the lowest or highest vertex.

On every face whose corners lie on both sides of a level, the line is the segment between
the two points where the level crosses the face's edges (linear interpolation).  Each
crossing is computed from its edge's two vertices in the edge table's order, so the two
faces of an edge give the same point, bit for bit, and chaining joins the segments into
long strokes.  Every point carries its back-references (the face it crosses, the other
face of the edge, the edge and its parameter, barycentric coordinates), which the
visibility stage and the contract suite rely on.

A plugin may add a curve kind of its own (``Algorithm(kinds=(Kind("name", "doc"),))``);
this one keeps the built-in kind ``isophote``, the kind of level sets on the surface, so
styles that select isophotes draw its lines too; the per-curve attribute
``elevation_level`` (declared below) tells which level a curve belongs to.

The plugin imports only :mod:`stylekit.plugin`, the module stylekit keeps stable for
plugin authors.
"""
from __future__ import annotations

import numpy as np

from stylekit.plugin import Algorithm, Attribute, Curves, Param, edges, hookimpl, \
    kind_curve_attrs

__version__ = "0.1.0"

#: The per-curve attribute this plugin writes: which level a curve lies at.
LEVEL = Attribute("elevation_level", "curve", (), "i4", "count", "", "first",
                  "index of the elevation line the curve lies at, 0 at the lowest")


def _direction(scene, axis: str) -> np.ndarray:
    """(3,) unit direction heights are measured along."""
    if axis == "up":
        up = np.asarray(scene.camera.up, np.float64)
        return up / np.linalg.norm(up)
    return np.eye(3)[("x", "y", "z").index(axis)]


def elevation(ctx, _data, lines: int, axis: str) -> Curves:
    """Two-point curves along ``lines`` evenly spaced levels of height (see the module
    docstring); ``ctx.scene`` is the whole scene, all meshes together."""
    scene = ctx.scene
    V, F = scene.vertices, scene.faces
    if len(F) == 0:
        return Curves.empty()
    h = V @ _direction(scene, axis)
    used = h[F.ravel()]
    lo, hi = float(used.min()), float(used.max())
    if not hi > lo:  # flat along the axis: no level crosses a face
        return Curves.empty()
    # level k sits where f == k, k = 0 .. lines - 1 (the middle of band k)
    f = (h - lo) / (hi - lo) * lines - 0.5
    fc = f[F]
    # the levels each face crosses: min corner < k <= max corner
    first = np.maximum(np.floor(fc.min(axis=1)) + 1, 0).astype(np.int64)
    last = np.minimum(np.floor(fc.max(axis=1)), lines - 1).astype(np.int64)
    count = np.maximum(last - first + 1, 0)
    face = np.repeat(np.arange(len(F)), count)
    if len(face) == 0:
        return Curves.empty()
    k = first[face] + np.arange(len(face)) - np.repeat(np.cumsum(count) - count, count)
    above = f[F[face]] >= k[:, None]  # a corner on the level counts as above it
    # local edge j runs from corner j to corner j + 1 (the edge table's face_edges order)
    cross = above != np.roll(above, -1, axis=1)
    one = np.argmax(cross, axis=1)
    two = 2 - np.argmax(cross[:, ::-1], axis=1)
    et = edges(scene)
    corners = F[face]
    ends = []
    for local in (one, two):
        e = et.face_edges[face, local]
        a, b = et.vertices[e, 0], et.vertices[e, 1]
        fa, fb = f[a] - k, f[b] - k
        t = fa / (fa - fb)  # fa and fb have opposite signs: no division by zero
        p = V[a] + t[:, None] * (V[b] - V[a])
        bary = (corners == a[:, None]) * (1.0 - t)[:, None] + (corners == b[:, None]) * t[:, None]
        ends.append((p, {"face": face, "face2": np.where(et.face0[e] == face, et.face1[e],
                                                         et.face0[e]),
                         "edge": e, "t": t, "vertex": np.full(len(face), -1, np.int64),
                         "bary": bary}))
    curve_attrs = kind_curve_attrs("isophote", scene.face_mesh[face])
    curve_attrs["elevation_level"] = k.astype(np.int32)
    out = Curves.from_segments(ends[0][0], ends[1][0], ends[0][1], ends[1][1], curve_attrs)
    # a level through a vertex makes a segment of length zero there
    return out.select_curves(np.any(ends[0][0] != ends[1][0], axis=1))


#: The algorithm record (tests use it directly).
ELEVATION = Algorithm(
    "contours", "elevation", elevation, (
        Param("lines", "int", 12, "count", 1, 1000,
              "number of elevation lines, evenly spaced over the model's height"),
        Param("axis", "choice", "up", "", doc="the height direction: the camera's up, or a "
                                              "world axis", choices=("up", "x", "y", "z")),
    ),
    "Elevation contour lines (a topographic map's lines): where the surface crosses evenly "
    "spaced heights along the camera's up or a world axis; kind isophote.",
    adds=("elevation_level",), attributes=(LEVEL,), concurrent=True, emits=("isophote",))


@hookimpl
def stylekit_register_algorithms():
    return [ELEVATION]
