"""Emit (stage 8b): the drawing as an SVG document (:mod:`stylekit.io.svg`, svgwrite).

Layers become ``<g id="layer-NAME">`` marked as Inkscape layers; every path carries
``data-kind`` and its item's ``data-*`` values.  Coordinates are written with
``decimals`` decimals (3: 1/1000 px).  The same drawing always gives the same bytes.
"""
from __future__ import annotations

from stylekit import hookimpl
from stylekit.io.svg import add_defs, add_path, document, fmt, path_data, serialise
from stylekit.registry import Algorithm, Param


def svg(ctx, drawing, decimals: int) -> str:
    """Serialise the Drawing (see the module docstring)."""
    root, groups = document(drawing.width, drawing.height, drawing.title,
                            [(layer.name, f"layer-{layer.name}", layer.paint)
                             for layer in drawing.layers])
    if drawing.defs:
        add_defs(root, groups, drawing.defs)
    for layer, g in zip(drawing.layers, groups):
        for item in layer.items:
            attrs = {"data-kind": item.kind}
            attrs.update({f"data-{k}": str(v) for k, v in item.data.items()})
            attrs.update({k: fmt(v) for k, v in item.paint.items()})
            d = getattr(item, "d", None)
            if d is None:
                d = " ".join(path_data(r, item.closed, decimals)
                             for r in [item.points, *getattr(item, "holes", ())])
            attrs["d"] = d
            add_path(g, attrs)
    return serialise(root)


@hookimpl
def stylekit_register_algorithms():
    return [Algorithm("emit", "svg", svg, (
        Param("decimals", "int", 3, "count", 0, 8, "decimals written for coordinates"),
    ), "SVG with Inkscape layers and data-kind tags (svgwrite).")]
