"""Curves along mesh edges, with every back-reference: what contour generators that
find edges (silhouettes, creases, borders, the regions' boundaries, plugins) return."""
from __future__ import annotations

import numpy as np

from stylekit.geometry.topology import edges, vertex_barycentric
from stylekit.model.curves import Curves, kind_curve_attrs

#: What every built-in generator writes: the back-references and the curve attributes.
EDGE_ATTRS = ("face", "face2", "edge", "t", "vertex", "bary", "kind", "nature", "mesh",
              "closed")


def edge_curves(scene, edge_ids: np.ndarray, kind: str, face: np.ndarray | None = None,
                face2: np.ndarray | None = None) -> Curves:
    """Two-point curves along the given mesh edges (global EdgeTable rows).

    :param face: (E,) the face each curve is said to lie on (default: the edge's first
        face); ``face2`` the other one (default: its second face, -1 on a border).
    """
    et = edges(scene)
    edge_ids = np.asarray(edge_ids, dtype=np.int64)
    ev = et.vertices[edge_ids]
    f0 = et.face0[edge_ids] if face is None else face
    f1 = et.face1[edge_ids] if face2 is None else face2
    verts = scene.vertices
    n = len(edge_ids)
    ends = []
    for j, t in ((0, 0.0), (1, 1.0)):
        ends.append({
            "face": f0, "face2": f1, "edge": edge_ids, "t": np.full(n, t),
            "vertex": ev[:, j], "bary": vertex_barycentric(scene.faces, f0, ev[:, j]),
        })
    curve_attrs = kind_curve_attrs(kind, scene.face_mesh[f0])
    return Curves.from_segments(verts[ev[:, 0]], verts[ev[:, 1]], ends[0], ends[1], curve_attrs)
