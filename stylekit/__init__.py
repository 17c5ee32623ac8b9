"""stylekit: stylized 2D vector art (SVG) from 3D triangle meshes.

Plugin authors need only :data:`hookimpl` and the descriptors in :mod:`stylekit.registry`.
Heavy modules (numpy geometry, embree, svgwrite) are imported by the commands that need
them, so ``import stylekit`` stays cheap.
"""
import pluggy

__version__ = "0.1.0"

#: Marker for hook implementations: ``@stylekit.hookimpl def stylekit_register_algorithms()``.
hookimpl = pluggy.HookimplMarker("stylekit")
