"""``stylekit animate --format svg-anim``: the animation as one SVG that plays in a browser
(SMIL), looping.

Each style layer is an Inkscape layer ``<g id="layer-NAME">``.  Within it:

- a stroke or ribbon that continues between frames (one chain identity,
  :mod:`~stylekit.animation.tracks`) is one ``<path>`` whose ``d`` is animated (SMIL
  ``<animate attributeName="d" calcMode="discrete">``: each frame's outline is shown for
  its frame's duration; no in-betweens, because consecutive frames' points do not
  correspond one to one), shown (``display``) only in the frames it is drawn in;
  paint that changes over its life is animated the same way;
- content without identity (region fills, hatching) is switched: one ``<g>`` per run of
  identical frames, shown in those frames only.

The file's ``<desc>`` says how many shapes were animated and how many frame runs
switched.  Without SMIL (a static renderer such as CairoSVG) it shows frame 0.  Coordinates
are px at 0.01 px; the same frames give the same bytes.
"""
from __future__ import annotations

from stylekit.io.svg import add_path, document, fmt, serialise


def _d(ring) -> str:
    """SVG path data of a :class:`~stylekit.animation.tracks.Ring` (0.01 px)."""
    v = ring.v
    if ring.i is None:
        body = "L".join(f"{_c(x)},{_c(y)}" for x, y in v.tolist())
    else:
        pts = v.tolist()
        i, o = ring.i.tolist(), ring.o.tolist()
        parts = [f"{_c(pts[0][0])},{_c(pts[0][1])}"]
        segs = list(range(1, len(pts))) + ([0] if ring.closed else [])
        for k in segs:
            a = (k - 1) % len(pts)
            c1 = (pts[a][0] + o[a][0], pts[a][1] + o[a][1])
            c2 = (pts[k][0] + i[k][0], pts[k][1] + i[k][1])
            parts.append("C" + " ".join(f"{_c(x)},{_c(y)}" for x, y in (c1, c2, pts[k])))
        body = "".join(parts)
    return "M" + body + ("Z" if ring.closed else "")


def _c(x: float) -> str:
    """A coordinate at 0.01 px, shortest (``12``, ``12.5``, ``12.25``)."""
    s = f"{x:.2f}".rstrip("0").rstrip(".")
    return "0" if s == "-0" else s


def item_d(item) -> str:
    """The path data of an item's rings."""
    return "".join(_d(r) for r in item.rings)


def _times(frames: list, n: int) -> str:
    return ";".join(fmt(round(k / n, 6)) if k else "0" for k in frames)


def _animate(attr: str, values: list, first: int, n: int, dur: str) -> dict | None:
    """A discrete ``<animate>``'s attributes for ``values`` over frames ``first ..``
    (a value per frame; only changes are written), or None when constant."""
    if all(v == values[0] for v in values):
        return None
    frames, vals = [0], [values[0]]
    for k, v in enumerate(values[1:], 1):
        if v != vals[-1]:
            frames.append(first + k)
            vals.append(v)
    return {"attributeName": attr, "calcMode": "discrete", "dur": dur,
            "repeatCount": "indefinite", "keyTimes": _times(frames, n),
            "values": ";".join(vals)}


def _shown(first: int, last: int, n: int, dur: str) -> dict | None:
    """The ``display`` animation of something drawn in frames ``first .. last``."""
    if first == 0 and last == n - 1:
        return None
    frames, vals = [0], ["none" if first else "inline"]
    if first:
        frames.append(first)
        vals.append("inline")
    if last < n - 1:
        frames.append(last + 1)
        vals.append("none")
    return {"attributeName": "display", "calcMode": "discrete", "dur": dur,
            "repeatCount": "indefinite", "keyTimes": _times(frames, n),
            "values": ";".join(vals)}


def _paint_attrs(item) -> dict:
    return {k: fmt(v) for k, v in item.paint.items()}


def _data_attrs(item, chain=None) -> dict:
    attrs = {"data-kind": item.kind}
    attrs.update({f"data-{k}": str(v) for k, v in item.data.items()})
    if chain is not None:
        attrs["data-chain"] = str(chain)
    return attrs


def svg_animation(tl, title: str = "stylekit animation") -> str:
    """The animated SVG document (text) of a
    :class:`~stylekit.animation.tracks.Timeline` (see the module docstring)."""
    from svgwrite.etree import etree
    w, h = (int(x) for x in tl.size)
    n = tl.n
    dur = f"{fmt(round(n / tl.fps, 6))}s"
    root, groups = document(w, h, title, [(L.name, f"layer-{L.name}", {})
                                          for L in tl.layers])
    animated = switched = 0
    for layer, g in zip(tl.layers, groups):
        for unit in layer.units:
            show = _shown(unit.first, unit.last, n, dur) if n > 1 else None
            if unit.switched:
                switched += 1
                node = etree.SubElement(g, "g", {"display": "none"} if unit.first else {})
                if show:
                    etree.SubElement(node, "animate", show)
                for it in unit.items[0]:
                    add_path(node, {**_data_attrs(it), **_paint_attrs(it), "d": item_d(it)})
                continue
            animated += 1
            items = [its[0] for its in unit.items]
            first = items[0]
            attrs = {**_data_attrs(first, unit.key[0]), **_paint_attrs(first),
                     "d": item_d(first)}
            if unit.first:
                attrs["display"] = "none"
            node = etree.SubElement(g, "path", {k: v for k, v in sorted(attrs.items()) if v})
            anims = [show, _animate("d", [item_d(it) for it in items], unit.first, n, dur)]
            names = sorted({k for it in items for k in it.paint})
            for name in names:
                vals = [fmt(it.paint.get(name, "")) for it in items]
                anims.append(_animate(name, vals, unit.first, n, dur))
            for a in anims:
                if a is not None:
                    etree.SubElement(node, "animate", a)
    desc = root.find("desc")
    note = (f"{n} frames at {fmt(float(tl.fps))} fps, looping (SMIL). {animated} shapes with "
            f"a chain identity: one path each, d animated (discrete: each frame's outline "
            f"for its frame's duration). {switched} runs of identical frames of content "
            f"without identity: switched (display).")
    if desc is None:
        desc = etree.Element("desc")
        root.insert(0, desc)
    desc.text = note
    return serialise(root)
