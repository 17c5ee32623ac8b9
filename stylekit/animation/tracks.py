"""The frames of an animation as shapes that last: what the one-file animated outputs
(:mod:`~stylekit.animation.lottie`, :mod:`~stylekit.animation.svganim`) are written from.

Every frame's :class:`~stylekit.model.drawing.Drawing` is reduced to :class:`Item` records
as it is rendered (:func:`frame_items`): rings of points rounded to 0.01 px, polylines
and straight rings thinned by Douglas-Peucker (shapely) within :data:`TOLERANCE` px,
the paint with the layer's paint inherited (as SVG does).  An item drawn from a chain
(``data-chain``, the identity of ``stylekit.plugins.chaining.tracking``) has a key: its
chain, its ribbon side, primitive, and its ordinal among the items of that chain with
those in its layer.  The pieces of one chain and side that share one opaque paint are
one item of several rings (a ribbon that trimming cuts differently from frame to frame
stays one shape); other pieces are matched to the frame before's by where they lie
(:func:`link_pieces`), and a chain split off another (``chain_parent``) is drawn in
that chain's shape (:func:`adopt_splits`).  Items of consecutive frames with one key
are one :class:`Unit` (a shape whose path changes per frame; born at its first frame,
gone after its last); items without a key (region fills, hatching) are the layer's
per-frame content, one unit for each run of consecutive frames whose content is
identical (frame switching, nothing repeated).

Within a style layer the units are stacked in one order that every frame's drawing
order follows where it can (:func:`stack_order`: each new unit goes right above the
unit drawn before it in its first frame).
"""
from __future__ import annotations

import re
from dataclasses import dataclass, field, replace

import numpy as np
import shapely

#: px: points of a polyline whose removal moves it by less than this are dropped
TOLERANCE = 0.05
#: decimals of every coordinate written (0.01 px)
DECIMALS = 2
#: px: pieces of one chain are compared at samples this far apart along them ...
PIECE_STEP = 2.0
#: ... a sample within this many px of a piece of the frame before lies on it (a frame's
#: motion moves the outline a few px; pieces of one chain lie far apart along it) ...
PIECE_RADIUS = 10.0
#: ... and two pieces continue each other when this share of the shorter lies on the other
PIECE_SHARE = 0.25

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
    #: the identity of the chain this item's chain was split off (``chain_parent``)
    parent: int | None = None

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


def result_items(result, tolerance: float = TOLERANCE) -> tuple:
    """:func:`frame_items` of a :class:`~stylekit.pipeline.FrameResult`: its drawing,
    with the ``chain_parent`` of its chains (the chaining stage's)."""
    chains = result.stages.get("chaining") if result.stages else None
    parents = {}
    if chains is not None and "chain_parent" in chains.curve_attrs:
        ids, par = chains.curve_attrs["chain"], chains.curve_attrs["chain_parent"]
        parents = {int(a): int(b) for a, b in zip(ids[par >= 0], par[par >= 0])}
    return frame_items(result.drawing, tolerance, parents)


def frame_items(drawing, tolerance: float = TOLERANCE, parents=None) -> tuple:
    """``[(layer name, [Item, ...]), ...]`` of one frame's Drawing, bottom first (see the
    module docstring), and the set of paint names dropped.  ``parents``: chain identity
    -> the identity it was split off (:func:`result_items`)."""
    parents = parents or {}
    layers, dropped = [], set()
    for layer in drawing.layers:
        items = []
        for item in layer.items:
            paint = {**layer.paint, **item.paint}
            for k in list(paint):
                if k not in PAINT or "url(" in str(paint[k]):
                    dropped.add(f"{k}={paint[k]}" if "url(" in str(paint[k]) else k)
                    del paint[k]
            d = getattr(item, "d", None)
            closed = bool(getattr(item, "closed", True))
            rings = [r if r.i is not None else  # straight rings are thinned too
                     Ring(round_points(r.v, tolerance, r.closed), r.closed)
                     for r in path_rings(d)] if d is not None else \
                [Ring(round_points(r, tolerance, closed), closed)
                 for r in [item.points, *getattr(item, "holes", ())]]
            rings = [r for r in rings if len(r.v)]
            if not rings:
                continue
            data = {k: v for k, v in item.data.items() if k != "chain"}
            key = parent = None
            if "chain" in item.data:
                # a stroke's kind is its points' most common one, which may change from
                # frame to frame; a ribbon's (its side) does not
                side = item.kind if item.kind.startswith("ribbon-") else ""
                key = (int(item.data["chain"]), side, type(item).__name__)
                parent = parents.get(key[0])
            items.append(Item(key, item.kind, rings, paint, data, parent))
        layers.append((layer.name, _pieces_together(items)))
    return layers, dropped


def _opaque(paint: dict) -> bool:
    return all(float(paint.get(k, 1)) >= 1 for k in ("opacity", "fill-opacity",
                                                     "stroke-opacity"))


def _pieces_together(items: list) -> list:
    """The keyed items of one layer and frame with an ordinal added to their key; the
    pieces of one chain and side drawn with one opaque paint (a ribbon cut by trimming,
    a stroke cut by a selection) become one item of several rings, in the place of its
    first piece, so the chain is one shape however it is cut (keyed ``(..., 0)``)."""
    groups: dict = {}
    for it in items:
        if it.key is not None and it.key[2] in ("Path", "Polygon"):
            groups.setdefault(it.key, []).append(it)
    merged = {}
    for pieces in groups.values():
        paint = pieces[0].paint
        if len(pieces) > 1 and _opaque(paint) and all(p.paint == paint for p in pieces):
            first = pieces[0]
            merged[id(first)] = replace(first, rings=[r for p in pieces for r in p.rings])
            merged.update({id(p): None for p in pieces[1:]})
    out, seen = [], {}
    for it in items:
        it = merged.get(id(it), it)
        if it is None:
            continue
        if it.key is not None:
            seen[it.key] = seen.get(it.key, -1) + 1
            it = replace(it, key=it.key + (seen[it.key],))
        out.append(it)
    return out


def _samples(items: list, step: float) -> tuple:
    """Points every ``step`` px along the rings of ``items`` (vertices included) and the
    item each belongs to."""
    pts, owner = [], []
    for j, it in enumerate(items):
        for r in it.rings:
            v = np.vstack([r.v, r.v[:1]]) if r.closed else r.v
            if len(v) < 2:
                pts.append(v)
                owner.append(np.full(len(v), j))
                continue
            seg = v[1:] - v[:-1]
            m = np.maximum(np.ceil(np.linalg.norm(seg, axis=1) / step), 1).astype(int)
            which = np.repeat(np.arange(len(seg)), m)
            t = (np.arange(len(which)) - (np.cumsum(m) - m)[which]) / m[which]
            pts.append(v[which] + t[:, None] * seg[which])
            owner.append(np.full(len(which), j))
    if not pts:
        return np.zeros((0, 2)), np.zeros(0, int)
    return np.vstack(pts), np.concatenate(owner)


def _match_pieces(prev: list, cur: list) -> list:
    """For each of ``cur`` (pieces of one chain, side and primitive in one frame), the
    index of the piece of ``prev`` (the frame before) it continues, or -1: pairs one to
    one, most shared first, sharing at least :data:`PIECE_SHARE` of the shorter (shared:
    the samples of a current piece within :data:`PIECE_RADIUS` px of the previous
    piece)."""
    from scipy.spatial import cKDTree
    out = [-1] * len(cur)
    a, a_of = _samples(prev, PIECE_STEP)
    b, b_of = _samples(cur, PIECE_STEP)
    if len(a) == 0 or len(b) == 0:
        return out
    d, j = cKDTree(a).query(b, distance_upper_bound=PIECE_RADIUS)
    hit = np.isfinite(d)
    pairs = {}
    for p, c in zip(a_of[j[hit]].tolist(), b_of[hit].tolist()):
        pairs[(p, c)] = pairs.get((p, c), 0) + 1
    size_p = np.bincount(a_of, minlength=len(prev))
    size_c = np.bincount(b_of, minlength=len(cur))
    used = set()
    for (p, c), n in sorted(pairs.items(), key=lambda kv: (-kv[1], kv[0])):
        if p in used or out[c] >= 0 or n < PIECE_SHARE * min(size_p[p], size_c[c]):
            continue
        used.add(p)
        out[c] = p
    return out


def ring_slots(items: list) -> list:
    """Where each ring of a shape goes over its frames (``items``: its item in each
    frame): ``slots[k][s]`` is the ring in slot ``s`` (one Lottie path) in frame ``k``, or
    None.  A ring takes the slot of the ring of the frame before it continues
    (``_match_pieces``), else a free slot whose largest ring so far is the smallest
    at least as large as it (or the largest free one, else a new slot): a slot keeps one
    piece as long as it can, and its vertex count grows little (see
    :func:`stylekit.animation.lottie.bezier`)."""
    slots: list = []
    most: list = []  # the largest vertex count each slot has held
    prev: list = []
    for item in items:
        rings = item.rings
        now = [None] * len(most)
        if prev and rings:
            alive = [s for s, r in enumerate(prev) if r is not None]
            match = _match_pieces([_One([prev[s]]) for s in alive], [_One([r]) for r in rings])
        else:
            alive, match = [], [-1] * len(rings)
        rest = []
        for r, m in zip(rings, match):
            if m >= 0:
                now[alive[m]] = r
            else:
                rest.append(r)
        for r in sorted(rest, key=lambda r: -len(r.v)):
            free = [s for s in range(len(now)) if now[s] is None]
            fits = [s for s in free if most[s] >= len(r.v)]
            if fits:
                s = min(fits, key=lambda s: (most[s], s))
            elif free:
                s = max(free, key=lambda s: (most[s], -s))
            else:
                now.append(None)
                most.append(0)
                s = len(now) - 1
            now[s] = r
        for s, r in enumerate(now):
            if r is not None:
                most[s] = max(most[s], len(r.v))
        slots.append(now)
        prev = now
    width = len(most)
    return [row + [None] * (width - len(row)) for row in slots]


@dataclass
class _One:
    """A stand-in item of one ring (for ``_match_pieces``)."""

    rings: list


def link_pieces(frames: list) -> list:
    """``frames`` (:func:`frame_items` output) with the ordinals in the keys of a chain's
    pieces matched from frame to frame by where they are (``_match_pieces``), not by
    their order: a chain whose ribbon is cut into more pieces in one frame keeps its long
    piece as the same shape.  A piece that continues none takes the next ordinal unused
    by its chain so far."""
    out, nxt = [], {}
    prev_groups: dict = {}
    for layers in frames:
        new_layers, groups_now = [], {}
        for li, (name, items) in enumerate(layers):
            groups: dict = {}
            for it in items:
                if it.key is not None:
                    groups.setdefault((li,) + it.key[:-1], []).append(it)
            renamed = {}
            for base, pieces in groups.items():
                before = prev_groups.get(base, [])
                if len(pieces) == 1 and len(before) == 1:
                    match = [0]
                elif before:
                    match = _match_pieces(before, pieces)
                else:
                    match = [-1] * len(pieces)
                for it, m in zip(pieces, match):
                    if m >= 0:
                        ordinal = before[m].key[-1]
                    else:
                        ordinal = nxt.get(base, 0)
                    nxt[base] = max(nxt.get(base, 0), ordinal + 1)
                    renamed[id(it)] = replace(it, key=base[1:] + (ordinal,))
                groups_now[base] = [renamed[id(it)] for it in pieces]
            new_layers.append((name, [renamed.get(id(it), it) for it in items]))
        out.append(new_layers)
        prev_groups = groups_now
    return out


def _paint_key(it) -> tuple:
    return tuple(sorted(it.paint.items()))


def adopt_splits(frames: list) -> list:
    """``frames`` (:func:`link_pieces` output) with a chain split off another
    (``chain_parent``: the tracking keeps the identity in the larger piece) drawn as part
    of that chain's shape of the frame before, when it has one of the same side,
    primitive and opaque paint: the piece is more of the old shape, not a new one.  A
    chain adopted once stays with that shape."""
    alias: dict = {}  # (layer, chain) -> the chain whose shape it is drawn in
    out = []
    for k, layers in enumerate(frames):
        new_layers = []
        for li, (name, items) in enumerate(layers):
            prev = {it.key: it for it in out[k - 1][li][1] if it.key is not None} if k \
                else {}
            now = []
            for it in items:
                if it.key is not None and (li, it.key[0]) in alias:
                    it = replace(it, key=(alias[(li, it.key[0])],) + it.key[1:])
                elif it.key is not None and it.key not in prev and it.parent is not None:
                    host = (alias.get((li, it.parent), it.parent),) + it.key[1:-1] + (0,)
                    was = prev.get(host)
                    if was is not None and _opaque(it.paint) and was.paint == it.paint:
                        alias[(li, it.key[0])] = host[0]
                        it = replace(it, key=host)
                now.append(it)
            new_layers.append((name, _merge_same_keys(now)))
        out.append(new_layers)
    return out


def _merge_same_keys(items: list) -> list:
    """Items of one key (an adopted chain and its shape's) as one, in the first's place."""
    first: dict = {}
    out = []
    for it in items:
        if it.key is not None and it.key in first:
            j = first[it.key]
            out[j] = replace(out[j], rings=out[j].rings + it.rings)
            continue
        if it.key is not None:
            first[it.key] = len(out)
        out.append(it)
    return out


def timeline(frames: list, size: tuple, fps: float, dropped=()) -> Timeline:
    """The :class:`Timeline` of ``frames`` (one :func:`frame_items` layer list per frame;
    every frame has the same layers, in order), pieces linked (:func:`link_pieces`)."""
    frames = adopt_splits(link_pieces(frames))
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
    drawn by keyed shapes that were drawn in the frame before (the same key, pieces
    linked and splits adopted as :func:`timeline` does, in the same style layer): how
    much of the picture continues as the same shapes."""
    frames = adopt_splits(link_pieces(frames))
    out = []
    for before, now in zip(frames, frames[1:]):
        total = kept = 0.0
        for (_, prev_items), (_, items) in zip(before, now):
            had = {it.key for it in prev_items if it.key is not None}
            for it in items:
                length = it.length()
                total += length
                if it.key is not None and it.key in had:
                    kept += length
        out.append(kept / total if total > 0 else 1.0)
    return np.asarray(out)
