"""Plugin loading: built-ins, ``stylekit`` entry points, ``--plugin`` modules; the registry.

Built-in algorithms are ordinary plugins listed in :data:`BUILTIN_PLUGINS`.  Third-party
plugins are loaded one entry point at a time: one that fails to import is recorded as a
:class:`BrokenPlugin` and reported in one line, and rendering goes on unless the style
needs an algorithm that is then missing.  ``STYLEKIT_DISABLE_PLUGIN_AUTOLOAD=1`` skips
entry points; ``STYLEKIT_TRACE_PLUGINS=1`` traces every hook call to stderr.
"""
from __future__ import annotations

import importlib
import importlib.util
import os
import sys
from dataclasses import dataclass, field
from importlib import metadata
from pathlib import Path

import pluggy

from . import hookspecs
from .errors import PluginError
from .registry import Registry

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
    "stylekit.plugins.stylize.layers",
    "stylekit.plugins.emit.svg",
)
ENTRY_POINT_GROUP = "stylekit"


@dataclass(frozen=True)
class BrokenPlugin:
    """A plugin that could not be loaded: its name, distribution and the error."""

    name: str
    dist: str
    error: BaseException

    def line(self) -> str:
        return f"{self.name} ({self.dist}): {type(self.error).__name__}: {self.error}"


@dataclass
class Manager:
    """The pluggy manager, the algorithm registry and the load report."""

    pm: pluggy.PluginManager
    registry: Registry
    broken: list = field(default_factory=list)
    #: plugin name -> "built-in", "DIST==VERSION" or "local FILE/MODULE"
    sources: dict = field(default_factory=dict)


def _import_local(spec: str):
    """Import ``--plugin`` SPEC: a module name, or a path to a ``.py`` file."""
    path = Path(spec)
    if spec.endswith(".py") or path.exists():
        if not path.is_file():
            raise PluginError(f"{spec}: plugin file not found")
        mod_spec = importlib.util.spec_from_file_location(f"stylekit_local_{path.stem}", path)
        module = importlib.util.module_from_spec(mod_spec)
        mod_spec.loader.exec_module(module)
        return module
    if os.getcwd() not in sys.path:
        sys.path.insert(0, os.getcwd())
    return importlib.import_module(spec)


def load_manager(plugins=(), blocked=(), autoload: bool | None = None,
                 extra_objects=()) -> Manager:
    """Build the plugin manager and the registry.

    :param plugins: ``--plugin`` specs (module names or ``.py`` paths); a failure is an error.
    :param blocked: plugin or entry-point names not to load (``--no-plugin``).
    :param autoload: load ``stylekit`` entry points; default: unless
        ``STYLEKIT_DISABLE_PLUGIN_AUTOLOAD`` is set.
    :param extra_objects: already imported plugin objects (tests, embedding programs).
    """
    pm = pluggy.PluginManager("stylekit")
    pm.add_hookspecs(hookspecs)
    for name in blocked:
        pm.set_blocked(name)
    mgr = Manager(pm, Registry())

    def register(obj, name, source):
        try:
            pm.register(obj, name=name)
        except pluggy.PluginValidationError as exc:
            raise PluginError(f"plugin {name}: {exc}") from exc
        mgr.sources[name] = source

    for modname in BUILTIN_PLUGINS:
        if not pm.is_blocked(modname):
            register(importlib.import_module(modname), modname, "built-in")
    if autoload is None:
        autoload = not os.environ.get("STYLEKIT_DISABLE_PLUGIN_AUTOLOAD")
    if autoload:
        for ep in sorted(metadata.entry_points(group=ENTRY_POINT_GROUP), key=lambda e: e.name):
            if pm.is_blocked(ep.name):
                continue
            dist = f"{ep.dist.name}=={ep.dist.version}" if ep.dist else "unknown distribution"
            try:
                obj = ep.load()
                pm.register(obj, name=ep.name)
            except Exception as exc:  # a broken plugin must not break rendering
                mgr.broken.append(BrokenPlugin(ep.name, dist, exc))
                continue
            mgr.sources[ep.name] = dist
    for spec in plugins:
        try:
            obj = _import_local(spec)
        except PluginError:
            raise
        except Exception as exc:
            raise PluginError(f"--plugin {spec}: could not import: "
                              f"{type(exc).__name__}: {exc}") from exc
        register(obj, getattr(obj, "__name__", spec), f"local {spec}")
    for i, obj in enumerate(extra_objects):
        register(obj, getattr(obj, "__name__", f"extra{i}"), "local object")
    try:
        pm.check_pending()  # a misspelled stylekit_* hook is an error, not a silent no-op
    except pluggy.PluginValidationError as exc:
        raise PluginError(str(exc)) from exc
    mgr.registry.broken = [b.line() for b in mgr.broken]

    for impl in pm.hook.stylekit_register_algorithms.get_hookimpls():
        source = mgr.sources.get(impl.plugin_name, "local")
        label = f"built-in {impl.plugin_name}" if source == "built-in" else \
            f"{source} ({impl.plugin_name})"
        try:
            algos = impl.function() or []
        except Exception as exc:
            if source == "built-in":
                raise
            mgr.broken.append(BrokenPlugin(impl.plugin_name, source, exc))
            mgr.registry.broken.append(mgr.broken[-1].line())
            continue
        for algo in algos:
            mgr.registry.add(algo, label)
    if os.environ.get("STYLEKIT_TRACE_PLUGINS"):
        pm.trace.root.setwriter(sys.stderr.write)
        pm.enable_tracing()
    return mgr
