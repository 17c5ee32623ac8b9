"""Curve kinds: the built-in ones, the kinds plugins add, and the table each render uses.

A curve's ``kind`` is an index into a :class:`KindTable` and its ``nature`` a bitmask
over it.  Each registry has its own table (built-ins at fixed indices, then plugin kinds
by name); the dispatcher makes the running render's table the one :data:`KINDS`,
:func:`kind_bit` and :func:`kind_curve_attrs` read (:func:`use_kinds`), so code without a
registry at hand sees the kinds of the plugins loaded for that render.
"""
from __future__ import annotations

import contextlib
import contextvars
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

#: The built-in curve kinds, in DESIGN.md's SVG tagging vocabulary.  The order is also the
#: priority when one mesh edge has several natures (a cube edge is a silhouette and a
#: crease: it is drawn once, tagged with the first kind the layer selects).
BUILTIN_KINDS = (
    "silhouette", "border", "crease", "intersection", "material", "isophote",
    "shadow-boundary", "cast-shadow", "suggestive", "ribbon-inside", "ribbon-outside",
)
#: what each curve kind is and which contour generator makes it
KIND_DOCS = {
    "silhouette": "visual contour (`silhouette`, `smooth_silhouette`)",
    "border": "open boundary edges (`border`)",
    "crease": "sharp edges by dihedral angle (`crease`)",
    "intersection": "where surfaces cross (`intersection`)",
    "material": "edges between materials or objects (`material`)",
    "isophote": "n.l = value (`isophote`)",
    "shadow-boundary": "the adjusted self-shadow boundary (`shadow_boundary`)",
    "cast-shadow": "outlines of cast shadows (`cast_shadow`)",
    "suggestive": "suggestive contours (`suggestive`)",
    "ribbon-inside": "the tag of an inside ribbon polygon (a `ribbon inside` statement)",
    "ribbon-outside": "the tag of an outside ribbon polygon (a `ribbon outside` statement)",
}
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


def kind_curve_attrs(kind: str, mesh: np.ndarray) -> dict:
    """Per-curve ``kind``, ``nature``, ``mesh`` and ``closed`` for generator output: C
    open curves of one kind, on the given (C,) meshes."""
    n = len(mesh)
    bit = kind_bit(kind)  # an unknown kind fails here, naming the kinds there are
    return {"kind": np.full(n, bit.bit_length() - 1, np.int8),
            "nature": np.full(n, bit, np.int32),
            "mesh": np.asarray(mesh, np.int32), "closed": np.zeros(n, bool)}
