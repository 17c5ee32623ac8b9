"""Stage 5, orientation: a 2D normal per curve point (``projected``)."""
