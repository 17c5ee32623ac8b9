"""Stage 2, visibility: one algorithm keeps the visible parts of the candidates (``ray``,
``voting``, ``exact``); :mod:`.rayrule` is the ray rule they share."""
