"""Stylize (stage 8a): evaluate the style's layers into drawing primitives.

``layers`` draws, for every layer of the style in order, each curve one of whose natures
the layer selects, as a polyline path tagged with the first selected kind (in
:data:`~stylekit.curves.KINDS` order).  Paint is shared by the layer's ``<g>``.
"""
from __future__ import annotations

import numpy as np

from stylekit import hookimpl
from stylekit.curves import KINDS, kind_bit
from stylekit.drawing import Drawing, DrawingLayer, Path
from stylekit.registry import Algorithm


def _lowest_bit_index(mask: np.ndarray) -> np.ndarray:
    low = mask & -mask
    return np.log2(np.maximum(low, 1)).astype(np.int64)


def layers(ctx, curves, regions=None) -> Drawing:
    """One DrawingLayer per style layer; one Path per selected curve (screen px)."""
    cam = ctx.scene.camera
    drawing = Drawing(cam.width, cam.height, title=ctx.style.name)
    nature = curves.curve_attrs.get("nature", np.zeros(curves.n_curves, np.int32))
    closed = curves.curve_attrs.get("closed", np.zeros(curves.n_curves, bool))
    screen = curves.attrs.get("screen", np.zeros((0, 2)))
    lengths = curves.screen_lengths() if curves.n_curves else np.zeros(0)
    off = curves.offsets
    for layer in ctx.style.layers:
        bits = 0
        for k in layer.kinds:
            bits |= kind_bit(k)
        sel = (nature & bits) != 0
        sel &= lengths >= layer.min_length
        sel &= curves.sizes() >= 2
        s = layer.stroke
        paint = {"fill": "none", "stroke": s.color, "stroke-width": s.width,
                 "stroke-linecap": s.linecap, "stroke-linejoin": s.linejoin}
        if s.opacity < 1:
            paint["stroke-opacity"] = s.opacity
        out = DrawingLayer(layer.name, paint)
        idx = np.flatnonzero(sel)
        kind_idx = _lowest_bit_index(nature[idx] & bits)
        for ci, kc in zip(idx.tolist(), kind_idx.tolist()):
            pts = screen[off[ci]:off[ci + 1]]
            if not np.all(np.isfinite(pts)):
                continue
            out.items.append(Path(pts, bool(closed[ci]), KINDS[kc], {}))
        drawing.layers.append(out)
    return drawing


@hookimpl
def stylekit_register_algorithms():
    return [Algorithm("stylize", "layers", layers, (),
                      "Draw each style layer's selected curves as constant-paint polylines.")]
