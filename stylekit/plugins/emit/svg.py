"""Emit (stage 8b): the drawing as an SVG document, written with svgwrite.

Layers become ``<g id="layer-NAME">`` marked as Inkscape layers (so Inkscape and
Illustrator open them as named, editable layers); every path carries ``data-kind``.
Coordinates are written with 3 decimals (1/1000 px).  Nothing time- or
machine-dependent is written, so the same drawing always gives the same bytes.
"""
from __future__ import annotations

import svgwrite
from svgwrite.etree import etree
from svgwrite.extensions import Inkscape

from stylekit import hookimpl
from stylekit.registry import Algorithm, Param


def path_data(points, closed: bool, decimals: int = 3) -> str:
    """SVG path data for an (n, 2) polyline in px: ``M x,y L x,y ... [Z]``.

    >>> import numpy as np
    >>> path_data(np.array([[0, 0], [1.5, 2.25], [3, 0]]), True, 2)
    'M0.00,0.00 L1.50,2.25 L3.00,0.00 Z'
    """
    n = len(points)
    f = f"%.{decimals}f,%.{decimals}f"
    tmpl = "M" + f + (" L" + f) * (n - 1) + (" Z" if closed else "")
    return tmpl % tuple(points.ravel().tolist())


def svg(ctx, drawing, decimals: int) -> str:
    """Serialise the Drawing (see the module docstring)."""
    dwg = svgwrite.Drawing(size=(drawing.width, drawing.height), profile="full", debug=False)
    dwg.viewbox(0, 0, drawing.width, drawing.height)
    inkscape = Inkscape(dwg)
    if drawing.title:
        dwg.set_desc(title=drawing.title)
    for layer in drawing.layers:
        g = inkscape.layer(label=layer.name, id=f"layer-{layer.name}")
        g.attribs.update({k: _fmt(v) for k, v in layer.paint.items()})
        dwg.add(g)
    # svgwrite writes the document and its layers; the paths (thousands on big models)
    # are added to its element tree directly, as svgwrite itself would write them
    # (attributes sorted, empty ones left out) without an svgwrite object each
    xml = dwg.get_xml()
    groups = [el for el in xml if el.tag == "g"]
    if drawing.defs:
        defs = etree.Element("defs")
        for el in drawing.defs:
            _element(defs, el)
        xml.insert(list(xml).index(groups[0]) if groups else len(xml), defs)
    for layer, g in zip(drawing.layers, groups):
        for item in layer.items:
            attrs = {"data-kind": item.kind}
            attrs.update({f"data-{k}": str(v) for k, v in item.data.items()})
            attrs.update({k: _fmt(v) for k, v in item.paint.items()})
            d = getattr(item, "d", None)
            attrs["d"] = d if d is not None else path_data(item.points, item.closed, decimals)
            etree.SubElement(g, "path", {k: v for k, v in sorted(attrs.items()) if v})
    text = etree.tostring(xml, encoding="utf-8").decode("utf-8")
    return '<?xml version="1.0" encoding="utf-8" ?>\n' + text + "\n"


def _element(parent, el) -> None:
    """Write a :class:`~stylekit.model.drawing.Element` and its children under ``parent``."""
    node = etree.SubElement(parent, el.tag, {k: _fmt(v) for k, v in sorted(el.attrs.items())})
    for child in el.children:
        _element(node, child)


def _fmt(v) -> str:
    return f"{v:g}" if isinstance(v, float) else str(v)


@hookimpl
def stylekit_register_algorithms():
    return [Algorithm("emit", "svg", svg, (
        Param("decimals", "int", 3, "count", 0, 8, "decimals written for coordinates"),
    ), "SVG with Inkscape layers and data-kind tags (svgwrite).")]
