"""Stage 8a, stylize: the style's layers evaluated into drawing primitives (``layers``)."""
