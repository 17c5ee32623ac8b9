"""Named algorithms with typed parameter declarations, and the registry that holds them.

A plugin returns :class:`Algorithm` records from ``stylekit_register_algorithms``; the
registry indexes them by stage and name.  The style checker, ``stylekit plugins`` and the
README's algorithm table all read the same :class:`Param` declarations.
"""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from types import MappingProxyType
from typing import Any, Callable

from stylekit.errors import PluginError, StyleError
from stylekit.hints import did_you_mean
from stylekit.stages import MULTI_STAGES, STAGES  # noqa: F401 (part of this module's API)

PARAM_TYPES = ("float", "int", "bool", "str", "choice")


@dataclass(frozen=True)
class Param:
    """One declared algorithm parameter.

    :param name: identifier used in styles.
    :param type: one of :data:`PARAM_TYPES`.
    :param default: value used when the style gives none (in ``unit``).
    :param unit: "px", "deg", "world", "count", "fraction" or "" (dimensionless).
    :param min: inclusive lower bound, or None.
    :param max: inclusive upper bound, or None.
    :param doc: one sentence for listings.
    :param choices: allowed values for ``type == "choice"``.
    """

    name: str
    type: str
    default: Any
    unit: str = ""
    min: float | None = None
    max: float | None = None
    doc: str = ""
    choices: tuple = ()

    def convert(self, value, where: str):
        """Check ``value`` against the declaration; return it converted, or raise StyleError."""
        t = self.type
        if t == "bool":
            if isinstance(value, bool):
                return value
            raise StyleError(f"{where}: parameter '{self.name}' takes on/off, got {value!r}")
        if t in ("float", "int"):
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise StyleError(f"{where}: parameter '{self.name}' takes a number"
                                 f"{' in ' + self.unit if self.unit else ''}, got {value!r}")
            if t == "int" and float(value) != int(value):
                raise StyleError(f"{where}: parameter '{self.name}' takes a whole number, "
                                 f"got {value!r}")
            v = int(value) if t == "int" else float(value)
            if v != v:
                raise StyleError(f"{where}: parameter '{self.name}' is not a number")
            lo = self.min if self.min is not None else float("-inf")
            hi = self.max if self.max is not None else float("inf")
            if not lo <= v <= hi:
                raise StyleError(f"{where}: parameter '{self.name}' = {v:g}{self.unit} is out "
                                 f"of range [{lo:g}, {hi:g}]{self.unit}")
            return v
        if t == "choice":
            if value not in self.choices:
                raise StyleError(f"{where}: parameter '{self.name}' must be one of "
                                 f"{', '.join(map(str, self.choices))}; got {value!r}"
                                 + did_you_mean(str(value), self.choices))
            return value
        if not isinstance(value, str):
            raise StyleError(f"{where}: parameter '{self.name}' takes a string, got {value!r}")
        return value

    def default_text(self) -> str:
        """The default with its unit, for listings: ``134 deg``, ``0.5 px``, ``6``."""
        v = self.default
        text = f"{v:g}" if isinstance(v, float) else str(v).lower() if isinstance(v, bool) \
            else str(v)
        return text if self.unit in ("", "count") else f"{text} {self.unit}"

    def describe(self) -> dict:
        d = {"name": self.name, "type": self.type, "unit": self.unit, "default": self.default,
             "min": self.min, "max": self.max, "doc": self.doc}
        if self.choices:
            d["choices"] = list(self.choices)
        return d


@dataclass(frozen=True)
class Algorithm:
    """A named algorithm for one stage.

    :param stage: one of :data:`STAGES`.
    :param name: the name styles use.
    :param fn: ``fn(ctx, data, **params)``; ``data`` is the stage input (None for contours).
    :param params: the parameter declarations.
    :param doc: what it does and when to use it.
    :param adds: the per-point and per-curve attributes it writes (every name declared in
        :mod:`stylekit.model.attributes` or in ``attributes``): the dispatcher fails the
        algorithm when its output has an attribute its input had not and ``adds`` does
        not name, or lacks one that ``adds`` names (the contract check).
    :param reads: attributes it needs in its input (an error names the missing ones).
    :param attributes: :class:`stylekit.model.attributes.Attribute` declarations of new
        attributes it adds (a plugin's own per-point data), merged into the schema.
    :param concurrent: a contour generator that may run in a thread beside the others
        (it only reads the scene and uses ``scene.cached`` for shared data).  Off unless
        declared, so a third-party generator is never run concurrently by surprise.
    :param prepare: ``prepare(ctx, **params)``, run before any generator of the stage and
        with no other thread alive: the part of a concurrent generator that must run alone
        (a native library unsafe beside threads), leaving its result in ``scene.cached``.
    :param needs_light: a contour generator that follows the scene's first light: a frame
        whose scene and style give no light is refused before any work (``MissingLight``).
    :param kinds: :class:`stylekit.model.kinds.Kind` declarations of new curve kinds its curves
        may have (a plugin's own kind of line); styles can select them while the plugin
        is loaded, and its paths are tagged ``data-kind="NAME"``.  A name must not be a
        built-in kind or another plugin's, and all kinds together fit the ``nature``
        bitmask (:data:`stylekit.model.kinds.MAX_KINDS`).
    :param emits: the kinds a contour generator's curves have (``("silhouette",)`` for
        ``smooth_silhouette``), so a style selecting a kind no generator of its pipeline
        makes is warned about; empty (unknown) for a plugin's generator that does not say,
        which turns the warning off.
    :param source: filled in by the registry: "built-in MODULE" or "DIST==VERSION (MODULE)".
    :param implied: chosen for its stage when a style needs the stage without naming an
        algorithm for it (a regions block and no ``regions:`` stage); the first registered
        such algorithm of the stage is taken.
    """

    stage: str
    name: str
    fn: Callable
    params: tuple = ()
    doc: str = ""
    adds: tuple = ()
    concurrent: bool = field(default=False, compare=False)
    prepare: Callable | None = field(default=None, compare=False)
    needs_light: bool = field(default=False, compare=False)
    reads: tuple = field(default=(), compare=False)
    attributes: tuple = field(default=(), compare=False)
    kinds: tuple = field(default=(), compare=False)
    emits: tuple = field(default=(), compare=False)
    source: str = field(default="", compare=False)
    implied: bool = field(default=False, compare=False)

    def resolve(self, given: dict, where: str) -> dict:
        """Defaults filled in and every given value checked (StyleError on a bad one)."""
        decl = {p.name: p for p in self.params}
        for k in given:
            if k not in decl:
                raise StyleError(f"{where}: {self.stage} algorithm '{self.name}' has no "
                                 f"parameter '{k}'" + did_you_mean(k, decl))
        return {p.name: p.convert(given[p.name], where) if p.name in given else p.default
                for p in self.params}


class Registry:
    """``registry[stage][name] -> Algorithm``, built from every plugin's registrations."""

    def __init__(self):
        self._by_stage: dict[str, dict[str, Algorithm]] = {s: {} for s in STAGES}
        self._kinds: dict = {}  # plugin kind name -> Kind
        self._attributes: dict = {}  # plugin attribute name -> Attribute
        self._table = None  # the KindTable of _kinds, built when first asked for
        #: one line per plugin that failed to load ("NAME (DIST): ERROR"); an unknown
        #: algorithm's error mentions them, since the broken plugin may be what provides it
        self.broken: list[str] = []

    def add(self, algo: Algorithm, source: str) -> None:
        if not isinstance(algo, Algorithm):
            raise PluginError(f"{source}: registered {algo!r}, which is not a stylekit Algorithm")
        if algo.stage not in self._by_stage:
            raise PluginError(f"{source}: algorithm '{algo.name}' names unknown stage "
                              f"'{algo.stage}'" + did_you_mean(algo.stage, STAGES))
        for p in algo.params:
            if p.type not in PARAM_TYPES:
                raise PluginError(f"{source}: parameter '{p.name}' of '{algo.name}' has "
                                  f"unknown type '{p.type}'")
        from stylekit.model.attributes import declare, declared
        attributes = dict(self._attributes)  # kept only if the algorithm is
        for attr in algo.attributes:
            declare(attr, f"{source}: algorithm '{algo.name}'", attributes)
        known = declared(attributes)
        unknown = [n for n in tuple(algo.adds) + tuple(algo.reads) if n not in known]
        if unknown:
            raise PluginError(f"{source}: algorithm '{algo.name}' names undeclared "
                              f"attribute(s) {', '.join(unknown)}: declare them with "
                              f"Algorithm(attributes=(Attribute(...),))")
        have = self._by_stage[algo.stage].get(algo.name)
        if have is not None:
            raise PluginError(f"{algo.stage} algorithm '{algo.name}' is registered twice: by "
                              f"{have.source} and by {source}")
        kinds = self._new_kinds(algo, source)
        object.__setattr__(algo, "source", source)
        self._by_stage[algo.stage][algo.name] = algo
        self._attributes = attributes
        for k in kinds:
            self._kinds[k.name] = k
        if kinds:
            self._table = None

    def _new_kinds(self, algo: Algorithm, source: str) -> list:
        """The kinds ``algo`` declares that are new (checked: names, clashes, room in the
        bitmask); PluginError naming the fault otherwise."""
        from stylekit.model.curves import BUILTIN_KINDS, KIND_NAME, MAX_KINDS, RESERVED_KINDS, Kind
        new: dict = {}
        for k in algo.kinds:
            if not isinstance(k, Kind):
                raise PluginError(f"{source}: algorithm '{algo.name}' declares kind {k!r}, "
                                  f"which is not a stylekit Kind")
            where = f"{source}: algorithm '{algo.name}': kind '{k.name}'"
            if not isinstance(k.name, str) or not KIND_NAME.fullmatch(k.name):
                raise PluginError(f"{where} is not a valid kind name (lowercase letters and "
                                  f"digits, words joined by single hyphens: 'my-kind')")
            if k.name in BUILTIN_KINDS or k.name in RESERVED_KINDS:
                raise PluginError(f"{where} is a built-in kind; choose another name")
            if not isinstance(k.doc, str) or not k.doc.strip():
                raise PluginError(f"{where} has no doc (one sentence for listings)")
            have = new.get(k.name) or self._kinds.get(k.name)
            if have is not None and k.name not in new and have.source != source:
                raise PluginError(f"kind '{k.name}' is registered twice: by {have.source} "
                                  f"and by {source}")
            if have is not None:
                if have.doc != k.doc:
                    raise PluginError(f"{where} is already declared differently")
                continue  # one plugin's algorithms may share a kind
            new[k.name] = replace(k, source=source)  # a copy: a Kind may be in many registries
        total = len(BUILTIN_KINDS) + len(self._kinds) + len(new)
        if total > MAX_KINDS:
            raise PluginError(f"{source}: algorithm '{algo.name}': {len(new)} new kind(s) "
                              f"do not fit: the int32 nature bitmask holds {MAX_KINDS} kinds, "
                              f"{len(BUILTIN_KINDS)} built in and {len(self._kinds)} from "
                              f"plugins already")
        return list(new.values())

    @property
    def kinds(self):
        """Every curve kind: a :class:`stylekit.model.kinds.KindTable`, the built-ins at their
        fixed indices, then the plugins' kinds sorted by name."""
        if self._table is None:
            from stylekit.model.curves import KindTable
            self._table = KindTable(self._kinds.values())
        return self._table

    @property
    def attributes(self) -> Mapping:
        """The plugins' attributes, name -> :class:`stylekit.model.attributes.Attribute`
        (read-only; the built-in ones are :data:`stylekit.model.attributes.ATTRIBUTES`)."""
        return MappingProxyType(self._attributes)

    def get(self, stage: str, name: str, where: str = "style") -> Algorithm:
        """The algorithm, or StyleError naming the nearest valid name."""
        if stage not in self._by_stage:
            raise StyleError(f"{where}: unknown stage '{stage}'" + did_you_mean(stage, STAGES))
        algo = self._by_stage[stage].get(name)
        if algo is None:
            names = sorted(self._by_stage[stage])
            msg = (f"{where}: unknown {stage} algorithm '{name}'"
                   + (did_you_mean(name, names) or f" (known: {', '.join(names) or 'none'})"))
            if self.broken:
                msg += (f"; it may come from a plugin that failed to load: "
                        f"{'; '.join(self.broken)} (see `stylekit plugins --debug`)")
            raise StyleError(msg)
        return algo

    def stage(self, stage: str) -> dict:
        return dict(self._by_stage[stage])

    def snapshot(self) -> dict:
        """The registered algorithms, to :meth:`restore` if a plugin's registration fails
        halfway (a plugin is registered all or none)."""
        snap = {stage: dict(algos) for stage, algos in self._by_stage.items()}
        snap[None] = dict(self._kinds)  # the kinds they declared
        snap["attributes"] = dict(self._attributes)  # and the attributes
        return snap

    def restore(self, snapshot: dict) -> None:
        """Go back to a :meth:`snapshot`."""
        self._by_stage = {stage: dict(snapshot[stage]) for stage in STAGES}
        self._kinds = dict(snapshot.get(None, {}))
        self._attributes = dict(snapshot.get("attributes", {}))
        self._table = None

    def all(self) -> list:
        """Every algorithm, in stage order then name order."""
        return [self._by_stage[s][n] for s in STAGES for n in sorted(self._by_stage[s])]
