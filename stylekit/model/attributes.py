"""The attribute schema: one declaration per curve attribute, which every
:class:`~stylekit.model.curves.Curves` operation follows.

A per-point attribute says how a point *between* two others gets its value (a point
inserted by resampling, a piece cut out of a segment, a point merged onto another
curve), and how values combine where curves are joined; a per-curve attribute says how
it combines when pieces are joined into one curve.  The docs' attribute table
(docs/attributes.md) is generated from :data:`ATTRIBUTES` (``python -m stylekit.docs
--write docs``; a test fails when they differ).

Interpolation rules (``Attribute.interpolate``), for a new point at fraction w of the
segment a -> b (w = 0 is a copy of point a, w = 1 of point b):

``projected``
    computed again from the new world position (``screen``, ``depth``).
``surface``
    the back-references ``face``, ``face2``, ``edge``, ``t``, ``vertex``, ``bary``, as
    one group: the new point is located on the mesh (see :func:`interpolate`), so it
    lies on ``face`` at ``bary``, on ``face2``, and on ``edge`` at ``t``, or says it
    cannot (-1).
``linear``
    a + w (b - a).
``unit``
    linear, then normalised (2D directions).
``owner``
    the value of the point that owns the segment, its end point b: in a chained curve the
    end point belongs to the piece the segment is part of, while the start point may be
    the previous piece's last point.
``end``
    kept at w = 0 and w = 1, -1 in between (curve-graph nodes: only ends are nodes).
``flag``
    True for every new point (``inserted``).

Combination rules (``Attribute.join``): where pieces are joined, the shared point is the
first piece's (``first``); per-curve values are the first piece's (``first``), the OR
of all pieces (``or``), or computed by the joining operation (``computed``).
"""
from __future__ import annotations

import contextlib
import contextvars
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np

POINT, CURVE = "point", "curve"
INTERPOLATIONS = ("projected", "surface", "linear", "unit", "owner", "end", "flag")
JOINS = ("first", "or", "computed")


@dataclass(frozen=True)
class Attribute:
    """One declared attribute.

    :param name: key in ``Curves.attrs`` (per point) or ``Curves.curve_attrs`` (per curve).
    :param per: ``"point"`` (first dimension N) or ``"curve"`` (first dimension C).
    :param shape: trailing shape: ``()``, ``(2,)``, ``(3,)``.
    :param dtype: numpy dtype string (``"f8"``, ``"i8"``, ``"i4"``, ``"i1"``, ``"?"``).
    :param unit: ``px``, ``world``, ``rad``, ``count``, ``bitmask``, ``0..1`` or ``""``.
    :param interpolate: one of :data:`INTERPOLATIONS` (point attributes).
    :param join: one of :data:`JOINS`.
    :param doc: one sentence for the docs' attribute table.
    """

    name: str
    per: str
    shape: tuple
    dtype: str
    unit: str
    interpolate: str
    join: str
    doc: str

    @property
    def fill(self):
        """The value where a curve set lacks the attribute (NaN, -1 or False)."""
        return _fill(np.dtype(self.dtype))

    def shape_text(self) -> str:
        n = "N" if self.per == POINT else "C"
        return f"({n}, {', '.join(map(str, self.shape))})" if self.shape else f"({n},)"


def _pt(name, shape, dtype, unit, interpolate, doc, join="first"):
    return Attribute(name, POINT, shape, dtype, unit, interpolate, join, doc)


def _cv(name, dtype, unit, join, doc):
    return Attribute(name, CURVE, (), dtype, unit, "", join, doc)


#: Every built-in attribute, per point then per curve, in the docs' table order.
ATTRIBUTES: dict = {a.name: a for a in (
    _pt("screen", (2,), "f8", "px", "projected", "projected position (x right, y down)"),
    _pt("depth", (), "f8", "world", "projected", "camera depth zc (> 0 in front)"),
    _pt("face", (), "i8", "", "surface",
        "global face the point lies on, at `bary` (a silhouette's front face); -1 when it "
        "lies on none (see below)"),
    _pt("face2", (), "i8", "", "surface",
        "a second face the point lies on: the other face of its mesh edge, or the other "
        "surface of an intersection; -1: none"),
    _pt("edge", (), "i8", "", "surface", "global mesh edge the point lies on, at `t`; -1: none"),
    _pt("t", (), "f8", "0..1", "surface",
        "position along `edge` from its lower vertex id (NaN without an edge)"),
    _pt("vertex", (), "i8", "", "surface", "global mesh vertex when the point is one, else -1"),
    _pt("bary", (3,), "f8", "", "surface", "barycentric coordinates in `face`"),
    _pt("node", (), "i8", "", "end",
        "curve-graph node at a piece's end (pieces meeting at one node are chained); "
        "-1 elsewhere and at free ends"),
    _pt("visibility", (), "f8", "0..1", "linear",
        "probability the point is visible (`ray`: 1 on visible pieces)"),
    _pt("qi", (), "i4", "count", "owner",
        "quantitative invisibility: surfaces in front of the point (0 = visible); hidden "
        "pieces only with `ray(hidden = on)`"),
    _pt("normal", (2,), "f8", "", "unit",
        "unit 2D normal in screen space (y down), from the orientation stage"),
    _pt("normal_probability", (), "f8", "0..1", "linear",
        "confidence of `normal`'s side"),
    _pt("ribbon_outside", (), "f8", "px", "linear",
        "widest outside ribbon (along +`normal`) the trimming stage allows at the point: "
        "where its width edge meets the medial axis or a curve in front"),
    _pt("ribbon_inside", (), "f8", "px", "linear",
        "widest inside ribbon (along -`normal`) the trimming stage allows at the point"),
    _pt("inserted", (), "?", "", "flag",
        "the point was inserted by resampling (stylize drops such points from constant "
        "strokes: they add nothing to a polyline)"),
    _pt("velocity", (2,), "f8", "px", "linear",
        "screen velocity, px per frame (x right, y down), of the surface point at `face` + "
        "`bary` between the previous and next frame (mesh and camera motion; animations "
        "only)"),
    _pt("speed", (), "f8", "px", "linear",
        "screen speed, px per frame: the length of `velocity` (animations only; a still "
        "reads 0)"),
    _pt("world_velocity", (3,), "f8", "world", "linear",
        "world velocity of the surface point, world units per frame (animations only)"),
    _pt("time", (), "f8", "", "linear",
        "the frame's time in seconds, frame / fps (animations only)"),
    _pt("point_kind", (), "i1", "", "owner",
        "the point's own kind, index into `stylekit.model.kinds.KINDS`: an outline chain "
        "crosses kinds (its curve `kind` is the one most of its points have)"),
    _pt("point_nature", (), "i4", "bitmask", "owner",
        "every kind of the point's own curve (bit i = `KINDS[i]`): what `kind in {...}` "
        "tests on an outline chain, so an outline edge that is a crease too is both"),
    _cv("kind", "i1", "", "first", "primary kind, index into `stylekit.model.kinds.KINDS`"),
    _cv("nature", "i4", "bitmask", "or", "every kind of the curve's edges (bit i = `KINDS[i]`)"),
    _cv("mesh", "i4", "", "first", "mesh index in the scene"),
    _cv("closed", "?", "", "computed", "closed loop (the last point joins the first)"),
    _cv("outline", "?", "", "first",
        "the curve is (part of) the image's outline: the boundary of what the object "
        "covers, chained across kinds and T-junctions by `chain`"),
    _cv("chain", "i8", "", "first",
        "the stroke's identity, kept from frame to frame of an animation where its curve "
        "continues (`chain`; 0, 1, ... in a single render)"),
    _cv("chain_parent", "i8", "", "first",
        "in an animation, the identity (`chain`) of the previous frame's chain this new "
        "chain was split off, -1 for none (`chain`)"),
    _cv("held_length", "f8", "px", "first",
        "the chain's screen length held through frame-to-frame jitter (`chain`: it keeps "
        "the previous frame's while it moves by at most 1.5 px or 15 %); the style "
        "language's `length` of a whole curve"),
    _cv("smooth", "?", "", "first",
        "an interpolated silhouette (`smooth_silhouette`): it lies on the front surface, so "
        "visibility does not ask it to be a depth step"),
)}

#: The back-reference group: located together for every new point.
SURFACE = tuple(n for n, a in ATTRIBUTES.items() if a.interpolate == "surface")
_NONE: Mapping = MappingProxyType({})
#: the plugin attributes of the render running in this context (thread, task): the
#: dispatcher sets it from ``ctx.registry.attributes`` around every stage, as it does the
#: curve kinds, so :func:`lookup` and :func:`declared` see the attributes of the plugins
#: loaded for *that* render and no other registry's; outside a render, none
_ACTIVE: contextvars.ContextVar = contextvars.ContextVar("stylekit_attributes",
                                                        default=_NONE)


def active_attributes() -> Mapping:
    """The plugin attributes (name -> Attribute) of the render running in this context
    (none outside one)."""
    return _ACTIVE.get()


@contextlib.contextmanager
def use_attributes(extra: Mapping | None):
    """Make ``extra`` (a registry's ``attributes``; None: no plugin attributes) what
    :func:`lookup` and :func:`declared` read, inside the ``with`` block and in this context
    only (other threads and managers are not affected)."""
    token = _ACTIVE.set(extra if extra is not None else _NONE)
    try:
        yield extra
    finally:
        _ACTIVE.reset(token)


def declare(attr: Attribute, source: str, extra: dict) -> None:
    """Add a plugin's attribute (an algorithm's ``attributes``) to ``extra``, the plugin
    attributes of one registry.  Declaring a built-in name, or one name twice differently,
    is an error."""
    from stylekit.errors import PluginError
    if attr.interpolate not in INTERPOLATIONS + ("",) or attr.join not in JOINS:
        raise PluginError(f"{source}: attribute '{attr.name}' has an unknown interpolation "
                          f"'{attr.interpolate}' or join '{attr.join}'")
    have = ATTRIBUTES.get(attr.name) or extra.get(attr.name)
    if have is not None and have != attr:
        raise PluginError(f"{source}: attribute '{attr.name}' is already declared "
                          f"differently")
    if attr.name not in ATTRIBUTES:
        extra[attr.name] = attr


def lookup(name: str, values: np.ndarray | None = None, per: str = POINT) -> Attribute:
    """The declaration of ``name`` (built in, or a plugin's of the active registry); an
    undeclared one (an algorithm's private scratch attribute) is treated by its dtype:
    floats linear, everything else ``owner``."""
    a = ATTRIBUTES.get(name) or _ACTIVE.get().get(name)
    if a is not None:
        return a
    dt = np.asarray(values).dtype if values is not None else np.dtype("f8")
    interp = "linear" if np.issubdtype(dt, np.floating) else "owner"
    return Attribute(name, per, np.shape(values)[1:] if values is not None else (), dt.str,
                     "", interp, "first", "")


def declared(extra: Mapping | None = None) -> dict:
    """Built-in and plugin-declared attributes, name -> Attribute: the plugins' of
    ``extra`` (a registry's ``attributes``), or else of the active registry."""
    return {**ATTRIBUTES, **(extra if extra is not None else _ACTIVE.get())}


def _fill(dtype):
    if np.issubdtype(dtype, np.floating):
        return np.nan
    if np.issubdtype(dtype, np.bool_):
        return False
    return -1


# -- interpolation ---------------------------------------------------------------------------

def interpolate(curves, a: np.ndarray, b: np.ndarray, w: np.ndarray, scene=None,
                only=None) -> tuple[np.ndarray, dict]:
    """World positions and attributes of new points at fraction ``w`` of segments a -> b.

    :param curves: the :class:`~stylekit.model.curves.Curves` the segments belong to.
    :param a: (M,) start point index.
    :param b: (M,) end point index (the owner).
    :param w: (M,) fraction in [0, 1]; 0 copies point a exactly, 1 copies point b.
    :param scene: the :class:`~stylekit.model.scene.Scene` (mesh and camera): needed to locate
        new points on the mesh and to project them; without it ``surface`` attributes of
        new points are -1 / NaN and ``projected`` ones are interpolated.
    :param only: attribute names to compute (default: all of ``curves.attrs``).
    :returns: (M, 3) world points and a dict of (M, ...) attributes.

    A new point lies on every face both segment ends lie on (a triangle is convex), so
    its ``face`` is the first of the owner's ``face``, ``face2``, then point a's, on which
    it lies within :data:`~stylekit.geometry.surface.ON_SURFACE` of the scene size, with
    its barycentric coordinates there; ``face2`` the next such face; ``edge``/``t`` the
    owner's or a's edge if it lies on it.  A point on none of them (a segment that
    shortcuts the surface, after clean-up dropped points between) gets ``face = -1``.
    """
    a, b = np.asarray(a, np.int64), np.asarray(b, np.int64)
    w = np.asarray(w, np.float64)
    P = curves.points
    pts = P[a] + w[:, None] * (P[b] - P[a])
    start, end = w == 0.0, w == 1.0
    pts[end] = P[b[end]]  # a + 1 (b - a) can miss b by an ulp
    new = ~(start | end)
    names = list(curves.attrs) if only is None else [n for n in only if n in curves.attrs]
    out = {}
    surface_done = False
    for name in names:
        v = curves.attrs[name]
        rule = lookup(name, v).interpolate
        if rule == "projected" and scene is not None:
            continue  # projected once below
        if rule == "surface":
            if not surface_done:
                out.update(_surface(curves, a, b, w, pts, scene, start, end, new))
                surface_done = True
            continue
        va, vb = v[a], v[b]
        if rule in ("linear", "unit", "projected"):
            ww = w.reshape((-1,) + (1,) * (v.ndim - 1))
            r = va + ww * (vb - va)
            if rule == "unit":
                n = np.linalg.norm(r, axis=-1, keepdims=True)
                r = np.where(n > 0, r / np.where(n > 0, n, 1.0), va)
            out[name] = r
        elif rule == "end":
            out[name] = np.where(start, va, np.where(end, vb, -1))
        elif rule == "flag":
            out[name] = np.where(start, va, np.where(end, vb, True))
        else:  # owner
            out[name] = np.where(start.reshape((-1,) + (1,) * (v.ndim - 1)), va, vb)
    if scene is not None and ("screen" in names or "depth" in names):
        out["screen"], out["depth"] = scene.camera.project(pts)
    return pts, {k: out[k] for k in names if k in out}


def _locate_new(curves, a, b, w, pts, scene, idx, face, face2, edge, t, bary) -> None:
    """Back-references of new points (rows ``idx`` of the output arrays, filled in place).

    Per segment first: when both its ends lie on a candidate face (a triangle is convex),
    every point between lies on it, with barycentric coordinates linear along the segment
    (exact: they are affine in the position); the same for a mesh edge and ``t``.  Only
    the points of segments whose ends share no face are located one by one."""
    from stylekit.geometry.surface import (edges_holding, faces_holding, first_two, locate_face)
    at, n = curves.attrs, curves.n_points
    f1, f2 = at["face"], at.get("face2", np.full(n, -1))
    useg, inv = np.unique(a * n + b, return_inverse=True)
    inv = inv.ravel()
    sa, sb = useg // n, useg % n
    cands = np.stack([f1[sb], f2[sb], f1[sa], f2[sa]], axis=1)
    P = curves.points
    on_a, bary_a = faces_holding(scene, P[sa], cands)
    on_b, bary_b = faces_holding(scene, P[sb], cands)
    first, second = first_two(on_a & on_b, cands)
    rows = np.arange(len(useg))
    fc = np.maximum(first, 0)
    ww = w[:, None]
    ba, bb = bary_a[rows, fc][inv], bary_b[rows, fc][inv]
    ok = (first >= 0)[inv]
    face[idx] = np.where(ok, cands[rows, fc][inv], -1)
    bary[idx] = np.where(ok[:, None], ba + ww * (bb - ba), np.nan)
    face2[idx] = np.where(ok & (second >= 0)[inv], cands[rows, np.maximum(second, 0)][inv], -1)
    lone = np.flatnonzero(~ok)
    if len(lone):  # no face holds both ends: each point on its own
        r = idx[lone]
        face[r], bary[r], face2[r] = locate_face(scene, pts[lone], cands[inv[lone]])
    if "edge" not in at:
        edge[idx], t[idx] = -1, np.nan
        return
    ecand = np.stack([at["edge"][sb], at["edge"][sa]], axis=1)
    eon_a, t_a = edges_holding(scene, P[sa], ecand)
    eon_b, t_b = edges_holding(scene, P[sb], ecand)
    efirst, _ = first_two(eon_a & eon_b, ecand)
    ec = np.maximum(efirst, 0)
    eok = (efirst >= 0)[inv]
    ta, tb = t_a[rows, ec][inv], t_b[rows, ec][inv]
    edge[idx] = np.where(eok, ecand[rows, ec][inv], -1)
    t[idx] = np.where(eok, ta + w * (tb - ta), np.nan)
    # a segment along no edge can still touch one at a point (rare): not worth a search


def _surface(curves, a, b, w, pts, scene, start, end, new) -> dict:
    """The back-reference group of new points (see :func:`interpolate`)."""
    at = curves.attrs
    m = len(a)
    out = {}
    pick = [np.where(start, a, b)]  # the copied point for w in {0, 1}

    def copy(name, fill):
        v = at.get(name)
        if v is None:
            return np.full((m,) + (3,) * (name == "bary"), fill)
        return v[pick[0]].copy()
    face, face2 = copy("face", -1), copy("face2", -1)
    edge, t, vertex, bary = copy("edge", -1), copy("t", np.nan), copy("vertex", -1), \
        copy("bary", np.nan)
    idx = np.flatnonzero(new)
    if len(idx):
        vertex[idx] = -1
        if scene is None or "face" not in at:
            face[idx], face2[idx], edge[idx], t[idx], bary[idx] = -1, -1, -1, np.nan, np.nan
        else:
            _locate_new(curves, a[idx], b[idx], w[idx], pts[idx], scene, idx,
                        face, face2, edge, t, bary)
    for name, v in (("face", face), ("face2", face2), ("edge", edge), ("t", t),
                    ("vertex", vertex), ("bary", bary)):
        if name in at:
            out[name] = v.astype(at[name].dtype, copy=False)
    return out
