"""The embedded demo scene: made in code, needs no files.

It has every feature the line and region stages care about: a smooth closed sphere, a
torus that interpenetrates it (intersection curves), a box (sharp creases), an open tube
(border edges) and a ground plane (receives cast shadows).  World units, z up.
"""
from __future__ import annotations

import numpy as np

from stylekit.model.scene import Light, Mesh

#: Light direction (towards the light) used by the demo: from the upper front left.
DEMO_LIGHT = (-0.45, -0.6, 1.0)


def demo_meshes() -> list:
    """The demo's meshes, in a fixed order with fixed names."""
    import trimesh  # primitives; imported here only

    sphere = trimesh.creation.icosphere(subdivisions=4, radius=0.8)
    sphere.apply_translation((0.0, 0.0, 0.8))
    # An upright ring through the sphere's right side: it enters and leaves the sphere,
    # so the two surfaces cross along two closed curves.
    torus = trimesh.creation.torus(major_radius=0.6, minor_radius=0.14, major_sections=96,
                                   minor_sections=32)
    rot = trimesh.transformations.rotation_matrix(np.radians(90.0), (1.0, 0.0, 0.0))
    torus.apply_transform(rot)
    torus.apply_translation((0.95, 0.0, 0.9))
    box = trimesh.creation.box(extents=(0.8, 0.8, 0.8))
    box.apply_transform(trimesh.transformations.rotation_matrix(np.radians(25.0), (0, 0, 1)))
    box.apply_translation((1.2, -1.3, 0.4))
    tube = trimesh.creation.cylinder(radius=0.35, height=1.1, sections=48)
    caps = np.abs(tube.face_normals[:, 2]) > 0.99
    tube.update_faces(~caps)
    tube.remove_unreferenced_vertices()
    tube.apply_translation((-1.5, -0.5, 0.55))
    s = 2.4
    ground_v = np.array([[-s, -s, 0.0], [s, -s, 0.0], [s, s, 0.0], [-s, s, 0.0]])
    ground_f = np.array([[0, 1, 2], [0, 2, 3]])
    out = [Mesh("ground", ground_v, ground_f)]
    for name, m in (("sphere", sphere), ("torus", torus), ("box", box), ("tube", tube)):
        out.append(Mesh(name, np.asarray(m.vertices), np.asarray(m.faces)))
    return out


def demo_lights() -> list:
    return [Light(DEMO_LIGHT)]
