"""Paint shared by the stylize stage's strokes and ribbons: SVG colours, fill paint, the
kind a drawn item is tagged with, and the chain it is drawn from."""
from __future__ import annotations

import numpy as np

from stylekit.dsl.env import object_names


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
    """What each curve's drawn items are tagged with: ``(chains, objects)``, each (C,)
    or None.  ``chains``: the ``chain`` identity (``data-chain``) in an animation
    (``ctx.fps`` set), where it tells which items of consecutive frames draw the same
    chain; None in a single render (nothing to tell apart) or without ``chain``.
    ``objects``: the name of the object (mesh) each curve lies on (``data-object``), in
    a scene of several objects; None with one."""
    chain = curves.curve_attrs.get("chain")
    chains = None if getattr(ctx, "fps", None) is None or chain is None else chain
    return chains, object_names(ctx, curves) if len(ctx.scene.meshes) > 1 else None


def tag_chain(items: list, tags, curve: int) -> list:
    """``items`` (drawn from curve ``curve``) with ``data-chain`` and ``data-object`` set
    where ``tags`` (:func:`chain_tags`) has them."""
    chains, objects = tags if tags is not None else (None, None)
    for item in items:
        if chains is not None:
            item.data["chain"] = int(chains[curve])
        if objects is not None:
            item.data["object"] = objects[curve]
    return items
