"""What a plugin author imports: the whole supported surface for third-party algorithms,
in one module (pytest's ``pytest`` over ``_pytest`` is the model).  Internal modules may
move between releases; the names here stay.

- :data:`hookimpl`, :class:`Algorithm`, :class:`Param`, :data:`STAGES`: registering
  algorithms (``@hookimpl def stylekit_register_algorithms(): return [Algorithm(...)]``);
- :class:`Curves`, :data:`KINDS`, :func:`kind_bit`, :func:`kind_curve_attrs`: the data
  every stage reads and writes; :class:`Kind`: a new curve kind an algorithm emits
  (``Algorithm(kinds=(Kind("ridge", "doc"),))``); :data:`ATTRIBUTES` and
  :class:`Attribute`: the attribute schema (declare a new attribute with
  ``Algorithm(attributes=(Attribute(...),))``);
  :func:`interpolate`: points between two others with every attribute by its rule;
  :func:`back_reference_errors`: the invariant check every stage keeps;
- :func:`edge_curves`: two-point curves along mesh edges, with every back-reference;
  :func:`position_nodes`: the ``node`` ids of new curve ends (a visibility cut);
- :func:`caster` / :class:`RayCaster`: first-hit rays against the scene (Embree);
- :func:`edges`, :func:`face_normals`, :func:`vertex_normals`: cached mesh topology;
- :class:`FrameContext`: what ``ctx`` holds (``scene``, ``style``, ``registry``, ``tol``,
  ``previous``, ``stages``, ``rng(identity)``, ``warn(message)``);
- :class:`Scene`, :class:`Mesh`, :class:`Light`, :class:`Camera`: the scene model;
- :class:`Regions`: what a regions algorithm returns (classified planar-map polygons);
- the errors a plugin may raise for bad input: :class:`StyleError`, :class:`MeshError`.
"""
from stylekit import hookimpl
from stylekit.model.attributes import ATTRIBUTES, Attribute, interpolate
from stylekit.model.camera import Camera
from stylekit.model.curves import KINDS, Curves, Kind, kind_bit, kind_curve_attrs
from stylekit.errors import MeshError, StyleError, StylekitError
from stylekit.geometry.raycast import RayCaster, caster
from stylekit.geometry.surface import back_reference_errors
from stylekit.geometry.topology import edges, face_normals, vertex_normals
from stylekit.pipeline import FrameContext
from stylekit.geometry.chains import position_nodes
from stylekit.geometry.edgecurves import edge_curves
from stylekit.model.regions import Regions
from stylekit.registry import STAGES, Algorithm, Param
from stylekit.model.scene import Light, Mesh, Scene

__all__ = ["ATTRIBUTES", "Attribute", "KINDS", "STAGES", "Algorithm", "Camera", "Curves",
           "FrameContext", "Kind", "Light", "Mesh", "MeshError", "Param", "RayCaster",
           "Regions", "Scene", "StyleError", "StylekitError", "back_reference_errors",
           "caster", "edge_curves", "edges", "face_normals", "hookimpl", "interpolate",
           "kind_bit", "kind_curve_attrs", "position_nodes", "vertex_normals"]
