"""A picklable render job, and the function that runs one in any worker process.

A :class:`RenderJob` holds only plain data (paths, Mesh arrays, style text or a checked
Style, a Camera), so it can be sent to a ``concurrent.futures`` process pool, Dask or any
executor; :func:`render_job` rebuilds the scene and renders it there.  Each process loads
its plugin manager once per plugin list and reuses it for every later job.

Example::

    from concurrent.futures import ProcessPoolExecutor
    jobs = [RenderJob("cow.obj", style="ink"), RenderJob("pig.stl")]
    with ProcessPoolExecutor() as pool:
        for i, result in enumerate(pool.map(render_job, jobs)):
            result.save(f"out{i}.svg")
"""
from __future__ import annotations

import os
import threading
from dataclasses import dataclass

from stylekit.model.camera import Camera


@dataclass(frozen=True)
class RenderJob:
    """Everything :func:`stylekit.render` takes, as plain picklable data.

    :param inputs: mesh file paths (str) and :class:`~stylekit.model.scene.Mesh` objects; a
        single path or mesh is accepted too, and objects with ``.vertices``/``.faces``
        (trimesh) are converted to Mesh.  Paths are read in the worker, relative to its
        current folder.
    :param style: None (default style), a built-in name or ``.style`` path, or a checked
        :class:`~stylekit.model.style.Style`.
    :param camera: a :class:`~stylekit.model.camera.Camera`, or None for the default framing.
    :param lights: tuple of :class:`~stylekit.model.scene.Light` or (3,) direction tuples.
    :param overrides: ``((name, value text), ...)``; a dict is accepted and sorted.
    :param plugins: local plugin modules or ``.py`` paths (``--plugin``).
    :param weld: merge bit-identical vertices of mesh files.
    :param repair: fix their
        inconsistent winding instead of failing.
    :param size: (width, height) px, ``up`` (3,), ``fov`` degrees: the default framing's.
    :param eye: (3,) world, or None: the default framing's eye (``--eye``; the framing
        still fits the model when ``target`` is None).
    :param target: (3,) world, or None: the point looked at (``--target``).
    """

    inputs: tuple
    style: object = None
    camera: Camera | None = None
    lights: tuple = ()
    overrides: tuple = ()
    plugins: tuple = ()
    weld: bool = True
    repair: bool = True
    size: tuple | None = None
    up: tuple | None = None
    fov: float | None = None
    eye: tuple | None = None
    target: tuple | None = None

    def __post_init__(self):
        from stylekit.build import in_memory, is_path
        from stylekit.model.scene import Light, Mesh
        items = self.inputs
        if is_path(items) or isinstance(items, Mesh) or hasattr(items, "faces"):
            items = (items,)
        # tuples and plain str paths: a job hashes and pickles the same in every process
        inputs = tuple(os.fspath(i) if is_path(i) else in_memory(i, n)
                       for n, i in enumerate(items))
        style = os.fspath(self.style) if isinstance(self.style, os.PathLike) else self.style
        overrides = self.overrides.items() if isinstance(self.overrides, dict) \
            else self.overrides
        set_ = object.__setattr__
        set_(self, "inputs", inputs)
        set_(self, "style", style)
        set_(self, "lights", tuple(v if isinstance(v, Light) else tuple(float(x) for x in v)
                                   for v in self.lights))
        set_(self, "overrides", tuple(sorted((str(k), v) for k, v in overrides)))
        set_(self, "plugins", tuple(os.fspath(p) for p in self.plugins))
        set_(self, "size", None if self.size is None else tuple(int(x) for x in self.size))
        set_(self, "up", None if self.up is None else tuple(float(x) for x in self.up))
        set_(self, "fov", None if self.fov is None else float(self.fov))
        for name in ("eye", "target"):
            v = getattr(self, name)
            set_(self, name, None if v is None else tuple(float(x) for x in v))


_MANAGERS: dict = {}
_MANAGERS_LOCK = threading.Lock()


def job_manager(plugins: tuple):
    """This process's plugin manager for ``plugins`` (module names or ``.py`` paths),
    loaded on first use and kept: workers run many jobs, and loading (imports,
    registration, entry points) costs each time.  Batches check their style with it too."""
    key = (plugins, bool(os.environ.get("STYLEKIT_DISABLE_PLUGIN_AUTOLOAD")))
    with _MANAGERS_LOCK:
        mgr = _MANAGERS.get(key)
        if mgr is None:
            from stylekit.manager import load_manager
            mgr = _MANAGERS[key] = load_manager(plugins=plugins)
    return mgr


def render_job(job: RenderJob):
    """Run ``job`` in this process; the same :class:`~stylekit.api.RenderResult` (and SVG
    bytes) as :func:`stylekit.render` with the same arguments.

    :raises StylekitError: as :func:`stylekit.render`; every error class pickles, so an
        executor hands it back to the submitting process with its message.
    """
    from stylekit.api import plugin_warnings, render_scene
    from stylekit.build import build_scene
    # no lights given: None, so that a scene file's own lights come in, as in render()
    scene, warnings = build_scene(list(job.inputs), job.camera, list(job.lights) or None,
                                  weld=job.weld, repair=job.repair, size=job.size,
                                  up=job.up, fov=job.fov, eye=job.eye, target=job.target)
    mgr = job_manager(job.plugins)
    return render_scene(scene, job.style, dict(job.overrides), manager=mgr,
                        warnings=plugin_warnings(mgr) + warnings)
