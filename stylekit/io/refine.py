"""``--subdivide N`` for mesh files: a loaded mesh refined as a subdivision surface.

A mesh whose file had polygons of more than three sides (the fans the readers made are
put back together) is refined by Catmull–Clark, so a quad control mesh stays quads until
the final triangulation; a triangle mesh by Loop.  Borders are sharp and a border vertex
of a single face a corner (USD's default ``edgeAndCorner``); files carry no crease tags.
Per-face materials and masks go to the child faces and the vertex mask is interpolated,
so what a style selects on the control mesh it selects on the refined one.  USD prims
are refined by the USD reader itself (``stylekit.io.usd``), by their own scheme and tags.
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from stylekit.geometry.subdivision import catmull_clark, loop, polygons_of_fans, triangulate
from stylekit.model.scene import Mesh


def refine_mesh(mesh: Mesh, face_polygon, levels: int) -> Mesh:
    """``mesh`` refined ``levels`` times (see the module docstring).

    :param mesh: a loaded (welded, validated) triangle mesh.
    :param face_polygon: (F,) the file polygon each triangle was cut from (fans in
        order), or None when the file had triangles only.
    :param levels: refinement levels; 0 returns ``mesh``.
    :returns: the refined :class:`~stylekit.model.scene.Mesh` (same name, materials,
        source), triangulated.
    """
    if levels <= 0:
        return mesh
    data = None if mesh.vertex_mask is None else np.asarray(mesh.vertex_mask, float)[:, None]
    counts = None
    if face_polygon is not None:
        counts, idx, first = polygons_of_fans(mesh.faces, face_polygon)
    if counts is not None and (counts > 3).any():
        r = catmull_clark(mesh.vertices, counts, idx, levels, vertex_data=data)
        parent = first[r.face_parent]  # a polygon's first triangle stands for it
        tris, src = triangulate(np.full(len(r.faces), 4), r.faces.ravel())
        parent = parent[src]
    else:
        r = loop(mesh.vertices, mesh.faces, levels, vertex_data=data)
        tris, parent = r.faces, r.face_parent
    return replace(mesh, vertices=r.points, faces=tris,
                   face_material=mesh.face_material[parent],
                   face_mask=None if mesh.face_mask is None else
                   np.asarray(mesh.face_mask)[parent],
                   vertex_mask=None if r.vertex_data is None else r.vertex_data[:, 0],
                   fallback_normals=None)
