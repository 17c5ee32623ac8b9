"""How many threads stylekit may use: the CPU count, or ``STYLEKIT_THREADS``.

Threads help where the work runs in native code that releases the GIL (Embree's ray
traversal, large numpy operations).  ``STYLEKIT_THREADS=1`` turns all of it off;
results are the same either way.  Native code that may abort the process on odd input
(pymeshlab) runs in forked child processes (:func:`in_children`), so a crash there is
an error message, not the end of the render.
"""
from __future__ import annotations

import faulthandler
import os
import pickle
import signal
import sys
import tempfile
import warnings


def workers() -> int:
    """Threads to use, >= 1 (``STYLEKIT_THREADS`` if set to a positive integer)."""
    env = os.environ.get("STYLEKIT_THREADS", "").strip()
    if env.isdigit() and int(env) > 0:
        return min(int(env), 64)
    return max(1, min(8, os.cpu_count() or 1))


def can_fork() -> bool:
    """Can :func:`in_child` run work in a forked process here?  Linux only (macOS forks
    are unsafe with its system libraries; Windows has none); ``STYLEKIT_FORK=0`` turns
    it off."""
    return (hasattr(os, "fork") and sys.platform.startswith("linux")
            and os.environ.get("STYLEKIT_FORK", "1").strip() != "0")


def in_children(calls) -> list:
    """``[fn(*args) for fn, args in calls]``, each computed in its own forked child
    process (all started at once), results returned via pipes (pickled); computed in
    this process, one by one, when :func:`can_fork` is false.

    For native libraries that may abort the process (pymeshlab double-frees on some
    meshes): a child has its own heap and runs only its ``fn``; if it dies, this
    process gets a ChildProcessError.  Call it with no other thread of this process
    running (a fork copies only the calling thread, and locks held by the others would
    stay held in the child).  A child exits with ``os._exit`` (no atexit handlers, no
    flushing of the parent's buffers).

    :raises ChildProcessError: when ``fn`` raised in a child (with its message) or the
        child died (with its wait status).
    """
    calls = list(calls)
    if not can_fork():
        return [fn(*args) for fn, args in calls]
    started, results = [], []
    collected = 0  # children handed to _collect, which always reaps its child
    try:
        for fn, args in calls:
            started.append(_fork(fn, args))
        for pid, r, err in started:
            collected += 1
            results.append(_collect(pid, r, err))
        return results
    finally:
        for pid, r, err in started[collected:]:  # after an error: reap the others
            os.close(r)  # a child still writing gets EPIPE and exits
            os.waitpid(pid, 0)
            err.close()


def _fork(fn, args):
    r, w = os.pipe()
    err = tempfile.TemporaryFile()  # the child's stderr: a native abort writes its reason
    try:
        with warnings.catch_warnings():  # Python >= 3.12 warns about forking with threads
            warnings.simplefilter("ignore", DeprecationWarning)
            pid = os.fork()
    except OSError as e:  # e.g. no memory to copy the page tables of a huge process
        os.close(r)
        os.close(w)
        err.close()
        raise ChildProcessError(f"cannot start a worker process ({e}); STYLEKIT_FORK=0 "
                                f"computes in this process instead") from None
    if pid == 0:  # the child
        code = 0
        try:
            os.close(r)
            os.dup2(err.fileno(), 2)
            faulthandler.disable()  # a native abort here is reported by the parent
            try:
                data = pickle.dumps((True, fn(*args)), protocol=pickle.HIGHEST_PROTOCOL)
            except BaseException as e:  # noqa: BLE001 - reported to the parent
                code, data = 1, pickle.dumps((False, f"{type(e).__name__}: {e}"))
            view = memoryview(data)
            while view:
                view = view[os.write(w, view):]
        finally:
            os._exit(code)
    os.close(w)
    return pid, r, err


def _collect(pid, r, err):
    try:
        with os.fdopen(r, "rb") as f:
            data = f.read()  # blocks without the GIL
    finally:
        _, status = os.waitpid(pid, 0)
        err.seek(0)
        said = err.read().decode("utf-8", "replace").strip().splitlines()
        err.close()
    if not data:
        how = (f"killed by {signal.Signals(os.WTERMSIG(status)).name}"
               if os.WIFSIGNALED(status) else f"exit status {os.WEXITSTATUS(status)}")
        raise ChildProcessError(f"worker process {how}" + (f": {said[-1]}" if said else ""))
    ok, value = pickle.loads(data)
    if not ok:
        raise ChildProcessError(value)
    return value
