"""Paint shared by the stylize stage's strokes and ribbons: SVG colours, fill paint, and
the kind a drawn item is tagged with."""
from __future__ import annotations

import numpy as np


def lowest_bit_index(mask: np.ndarray) -> np.ndarray:
    """(N,) int64 index of the lowest set bit of each ``nature`` bitmask (0 for 0): the
    first kind, in :data:`~stylekit.model.kinds.KINDS` order, a curve has."""
    low = mask & -mask
    return np.log2(np.maximum(low, 1)).astype(np.int64)


def hex_rgb(rgba) -> str:
    """``#rrggbb`` of an RGBA colour with channels in 0..1 (alpha dropped)."""
    r, g, b = (int(round(float(c) * 255)) for c in rgba[:3])
    return f"#{r:02x}{g:02x}{b:02x}"


def fill_paint(rgba, opacity) -> dict:
    """SVG paint of a filled, unstroked polygon: colour ``rgba`` (0..1) at ``opacity``
    (0..1; written only below 1, to 4 decimals)."""
    paint = {"fill": hex_rgb(rgba), "stroke": "none"}
    if opacity < 1:
        paint["fill-opacity"] = round(float(opacity), 4)
    return paint
