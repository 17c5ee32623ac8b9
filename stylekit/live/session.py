"""A live render session: one model and one style, rendered again in a background thread
whenever the style file, a file it includes (``extends``/``use``) or the model file
changes (watched with watchfiles), or the camera is orbited.

Renders are serialised: one thread renders, and a change that arrives while it renders
makes exactly one more render afterwards (changes are coalesced, not queued).  A failed
render (a style error, a half-written model) publishes the error text the command line
would print and keeps the last good SVG.
"""
from __future__ import annotations

import math
import os
import threading
import time
from pathlib import Path

import numpy as np

from stylekit.errors import StyleError, StylekitError, UsageError, report_text
from stylekit.model.camera import Camera

#: watchfiles' wait for further changes after one, ms (an editor's save is several events)
STEP_MS = 20
#: without file events, compare the watched files' stamps this often, ms
POLL_MS = 500


def _number(x: float) -> str:
    """Short text that reads back as exactly ``x``: 6 significant digits when they do
    (``1`` for 1.0), more only when needed."""
    x = float(x)
    for digits in range(6, 18):
        text = format(x, f".{digits}g")
        if float(text) == x:
            return text
    return repr(x)


def camera_flags(camera: Camera) -> str:
    """The ``stylekit render`` options that give ``camera``: ``--eye X,Y,Z --target X,Y,Z
    --up X,Y,Z --fov DEG --size WxH`` (world units, degrees, px), exact: ``stylekit render``
    with them draws the same SVG."""
    def vec(v):
        return ",".join(_number(x) for x in v)
    return (f"--eye {vec(camera.eye)} --target {vec(camera.target)} --up {vec(camera.up)} "
            f"--fov {_number(camera.fov)} --size {camera.width}x{camera.height}")


def _rotate(v: np.ndarray, axis: np.ndarray, angle: float) -> np.ndarray:
    """``v`` rotated by ``angle`` radians about the unit ``axis`` (Rodrigues)."""
    c, s = math.cos(angle), math.sin(angle)
    return v * c + np.cross(axis, v) * s + axis * float(axis @ v) * (1.0 - c)


def orbit_camera(camera: Camera, yaw: float = 0.0, pitch: float = 0.0,
                 zoom: float = 1.0) -> Camera:
    """The camera moved on a sphere about its target.

    :param yaw: degrees about the world up (positive: counter-clockwise seen from above).
    :param pitch: degrees towards the up direction (positive: the eye rises); the eye stays
        at least 1 degree away from straight above or below the target.
    :param zoom: factor on the eye's distance to the target (< 1 comes closer), > 0.
    :raises UsageError: a non-finite angle or a zoom that is not a positive finite number.
    """
    if not all(math.isfinite(x) for x in (yaw, pitch, zoom)) or zoom <= 0:
        raise UsageError(f"orbit needs finite degrees and a zoom > 0, got yaw {yaw}, "
                         f"pitch {pitch}, zoom {zoom}")
    up = np.asarray(camera.up, float)
    up = up / np.linalg.norm(up)
    target = np.asarray(camera.target, float)
    d = _rotate(np.asarray(camera.eye, float) - target, up, math.radians(yaw))
    dist = float(np.linalg.norm(d))
    polar = math.degrees(math.acos(max(-1.0, min(1.0, float(d @ up) / dist))))
    turn = polar - min(179.0, max(1.0, polar - pitch))
    side = np.cross(d, up)
    if turn and np.linalg.norm(side) > 0:
        d = _rotate(d, side / np.linalg.norm(side), math.radians(turn))
    d = d * zoom
    # 6 significant digits: the new eye's flags stay short and still give it exactly
    eye = tuple(float(format(float(v), ".6g")) for v in target + d)
    return Camera(eye, camera.target, camera.up, camera.fov, camera.width, camera.height)


def style_files(path: Path) -> set:
    """Real paths of the style file and every file it includes that could be read (also
    when the style has an error: the files read up to it)."""
    from stylekit.dsl.load import collect_includes
    sources: dict = {}
    try:
        collect_includes(path, sources, (), False, [])
    except StyleError:
        pass
    return {os.path.realpath(k) for k in sources} | {os.path.realpath(path)}


class LiveSession:
    """Renders one model with one style again on every change; :meth:`state` is what the
    page shows.  Made by :func:`stylekit.live.watch`; call :meth:`start`, then
    :meth:`stop`.

    :param model: a mesh file path.
    :param style: a ``.style`` path or a built-in style name (resolved now).
    :param scene_options: :func:`stylekit.build.build_scene`'s keywords (``lights``,
        ``weld``, ``repair``, ``size``, ``up``, ``fov``, ``eye``, ``target``).
    :param on_render: called with the new state after every render (from the render
        thread).
    :raises MeshError: the model cannot be loaded.
    :raises StyleError: no such style file or built-in style.
    """

    def __init__(self, model, style, overrides=None, plugins=(), on_render=None,
                 **scene_options):
        from stylekit.build import build_scene
        from stylekit.dsl.load import find_style
        from stylekit.manager import load_manager
        from stylekit.plugins.observers import Profiler
        if style is None or not str(style).strip():
            raise UsageError("watch needs a style: a .style file or a built-in style name")
        self.model = os.path.realpath(os.fspath(model))
        self.style = os.fspath(style)
        self.style_path = Path(os.path.realpath(find_style(self.style)))
        self.overrides = dict(overrides or {})
        self._lights = scene_options.get("lights")
        self._mesh_options = {k: scene_options[k] for k in ("weld", "repair", "subdivide")
                              if k in scene_options}
        self._profiler = Profiler()
        self.manager = load_manager(plugins=tuple(plugins), extra_objects=[self._profiler])
        self._scene, self._load_warnings = build_scene(os.fspath(model), **scene_options)
        self.home = self._scene.camera  #: the camera the session started with
        self.camera = self.home  #: the camera of the next render
        self._on_render = on_render
        self._lock = threading.Lock()
        self._wake = threading.Event()
        self._stopping = threading.Event()
        self._rewatch = threading.Event()  # the watched folders changed, or stopping
        self._reload = False
        self._changed_at = None
        self._failing = False
        self._files = style_files(self.style_path) | {self.model}
        self._watched = self._files
        self._seen: dict = {}  # the files' stamps when the last render started
        self._threads: list = []
        self._state = {"version": 0, "svg": None, "error": None, "warnings": [],
                       "timings": [], "rendering": True, "faces": int(len(self._scene.faces)),
                       "files": sorted(self._files), "latency": None}
        self._state.update(self._camera_state(self.camera))

    # -- what the page reads and does ---------------------------------------------------

    def state(self) -> dict:
        """A copy of the current state: ``version`` (counts finished renders), ``svg`` (the
        last good picture, or None), ``error`` (the CLI's text, or None), ``warnings``,
        ``timings`` ([name, seconds] per stage, then ``total``), ``rendering``, ``faces``,
        ``files`` (what is watched), ``latency`` (s from the change seen to the picture),
        ``camera`` (eye, target, up, fov, size) and ``flags`` (the same as CLI options)."""
        with self._lock:
            return dict(self._state)

    def wait(self, version: int, timeout: float = 10.0) -> dict:
        """The state once its version is above ``version``, or as it is after ``timeout``
        seconds."""
        end = time.monotonic() + timeout
        while True:
            st = self.state()
            if st["version"] > version or time.monotonic() >= end:
                return st
            time.sleep(0.01)

    def orbit(self, yaw: float = 0.0, pitch: float = 0.0, zoom: float = 1.0) -> dict:
        """Move the camera (see :func:`orbit_camera`: degrees, a distance factor) and render
        again; returns the new ``camera`` and ``flags``."""
        with self._lock:
            self.camera = orbit_camera(self.camera, yaw, pitch, zoom)
            cam = self._camera_state(self.camera)
            self._state.update(cam)
        self.request()
        return cam

    def reset_camera(self) -> dict:
        """Back to the camera the session started with; returns ``camera`` and ``flags``."""
        with self._lock:
            self.camera = self.home
            cam = self._camera_state(self.camera)
            self._state.update(cam)
        self.request()
        return cam

    def request(self, reload: bool = False) -> None:
        """Ask for a render (``reload``: read the model file again first)."""
        with self._lock:
            self._reload = self._reload or reload
            if self._changed_at is None:
                self._changed_at = time.perf_counter()
        self._wake.set()

    @staticmethod
    def _camera_state(camera: Camera) -> dict:
        return {"camera": {"eye": list(camera.eye), "target": list(camera.target),
                           "up": list(camera.up), "fov": camera.fov,
                           "size": [camera.width, camera.height]},
                "flags": camera_flags(camera)}

    # -- threads ------------------------------------------------------------------------

    def start(self) -> None:
        """Start the render and the file-watching threads; the first render starts now."""
        for target, name in ((self._render_loop, "stylekit-render"),
                             (self._watch_loop, "stylekit-watch")):
            t = threading.Thread(target=target, name=name, daemon=True)
            t.start()
            self._threads.append(t)
        self.request()

    def stop(self, timeout: float = 30.0) -> None:
        """Stop both threads (a render under way finishes first, up to ``timeout`` s)."""
        self._stopping.set()
        self._rewatch.set()
        self._wake.set()
        for t in self._threads:
            t.join(timeout)
        self._threads = []

    def _render_loop(self) -> None:
        while True:
            self._wake.wait()
            if self._stopping.is_set():
                return
            self._wake.clear()
            with self._lock:
                reload, self._reload = self._reload, False
                changed_at, self._changed_at = self._changed_at, None
                camera = self.camera
                self._state["rendering"] = True
            seen = self._stamps()  # before reading: a write during the render is new
            with self._lock:
                self._seen = seen
            self._render(reload, camera, changed_at)

    def _render(self, reload: bool, camera: Camera, changed_at) -> None:
        from stylekit.api import render_scene
        from stylekit.build import build_scene
        t0 = time.perf_counter()
        timings, svg, error, warnings = [], None, None, []
        try:
            if reload:
                self._scene, self._load_warnings = build_scene(
                    self.model, camera=camera, lights=self._lights, **self._mesh_options)
                timings.append(["load", time.perf_counter() - t0])
            self._scene.camera = camera
            self._profiler.rows.clear()
            result = render_scene(self._scene, self.style, self.overrides,
                                  manager=self.manager, warnings=self._load_warnings)
            svg, warnings = result.svg, list(result.warnings)
            timings += [[row[0], row[2]] for row in self._profiler.rows if "/" not in row[0]]
        except StylekitError as exc:
            error = report_text(exc)
        except Exception as exc:  # a bug: the CLI's internal-error line, the session lives on
            error = (f"stylekit: internal error: {type(exc).__name__}: "
                     f"{' '.join(str(exc).split())}")
        now = time.perf_counter()
        timings.append(["total", now - t0])
        files = style_files(self.style_path) | {self.model}
        with self._lock:
            self._failing = error is not None
            self._files = files
            if {os.path.dirname(f) for f in files} != {os.path.dirname(f) for f in
                                                        self._watched}:
                self._rewatch.set()
            st = self._state
            st.update(version=st["version"] + 1, error=error, timings=timings,
                      rendering=False, files=sorted(files),
                      latency=None if changed_at is None else now - changed_at)
            if svg is not None:
                st.update(svg=svg, warnings=warnings, faces=int(len(self._scene.faces)))
            snapshot = dict(st)
        if self._on_render is not None:
            try:
                self._on_render(snapshot)
            except Exception:  # noqa: BLE001 - a caller's bug must not stop the renders
                pass

    def _relevant(self, _change, path: str) -> bool:
        """A watched file, or while the style fails any ``.style`` file beside it (the
        missing include may just have been written)."""
        path = os.path.realpath(path)
        return path in self._files or (self._failing and path.endswith(".style"))

    def _stamps(self) -> dict:
        """(mtime ns, size) of every watched file and every ``.style`` file beside them;
        None for a missing file."""
        with self._lock:
            files = set(self._files)
        for folder in {os.path.dirname(f) for f in files}:
            files.update(os.path.realpath(p) for p in Path(folder).glob("*.style"))
        out = {}
        for f in files:
            try:
                st = os.stat(f)
                out[f] = (st.st_mtime_ns, st.st_size)
            except OSError:
                out[f] = None
        return out

    def _watch_loop(self) -> None:
        """watchfiles over the watched files' folders; every ``POLL_MS`` without an event,
        the files' stamps are compared too (a change made while the folders were being
        watched anew, or one the OS did not report)."""
        import watchfiles
        while not self._stopping.is_set():
            with self._lock:
                self._watched = set(self._files)
                self._rewatch.clear()
            folders = sorted({os.path.dirname(f) for f in self._watched})
            try:
                for changes in watchfiles.watch(
                        *folders, watch_filter=self._relevant, stop_event=self._rewatch,
                        recursive=False, step=STEP_MS, debounce=400, rust_timeout=POLL_MS,
                        yield_on_timeout=True, raise_interrupt=False):
                    if changes:
                        paths = {os.path.realpath(p) for _, p in changes}
                        self.request(reload=self.model in paths)
                    else:
                        self._check_stamps()
            except (OSError, RuntimeError):  # a folder went away: stamps until it is back
                self._stopping.wait(POLL_MS / 1000)
                self._check_stamps()

    def _check_stamps(self) -> None:
        """Ask for a render when a relevant file's stamp differs from the last render's."""
        stamps = self._stamps()
        with self._lock:
            changed = {f for f, v in stamps.items() if self._seen.get(f) != v
                       and self._relevant(None, f)}
        if changed:
            self.request(reload=self.model in changed)
