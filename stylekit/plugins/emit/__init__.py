"""Stage 8b, emit: the drawing serialised (``svg``)."""
