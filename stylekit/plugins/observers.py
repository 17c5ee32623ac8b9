"""Cross-cutting stage observers, as hook wrappers around every stage.

:class:`Profiler` (``--profile``) records each stage's wall time; :class:`Dumper`
(``--dump FILE.json``) records each stage's output curves for external tools.  The CLI
registers them only when asked for; the pipeline knows nothing about them.  A stage run
that another stage asked for (:func:`stylekit.dispatch.run_stage`: the regions run
contour generators and visibility on their boundary curves) is observed too, as
``ASKING/STAGE`` (``regions/contours``); its time is part of the asking stage's.
"""
from __future__ import annotations

import json
import time

import numpy as np

from stylekit import hookimpl
from stylekit.dispatch import asked_by, use_registry
from stylekit.model.curves import KINDS, Curves
from stylekit.registry import STAGES


class StageObserver:
    """Base: ``observe(stage, choices, seconds, result)`` is called after every stage, with
    the render's curve kinds active (:data:`~stylekit.model.kinds.KINDS` names a plugin's kinds
    too); ``stage`` is ``ASKING/STAGE`` for a run another stage asked for."""

    def observe(self, stage, choices, seconds, result):
        """Called after every stage with its output; subclasses record what they need."""


def _wrapper(stage):
    def method(self, ctx, choices):
        asking = asked_by()
        label = stage if asking is None else f"{asking}/{stage}"
        t0 = time.perf_counter()
        result = yield
        seconds = time.perf_counter() - t0
        # outside the dispatcher's stage: make this render's kinds (and plugin attributes)
        # the active ones again
        with use_registry(ctx):
            self.observe(label, choices, seconds, result)
        return result
    method.__name__ = f"stylekit_run_{stage}"
    return hookimpl(wrapper=True)(method)


for _stage in STAGES:
    setattr(StageObserver, f"stylekit_run_{_stage}", _wrapper(_stage))


class Profiler(StageObserver):
    """Per-stage timing rows: (stage, algorithms, seconds, curves, points)."""

    def __init__(self):
        self.rows = []

    def observe(self, stage, choices, seconds, result):
        self.rows.append((stage, ", ".join(c.name for c in choices), seconds,
                          getattr(result, "n_curves", ""), getattr(result, "n_points", "")))

    def table(self, extra=()) -> str:
        """Plain-text table of the rows, plus ``extra`` (name, seconds) rows (load, write)."""
        # as wide as the longest label (a nested run's: regions/visibility)
        w = max([12] + [len(row[0]) for row in self.rows])
        head = f"{'stage':<{w}} {'algorithms':<30} {'seconds':>9} {'curves':>8} {'points':>9}"
        lines, total = [head], 0.0
        for name, sec in extra[:1]:
            lines.append(f"{name:<{w}} {'':<30} {sec:9.4f}")
            total += sec
        for stage, algos, sec, nc, npt in self.rows:
            lines.append(f"{stage:<{w}} {algos[:30]:<30} {sec:9.4f} {nc!s:>8} {npt!s:>9}")
            if "/" not in stage:  # a nested run's time is in its asking stage's
                total += sec
        for name, sec in extra[1:]:
            lines.append(f"{name:<{w}} {'':<30} {sec:9.4f}")
            total += sec
        lines.append(f"{'total':<{w}} {'':<30} {total:9.4f}")
        return "\n".join(lines)


class Dumper(StageObserver):
    """Every stage's output curves (and, later, regions), as JSON-ready dicts."""

    def __init__(self):
        self.stages = []

    def observe(self, stage, choices, seconds, result):
        entry = {"stage": stage, "algorithms": [{"name": c.name, "params": c.params}
                                                for c in choices]}
        if isinstance(result, Curves):
            entry["curves"] = curves_to_json(result)
        elif stage.rsplit("/", 1)[-1] == "regions":
            entry["regions"] = None if result is None else result.to_json()
        self.stages.append(entry)

    def document(self, camera) -> str:
        """The dump as JSON text (deterministic key order)."""
        return json.dumps({"format": "stylekit-dump/1", "camera": camera.describe(),
                           "stages": self.stages}, sort_keys=True) + "\n"


def curves_to_json(c: Curves) -> dict:
    """Curves as lists: world ``points``, CSR ``offsets``, every point and curve attribute,
    and ``kind`` names."""
    def lst(a):
        a = np.asarray(a)
        if np.issubdtype(a.dtype, np.floating):
            a = np.round(a.astype(np.float64), 6)
            if a.ndim == 1:
                return [None if x != x else x for x in a.tolist()]
            rows = a.reshape(len(a), int(np.prod(a.shape[1:])))  # (0, 3) too: no -1
            return [[None if x != x else x for x in row] for row in rows.tolist()]
        return a.tolist()
    return {
        "points": lst(c.points), "offsets": c.offsets.tolist(),
        "attrs": {k: lst(v) for k, v in sorted(c.attrs.items())},
        "curve_attrs": {k: lst(v) for k, v in sorted(c.curve_attrs.items())},
        "kinds": [KINDS[k] for k in c.curve_attrs.get("kind", [])],
    }
