"""The core dispatcher: implements every stage hook by calling the selected algorithms.

Registered as a plugin like any other (``trylast``, so a plugin that implements a stage
hook itself wins).  Stages the style leaves empty pass their input through.  Every stage
runs with the registry's curve kinds and plugin attributes active (:func:`use_registry`),
so :data:`~stylekit.model.kinds.KINDS`, ``kind_bit``, ``kind_curve_attrs`` and the
attribute schema know the loaded plugins' kinds and attributes, and only theirs.

A stage that needs another stage's work on its own input (the regions run contour
generators and ``exact`` visibility on their boundary curves) asks for it with
:func:`run_stage`: through that stage's hook, so wrappers (``--profile``, ``--dump``) and
a plugin that replaces the stage apply, with the same contract checks.  A contour
generator the line stages already ran this frame with the same parameters is not run
again (:meth:`stylekit.pipeline.FrameContext.generated`).
"""
from __future__ import annotations

import contextlib
import contextvars
from concurrent.futures import ThreadPoolExecutor
from dataclasses import replace

import numpy as np

from stylekit import hookimpl
from stylekit.model.attributes import declared, use_attributes
from stylekit.model.checks import structure_problems
from stylekit.model.curves import Curves, active_kinds, use_kinds
from stylekit.errors import PluginError, PluginFailed, StylekitError
from stylekit.geometry.chains import end_nodes
from stylekit.parallel import workers


#: the stage whose algorithm runs in this context (set by the dispatcher around it)
_RUNNING: contextvars.ContextVar = contextvars.ContextVar("stylekit_stage", default=None)
#: inside :func:`run_stage`: the stage that asked for the nested run
_ASKED_BY: contextvars.ContextVar = contextvars.ContextVar("stylekit_asked_by",
                                                          default=None)


@contextlib.contextmanager
def use_registry(ctx, stage: str | None = None):
    """A ``with`` block in which the curve kinds and the plugin attributes of ``ctx``'s
    registry are the active ones (in this context only: other threads and renders are not
    affected), and ``stage`` (if given) the running one.  A ``ctx`` without a registry
    activates the built-ins."""
    registry = getattr(ctx, "registry", None)
    token = _RUNNING.set(stage) if stage is not None else None
    try:
        with use_kinds(getattr(registry, "kinds", None)), \
                use_attributes(getattr(registry, "attributes", None)):
            yield
    finally:
        if token is not None:
            _RUNNING.reset(token)


def asked_by() -> str | None:
    """The stage that asked for the stage hook running now (:func:`run_stage`: the
    regions ask for contours and visibility), or None when the pipeline runs it."""
    return _ASKED_BY.get()


def run_stage(ctx, stage: str, data, choice):
    """``stage``'s output for ``data`` with the one algorithm ``choice`` (a
    :class:`~stylekit.model.style.Choice`, its parameters resolved), for a stage that
    needs another stage's work on its own input.

    It goes through the stage's hook (``ctx.hook``), so wrappers (``--profile``,
    ``--dump``: they see it as asked for by the running stage, :func:`asked_by`) and a
    plugin that replaces the stage apply, and the dispatcher checks the algorithm's
    contract as in the pipeline; a ``ctx`` made without a plugin manager calls the
    dispatcher's own implementation.  ``data`` is the stage input (None for contours; a
    contours output has ``screen``, ``depth`` and ``node``, as stage 1's)."""
    if stage not in _ARGS:
        raise StylekitError(f"run_stage: no stage '{stage}'")
    hook = getattr(ctx, "hook", None)
    fn = getattr(hook, f"stylekit_run_{stage}") if hook is not None else _IMPLS[stage]
    kwargs = dict(zip(_ARGS[stage], (data, getattr(ctx, "stages", {}).get("regions"))))
    token = _ASKED_BY.set(_RUNNING.get() or "?")
    try:
        return fn(ctx=ctx, choices=(choice,), **kwargs)
    finally:
        _ASKED_BY.reset(token)


def _call(ctx, stage, data, choice):
    algo = ctx.registry.get(stage, choice.name)
    check_reads(algo, data)
    return check_adds(algo, data, _guarded(algo, "run", algo.fn, ctx, data, **choice.params),
                      _kinds(ctx))


def _kinds(ctx):
    """The kind table of ``ctx``'s registry (None: the running render's)."""
    return getattr(getattr(ctx, "registry", None), "kinds", None)


def _guarded(algo, step, fn, *args, **kwargs):
    """``fn(*args, **kwargs)``, where an exception from a plugin's algorithm becomes a
    :class:`~stylekit.errors.PluginFailed` naming the plugin, the algorithm and the stage.

    Built-in algorithms' exceptions stay what they are (a bug of stylekit: "internal
    error"), and so do StylekitErrors (already a message for the user), MemoryError and
    Ctrl-C."""
    try:
        return fn(*args, **kwargs)
    except Exception as exc:
        failed = _failed(algo, step, exc)
        if failed is exc:
            raise
        raise failed from exc


def _failed(algo, step: str, exc: BaseException) -> BaseException:
    """The exception to raise for ``exc`` from ``algo`` (see :func:`_guarded`)."""
    if isinstance(exc, (StylekitError, MemoryError)) or not isinstance(exc, Exception) \
            or algo.source.startswith("built-in"):
        return exc
    what = " ".join(str(exc).split())
    return PluginFailed(f"{algo.source}: {algo.stage} algorithm '{algo.name}' failed"
                        f"{' in its prepare step' if step == 'prepare' else ''}: "
                        f"{type(exc).__name__}{': ' + what if what else ''}")


#: Attributes the dispatcher itself adds to the generators' curves.
DISPATCH_ADDS = frozenset({"screen", "depth", "node"})
#: Attributes the Curves operations a plugin may call add (``Curves.resample``)
OPERATION_ADDS = frozenset({"inserted"})
#: What every contour generator may write without declaring it: the back-references and
#: per-curve tags of the contours hookspec (``edge_curves`` writes all of them).
GENERATOR_ATTRS = frozenset({"face", "face2", "edge", "t", "vertex", "bary", "kind",
                             "nature", "mesh", "closed"})


def _names(curves) -> set:
    return set(curves.attrs) | set(curves.curve_attrs)


def check_reads(algo, data) -> None:
    """An algorithm's input must have what it reads (unless there is nothing to read)."""
    if isinstance(data, Curves) and data.n_points and algo.reads:
        missing = sorted(set(algo.reads) - _names(data))
        if missing:
            raise PluginError(f"{algo.stage} algorithm '{algo.name}' ({algo.source}) reads "
                              f"{', '.join(missing)}, which no earlier stage wrote")


#: the stages whose algorithms return Curves
CURVE_STAGES = frozenset({"contours", "visibility", "cleanup", "chaining", "orientation",
                          "trimming"})


def check_returned(algo, out, kinds=None) -> None:
    """A plugin's return value, where the dispatcher receives it: Curves for a curve
    stage, well formed (:func:`stylekit.model.checks.structure_problems`: offsets, every
    attribute's rows, trailing shape and dtype against the schema, kinds).  A fault is
    a :class:`PluginError` naming the plugin (distribution, version, module), the
    algorithm and the stage, not a failure of the next built-in stage.  Built-in
    algorithms are not checked here (the contract suite tests them).  ``kinds``: the
    kind table ``kind`` indexes (the registry's; default the running render's)."""
    if algo.source.startswith("built-in") or algo.stage not in CURVE_STAGES:
        return
    who = f"{algo.source}: {algo.stage} algorithm '{algo.name}'"
    if not isinstance(out, Curves):
        raise PluginError(f"{who} returned {type(out).__name__}, not stylekit Curves")
    problems = structure_problems(out, declared(), kinds if kinds is not None
                                  else active_kinds())
    if problems:
        more = f" (and {len(problems) - 3} more)" if len(problems) > 3 else ""
        raise PluginError(f"{who} returned malformed curves: "
                          f"{'; '.join(m for _, m in problems[:3])}{more}")


def check_adds(algo, data, out, kinds=None, structure: bool = True):
    """The contract check: a plugin's output is well formed (:func:`check_returned`,
    unless not ``structure``: the contract suite checks that itself) and a Curves output
    has exactly its input's attributes plus the algorithm's declared ``adds`` (an empty
    output may lack them)."""
    if structure:
        check_returned(algo, out, kinds)
    if not isinstance(out, Curves):
        return out
    before = _names(data) if isinstance(data, Curves) else set(GENERATOR_ATTRS)
    after = _names(out)
    extra = sorted(after - before - set(algo.adds) - DISPATCH_ADDS - OPERATION_ADDS)
    if extra:
        raise PluginError(f"{algo.stage} algorithm '{algo.name}' ({algo.source}) wrote "
                          f"undeclared attribute(s) {', '.join(extra)}: name them in its "
                          f"Algorithm(adds=...)")
    if out.n_points:
        missing = sorted(set(algo.adds) - after)
        if missing:
            raise PluginError(f"{algo.stage} algorithm '{algo.name}' ({algo.source}) "
                              f"declares {', '.join(missing)} in adds but did not write it")
    return out


def _single(stage):
    def run(ctx, curves, choices):
        if not choices:
            return curves
        with use_registry(ctx, stage):
            return _call(ctx, stage, curves, choices[0])
    run.__name__ = f"stylekit_run_{stage}"
    return hookimpl(trylast=True)(run)


def _generate(ctx, choices) -> list:
    """Every chosen contour generator's curves, in the style's order.

    Generators that declare ``concurrent`` run in threads (their time is in Embree and
    numpy, which release the GIL); the others run first, one by one, with no other
    thread alive (a third-party generator is never run beside others unless it says it
    may), and before them every generator's ``prepare``: a plugin's part that must run
    alone (no built-in generator needs one any more).  Each thread gets its own warnings
    list, merged in order, so output and messages do not depend on timing.  A generator
    already run this frame on the same scene with the same parameters (the regions ask
    again for the line stages' silhouettes) is not run again: generators are
    deterministic, so its curves are the same."""
    algos = [ctx.registry.get("contours", c.name) for c in choices]
    parts: list = [_recall(ctx, c) for c in choices]
    pending = [i for i, p in enumerate(parts) if p is None]
    together = [i for i in pending if algos[i].concurrent]
    if min(len(together), workers()) < 2:
        together = []
    alone = [i for i in pending if i not in together]
    for i in pending:  # the parts that must run alone, before any thread
        if algos[i].prepare is not None:
            _guarded(algos[i], "prepare", algos[i].prepare, ctx, **choices[i].params)
    for i in alone:
        a, c = algos[i], choices[i]
        parts[i] = check_adds(a, None, _guarded(a, "run", a.fn, ctx, None, **c.params),
                              _kinds(ctx))
    if together:
        _run_together(ctx, algos, choices, together, parts)
    for i in pending:
        _remember(ctx, choices[i], parts[i])
    return parts


def _run_together(ctx, algos, choices, together, parts) -> None:
    """Run the generators ``together`` (indices) in threads, their checked outputs into
    ``parts``, their warnings after them in order."""
    ctx.scene.geometry_key()  # the combined mesh, built before the threads share it
    subs = {i: replace(ctx, warnings=[]) for i in together}
    with ThreadPoolExecutor(min(len(together), workers()),
                            thread_name_prefix="stylekit-contours") as pool:
        # generators with a prepared part first: theirs is the longest remaining work
        # (only the start order changes, never the output)
        start = sorted(together, key=lambda i: algos[i].prepare is None)
        # each thread runs in a copy of this context: the same active kinds
        futures = {i: pool.submit(contextvars.copy_context().run, algos[i].fn, subs[i],
                                  None, **choices[i].params)
                   for i in start}
        for i in together:
            try:
                out = futures[i].result()
            except Exception as exc:  # raised in the thread: name the plugin here
                failed = _failed(algos[i], "run", exc)
                if failed is exc:
                    raise
                raise failed from exc
            parts[i] = check_adds(algos[i], None, out, _kinds(ctx))
    for i in together:
        ctx.warnings.extend(subs[i].warnings)


def _memo_key(choice):
    try:
        key = (choice.name, tuple(sorted(choice.params.items())))
        hash(key)
    except TypeError:  # a parameter value that is not hashable: not remembered
        return None
    return key


def _recall(ctx, choice):
    """The curves generator ``choice`` gave this frame on ``ctx.scene``, or None.  A copy
    of the containers (the arrays are shared, and never written in place): the caller
    may add attributes to it."""
    memo, key = getattr(ctx, "generated", None), _memo_key(choice)
    hit = memo.get(key) if memo is not None and key is not None else None
    if hit is None or hit[0] is not ctx.scene or not isinstance(hit[1], Curves):
        return None
    c = hit[1]
    return Curves(c.points, c.offsets, dict(c.attrs), dict(c.curve_attrs))


def _remember(ctx, choice, part) -> None:
    memo, key = getattr(ctx, "generated", None), _memo_key(choice)
    if memo is not None and key is not None and isinstance(part, Curves):
        memo[key] = (ctx.scene, Curves(part.points, part.offsets, dict(part.attrs),
                                       dict(part.curve_attrs)))


@hookimpl(trylast=True)
def stylekit_run_contours(ctx, choices):
    with use_registry(ctx, "contours"):
        return finish_contours(ctx, _generate(ctx, choices))


def finish_contours(ctx, parts: list) -> Curves:
    """Join generator outputs as stage 1 does: shared mesh edges kept once, then
    ``screen`` (px), ``depth`` (world units) and the curve-graph ``node`` of each end.
    Also used by stages that build their own curve set (the regions' boundaries)."""
    curves = merge_shared_edges(Curves.concat(parts))
    screen, depth = ctx.scene.camera.project(curves.points)
    curves.attrs["screen"] = screen
    curves.attrs["depth"] = depth
    # every curve end is a node of the curve graph, from here to chaining: its mesh
    # vertex, or (level sets, intersections, cast shadows) its exact position
    node = end_nodes(curves)
    inner = np.ones(curves.n_points, bool)
    inner[curves.offsets[:-1]] = inner[curves.offsets[1:] - 1] = False
    node[inner] = -1
    curves.attrs["node"] = node
    return curves


stylekit_run_visibility = _single("visibility")
stylekit_run_cleanup = _single("cleanup")
stylekit_run_chaining = _single("chaining")
stylekit_run_orientation = _single("orientation")


@hookimpl(trylast=True)
def stylekit_run_trimming(ctx, curves, choices):
    """Every chosen trimming algorithm, one after the other in the style's order: each
    narrows the width limits the previous ones wrote (they compose)."""
    with use_registry(ctx, "trimming"):
        for choice in choices:
            curves = _call(ctx, "trimming", curves, choice)
    return curves


@hookimpl(trylast=True)
def stylekit_run_regions(ctx, curves, choices):
    if not choices:
        return None
    with use_registry(ctx, "regions"):
        return _call(ctx, "regions", curves, choices[0])


@hookimpl(trylast=True)
def stylekit_run_stylize(ctx, curves, regions, choices):
    algo = ctx.registry.get("stylize", choices[0].name)
    check_reads(algo, curves)
    with use_registry(ctx, "stylize"):
        return _guarded(algo, "run", algo.fn, ctx, curves, regions=regions,
                        **choices[0].params)


@hookimpl(trylast=True)
def stylekit_run_emit(ctx, drawing, choices):
    with use_registry(ctx, "emit"):
        return _call(ctx, "emit", drawing, choices[0])


#: each stage hook's arguments besides ``ctx`` and ``choices``, in :func:`run_stage`'s order
_ARGS = {"contours": (), "visibility": ("curves",), "cleanup": ("curves",),
         "chaining": ("curves",), "orientation": ("curves",), "trimming": ("curves",),
         "regions": ("curves",), "stylize": ("curves", "regions"), "emit": ("drawing",)}
#: the dispatcher's implementation of each stage hook
_IMPLS = {"contours": stylekit_run_contours, "visibility": stylekit_run_visibility,
          "cleanup": stylekit_run_cleanup, "chaining": stylekit_run_chaining,
          "orientation": stylekit_run_orientation, "trimming": stylekit_run_trimming,
          "regions": stylekit_run_regions, "stylize": stylekit_run_stylize,
          "emit": stylekit_run_emit}


def merge_shared_edges(curves: Curves) -> Curves:
    """Keep each mesh edge once when several generators found it.

    Two-point curves lying on the same mesh ``edge`` collapse into the one whose kind comes
    first in :data:`~stylekit.model.kinds.KINDS` (a plugin's kinds after every built-in one);
    its ``nature`` becomes the OR of all of them.
    Other curves are kept as they are.
    """
    if curves.n_curves == 0 or "edge" not in curves.attrs:
        return curves
    start = curves.offsets[:-1]
    edge = curves.attrs["edge"][start]
    on_edge = (curves.sizes() == 2) & (edge >= 0) & (curves.attrs["edge"][start + 1] == edge)
    idx = np.flatnonzero(on_edge)
    if len(idx) == 0:
        return curves
    kind = curves.curve_attrs["kind"]
    order = idx[np.lexsort((kind[idx], edge[idx]))]
    e_sorted = edge[order]
    first = np.r_[True, e_sorted[1:] != e_sorted[:-1]]
    starts = np.flatnonzero(first)
    nature = curves.curve_attrs["nature"].copy()
    nature[order[starts]] = np.bitwise_or.reduceat(nature[order], starts)
    keep = ~on_edge
    keep[order[starts]] = True
    curves.curve_attrs["nature"] = nature
    return curves.select_curves(keep)
