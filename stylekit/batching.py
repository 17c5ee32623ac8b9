"""Render a whole model library with one style: ``stylekit batch`` as a function.

Every mesh file under LIBRARY (any extension of :data:`stylekit.io.meshes.FORMATS`) is
rendered to ``OUT/<same folders>/<file name>.svg`` (``.png``/``.pdf`` with ``format``,
through :mod:`stylekit.formats`).  A model may carry a sidecar,
``MODEL.stylekit.toml`` beside it (``cow.obj.stylekit.toml``, or ``cow.stylekit.toml``),
with its camera, lights, style and style parameters.

The run is resumable: ``OUT/manifest.json`` records, per model, content hashes of the
model file, the style (the file and its includes), the parameters and the stylekit
version, and of the output written; a model whose hashes all match and whose output is
still there unchanged is skipped.  Every file is written atomically, and each model's
manifest entry just before its output, so a run killed at any point leaves no partial
file, and the next run renders only what is missing.  ``OUT/index.html`` is a contact
sheet of the results.

Renders run in this process, in local worker processes or on a Dask cluster
(:mod:`stylekit.executors`); whichever, this process writes every file.  Nothing here
prints by itself: progress goes through the ``progress`` callback, for which
:class:`BatchProgress` draws a bar (count, rate, ETA) or writes lines.
"""
from __future__ import annotations

import hashlib
import html
import json
import os
import re
import sys
import time
import tomllib
from dataclasses import asdict, dataclass, field
from pathlib import Path
from urllib.parse import quote

from stylekit.errors import MeshError, OutputError, StylekitError, UsageError
from stylekit.formats import write_output
from stylekit.io.output import write_atomic
from stylekit.jobs import RenderJob, job_manager, render_job

#: Manifest file format version (bump when the hashed inputs change meaning).
MANIFEST_VERSION = 2
#: Suffix of a model's sidecar file.
SIDECAR = ".stylekit.toml"
#: Keys a sidecar may hold.
SIDECAR_KEYS = ("eye", "target", "up", "fov", "size", "lights", "style", "params")
#: Characters replaced by ``_`` in output names: separators, Windows-reserved characters
#: and control characters, so every name is one legal path component on every system.
_UNSAFE = re.compile(r'[\x00-\x1f\x7f/\\:*?"<>|]')
#: A temporary file of write_atomic: ``.`` + at most 32 characters of the target's name +
#: ``.`` + mkstemp's 8 random characters + ``.tmp`` (the name alone may lose ``.svg``).
_TEMP = re.compile(r"^\..+\.[a-z0-9_]{8}\.tmp$")


@dataclass(frozen=True)
class ModelResult:
    """The outcome for one model.

    :param model: its path relative to LIBRARY, ``/``-separated.
    :param status: ``"ok"`` (rendered now), ``"skipped"`` (up to date) or ``"failed"``.
    :param error: the one-line error of a failed model, else None.
    :param seconds: wall time of its render, s (for a skipped model, of the render that
        made its output).
    :param faces: triangle count of its scene (None if it failed before loading).
    :param output: the SVG's path relative to OUT, ``/``-separated (None if failed).
    :param hashes: sha256 hex digests: ``model``, ``style``, ``params``, ``version`` (of
        the inputs; ``params`` covers camera, lights, overrides, plugins, format and
        scale) and ``output`` (of the file written).
    :param warnings: the render's one-line warnings (loading, plugins, stages), as
        :class:`~stylekit.api.RenderResult`'s ``warnings``; a skipped model keeps those of the
        render that made its output.
    :param plotter: with ``plotter``, what the pen-plotter pass did
        (:class:`~stylekit.plotter.PlotterStats` as a dict: paths and pen-up px before and
        after, pens), else None.
    """

    model: str
    status: str
    error: str | None = None
    seconds: float = 0.0
    faces: int | None = None
    output: str | None = None
    hashes: dict = field(default_factory=dict)
    warnings: list = field(default_factory=list)
    plotter: dict | None = None


@dataclass
class BatchReport:
    """What :func:`batch` did.

    :param out: the output folder.
    :param results: one :class:`ModelResult` per model,
        sorted by model path.  :param seconds: wall time of the whole batch, s.
    """

    out: Path
    results: list
    seconds: float

    def count(self, status: str) -> int:
        """How many models ended with ``status`` (ok, skipped, failed)."""
        return sum(r.status == status for r in self.results)

    @property
    def failed(self) -> list:
        """The failed models' results."""
        return [r for r in self.results if r.status == "failed"]


@dataclass(frozen=True)
class _Task:
    """One model's render for a worker process: its :class:`~stylekit.jobs.RenderJob` and
    what becomes of the SVG (plain picklable data)."""

    model: str  # relative to the library, for messages
    job: RenderJob  # the model's absolute path, its style, parameters and sidecar camera
    format: str = "svg"
    scale: float = 1.0
    plotter: bool = False  # stylekit.plotter's pen-plotter SVG instead of the render's


# -- finding models -------------------------------------------------------------------------

def find_models(library) -> list:
    """Mesh files under ``library``: ``[(relative posix path, absolute Path)]`` sorted by
    the relative path.  Folder symlinks are not descended (no loops, nothing outside); a
    file symlink is used only if its target lies inside the library."""
    from stylekit.io.meshes import FORMATS
    root = Path(library).resolve()
    found = []
    for folder, dirs, files in os.walk(root, followlinks=False):
        dirs.sort()
        for name in files:
            if not name.lower().endswith(FORMATS):
                continue
            path = Path(folder) / name
            real = path.resolve()
            if path.is_symlink() and not real.is_relative_to(root):
                continue
            if not real.is_file():
                continue
            found.append((path.relative_to(root).as_posix(), path))
    return sorted(found)


def safe_output(model: str, taken: set, fmt: str = "svg") -> str:
    """The output path (relative, posix) for ``model``: each folder name made safe, the
    file's full name plus ``.svg`` (or ``.png``, ``.pdf``: ``fmt``; ``cow.obj`` and
    ``cow.ply`` stay apart), and ``~2``, ``~3``... when two models would land on the
    same name."""
    parts = [_UNSAFE.sub("_", p).strip() or "_" for p in model.split("/")]
    parts = ["_" + p if p in (".", "..") or p.startswith(".") else p for p in parts]
    stem = "/".join(parts)
    out, n = f"{stem}.{fmt}", 1
    while out.casefold() in taken:  # case-insensitive file systems would merge them
        n += 1
        out = f"{stem}~{n}.{fmt}"
    taken.add(out.casefold())
    return out


# -- inputs and their hashes ----------------------------------------------------------------

def _sha(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def style_hash(style) -> str:
    """sha256 of the style's content: the resolved file's bytes and its includes'
    (``extends``/``use``), in load order.  None stands for the built-in default style."""
    if style is None:
        return _sha(b"<default style>")
    from stylekit.dsl.load import collect_includes, find_style
    sources: dict = {}
    collect_includes(find_style(str(style)), sources, (), False, [])
    h = hashlib.sha256()
    for text in sources.values():
        data = text.encode("utf-8")
        h.update(len(data).to_bytes(8, "little") + data)
    return h.hexdigest()


def _vec(sidecar: str, key: str, value, n: int = 3) -> tuple:
    if not (isinstance(value, list) and len(value) == n
            and all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in value)):
        raise UsageError(f"{sidecar}: '{key}' must be a list of {n} numbers, got {value!r}")
    return tuple(float(x) for x in value)


def read_sidecar(path: Path) -> dict:
    """A sidecar's settings, checked: ``eye``/``target``/``up`` (3 numbers, world),
    ``fov`` (degrees), ``size`` ([width, height] px), ``lights`` (list of directions
    towards the light), ``style`` (a name, or a path relative to the sidecar), ``params``
    (table of style parameter name -> value text).

    :raises UsageError: unreadable TOML, an unknown key or a value of the wrong type.
    """
    name = path.name
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise UsageError(f"{name}: cannot read sidecar: {exc}") from None
    unknown = sorted(set(data) - set(SIDECAR_KEYS))
    if unknown:
        raise UsageError(f"{name}: unknown sidecar key(s) {', '.join(unknown)} (known: "
                         f"{', '.join(SIDECAR_KEYS)})")
    out: dict = {}
    for key in ("eye", "target", "up"):
        if key in data:
            out[key] = _vec(name, key, data[key])
    if "fov" in data:
        fov = data["fov"]
        if isinstance(fov, bool) or not isinstance(fov, (int, float)) or not 0 < fov < 180:
            raise UsageError(f"{name}: 'fov' must be degrees in (0, 180), got {fov!r}")
        out["fov"] = float(fov)
    if "size" in data:
        size = data["size"]
        if not (isinstance(size, list) and len(size) == 2
                and all(type(x) is int and 1 <= x <= 100000 for x in size)):
            raise UsageError(f"{name}: 'size' must be [width, height], 1..100000 px, "
                             f"got {size!r}")
        out["size"] = tuple(size)
    if "lights" in data:
        if not isinstance(data["lights"], list):
            raise UsageError(f"{name}: 'lights' must be a list of [x, y, z]")
        out["lights"] = tuple(_vec(name, "lights", v) for v in data["lights"])
    if "style" in data:
        if not isinstance(data["style"], str) or not data["style"].strip():
            raise UsageError(f"{name}: 'style' must be a style name or path")
        rel = path.parent / data["style"]
        out["style"] = str(rel.resolve()) if rel.is_file() else data["style"]
    if "params" in data:
        params = data["params"]
        if not isinstance(params, dict) or not all(isinstance(v, str) for v in params.values()):
            raise UsageError(f"{name}: [params] must map names to value text, e.g. "
                             f"width = \"2px\"")
        out["params"] = dict(params)
    return out


def _sidecar_of(path: Path) -> Path | None:
    for candidate in (path.with_name(path.name + SIDECAR), path.with_name(path.stem + SIDECAR)):
        if candidate.is_file():
            return candidate
    return None


# -- rendering (in a worker, or here) --------------------------------------------------------

def _render(task: _Task) -> tuple:
    """Render one task: ``(output, face count, seconds, warnings, plotter stats dict or
    None)``, the output the SVG text (str) or the PNG/PDF bytes of ``task.format``.
    Raises what the render raised (every StylekitError pickles back to the caller)."""
    from stylekit.formats import convert, dropped_filters
    t0 = time.perf_counter()
    result = render_job(task.job)
    stats = None
    if task.plotter:
        svg, plot = result.plotter()
        stats = asdict(plot)
    else:
        svg = result.svg
    data = convert(svg, task.format, task.scale)  # here: workers share the work
    dropped = dropped_filters(svg, task.format)
    warnings = list(result.warnings) + ([dropped] if dropped is not None else [])
    return data, result.faces, time.perf_counter() - t0, warnings, stats


def _one_line(exc: BaseException) -> str:
    if isinstance(exc, StylekitError):
        text = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
    else:  # not a user error: a bug in a stage or a plugin; name the exception type
        text = f"internal error: {type(exc).__name__}: {exc}"
    return " ".join(text.split())


# -- the batch ------------------------------------------------------------------------------

def batch(library, style, out, *, jobs: int | None = None, force: bool = False,
          timeout: float | None = None, overrides: dict | None = None, plugins=(),
          progress=None, executor: str = "local", scheduler=None, format: str = "svg",
          scale: float = 1.0, plotter: bool = False) -> BatchReport:
    """Render every mesh file under ``library`` with ``style`` into ``out``.

    :param library: folder of mesh files (searched recursively).
    :param style: a built-in style name, a ``.style`` path, or None (the default style);
        a model's sidecar ``style`` replaces it for that model.
    :param out: output folder (created); mirrors the library's folders.
    :param jobs: worker processes (default: all cores).  ``1`` renders in this process
        (unless ``timeout`` is given: then in one worker process, which can be stopped).
    :param force: render every model, even when its output is up to date.
    :param timeout: per-model limit, s; a model over it is stopped (its worker process
        killed) and recorded as failed.  None: no limit.
    :param overrides: style parameter name -> value text (``--set``); a sidecar's
        ``[params]`` win over these for its model.
    :param plugins: local plugin modules or ``.py`` paths to load in every worker.
    :param progress: called as ``progress(done, total, ModelResult)`` after each model
        (:class:`BatchProgress` prints a bar or lines).
    :param executor: ``"local"`` (worker processes here, ``jobs`` of them) or ``"dask"``
        (a Dask distributed cluster; ``jobs`` is ignored, the cluster's workers decide):
        see :mod:`stylekit.executors` for pointing it at a real cluster.
    :param scheduler: for ``"dask"``: the scheduler address (``tcp://HOST:8786``), a
        ``distributed.Client`` or a cluster object such as ``LocalCluster``.
    :param format: ``svg``, ``png`` or ``pdf`` (:mod:`stylekit.formats`): outputs are
        named ``MODEL.svg``/``.png``/``.pdf``.
    :param scale: canvas factor for png and pdf (2: twice the px of ``size``).
    :param plotter: write pen-plotter drawings (:func:`stylekit.plotter.plotter_svg`).
    :returns: a :class:`BatchReport`; failures are in it, not raised.
    :raises MeshError: ``library`` is not a folder.
    :raises UsageError: bad ``jobs``, ``timeout``, ``executor``, ``format`` or ``scale``;
        no Dask scheduler answers.
    :raises BackendUnavailable: png/pdf without CairoSVG, dask without Dask installed.
    :raises StyleError: the batch's own style cannot be read, or ``overrides`` do not
        fit it.
    :raises OutputError: ``out`` cannot be created, or the manifest or index cannot be
        written.
    """
    from stylekit import __version__
    t_start = time.perf_counter()
    lib = Path(library)
    cores = os.cpu_count() or 1
    jobs, timeout, fmt, scale = _checked_options(lib, library, jobs, timeout, executor,
                                                 scheduler, format, scale, plotter, cores)
    out = Path(out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"{out}: cannot create the output folder: {exc.strerror}") from None
    out_root = out.resolve()
    style, overrides, plugins = _checked_style(style, overrides, plugins)
    inputs = _Inputs(style, style_hash(style), _sha(f"stylekit {__version__}".encode()),
                     overrides, plugins, fmt, scale, plotter)
    previous = _read_manifest(out / "manifest.json")
    _remove_stale_temps(out_root)
    models = [(rel, path) for rel, path in find_models(lib)
              if not path.resolve().is_relative_to(out_root)]  # OUT inside LIBRARY
    run = _Run(out, out_root, models, previous, progress)
    todo = run.plan(inputs, force)
    _execute(todo, run.finish, executor, jobs, cores, timeout, scheduler)
    _write_manifest(run.manifest, run.results, {}, models)
    report = BatchReport(out, [run.results[rel] for rel in sorted(run.results)],
                         time.perf_counter() - t_start)
    write_atomic(out / "index.html", contact_sheet(report))
    return report


def _checked_options(lib: Path, library, jobs, timeout, executor: str, scheduler,
                     format: str, scale: float, plotter: bool, cores: int) -> tuple:
    """:func:`batch`'s options checked, before anything is written: ``(jobs, timeout
    (s, or None), format, scale)``."""
    from stylekit.executors import EXECUTORS
    from stylekit.formats import available, check
    if not lib.is_dir():
        raise MeshError(library, "not a folder of models")
    jobs = cores if jobs is None else int(jobs)
    if jobs < 1:
        raise UsageError(f"jobs must be at least 1, got {jobs}")
    if timeout is not None and not timeout > 0:
        raise UsageError(f"timeout must be a positive number of seconds, got {timeout}")
    if timeout == float("inf"):
        timeout = None  # a wait cannot take an infinite time-out
    if executor not in EXECUTORS:
        raise UsageError(f"unknown executor '{executor}' (known: {', '.join(EXECUTORS)})")
    if executor == "dask" and scheduler is None:
        raise UsageError("the dask executor needs a scheduler address "
                         "(--scheduler tcp://HOST:8786)")
    fmt, scale = check(format, scale)
    available(fmt)  # a missing CairoSVG fails the batch now, not every model
    if plotter:
        from stylekit.plotter import available as plotter_available
        plotter_available()  # and a missing vpype
    return jobs, timeout, fmt, scale


def _checked_style(style, overrides: dict | None, plugins) -> tuple:
    """``(style, overrides, plugins)`` as the workers and the hashes see them (a style
    file by its absolute path), checked: a bad style or ``--set`` fails the whole batch
    here, once, rather than every model."""
    from stylekit.api import resolve_style
    style = os.fspath(style) if isinstance(style, os.PathLike) else style
    if isinstance(style, str) and Path(style).is_file():
        style = str(Path(style).resolve())  # workers and hashes see the same file
    overrides = {str(k): v for k, v in (overrides or {}).items()}
    plugins = tuple(os.fspath(p) for p in plugins)
    resolve_style(style, job_manager(plugins).registry, overrides)
    return style, overrides, plugins


@dataclass(frozen=True)
class _Inputs:
    """What every model of a batch shares: the batch's style (and its content hash), the
    stylekit version's hash, the parameters and the output format."""

    style: object
    style_hash: str
    version_hash: str
    overrides: dict
    plugins: tuple
    format: str
    scale: float
    plotter: bool


@dataclass
class _Run:
    """One batch while it runs: where the outputs go, the earlier run's manifest, the
    results so far and the progress count.  :meth:`finish` is the executors' callback."""

    out: Path
    out_root: Path  # resolved
    models: list  # [(relative path, Path)]
    previous: dict  # model -> the earlier manifest's entry
    progress: object  # progress(done, total, ModelResult) or None
    results: dict = field(default_factory=dict)
    done: int = 0

    @property
    def manifest(self) -> Path:
        return self.out / "manifest.json"

    def _count(self, r: ModelResult) -> None:
        self.done += 1
        if self.progress is not None:
            self.progress(self.done, len(self.models), r)

    def plan(self, inputs: _Inputs, force: bool) -> list:
        """Record the models that fail before rendering or are up to date (and report
        their progress); returns the rest: ``[(task, output, hashes)]``."""
        todo: list = []
        taken: set = set()
        for rel, path in self.models:
            output = safe_output(rel, taken, inputs.format)
            try:
                target = (self.out_root / output).resolve()
                if not target.is_relative_to(self.out_root):  # a symlinked folder in OUT
                    raise UsageError(f"{output}: would be written outside {self.out}")
                task, hashes = _prepare(rel, path, inputs.style, inputs.style_hash,
                                        inputs.overrides, inputs.plugins, inputs.format,
                                        inputs.scale, inputs.plotter)
                hashes["version"] = inputs.version_hash
            except (StylekitError, OSError) as exc:
                self.results[rel] = ModelResult(rel, "failed", _one_line(exc))
                continue
            old = self.previous.get(rel)
            if not force and self._up_to_date(old, output, hashes):
                self.results[rel] = ModelResult(
                    rel, "skipped", None, old.get("seconds", 0.0), old.get("faces"), output,
                    dict(old["hashes"]), list(old.get("warnings", [])), old.get("plotter"))
                continue
            todo.append((task, output, hashes))
        for rel in sorted(self.results):  # failed before rendering, or skipped
            self._count(self.results[rel])
        return todo

    def _up_to_date(self, old: dict | None, output: str, hashes: dict) -> bool:
        """The earlier run made this output from these inputs, and it is still there
        unchanged."""
        return old is not None and old.get("status") in ("ok", "skipped") \
            and old.get("output") == output and _same_inputs(old, hashes) \
            and _file_sha(self.out_root / output) == old["hashes"].get("output")

    def finish(self, task: _Task, output: str, hashes: dict, outcome) -> None:
        """Write a rendered model's output (``outcome``: what :func:`_render` returned,
        or the exception it raised), record it, and write the manifest."""
        if isinstance(outcome, BaseException):
            r = ModelResult(task.model, "failed", _one_line(outcome))
        else:
            data, faces, seconds, warnings, plot = outcome
            try:
                target = self.out_root / output
                target.parent.mkdir(parents=True, exist_ok=True)
                # checked again: now the folder exists
                if not target.resolve().is_relative_to(self.out_root):
                    raise UsageError(f"{output}: would be written outside {self.out}")
                raw = data.encode("utf-8") if isinstance(data, str) else data
                r = ModelResult(task.model, "ok", None, round(seconds, 3), faces, output,
                                {**hashes, "output": _sha(raw)}, warnings, plot)
                # recorded before the output is written: a run killed between the two
                # finds the output missing (not up to date) and renders it again, while
                # one killed after both skips it; the other order re-rendered a model
                # whose output was already there
                self.results[task.model] = r
                _write_manifest(self.manifest, self.results, self.previous, self.models)
                write_output(target, data)
                self._count(r)
                return
            except (StylekitError, OSError) as exc:
                r = ModelResult(task.model, "failed", _one_line(exc))
        self.results[task.model] = r
        # after every model, so that a run killed now resumes from here
        _write_manifest(self.manifest, self.results, self.previous, self.models)
        self._count(r)


def _execute(todo: list, finish, executor: str, jobs: int, cores: int, timeout,
             scheduler) -> None:
    """Render ``todo`` here (one job, no time-out), in local worker processes or on a
    Dask cluster, calling ``finish(task, output, hashes, outcome)`` for each."""
    from stylekit.executors import run_dask, run_local
    if executor == "local" and jobs == 1 and timeout is None:
        for task, output, hashes in todo:
            try:
                outcome = _render(task)
            except Exception as exc:  # noqa: BLE001 -- recorded, and the batch goes on
                outcome = exc
            finish(task, output, hashes, outcome)
    elif executor == "dask":
        run_dask(todo, _render, scheduler, timeout, finish)
    else:
        run_local(todo, _render, max(1, min(jobs, len(todo))), max(1, cores // jobs),
                  timeout, finish)

def _remove_stale_temps(out_root: Path) -> None:
    """Remove the temporary files a killed run left (``.NAME.<random>.tmp``, made by
    :func:`~stylekit.io.output.write_atomic` beside an SVG, the manifest or the index)."""
    for folder, _, files in os.walk(out_root, followlinks=False):
        for name in files:
            if _TEMP.match(name):
                try:
                    os.unlink(os.path.join(folder, name))
                except OSError:
                    pass


def _prepare(rel: str, path: Path, style, base_hash: str, overrides: dict,
             plugins: tuple, fmt: str = "svg", scale: float = 1.0,
             plotter: bool = False) -> tuple:
    """A model's task and input hashes (model file, style, parameters)."""
    side = _sidecar_of(path)
    settings = read_sidecar(side) if side is not None else {}
    model_style = settings.get("style", style)
    params = {**overrides, **settings.get("params", {})}
    camera = [settings.get(k) for k in ("eye", "target", "up", "fov", "size")]
    lights, overrides = settings.get("lights", ()), tuple(sorted(params.items()))
    job = RenderJob(str(path.resolve()), model_style, None, lights, overrides, plugins,
                    size=camera[4], up=camera[2], fov=camera[3], eye=camera[0],
                    target=camera[1])
    task = _Task(rel, job, fmt, scale, plotter)
    described = {"camera": camera, "lights": lights, "overrides": overrides,
                 "plugins": plugins, "format": [fmt, scale]}
    if plotter:  # only then: the hashes of existing manifests stay what they were
        described["plotter"] = True
    hashes = {"model": _sha(path.read_bytes()),
              "style": base_hash if model_style == style else style_hash(model_style),
              "params": _sha(json.dumps(described, sort_keys=True).encode())}
    return task, hashes


def _same_inputs(old: dict, hashes: dict) -> bool:
    got = old.get("hashes") or {}
    return all(got.get(k) == v for k, v in hashes.items())


def _file_sha(path: Path) -> str | None:
    try:
        return _sha(path.read_bytes())
    except OSError:
        return None


# -- progress -------------------------------------------------------------------------------

class BatchProgress:
    """``progress`` callback of :func:`batch` for a terminal or a log.

    On a terminal (``stream.isatty()``) a tqdm bar redrawn in place: models done of all,
    models per second and the ETA, with failures and warnings printed above it as they
    happen.  Elsewhere one plain line per model: ``[3/10] cow.obj ok 1.25 s (0.80 models/s,
    ETA 0:09)``, its warnings indented below it.  The rate counts models rendered now (not
    skipped ones) over the wall time since the first result.
    """

    def __init__(self, stream=None):
        self.stream = sys.stderr if stream is None else stream
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.start = time.perf_counter()
        self.rendered = 0
        self.bar = None

    def __call__(self, done: int, total: int, r: ModelResult) -> None:
        if r.status != "skipped":
            self.rendered += 1
        elapsed = max(time.perf_counter() - self.start, 1e-9)
        rate = self.rendered / elapsed
        eta = (total - done) / rate if rate > 0 else 0.0
        what = f"failed: {r.error}" if r.status == "failed" else \
            f"{r.status} {r.seconds:.2f} s"
        # a skipped model's warnings were shown when it was rendered
        notes = [f"{r.model}: {w}" for w in r.warnings] if r.status == "ok" else []
        if r.status == "ok" and r.plotter:
            from stylekit.plotter import PlotterStats
            notes.append(f"{r.model}: {PlotterStats(**r.plotter).line()}")
        if not self.tty:
            self.stream.write(f"[{done}/{total}] {r.model} {what} ({rate:.2f} models/s, "
                              f"ETA {_clock(eta)})\n")
            self.stream.writelines(f"  {n}\n" for n in notes)
            self.stream.flush()
            return
        if self.bar is None:
            from tqdm import tqdm
            # models, not bytes: tqdm's own rate and ETA read "models/s"
            self.bar = tqdm(total=total, file=self.stream, unit="model", dynamic_ncols=True,
                            initial=done - 1, smoothing=0.1)
        if r.status == "failed":
            self.bar.write(f"{r.model}: {what}", file=self.stream)
        for n in notes:
            self.bar.write(n, file=self.stream)
        self.bar.set_postfix_str(r.model, refresh=False)
        self.bar.update(done - self.bar.n)
        if done >= total:
            self.close()

    def close(self) -> None:
        """End the bar (its last state stays on screen); safe to call more than once."""
        if self.bar is not None:
            self.bar.close()
            self.bar = None


def _clock(seconds: float) -> str:
    s = int(round(seconds))
    return f"{s // 3600}:{s // 60 % 60:02d}:{s % 60:02d}" if s >= 3600 else \
        f"{s // 60}:{s % 60:02d}"


# -- manifest and contact sheet -------------------------------------------------------------

def _read_manifest(path: Path) -> dict:
    """model -> entry of an earlier run's manifest ({} when missing or unreadable: then
    everything is rendered again, which is always correct)."""
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
        if data.get("version") != MANIFEST_VERSION:
            return {}
        return {m["model"]: m for m in data["models"] if isinstance(m, dict) and "model" in m}
    except (OSError, ValueError, KeyError, TypeError, AttributeError):
        return {}


def _write_manifest(path: Path, results: dict, previous: dict, models: list) -> None:
    """The manifest: this run's results, and (while the run goes on) the earlier run's
    entries of models not reached yet, so a killed run loses none of them."""
    entries = []
    for rel, _ in models:
        if rel in results:
            entries.append(asdict(results[rel]))
        elif rel in previous:
            entries.append(previous[rel])
    doc = {"version": MANIFEST_VERSION, "models": entries}
    write_atomic(path, json.dumps(doc, indent=2, sort_keys=True, ensure_ascii=False) + "\n")


def contact_sheet(report: BatchReport) -> str:
    """``index.html``: one card per model (thumbnail, name, status, time, link to the SVG),
    links relative to OUT."""
    e = html.escape
    cards = []
    for r in report.results:
        if r.output:
            url = quote(r.output)
            if r.output.endswith(".pdf"):  # an <img> cannot show a PDF: a link only
                thumb = f'<a class="none" href="{e(url)}">PDF</a>'
            else:
                thumb = (f'<a href="{e(url)}"><img src="{e(url)}" alt="{e(r.model)}" '
                         f'loading="lazy"></a>')
        else:
            thumb = '<div class="none">no output</div>'
        info = f"{r.seconds:.2f} s" if r.status != "failed" else e(r.error or "")
        cards.append(f'<figure class="{e(r.status)}">{thumb}<figcaption>{e(r.model)}<br>'
                     f'<b>{e(r.status)}</b> {info}</figcaption></figure>')
    counts = ", ".join(f"{report.count(s)} {s}" for s in ("ok", "skipped", "failed"))
    return ("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
            "<title>stylekit batch</title>\n<style>\n"
            "body{font-family:sans-serif;margin:1em}"
            "figure{display:inline-block;width:220px;margin:6px;vertical-align:top}"
            "figcaption{overflow-wrap:anywhere}"
            "img{width:220px;height:165px;object-fit:contain;border:1px solid #ccc}"
            ".failed figcaption b{color:#b00}.none{display:block;width:220px;height:165px;"
            "border:1px dashed #b00}\n</style>\n</head>\n<body>\n"
            f"<h1>stylekit batch</h1>\n<p>{len(report.results)} models: {counts}</p>\n"
            + "\n".join(cards) + "\n</body>\n</html>\n")
