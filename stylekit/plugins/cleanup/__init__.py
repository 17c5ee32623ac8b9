"""Stage 3, cleanup: simplification of the visible curves (``pixar``)."""
