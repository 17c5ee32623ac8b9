"""Geometry over the scene's combined mesh and over screen-space polylines: topology
(edge table, normals, rings), ray casting (Embree), 2D polyline helpers, chain joining."""
