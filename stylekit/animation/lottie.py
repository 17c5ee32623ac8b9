"""``stylekit animate --format lottie``: the animation as one Lottie (Bodymovin) JSON file.

Written to the published Lottie schema (lottie-spec 1.0; the tests validate against the
``lottie-specs`` package's schema and play the file with rlottie):

- the composition is the frame size, ``fr`` the frame rate, frames ``0 .. n`` (``op``);
- one precomposition layer per style layer (top first, as Lottie stacks), whose asset
  holds one shape layer per :class:`~stylekit.animation.tracks.Unit`: a stroke or ribbon
  that continues between frames (one chain identity) is one shape layer with in and out
  points (``ip``/``op``: the frames it is drawn in) whose path is keyed at every frame
  it changes; a layer's content without identity (region fills, hatching) is one shape
  layer per run of identical frames;
- keys hold (``h``): each frame shows exactly its rendered shapes, no in-betweens are made
  up (consecutive frames' points do not correspond one to one);
- fill and stroke colour, opacity and stroke width are static properties where they do
  not change over a shape's life and hold keys where they do; dashes are stroke dashes;
  caps, joins and the fill rule follow the SVG paint.

Coordinates are px at 0.01 px; the same frames give the same bytes.
"""
from __future__ import annotations

import json

import numpy as np

from stylekit.animation.tracks import Ring, ring_slots

#: the lottie-spec version written (``ver``: MMmmpp)
SPEC_VERSION = 10000
_CAPS = {"butt": 1, "round": 2, "square": 3}
_JOINS = {"miter": 1, "round": 2, "bevel": 3}


def _static(value) -> dict:
    return {"a": 0, "k": value}


#: a layer's transform: the identity (Lottie's defaults, so nothing needs writing)
_TRANSFORM: dict = {}
#: a group's transform (``tr``), written out in full as players expect
_GROUP_TRANSFORM = {"a": _static([0, 0]), "p": _static([0, 0]), "s": _static([100, 100]),
                    "r": _static(0), "o": _static(100)}


def _num(x: float):
    """A coordinate as JSON: an int where it is whole (shorter), else the float."""
    return int(x) if x == int(x) else x


def _pairs(a) -> list:
    return [[_num(x), _num(y)] for x, y in a.tolist()]


def bezier(ring, count: int = 0) -> dict:
    """A Lottie Bezier (``c``, ``v``, ``i``, ``o``) of a
    :class:`~stylekit.animation.tracks.Ring` (px), padded to ``count`` vertices with
    copies of its last one (zero-length segments, the last out tangent moved to the
    last copy)."""
    v = _pairs(ring.v)
    if ring.i is None:
        i, o = [[0, 0]] * len(v), [[0, 0]] * len(v)
    else:
        i, o = _pairs(ring.i), _pairs(ring.o)
    extra = count - len(v)
    if extra > 0:
        v = v + [v[-1]] * extra
        i = i + [[0, 0]] * extra
        o = o[:-1] + [[0, 0]] * extra + o[-1:]
    return {"c": bool(ring.closed), "i": i, "o": o, "v": v}


def _rgba(hex_colour: str) -> list:
    h = hex_colour.lstrip("#")
    if len(h) == 3:
        h = "".join(c * 2 for c in h)
    return [_num(round(int(h[k:k + 2], 16) / 255, 4)) for k in (0, 2, 4)] + [1]


def _prop(values: list, first: int) -> dict:
    """A property over frames ``first ..`` (``values[k]`` at frame ``first + k``): static
    when constant, else a hold key at every change."""
    if all(v == values[0] for v in values):
        return _static(values[0])
    keys, last = [], object()
    for k, v in enumerate(values):
        if v != last:
            keys.append({"t": first + k, "s": v if isinstance(v, list) else [v], "h": 1})
            last = v
    return {"a": 1, "k": keys}


def _paint(item) -> dict:
    """The Lottie-relevant paint of an item: colours (None: not painted), opacities
    0..100, width, caps, joins, rule, dashes."""
    p = item.paint
    op = float(p.get("opacity", 1.0))
    fill = p.get("fill", "#000000")  # SVG's initial fill
    stroke = p.get("stroke", "none")
    dash = str(p.get("stroke-dasharray", "none"))
    return {
        "fill": None if fill == "none" else _rgba(str(fill)),
        "fo": _num(round(100 * op * float(p.get("fill-opacity", 1.0)), 2)),
        "rule": 2 if p.get("fill-rule") == "evenodd" else 1,
        "stroke": None if stroke == "none" else _rgba(str(stroke)),
        "so": _num(round(100 * op * float(p.get("stroke-opacity", 1.0)), 2)),
        "w": _num(round(float(p.get("stroke-width", 1.0)), 4)),
        "lc": _CAPS.get(str(p.get("stroke-linecap", "butt")), 1),
        "lj": _JOINS.get(str(p.get("stroke-linejoin", "miter")), 1),
        "ml": _num(float(p.get("stroke-miterlimit", 4))),
        "dash": None if dash == "none" else [_num(float(x)) for x in
                                             dash.replace(",", " ").split()],
        "dash_offset": _num(float(p.get("stroke-dashoffset", 0.0))),
    }


def _styles(paints: list, first: int) -> list:
    """Stroke then fill (Lottie draws earlier items on top) over a shape's frames."""
    out = []
    p0 = paints[0]
    if any(p["stroke"] is not None for p in paints):
        st = {"ty": "st", "c": _prop([p["stroke"] or p0["stroke"] or [0, 0, 0, 1]
                                      for p in paints], first),
              "o": _prop([p["so"] if p["stroke"] is not None else 0 for p in paints], first),
              "w": _prop([p["w"] for p in paints], first),
              "lc": p0["lc"], "lj": p0["lj"], "ml": p0["ml"]}
        if p0["dash"]:
            pattern = p0["dash"] * (2 if len(p0["dash"]) % 2 else 1)  # SVG repeats odd lists
            st["d"] = [{"n": "d" if k % 2 == 0 else "g", "v": _static(v)}
                       for k, v in enumerate(pattern)] + \
                [{"n": "o", "v": _static(p0["dash_offset"])}]
        out.append(st)
    if any(p["fill"] is not None for p in paints):
        out.append({"ty": "fl", "c": _prop([p["fill"] or p0["fill"] or [0, 0, 0, 1]
                                            for p in paints], first),
                    "o": _prop([p["fo"] if p["fill"] is not None else 0 for p in paints],
                               first),
                    "r": p0["rule"]})
    return out


def _timing(unit, n: int) -> dict:
    """In and out points of a shape drawn in frames ``unit.first .. unit.last`` (``op``
    exclusive, as the spec says) and its transform.  A shape that goes out before the
    end also goes to opacity 0 at its out point (a hold key), because rlottie draws a
    layer at its out point as well."""
    ks = _TRANSFORM
    if unit.last < n - 1:
        ks = dict(_TRANSFORM, o={"a": 1, "k": [{"t": unit.first, "s": [100], "h": 1},
                                               {"t": unit.last + 1, "s": [0], "h": 1}]})
    return {"ip": unit.first, "op": unit.last + 1, "st": 0, "ks": ks}


#: px: where a path of a shape that has fewer pieces in a frame waits, a single point far
#: outside the canvas (drawn by no fill and no cap)
PARKED = (-10000.0, -10000.0)
#: a key with at least this share of the vertices of the key before is padded to them
PAD_SHARE = 0.75
#: frames: a bridge key (see ``_path``) comes this long before the key it leads to
BRIDGE = 0.001
_PARKED = Ring(np.array([PARKED]), False)


def _path(rings: list, first: int) -> dict:
    """A path property over frames ``first ..`` (``rings[k]`` in frame ``first + k``):
    static when it never changes, else a hold key at every change.

    rlottie blends every key with the next one (at weight 0 for a hold key) over the
    key's vertices, so a next key with fewer vertices draws garbage.  A key with fewer
    vertices than the one before is padded up to it when it is at least
    :data:`PAD_SHARE` of it; otherwise a bridge key goes :data:`BRIDGE` frames before it:
    the earlier key's vertex count, all at :data:`PARKED` (drawn for that instant only,
    as nothing, and never at a whole frame)."""
    values = [bezier(r) for r in rings]
    if all(v == values[0] for v in values):
        return _static(values[0])
    keys, last, count = [], None, 0
    for k, (ring, v) in enumerate(zip(rings, values)):
        if v == last:
            continue
        last = v
        n = len(ring.v)
        if n < count and n >= PAD_SHARE * count:
            v = bezier(ring, count)
        elif n < count:
            keys.append({"t": round(first + k - BRIDGE, 3), "s": [bezier(_PARKED, count)],
                         "h": 1})
            count = n
        count = max(count, n)
        keys.append({"t": first + k, "s": [v], "h": 1})
    return {"a": 1, "k": keys}


def _keyed_layer(unit, ind: int, n: int) -> dict:
    """The shape layer of a shape with identity: its rings keyed per frame."""
    items = [its[0] for its in unit.items]
    shapes = []
    # one path per slot (tracks.ring_slots): a chain's pieces (rings) may be more in some
    # frames than in others; a frame with fewer parks the rest (PARKED)
    slots = ring_slots(items)
    for r in range(len(slots[0])):
        rings = [row[r] if row[r] is not None else _PARKED for row in slots]
        shapes.append({"ty": "sh", "ks": _path(rings, unit.first)})
    shapes += _styles([_paint(it) for it in items], unit.first)
    chain, kind = unit.key[0], unit.key[1]
    return {"ty": 4, "nm": f"chain {chain} {kind} {unit.key[-1]}", "ind": ind,
            **_timing(unit, n),
            "shapes": shapes}


def _switched_layer(unit, ind: int, n: int) -> dict:
    """The shape layer of a run of identical frames of content without identity: one
    group per item, top first."""
    groups = []
    for it in reversed(unit.items[0]):
        body = [{"ty": "sh", "ks": _static(bezier(r))} for r in it.rings]
        body += _styles([_paint(it)], unit.first)
        body.append({"ty": "tr", **_GROUP_TRANSFORM})
        groups.append({"ty": "gr", "nm": it.kind, "it": body})
    return {"ty": 4, "nm": f"frames {unit.first}-{unit.last}", "ind": ind,
            **_timing(unit, n),
            "shapes": groups}


def lottie_document(tl, title: str = "stylekit animation") -> dict:
    """The Lottie animation (a JSON-ready dict) of a
    :class:`~stylekit.animation.tracks.Timeline`."""
    w, h = (int(x) for x in tl.size)
    assets, layers = [], []
    for li, layer in enumerate(tl.layers):
        ref = f"layer-{layer.name}"
        shape_layers = [(_switched_layer if u.switched else _keyed_layer)(u, j + 1, tl.n)
                        for j, u in enumerate(reversed(layer.units))]
        assets.append({"id": ref, "nm": layer.name, "layers": shape_layers})
        layers.append({"ty": 0, "nm": layer.name, "ind": li + 1, "refId": ref, "ip": 0,
                       "op": tl.n, "st": 0, "w": w, "h": h, "ks": _TRANSFORM})
    return {"v": "5.7.0", "ver": SPEC_VERSION, "nm": title, "fr": tl.fps, "ip": 0,
            "op": tl.n, "w": w, "h": h, "ddd": 0, "assets": assets,
            "layers": layers[::-1]}


def lottie_json(tl, title: str = "stylekit animation") -> str:
    """:func:`lottie_document` as compact JSON text (deterministic)."""
    return json.dumps(lottie_document(tl, title), separators=(",", ":"),
                      ensure_ascii=True) + "\n"


def frame_count(doc: dict) -> int:
    """Frames of a Lottie document (``op - ip``)."""
    return int(np.round(doc["op"] - doc["ip"]))
