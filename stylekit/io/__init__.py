"""Reading and writing files: mesh readers (:mod:`stylekit.io.meshes`), atomic output."""
