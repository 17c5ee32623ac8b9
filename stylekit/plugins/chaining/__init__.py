"""Stage 4, chaining: pieces joined into strokes (``chain``)."""
