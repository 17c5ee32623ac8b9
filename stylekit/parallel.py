"""How many threads stylekit may use (the CPU count, or ``STYLEKIT_THREADS``), and the
worker processes for native code that may take its process down.

Threads help where the work runs in native code that releases the GIL (Embree's ray
traversal, large numpy operations).  ``STYLEKIT_THREADS=1`` turns all of it off;
results are the same either way.  Native code that is unsafe beside other threads or
may abort the process on odd input (pymeshlab) runs in a pool of worker processes
(:func:`in_processes`) started by a fork server (spawn where there is none): a fresh
single-threaded process forks them, so they are safe to start from any thread of any
host (a Dask worker, a Jupyter kernel, a web server), and a crash there is an error
message, not the end of the render.
"""
from __future__ import annotations

import atexit
import contextvars
import faulthandler
import multiprocessing
import os
import sys
import tempfile
import threading
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool

#: Worker processes in the pool: suggestive contours' two pymeshlab fits run at once.
PROCESS_WORKERS = 2

_POOL: ProcessPoolExecutor | None = None
_POOL_LOCK = threading.Lock()


def workers() -> int:
    """Threads to use, >= 1 (``STYLEKIT_THREADS`` if set to a positive integer)."""
    env = os.environ.get("STYLEKIT_THREADS", "").strip()
    if env.isdigit() and int(env) > 0:
        return min(int(env), 64)
    return max(1, min(8, os.cpu_count() or 1))


def beside(fn, *args):
    """Start ``fn(*args)`` in a thread beside the caller when :func:`workers` allows two
    (else run it now); returns a zero-argument function that waits for and returns its
    result (an exception it raised is raised there).  For a pure computation whose time
    overlaps the caller's own native code (Embree, shapely and large numpy calls release
    the GIL): the answer does not depend on timing."""
    if workers() < 2:
        out = fn(*args)
        return lambda: out
    from concurrent.futures import ThreadPoolExecutor
    pool = ThreadPoolExecutor(1, thread_name_prefix="stylekit-beside")
    future = pool.submit(contextvars.copy_context().run, fn, *args)
    pool.shutdown(wait=False)
    return future.result


def start_method() -> str:
    """``forkserver`` where the platform has it (Linux, macOS), else ``spawn`` (Windows).
    Never ``fork``: a fork copies only the calling thread, and locks the others hold
    stay held in the child."""
    return "forkserver" if "forkserver" in multiprocessing.get_all_start_methods() \
        else "spawn"


def _new_pool(n: int) -> ProcessPoolExecutor:
    return ProcessPoolExecutor(n, mp_context=multiprocessing.get_context(start_method()),
                               initializer=faulthandler.disable)


def process_pool() -> ProcessPoolExecutor:
    """The process's pool of :data:`PROCESS_WORKERS` worker processes, made on first use
    and reused (its workers keep their imports, so later calls start fast); shut down at
    exit, and made anew after a worker died (:func:`in_processes`)."""
    global _POOL
    with _POOL_LOCK:
        if _POOL is None:
            _POOL = _new_pool(PROCESS_WORKERS)
        return _POOL


def _discard(pool: ProcessPoolExecutor) -> None:
    """Forget a broken pool (once, whichever thread saw it break first)."""
    global _POOL
    with _POOL_LOCK:
        if _POOL is pool:
            _POOL = None
    pool.shutdown(wait=False, cancel_futures=True)


@atexit.register
def _shutdown() -> None:
    with _POOL_LOCK:
        pool = _POOL
    if pool is not None:
        pool.shutdown(wait=True, cancel_futures=True)


def in_processes(calls) -> list:
    """``[fn(*args) for fn, args in calls]``, computed at once in the worker processes of
    :func:`process_pool` (``fn``, its arguments and its result are pickled: ``fn`` must
    be a module-level function).  Safe to call from any thread, and from several at once.

    For native libraries that are unsafe beside threads or may abort the process
    (pymeshlab double-frees on some meshes): a worker runs one call at a time, alone.
    When a worker dies, every call in the pool fails, so the shared pool is replaced
    and these calls are tried once more in a pool of their own (the death may have been
    another caller's); a death there is theirs.  A worker's stderr goes to a file per
    call meanwhile, so a native library's last words become the message instead of
    noise on this process's stderr.

    :raises ChildProcessError: a worker died (with its last line on stderr, if any), or
        workers cannot be started here (inside a daemonic process, such as a
        multiprocessing worker; or under a main script that is not a file, ``python -``,
        which multiprocessing's workers would try to import).
    :raises Exception: whatever ``fn`` raised in the worker, re-raised here.
    """
    calls = list(calls)
    main = sys.modules.get("__main__")
    path = getattr(main, "__file__", None)
    if getattr(getattr(main, "__spec__", None), "name", None) is None and path \
            and str(path).startswith("<"):
        raise ChildProcessError(f"cannot start a worker process under the main script "
                                f"{path} (multiprocessing would import it there)")
    with tempfile.TemporaryDirectory(prefix="stylekit-worker-") as errdir:
        pool = process_pool()
        try:
            return _run(pool, calls, os.path.join(errdir, "shared"))
        except BrokenProcessPool:
            _discard(pool)
        own = _new_pool(min(len(calls), PROCESS_WORKERS))
        try:
            return _run(own, calls, os.path.join(errdir, "own"))
        except BrokenProcessPool:
            said = _last_line([f"{errdir}/own-{i}.err" for i in range(len(calls))])
            raise ChildProcessError("a worker process died"
                                    + (f": {said}" if said else "")) from None
        finally:
            own.shutdown(wait=True, cancel_futures=True)


def _run(pool: ProcessPoolExecutor, calls: list, log_prefix: str) -> list:
    try:
        futures = [pool.submit(_run_logged, f"{log_prefix}-{i}.err", fn, args)
                   for i, (fn, args) in enumerate(calls)]
    except (AssertionError, OSError) as e:  # multiprocessing refused to start a worker
        _discard(pool)
        raise ChildProcessError(f"cannot start a worker process ({e})") from None
    return [f.result() for f in futures]


def _run_logged(log: str, fn, args):
    """In a worker: ``fn(*args)`` with file descriptor 2 sent to ``log`` meanwhile (a
    native abort writes its reason there, for the caller's message)."""
    saved = os.dup(2)
    fd = os.open(log, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
    try:
        os.dup2(fd, 2)
        return fn(*args)
    finally:
        os.dup2(saved, 2)
        os.close(saved)
        os.close(fd)


def _last_line(paths) -> str:
    for path in paths:
        try:
            with open(path, "rb") as f:
                lines = f.read().decode("utf-8", "replace").strip().splitlines()
        except OSError:
            continue
        if lines:
            return lines[-1].strip()
    return ""
