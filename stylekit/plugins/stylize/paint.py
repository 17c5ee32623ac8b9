"""Paint shared by the stylize stage's strokes and ribbons: SVG colours, fill paint, the
kind a drawn item is tagged with, and the chain it is drawn from."""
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


def chain_tags(ctx, curves):
    """(C,) the ``chain`` identity each curve's drawn items are tagged with
    (``data-chain``) in an animation (``ctx.fps`` set), where it tells which items of
    consecutive frames draw the same chain; None in a single render (nothing to tell
    apart) or without ``chain``."""
    chain = curves.curve_attrs.get("chain")
    if getattr(ctx, "fps", None) is None or chain is None:
        return None
    return chain


def tag_chain(items: list, chains, curve: int) -> list:
    """``items`` (drawn from curve ``curve``) with ``data-chain`` set when ``chains``
    (:func:`chain_tags`) is not None."""
    if chains is not None:
        for item in items:
            item.data["chain"] = int(chains[curve])
    return items
