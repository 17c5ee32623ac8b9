"""The data model: the scene (meshes, lights, camera), curves and their attribute schema,
kinds, regions, the drawing between stylize and emit, and the checked style."""
