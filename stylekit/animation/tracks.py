"""The frames of an animation as shapes that last: what the one-file animated outputs
(:mod:`~stylekit.animation.lottie`, :mod:`~stylekit.animation.svganim`) are written from.

Every frame's :class:`~stylekit.model.drawing.Drawing` is reduced to :class:`Item` records
as it is rendered (:func:`frame_items`): rings of points rounded to 0.01 px, polylines
thinned by Douglas-Peucker (shapely) within :data:`TOLERANCE` px, the paint with the
layer's paint inherited (as SVG does).  An item drawn from a chain (``data-chain``, the
chain identity of :mod:`stylekit.plugins.chaining.tracking`) has a key: its chain, its
ribbon side, primitive and ring count, and its ordinal among the items of that chain
with those in its layer.
Items of consecutive frames with one key are one :class:`Unit` (a shape whose path
changes per frame; born at its first frame, gone after its last); items without a key
(region fills, hatching) are the layer's per-frame content, one unit for each run of
consecutive frames whose content is identical (frame switching, nothing repeated).

Within a style layer the units are stacked in one order that every frame's drawing
order follows where it can (:func:`stack_order`: each new unit goes right above the
unit drawn before it in its first frame).
"""
from __future__ import annotations

import re
from dataclasses import dataclass, field

import numpy as np
import shapely

#: px: points of a polyline whose removal moves it by less than this are dropped
TOLERANCE = 0.05
#: decimals of every coordinate written (0.01 px)
DECIMALS = 2
#: SVG paint the animated outputs understand (others are dropped with a warning)
PAINT = ("fill", "fill-opacity", "fill-rule", "stroke", "stroke-width", "stroke-opacity",
         "stroke-linecap", "stroke-linejoin", "stroke-dasharray", "stroke-dashoffset",
         "stroke-miterlimit", "opacity")


@dataclass
class Ring:
    """One ring of a shape: vertices ``v`` (n, 2) px and, for Bezier rings, the in and
    out tangents ``i``/``o`` (n, 2) px relative to their vertex (None: straight)."""

    v: np.ndarray
    closed: bool
    i: np.ndarray | None = None
    o: np.ndarray | None = None

    def length(self) -> float:
        """Length of the polygon through the vertices, px (closing segment included)."""
        p = np.vstack([self.v, self.v[:1]]) if self.closed else self.v
        return float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum()) if len(p) > 1 else 0.0


@dataclass
class Item:
    """One drawn primitive of one frame: its key (None: no identity), ``data-kind``, rings,
    paint (SVG attribute -> value, the layer's inherited) and other ``data-*`` values."""

    key: tuple | None
    kind: str
    rings: list
    paint: dict
    data: dict

    def signature(self) -> tuple:
        """Everything drawn, as hashable values (equal: the same picture)."""
        return (self.kind, tuple(sorted(self.paint.items())), tuple(sorted(self.data.items())),
                tuple((r.closed, r.v.tobytes(), None if r.i is None else r.i.tobytes(),
                       None if r.o is None else r.o.tobytes()) for r in self.rings))

    def length(self) -> float:
        """Outline length, px."""
        return sum(r.length() for r in self.rings)


@dataclass
class Unit:
    """A shape of one style layer over frames ``first`` ... ``last``: ``items[k]`` its
    item(s) in frame ``first + k`` (a list of one for a keyed shape, the frame's items
    without identity for a switched run, where every frame's are the same)."""

    key: tuple | None
    first: int
    last: int
    items: list = field(default_factory=list)

    @property
    def switched(self) -> bool:
        """A run of identical per-frame content (no identity)."""
        return self.key is None


@dataclass
class Layer:
    """A style layer's name, its stacked units (bottom first) and its paint."""

    name: str
    units: list


@dataclass
class Timeline:
    """Every style layer of an animation, as units: ``n`` frames of ``size`` px at
    ``fps``; ``warnings`` name what the animated outputs cannot show."""

    layers: list
    n: int
    size: tuple
    fps: float
    warnings: list = field(default_factory=list)


def round_points(points, tolerance: float = TOLERANCE, closed: bool = False) -> np.ndarray:
    """(m, 2) the points of a polyline thinned within ``tolerance`` px (Douglas-Peucker,
    shapely; the ends stay) and rounded to :data:`DECIMALS` decimals."""
    p = np.asarray(points, float)
    if tolerance > 0 and len(p) > 2:
        ring = np.vstack([p, p[:1]]) if closed else p
        thin = shapely.get_coordinates(shapely.simplify(shapely.linestrings(ring), tolerance,
                                                        preserve_topology=False))
        if len(thin) >= (4 if closed else 2):
            p = thin[:-1] if closed else thin
    return np.round(p, DECIMALS) + 0.0  # + 0.0: no -0.0


_TOKENS = re.compile(r"[MLCZmlcz]|-?\d*\.?\d+(?:[eE][-+]?\d+)?")


def path_rings(d: str) -> list:
    """The :class:`Ring` objects of SVG path data made of absolute ``M``, ``L``, ``C`` and
    ``Z`` (what the stylize stage writes), coordinates rounded to :data:`DECIMALS`."""
    rings, cur, cmd, nums = [], None, None, []

    def flush_cmd():
        nonlocal nums
        if cmd in "ML":
            for k in range(0, len(nums) - 1, 2):
                cur.append(("L", (nums[k], nums[k + 1])))
        elif cmd == "C":
            for k in range(0, len(nums) - 5, 6):
                cur.append(("C", tuple(nums[k:k + 6])))
        nums = []

    for tok in _TOKENS.findall(d):
        if tok[0].isalpha():
            if cmd is not None and cur is not None:
                flush_cmd()
            cmd = tok.upper()
            if cmd == "M":
                cur = []
                rings.append([cur, False])
            elif cmd == "Z" and rings:
                rings[-1][1] = True
        else:
            nums.append(float(tok))
    if cmd is not None and cur is not None:
        flush_cmd()
    return [r for r in (_bezier_ring(segs, closed) for segs, closed in rings) if r is not None]


def _bezier_ring(segs, closed) -> Ring | None:
    """A ring from ``[("L", (x, y)) | ("C", (x1, y1, x2, y2, x, y))]`` (the first an
    ``M``), tangents relative to their vertices (Lottie's convention)."""
    if not segs:
        return None
    v = [segs[0][1]]
    i, o = [(0.0, 0.0)], [(0.0, 0.0)]
    for op, a in segs[1:]:
        if op == "L":
            v.append(a)
            i.append((0.0, 0.0))
            o.append((0.0, 0.0))
        else:
            x, y = v[-1]
            o[-1] = (a[0] - x, a[1] - y)
            v.append((a[4], a[5]))
            i.append((a[2] - a[4], a[3] - a[5]))
            o.append((0.0, 0.0))
    v, i, o = (np.round(np.asarray(q, float), DECIMALS) + 0.0 for q in (v, i, o))
    if closed and len(v) > 1 and np.allclose(v[0], v[-1]):  # an explicit closing point
        i[0] = i[-1]
        v, i, o = v[:-1], i[:-1], o[:-1]
    bezier = bool(np.any(i) or np.any(o))
    return Ring(v, closed, i if bezier else None, o if bezier else None)


def frame_items(drawing, tolerance: float = TOLERANCE) -> list:
    """``[(layer name, [Item, ...]), ...]`` of one frame's Drawing, bottom first (see the
    module docstring), and the set of paint names dropped."""
    layers, dropped = [], set()
    for layer in drawing.layers:
        items, seen = [], {}
        for item in layer.items:
            paint = {**layer.paint, **item.paint}
            for k in list(paint):
                if k not in PAINT or "url(" in str(paint[k]):
                    dropped.add(f"{k}={paint[k]}" if "url(" in str(paint[k]) else k)
                    del paint[k]
            d = getattr(item, "d", None)
            closed = bool(getattr(item, "closed", True))
            rings = path_rings(d) if d is not None else \
                [Ring(round_points(item.points, tolerance, closed), closed)]
            rings = [r for r in rings if len(r.v)]
            if not rings:
                continue
            data = {k: v for k, v in item.data.items() if k != "chain"}
            key = None
            if "chain" in item.data:
                # a stroke's kind is its points' most common one, which may change from
                # frame to frame; a ribbon's (its side) does not
                side = item.kind if item.kind.startswith("ribbon-") else ""
                base = (int(item.data["chain"]), side, type(item).__name__, len(rings))
                seen[base] = seen.get(base, -1) + 1
                key = base + (seen[base],)
            items.append(Item(key, item.kind, rings, paint, data))
        layers.append((layer.name, items))
    return layers, dropped


def timeline(frames: list, size: tuple, fps: float, dropped=()) -> Timeline:
    """The :class:`Timeline` of ``frames`` (one :func:`frame_items` layer list per frame;
    every frame has the same layers, in order)."""
    n = len(frames)
    names = [name for name, _ in frames[0]] if frames else []
    layers = []
    for li, name in enumerate(names):
        per_frame = [frames[k][li][1] for k in range(n)]
        layers.append(Layer(name, _layer_units(per_frame)))
    warnings = [f"animated output: SVG paint not drawn: {', '.join(sorted(dropped))}"] \
        if dropped else []
    return Timeline(layers, n, tuple(size), float(fps), warnings)


def _layer_units(per_frame: list) -> list:
    """The stacked units of one style layer (``per_frame[k]``: its items in frame k)."""
    units, open_by_key = [], {}
    sequences = []  # per frame: the unit of every item, in drawing order
    switched = None
    for k, items in enumerate(per_frame):
        loose = [it for it in items if it.key is None]
        sig = tuple(it.signature() for it in loose)
        if loose and switched is not None and switched[1] == sig and switched[0].last == k - 1:
            switched[0].last = k
        elif loose:
            switched = (Unit(None, k, k, [loose]), sig)
            units.append(switched[0])
        seq = []
        for it in items:
            if it.key is None:
                u = switched[0]
            else:
                u = open_by_key.get(it.key)
                if u is None or u.last != k - 1:  # new, or back after a gap: a new shape
                    u = Unit(it.key, k, k, [])
                    open_by_key[it.key] = u
                    units.append(u)
                u.last = k
                u.items.append([it])
            if not seq or seq[-1] is not u:
                seq.append(u)
        sequences.append(seq)
    return stack_order(sequences)


def stack_order(sequences: list) -> list:
    """One bottom-to-top order of all units that each frame's sequence (its units in
    drawing order) follows where they do not contradict: a unit not yet placed goes right
    above the one drawn before it in its frame (or at the bottom)."""
    order: list = []
    where: dict = {}
    for seq in sequences:
        last = -1
        for u in seq:
            p = where.get(id(u))
            if p is None:
                p = last + 1
                order.insert(p, u)
                where = {id(x): j for j, x in enumerate(order)} if p < len(order) - 1 else \
                    {**where, id(u): p}
            last = max(last, p)
    return order


def continued_shares(frames: list) -> np.ndarray:
    """(n - 1,) for each frame after the first: the share of its outline length (px)
    drawn by keyed shapes that were drawn in the frame before (the same key in the same
    style layer): how much of the picture continues as the same shapes."""
    out = []
    for before, now in zip(frames, frames[1:]):
        total = kept = 0.0
        for (name, prev_items), (_, items) in zip(before, now):
            had = {it.key for it in prev_items if it.key is not None}
            for it in items:
                length = it.length()
                total += length
                if it.key is not None and it.key in had:
                    kept += length
        out.append(kept / total if total > 0 else 1.0)
    return np.asarray(out)
