"""Plugin loading: built-ins, ``stylekit`` entry points, ``--plugin`` modules; the registry.

Built-in algorithms are ordinary plugins listed in :data:`BUILTIN_PLUGINS`.  Third-party
plugins from entry points load fail-soft, one at a time: one that fails to import,
implements a hook that does not exist (a misspelling), gives a hook implementation
arguments its spec lacks, registers an invalid algorithm or a name another plugin already
has, declares a curve kind that is invalid, built in, another plugin's, or more than the
``nature`` bitmask holds, or whose ``stylekit_register_algorithms`` raises, is taken out
whole (its hook
wrappers too) and recorded as a :class:`BrokenPlugin` with the reason and its
distribution (``DIST==VERSION``).  Every command goes on with the rest; only a style that
needs an algorithm that is then missing fails, and its error mentions the broken plugins.

A plugin given explicitly -- ``--plugin MODULE`` or ``load_manager(extra_objects=...)`` --
is loaded strictly: any of those faults is a :class:`~stylekit.errors.PluginError`
(exit 5), since the user asked for exactly that plugin and a drawing without it would be
a silent surprise.  Built-ins are strict as well (a fault there is a bug of stylekit).

``STYLEKIT_DISABLE_PLUGIN_AUTOLOAD=1`` skips entry points; ``STYLEKIT_TRACE_PLUGINS=1``
traces every hook call to stderr.
"""
from __future__ import annotations

import importlib
import importlib.util
import os
import re
import sys
from dataclasses import dataclass, field
from importlib import metadata
from pathlib import Path

import pluggy

from stylekit import hookspecs
from stylekit.hints import did_you_mean
from stylekit.errors import PluginError
from stylekit.registry import Registry

#: Built-in plugins, one stage family per module, registered exactly like third-party ones.
BUILTIN_PLUGINS = (
    "stylekit.dispatch",
    "stylekit.plugins.contours.edges",
    "stylekit.plugins.contours.intersections",
    "stylekit.plugins.contours.levelsets",
    "stylekit.plugins.contours.suggestive",
    "stylekit.plugins.contours.shadows",
    "stylekit.plugins.visibility.ray",
    "stylekit.plugins.visibility.voting",
    "stylekit.plugins.visibility.exact",
    "stylekit.plugins.cleanup.pixar",
    "stylekit.plugins.chaining.chain",
    "stylekit.plugins.orientation.projected",
    "stylekit.plugins.orientation.mrf",
    "stylekit.plugins.trimming.medial_axis",
    "stylekit.plugins.trimming.depth",
    "stylekit.plugins.trimming.tjunction",
    "stylekit.plugins.regions.classify",
    "stylekit.plugins.stylize.layers",
    "stylekit.plugins.emit.svg",
)
ENTRY_POINT_GROUP = "stylekit"


@dataclass(frozen=True)
class BrokenPlugin:
    """A plugin that could not be loaded: its name, distribution and the error.

    :param name: the entry point's (or plugin's) name.
    :param dist: ``DIST==VERSION``, or "unknown distribution".
    :param error: the exception; a :class:`~stylekit.errors.PluginError` for faults
        stylekit found itself (its message is the whole reason).
    """

    name: str
    dist: str
    error: BaseException

    @property
    def reason(self) -> str:
        """Why it is broken, in one line (an import error keeps its exception type)."""
        text = " ".join(str(self.error).split())
        if isinstance(self.error, PluginError):
            return text
        return f"{type(self.error).__name__}: {text}" if text else type(self.error).__name__

    def line(self) -> str:
        """``NAME (DIST): REASON``, as warnings and listings show it."""
        return f"{self.name} ({self.dist}): {self.reason}"


@dataclass(frozen=True)
class PluginInfo:
    """One loaded plugin, for listings (:meth:`Manager.plugins`).

    :param name: the plugin's registered name (entry point name, module name).
    :param source: "built-in", "DIST==VERSION", "local SPEC" or "local object".
    :param hooks: names of the hooks it implements, in pipeline order.
    :param wrappers: those of ``hooks`` it implements as wrappers (around every stage:
        timing, dumps, caching).
    :param algorithms: ``"stage/name"`` of every algorithm it registered.
    :param kinds: the curve kinds its algorithms declare (:class:`stylekit.model.kinds.Kind`),
        by name.
    """

    name: str
    source: str
    hooks: tuple
    wrappers: tuple
    algorithms: tuple
    kinds: tuple = ()


@dataclass
class Manager:
    """The pluggy manager, the algorithm registry and the load report."""

    pm: pluggy.PluginManager
    registry: Registry
    #: :class:`BrokenPlugin` records, in load order
    broken: list = field(default_factory=list)
    #: plugin name -> "built-in", "DIST==VERSION" or "local FILE/MODULE"
    sources: dict = field(default_factory=dict)
    #: whether ``stylekit`` entry points were looked at
    autoload: bool = True

    def plugins(self) -> list:
        """Every loaded plugin, built-ins first, then in load order: a
        :class:`PluginInfo` each, wrapper-only plugins (no algorithm) included."""
        order = {name: i for i, name in enumerate(_HOOK_ORDER)}
        algos: dict = {}
        for a in self.registry.all():
            algos.setdefault(plugin_of(a.source), []).append(f"{a.stage}/{a.name}")
        kinds: dict = {}
        for k in self.registry.kinds.plugin_kinds.values():  # sorted by name
            kinds.setdefault(plugin_of(k.source), []).append(k)
        out = []
        for name, source in self.sources.items():
            plugin = self.pm.get_plugin(name)
            if plugin is None:
                continue
            impls = [(caller.name, impl) for caller in self.pm.get_hookcallers(plugin) or ()
                     for impl in caller.get_hookimpls() if impl.plugin is plugin]
            impls.sort(key=lambda x: (order.get(x[0], len(order)), x[0]))
            hooks = tuple(dict.fromkeys(n for n, _ in impls))
            wrappers = tuple(dict.fromkeys(n for n, impl in impls
                                           if impl.wrapper or impl.hookwrapper))
            out.append(PluginInfo(name, source, hooks, wrappers, tuple(algos.get(name, ())),
                                  tuple(kinds.get(name, ()))))
        return out


#: hook names in the order of hookspecs.py (registration, then the stages in order)
_HOOK_ORDER = tuple(sorted((n for n in vars(hookspecs) if n.startswith("stylekit_")),
                           key=lambda n: getattr(hookspecs, n).__code__.co_firstlineno))


def plugin_of(label: str) -> str:
    """The plugin name in a registry source label ("built-in M" or "SOURCE (NAME)")."""
    if label.startswith("built-in "):
        return label[len("built-in "):]
    m = re.search(r"\(([^()]*)\)$", label)
    return m.group(1) if m else label


def _import_local(spec: str):
    """Import ``--plugin`` SPEC: a module name, or a path to a ``.py`` file."""
    path = Path(spec)
    # a folder named like the module (a source checkout's package) is not a file spec
    if spec.endswith(".py") or path.is_file():
        if not path.is_file():
            raise PluginError(f"{spec}: plugin file not found")
        mod_spec = importlib.util.spec_from_file_location(f"stylekit_local_{path.stem}", path)
        module = importlib.util.module_from_spec(mod_spec)
        mod_spec.loader.exec_module(module)
        return module
    if os.getcwd() not in sys.path:
        sys.path.insert(0, os.getcwd())
    return importlib.import_module(spec)


def _unknown_hooks(pm: pluggy.PluginManager, plugin) -> list:
    """Reasons for every hook ``plugin`` implements that no hookspec declares, each with
    the nearest hook name (pluggy's own check names a module repr and no alternative)."""
    out = []
    for caller in pm.get_hookcallers(plugin) or ():
        if caller.has_spec() or caller.name.startswith("_"):  # pluggy skips private names too
            continue
        for impl in caller.get_hookimpls():
            if impl.plugin is plugin and not impl.optionalhook:
                out.append(f"unknown hook '{caller.name}'"
                           + (did_you_mean(caller.name, _HOOK_ORDER)
                              or f" (hooks: {', '.join(_HOOK_ORDER)})"))
    return sorted(set(out))


def _validation_reason(exc: pluggy.PluginValidationError) -> str:
    """pluggy's multi-line validation message as one line, without the module repr."""
    lines = str(exc).splitlines()
    m = re.search(r"for hook '(\w+)'", lines[0]) if lines else None
    rest = " ".join(" ".join(line.split()) for line in lines[1:]) or " ".join(str(exc).split())
    return f"hook '{m.group(1)}': {rest}" if m else rest


class _Loader:
    """Registers plugins into one manager: strictly, or fail-soft (entry points)."""

    def __init__(self, mgr: Manager):
        self.mgr = mgr
        self.pm = mgr.pm

    def hooks(self, obj, name: str, source: str) -> str | None:
        """Register ``obj``'s hook implementations; the reason it cannot be, or None."""
        try:
            if self.pm.register(obj, name=name) is None:
                return None  # blocked (--no-plugin): not loaded, not broken
        except pluggy.PluginValidationError as exc:
            return _validation_reason(exc)
        except ValueError as exc:  # pluggy: the name or the object is registered already
            have = self.mgr.sources.get(name)
            return (f"the plugin name '{name}' is taken (by {have})" if have else
                    " ".join(str(exc).split()))
        bad = _unknown_hooks(self.pm, obj)
        if bad:
            self.pm.unregister(obj)
            return "; ".join(bad)
        self.mgr.sources[name] = source
        return None

    def algorithms(self, name: str, source: str) -> str | None:
        """Add the algorithms plugin ``name`` registers, all or none; the reason it
        cannot, or None."""
        plugin = self.pm.get_plugin(name)
        label = f"built-in {name}" if source == "built-in" else f"{source} ({name})"
        impls = [i for i in self.pm.hook.stylekit_register_algorithms.get_hookimpls()
                 if i.plugin is plugin]
        reg = self.mgr.registry
        saved = reg.snapshot()
        try:
            for impl in impls:
                for algo in impl.function() or []:
                    reg.add(algo, label)
        except PluginError as exc:
            reg.restore(saved)  # no half-registered plugin
            return " ".join(str(exc).split())
        except Exception as exc:
            reg.restore(saved)
            if source == "built-in":
                raise
            text = " ".join(str(exc).split())
            return (f"stylekit_register_algorithms raised {type(exc).__name__}"
                    + (f": {text}" if text else ""))
        return None

    def drop(self, name: str, dist: str, reason, error=None) -> None:
        """Take plugin ``name`` out whole and record it as broken."""
        plugin = self.pm.get_plugin(name)
        if plugin is not None:
            self.pm.unregister(plugin)
        self.mgr.sources.pop(name, None)
        self.mgr.broken.append(BrokenPlugin(name, dist, error if error is not None
                                            else PluginError(reason)))


def load_manager(plugins=(), blocked=(), autoload: bool | None = None,
                 extra_objects=()) -> Manager:
    """Build the plugin manager and the registry.

    :param plugins: ``--plugin`` specs (module names or ``.py`` paths) or imported
        modules; loaded strictly: any fault is a :class:`~stylekit.errors.PluginError`.
        One already loaded (an installed plugin named again) is not loaded twice.
    :param blocked: plugin or entry-point names not to load (``--no-plugin``).
    :param autoload: load ``stylekit`` entry points (fail-soft: a faulty one becomes a
        :class:`BrokenPlugin`); default: unless ``STYLEKIT_DISABLE_PLUGIN_AUTOLOAD`` is set.
    :param extra_objects: already imported plugin objects (tests, embedding programs),
        loaded strictly like ``plugins``.
    """
    pm = pluggy.PluginManager("stylekit")
    pm.add_hookspecs(hookspecs)
    for name in blocked:
        pm.set_blocked(name)
    if autoload is None:
        autoload = not os.environ.get("STYLEKIT_DISABLE_PLUGIN_AUTOLOAD")
    mgr = Manager(pm, Registry(), autoload=bool(autoload))
    load = _Loader(mgr)

    def strict(obj, name, source, what):
        reason = load.hooks(obj, name, source) or load.algorithms(name, source)
        if reason is not None:
            if pm.get_plugin(name) is not None:
                pm.unregister(name=name)
            raise PluginError(f"{what}: {reason}")

    for modname in BUILTIN_PLUGINS:
        if not pm.is_blocked(modname):
            strict(importlib.import_module(modname), modname, "built-in",
                   f"built-in plugin {modname}")
    if autoload:
        for ep in sorted(metadata.entry_points(group=ENTRY_POINT_GROUP), key=lambda e: e.name):
            if pm.is_blocked(ep.name):
                continue
            dist = f"{ep.dist.name}=={ep.dist.version}" if ep.dist else "unknown distribution"
            try:
                obj = ep.load()
            except Exception as exc:  # a broken plugin must not break rendering
                mgr.broken.append(BrokenPlugin(ep.name, dist, exc))
                continue
            reason = load.hooks(obj, ep.name, dist)
            if reason is None:
                reason = load.algorithms(ep.name, dist)
            if reason is not None:
                load.drop(ep.name, dist, reason)
    for spec in plugins:
        if not isinstance(spec, (str, os.PathLike)):  # an imported module (the API's)
            extra_objects = (*extra_objects, spec)
            continue
        spec = str(spec)
        try:
            obj = _import_local(spec)
        except PluginError:
            raise
        except Exception as exc:
            raise PluginError(f"--plugin {spec}: could not import: "
                              f"{type(exc).__name__}: {exc}") from exc
        if pm.is_registered(obj):  # an installed plugin, named again: it is loaded
            continue
        name = getattr(obj, "__name__", spec)
        strict(obj, name, f"local {spec}", f"--plugin {spec} ({name})")
    for i, obj in enumerate(extra_objects):
        if pm.is_registered(obj):
            continue
        name = getattr(obj, "__name__", f"extra{i}")
        strict(obj, name, "local object", f"plugin {name}")
    mgr.registry.broken = [b.line() for b in mgr.broken]
    if os.environ.get("STYLEKIT_TRACE_PLUGINS"):
        pm.trace.root.setwriter(sys.stderr.write)
        pm.enable_tracing()
    return mgr
