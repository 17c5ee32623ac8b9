"""The SVG writer the emit stage and the plotter output share (svgwrite).

Layers are ``<g id="layer-NAME">`` marked as Inkscape layers (Inkscape and Illustrator
open them as named, editable layers); paths are added to svgwrite's element tree
directly, as svgwrite itself would write them (attributes sorted, empty ones left out),
without an svgwrite object each: thousands of paths on big models.  Nothing time- or
machine-dependent is written, so the same drawing always gives the same bytes.
"""
from __future__ import annotations

import svgwrite
from svgwrite.etree import etree
from svgwrite.extensions import Inkscape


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


def fmt(v) -> str:
    """An attribute value as SVG text: floats shortest (``%g``), the rest as ``str``."""
    return f"{v:g}" if isinstance(v, float) else str(v)


def document(width: int, height: int, title: str, layers) -> tuple:
    """An SVG document of ``width`` x ``height`` px (viewBox in px) with one Inkscape layer
    per ``(label, id, paint)`` of ``layers`` (paint: attribute name -> value).

    :returns: ``(root, groups)``: the root element and the layers' ``<g>`` elements, in
        order, to add paths to (:func:`add_path`) before :func:`serialise`.
    """
    dwg = svgwrite.Drawing(size=(width, height), profile="full", debug=False)
    dwg.viewbox(0, 0, width, height)
    inkscape = Inkscape(dwg)
    if title:
        dwg.set_desc(title=title)
    for label, ident, paint in layers:
        g = inkscape.layer(label=label, id=ident)
        g.attribs.update({k: fmt(v) for k, v in paint.items()})
        dwg.add(g)
    root = dwg.get_xml()
    return root, [el for el in root if el.tag == "g"]


def add_path(group, attrs: dict) -> None:
    """A ``<path>`` under ``group`` with ``attrs`` (str values), sorted, empty ones left out."""
    etree.SubElement(group, "path", {k: v for k, v in sorted(attrs.items()) if v})


def add_defs(root, groups, elements) -> None:
    """A ``<defs>`` of :class:`~stylekit.model.drawing.Element` trees before the layers."""
    defs = etree.Element("defs")
    for el in elements:
        _element(defs, el)
    root.insert(list(root).index(groups[0]) if groups else len(root), defs)


def serialise(root) -> str:
    """The document's text, with the XML declaration and a final newline."""
    text = etree.tostring(root, encoding="utf-8").decode("utf-8")
    return '<?xml version="1.0" encoding="utf-8" ?>\n' + text + "\n"


def _element(parent, el) -> None:
    node = etree.SubElement(parent, el.tag, {k: fmt(v) for k, v in sorted(el.attrs.items())})
    for child in el.children:
        _element(node, child)
