"""Struct-of-arrays polylines with per-point and per-curve attributes.

A :class:`Curves` holds C polylines with N points in total.  Curve ``i`` is the point
range ``offsets[i]:offsets[i+1]`` (CSR layout).  ``points`` are world positions; every
other per-point quantity lives in ``attrs`` (first dimension N), every per-curve one in
``curve_attrs`` (first dimension C).  Stages read attributes and add attributes; the
README's attribute table lists each one with its unit.

Every attribute is declared once in :mod:`stylekit.attributes` (shape, dtype, unit, how it
interpolates along a curve and combines where curves join); every operation here follows
those declarations.  The README's attribute table is generated from them.
"""
from __future__ import annotations

import contextlib
import contextvars
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from .attributes import interpolate, lookup

#: The built-in curve kinds, in DESIGN.md's SVG tagging vocabulary.  The order is also the
#: priority when one mesh edge has several natures (a cube edge is a silhouette and a
#: crease: it is drawn once, tagged with the first kind the layer selects).
BUILTIN_KINDS = (
    "silhouette", "border", "crease", "intersection", "material", "isophote",
    "shadow-boundary", "cast-shadow", "suggestive", "ribbon-inside", "ribbon-outside",
)
#: How many kinds there can be in all: ``nature`` is an int32 bitmask and its sign bit is
#: not used (``1 << 31`` does not fit an int32), so 31, of which 11 are built in.
MAX_KINDS = 31
#: A kind name: lowercase words joined by single hyphens (a style's ``{...}`` tag).
KIND_NAME = re.compile(r"[a-z][a-z0-9]*(-[a-z0-9]+)*")
#: data-kind tags the drawing uses for things that are not curves; no plugin may take them
RESERVED_KINDS = frozenset({"region"})


@dataclass(frozen=True)
class Kind:
    """A curve kind a plugin adds, declared on the algorithm that emits it
    (``Algorithm(kinds=(Kind("ridge", "..."),))``).

    :param name: the name styles select (``kind in {ridge}``) and SVG paths carry as
        ``data-kind``; lowercase words joined by hyphens, not a built-in kind.
    :param doc: one sentence: what the curves are (``stylekit plugins`` shows it).
    :param source: filled in by the registry: the plugin that declared it.
    """

    name: str
    doc: str
    source: str = field(default="", compare=False)


class KindTable(Sequence):
    """The curve kinds of one registry, as an immutable sequence of names: the built-in
    kinds at their fixed indices, then every plugin kind sorted by name (so a kind's index
    depends on which plugins are loaded, never on the order they loaded in).  ``kind`` is
    an index into it and bit ``i`` of ``nature`` is ``table[i]``.

    :param extra: the plugins' :class:`Kind` records (at most ``MAX_KINDS - 11``).
    """

    def __init__(self, extra=()):
        extra = sorted(extra, key=lambda k: k.name)
        self.names = BUILTIN_KINDS + tuple(k.name for k in extra)
        self.code = {k: i for i, k in enumerate(self.names)}
        #: name -> :class:`Kind` of every plugin kind
        self.plugin_kinds = {k.name: k for k in extra}

    def __getitem__(self, i):
        return self.names[i]

    def __len__(self) -> int:
        return len(self.names)

    def __iter__(self):
        return iter(self.names)

    def __contains__(self, name) -> bool:
        return name in self.code

    def __eq__(self, other) -> bool:
        if isinstance(other, (KindTable, _ActiveKinds)):
            return self.names == tuple(other)
        return self.names == other if isinstance(other, tuple) else NotImplemented

    def __hash__(self) -> int:
        return hash(self.names)

    def __repr__(self) -> str:
        return f"KindTable{self.names!r}"

    def index(self, name, *args) -> int:
        """The index of kind ``name`` (ValueError when it is not a kind)."""
        return self.names.index(name, *args)

    def bit(self, name: str) -> int:
        """The ``nature`` bit of kind ``name``."""
        try:
            return 1 << self.code[name]
        except KeyError:
            raise KeyError(f"unknown curve kind {name!r} (kinds: {', '.join(self.names)}; a "
                           f"plugin's kind exists only while that plugin is loaded)") from None

    def doc(self, name: str) -> str:
        """One sentence on kind ``name``: the plugin's doc, or the built-in one."""
        if name in self.plugin_kinds:
            return self.plugin_kinds[name].doc
        from .dsl.names import KIND_DOCS
        return KIND_DOCS[name]


BUILTIN_TABLE = KindTable()
#: the kind table of the render running in this context (thread, task): the dispatcher
#: sets it from ``ctx.registry.kinds`` around every stage, so code without a registry at
#: hand (:data:`KINDS`, :func:`kind_bit`, :func:`kind_curve_attrs`) sees the kinds of the
#: plugins loaded for *that* render; outside a render, the built-ins
_ACTIVE: contextvars.ContextVar = contextvars.ContextVar("stylekit_kinds",
                                                        default=BUILTIN_TABLE)


def active_kinds() -> KindTable:
    """The :class:`KindTable` of the render running in this context (the built-ins
    outside one)."""
    return _ACTIVE.get()


@contextlib.contextmanager
def use_kinds(table: KindTable | None):
    """Make ``table`` (a registry's ``kinds``; None: the built-ins) what :data:`KINDS`,
    :func:`kind_bit` and :func:`kind_curve_attrs` read, inside the ``with`` block and in
    this context only (other threads and managers are not affected)."""
    token = _ACTIVE.set(table if table is not None else BUILTIN_TABLE)
    try:
        yield table
    finally:
        _ACTIVE.reset(token)


class _ActiveKinds(Sequence):
    """:data:`KINDS`: a live view of :func:`active_kinds` that behaves like the tuple it
    once was (``KINDS[i]``, ``in``, iteration, ``len``, ``index``)."""

    def __getitem__(self, i):
        return _ACTIVE.get().names[i]

    def __len__(self) -> int:
        return len(_ACTIVE.get().names)

    def __iter__(self):
        return iter(_ACTIVE.get().names)

    def __contains__(self, name) -> bool:
        return name in _ACTIVE.get().code

    def index(self, name, *args) -> int:
        return _ACTIVE.get().names.index(name, *args)

    def __eq__(self, other) -> bool:
        return _ACTIVE.get() == other

    def __hash__(self) -> int:
        return hash(_ACTIVE.get().names)

    def __repr__(self) -> str:
        return repr(_ACTIVE.get().names)

    def __reduce__(self):
        return (tuple, (_ACTIVE.get().names,))  # pickles as the names it holds now


class _ActiveCodes(Mapping):
    """:data:`KIND_CODE`: kind name -> index in the active table (a live view)."""

    def __getitem__(self, name) -> int:
        return _ACTIVE.get().code[name]

    def __iter__(self):
        return iter(_ACTIVE.get().code)

    def __len__(self) -> int:
        return len(_ACTIVE.get().code)

    def __reduce__(self):
        return (dict, (dict(_ACTIVE.get().code),))


#: Every curve kind of the running render: the built-ins (:data:`BUILTIN_KINDS`, fixed
#: indices) then the loaded plugins' kinds by name; outside a render, the built-ins.  Code
#: holding a registry may read ``registry.kinds`` (a :class:`KindTable`) instead.
KINDS = _ActiveKinds()
#: kind name -> index into :data:`KINDS` (the same live view)
KIND_CODE = _ActiveCodes()


def kind_bit(kind: str) -> int:
    """The ``nature`` bit of a kind name (of the running render's kinds)."""
    return _ACTIVE.get().bit(kind)


def needs_depth_step(curves: "Curves") -> np.ndarray:
    """(C,) bool: curves that visibility must also confirm as a depth step -- face-normal
    silhouettes that are nothing else (not also a crease or border).  A smooth silhouette
    (``smooth`` curve attribute) lies on the front surface inside the faces, not at the
    depth step, so it is exempt."""
    nature = curves.curve_attrs.get("nature", np.zeros(curves.n_curves, np.int32))
    smooth = curves.curve_attrs.get("smooth", np.zeros(curves.n_curves, bool))
    return (nature == kind_bit("silhouette")) & ~smooth


def kind_curve_attrs(kind: str, mesh: np.ndarray) -> dict:
    """Per-curve ``kind``, ``nature``, ``mesh`` and ``closed`` for generator output: C
    open curves of one kind, on the given (C,) meshes."""
    n = len(mesh)
    bit = kind_bit(kind)  # an unknown kind fails here, naming the kinds there are
    return {"kind": np.full(n, bit.bit_length() - 1, np.int8),
            "nature": np.full(n, bit, np.int32),
            "mesh": np.asarray(mesh, np.int32), "closed": np.zeros(n, bool)}


@dataclass
class Curves:
    """C polylines, N points, CSR offsets (see the module docstring for attributes).

    :param points: (N, 3) float64 world positions.
    :param offsets: (C + 1,) int64, ``offsets[0] == 0`` and ``offsets[-1] == N``.
    :param attrs: per-point arrays, first dimension N.
    :param curve_attrs: per-curve arrays, first dimension C.
    """

    points: np.ndarray
    offsets: np.ndarray
    attrs: dict = field(default_factory=dict)
    curve_attrs: dict = field(default_factory=dict)

    def __post_init__(self):
        self.points = np.asarray(self.points, dtype=np.float64).reshape(-1, 3)
        self.offsets = np.asarray(self.offsets, dtype=np.int64)

    # -- sizes -----------------------------------------------------------------------------
    @property
    def n_points(self) -> int:
        return len(self.points)

    @property
    def n_curves(self) -> int:
        return len(self.offsets) - 1

    def __len__(self) -> int:
        return self.n_curves

    def sizes(self) -> np.ndarray:
        """(C,) number of points of each curve."""
        return np.diff(self.offsets)

    def curve_of_point(self) -> np.ndarray:
        """(N,) index of the curve each point belongs to."""
        return np.repeat(np.arange(self.n_curves), self.sizes())

    def kinds(self, table: "KindTable | None" = None) -> list:
        """Kind name of each curve.

        :param table: the kinds the curves were made with (a registry's ``kinds``);
            default: those of the running render (:data:`KINDS`)."""
        names = (table if table is not None else _ACTIVE.get()).names
        return [names[k] for k in self.curve_attrs.get("kind", np.zeros(0, np.int8))]

    # -- construction ----------------------------------------------------------------------
    @classmethod
    def empty(cls) -> "Curves":
        """No curves."""
        return cls(np.zeros((0, 3)), np.zeros(1, np.int64))

    @classmethod
    def from_segments(cls, a: np.ndarray, b: np.ndarray, attrs_a: dict, attrs_b: dict,
                      curve_attrs: dict) -> "Curves":
        """Two-point curves a[i] -> b[i], with per-end attributes and per-curve attributes."""
        n = len(a)
        pts = np.empty((2 * n, 3))
        pts[0::2], pts[1::2] = a, b
        attrs = {}
        for k in attrs_a:
            va, vb = np.asarray(attrs_a[k]), np.asarray(attrs_b[k])
            out = np.empty((2 * n,) + va.shape[1:], dtype=np.result_type(va, vb))
            out[0::2], out[1::2] = va, vb
            attrs[k] = out
        return cls(pts, np.arange(0, 2 * n + 1, 2, dtype=np.int64), attrs, dict(curve_attrs))

    @staticmethod
    def concat(parts: list) -> "Curves":
        """Concatenate curve sets; attributes missing from a part are filled (-1 / 0 / nan)."""
        parts = [p for p in parts if p.n_curves]
        if not parts:
            return Curves.empty()
        if len(parts) == 1:
            return parts[0]

        def merged(getter, sizer):
            names = []
            for p in parts:
                names += [k for k in getter(p) if k not in names]
            out = {}
            for k in names:
                ref = next(getter(p)[k] for p in parts if k in getter(p))
                chunks = []
                for p in parts:
                    if k in getter(p):
                        chunks.append(getter(p)[k])
                    else:
                        chunks.append(np.full((sizer(p),) + ref.shape[1:],
                                              lookup(k, ref).fill, dtype=ref.dtype))
                out[k] = np.concatenate(chunks)
            return out

        offs = [np.zeros(1, np.int64)]
        base = 0
        for p in parts:
            offs.append(p.offsets[1:] + base)
            base += p.n_points
        return Curves(np.concatenate([p.points for p in parts]), np.concatenate(offs),
                      merged(lambda p: p.attrs, lambda p: p.n_points),
                      merged(lambda p: p.curve_attrs, lambda p: p.n_curves))

    def select_curves(self, keep: np.ndarray) -> "Curves":
        """The curves where ``keep`` (C,) is True (or the given curve indices), in order."""
        idx = np.flatnonzero(keep) if np.asarray(keep).dtype == bool else np.asarray(keep)
        sizes = self.sizes()[idx]
        starts = self.offsets[idx]
        point_idx = _ranges(starts, sizes)
        return Curves(self.points[point_idx], np.r_[0, np.cumsum(sizes)].astype(np.int64),
                      {k: v[point_idx] for k, v in self.attrs.items()},
                      {k: v[idx] for k, v in self.curve_attrs.items()})

    def gather(self, point_idx: np.ndarray, sizes: np.ndarray, curve_idx: np.ndarray) -> "Curves":
        """New curves made of ``points[point_idx]`` split into runs of ``sizes``; curve
        attributes are taken from ``curve_idx`` (C',)."""
        return Curves(self.points[point_idx], np.r_[0, np.cumsum(sizes)].astype(np.int64),
                      {k: v[point_idx] for k, v in self.attrs.items()},
                      {k: v[curve_idx] for k, v in self.curve_attrs.items()})

    def resample(self, step: float, scene) -> "Curves":
        """Insert points so no segment is longer than ``step`` px on screen.

        New points are interpolated in world space (a straight 3D segment projects to a
        straight 2D one) and get every attribute by its declared rule
        (:func:`stylekit.attributes.interpolate`): ``screen`` and ``depth`` projected,
        back-references located on the mesh, ``inserted`` True.

        :param step: px (> 0).
        :param scene: the Scene (camera and mesh).
        """
        s = self.attrs["screen"]
        cid = self.curve_of_point()
        seg_len = np.linalg.norm(np.diff(s, axis=0), axis=1)
        inside = cid[1:] == cid[:-1]
        extra = np.where(inside & np.isfinite(seg_len),
                         np.maximum(np.ceil(seg_len / step) - 1, 0), 0).astype(np.int64)
        extra = np.minimum(extra, 4096)
        if not extra.any():
            return self
        reps = np.r_[extra + 1, 1]  # point i is followed by extra[i] new points
        src = np.repeat(np.arange(self.n_points), reps)
        first = np.r_[0, np.cumsum(reps)[:-1]]
        k = np.arange(len(src)) - np.repeat(first, reps)
        frac = k / np.repeat(np.r_[extra, 0] + 1, reps)
        nxt = np.minimum(src + 1, self.n_points - 1)
        attrs = dict(self.attrs)
        attrs.setdefault("inserted", np.zeros(self.n_points, bool))
        pts, attrs = interpolate(Curves(self.points, self.offsets, attrs), src, nxt, frac,
                                 scene)
        sizes = np.bincount(np.repeat(cid, reps), minlength=self.n_curves)
        return Curves(pts, np.r_[0, np.cumsum(sizes)].astype(np.int64), attrs,
                      dict(self.curve_attrs))

    def screen_lengths(self) -> np.ndarray:
        """(C,) projected length of each curve, px (needs the ``screen`` attribute)."""
        s = self.attrs["screen"]
        seg = np.linalg.norm(np.diff(s, axis=0), axis=1)
        cid = self.curve_of_point()
        inside = cid[1:] == cid[:-1]
        return np.bincount(cid[1:][inside], weights=seg[inside], minlength=self.n_curves)


def _ranges(starts: np.ndarray, sizes: np.ndarray) -> np.ndarray:
    """Concatenation of ``arange(s, s + n)`` for each start s and size n, vectorised."""
    sizes = np.asarray(sizes, dtype=np.int64)
    total = int(sizes.sum())
    if total == 0:
        return np.zeros(0, np.int64)
    ends = np.cumsum(sizes)
    shift = np.repeat(np.asarray(starts, np.int64) - (ends - sizes), sizes)
    return np.arange(total, dtype=np.int64) + shift
