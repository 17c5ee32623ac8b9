"""Where a batch's renders run: worker processes on this machine, or a Dask cluster.

Both take the batch's picklable tasks and a ``render`` function (module-level, so it
pickles by reference) and hand every outcome -- the render's return value or the
exception it raised -- to ``finish`` in this process, as soon as it arrives.  Only this
process writes files, so outputs are written atomically, by one writer, whatever the
executor (nothing needs a shared output folder).

**Local** (:func:`run_local`): ``jobs`` spawned worker processes, each rendering with
``cores // jobs`` threads.

**Dask** (:func:`run_dask`, ``stylekit batch --executor dask --scheduler ADDRESS``): the
tasks go to an existing `Dask distributed <https://distributed.dask.org>`_ cluster and
the results stream back (``pip install 'stylekit[dask]'``).  To use a real cluster::

    # on the scheduler machine
    dask scheduler                                   # listens on tcp://HOST:8786
    # on every worker machine (same Python, stylekit and plugins installed)
    dask worker tcp://HOST:8786 --nworkers 4 --nthreads 1
    # on the client
    stylekit batch LIBRARY -s ink -o OUT --executor dask --scheduler tcp://HOST:8786

Workers open the model files and ``.style`` files by the absolute paths the client sees,
so LIBRARY and the style must be on a file system mounted at the same path on every
worker (NFS, a shared volume); ``--plugin`` modules must be importable there too.
``--nthreads 1`` with several ``--nworkers`` is the fast setting: a render uses
``cores // threads-per-worker`` threads of its own.  Suggestive contours with
``curvature = pymeshlab`` start worker processes of their own, which Dask's daemonic
worker processes may not: run such workers with
``DASK_DISTRIBUTED__WORKER__DAEMON=False`` (the default ``rusinkiewicz`` estimator
needs nothing).  ``--timeout`` marks a late model failed and cancels its task, but Dask
cannot stop a task already running: its worker thread is busy until it ends.
"""
from __future__ import annotations

import asyncio
import multiprocessing
import os
import threading
import time
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool

from stylekit.errors import BackendUnavailable, UsageError

#: Executors :func:`stylekit.batch` accepts.
EXECUTORS = ("local", "dask")
#: ``STYLEKIT_THREADS`` as this process started (read at import, before a Dask worker's
#: first task here sets it): a value its owner gave wins over the computed cap.
_OWN_THREADS = os.environ.get("STYLEKIT_THREADS")


def _init_worker(threads: int) -> None:
    """Worker initializer: cap the threads a render uses so jobs x threads <= cores, and
    end this worker when the batch's process dies (SIGKILL): the pool's queues keep a
    pipe end open in every worker, so an orphan would otherwise wait forever."""
    os.environ["STYLEKIT_THREADS"] = str(threads)
    parent = multiprocessing.parent_process()
    if parent is not None:
        threading.Thread(target=_exit_with, args=(parent,), name="stylekit-parent-watch",
                         daemon=True).start()


def _exit_with(parent) -> None:
    parent.join()  # returns when the parent process has ended
    os._exit(1)  # no clean-up to run: whatever this worker was doing is abandoned


def _late(timeout) -> TimeoutError:
    return TimeoutError(f"took longer than {timeout:g} s; stopped")


def run_local(todo: list, render, jobs: int, threads: int, timeout, finish) -> None:
    """Render ``todo`` (items whose ``[0]`` is the task) in ``jobs`` spawned worker
    processes, at most ``jobs`` tasks in flight, so that a task's clock starts when a
    worker takes it; ``finish(*item, outcome)`` for each.

    :param threads: threads per render (``STYLEKIT_THREADS`` in the workers).
    :param timeout: per-task limit, s, or None.  A task over it cannot be cancelled
        inside its worker: the pool's processes are killed and the other tasks in flight
        start again in a new pool.
    """
    if not todo:
        return
    ctx = multiprocessing.get_context("spawn")

    def new_pool():
        return ProcessPoolExecutor(jobs, mp_context=ctx, initializer=_init_worker,
                                   initargs=(threads,))

    pending = list(reversed(todo))  # pop() takes them in order
    flight: dict = {}  # future -> (item, deadline)
    pool = new_pool()
    try:
        while pending or flight:
            while pending and len(flight) < jobs:
                item = pending.pop()
                flight[pool.submit(render, item[0])] = (
                    item, None if timeout is None else time.monotonic() + timeout)
            deadlines = [d for _, d in flight.values() if d is not None]
            wait_for = None if not deadlines else max(0.0, min(deadlines) - time.monotonic())
            finished, _ = wait(list(flight), timeout=wait_for, return_when=FIRST_COMPLETED)
            broken = False
            for fut in finished:
                item, _ = flight.pop(fut)
                try:
                    outcome = fut.result()
                except BrokenProcessPool:
                    outcome = ChildProcessError("a worker process died while rendering "
                                                "(its native code crashed)")
                    broken = True
                except Exception as exc:  # noqa: BLE001 -- recorded, the batch goes on
                    outcome = exc
                finish(*item, outcome)
            now = time.monotonic()
            late = [f for f, (_, d) in flight.items() if d is not None and d <= now]
            for fut in late:
                item, _ = flight.pop(fut)
                finish(*item, _late(timeout))
            if late or broken:
                _kill(pool)
                pending.extend(reversed([item for item, _ in flight.values()]))
                flight.clear()
                pool = new_pool()
    finally:
        _kill(pool)


def _kill(pool: ProcessPoolExecutor) -> None:
    """Stop a pool now, its running tasks included (shutdown alone waits for them)."""
    # the executor has no public way to stop a running task: terminate its processes
    for proc in list(getattr(pool, "_processes", {}).values()):
        proc.terminate()
    pool.shutdown(wait=True, cancel_futures=True)


# -- Dask ------------------------------------------------------------------------------------

def _distributed():
    try:
        import distributed
    except ImportError:
        raise BackendUnavailable("--executor dask needs Dask distributed: pip install "
                                 "'stylekit[dask]'") from None
    return distributed


def connect(scheduler):
    """A ``distributed.Client`` and whether this call made it (and must close it).

    :param scheduler: a scheduler address (``tcp://HOST:8786``), a running
        ``distributed.Client`` (used as is), or a cluster object with a
        ``scheduler_address`` (``LocalCluster``, dask-jobqueue, dask-kubernetes).
    :raises UsageError: no scheduler given, or none answers at the address within 10 s.
    :raises BackendUnavailable: Dask distributed is not installed.
    """
    distributed = _distributed()
    if scheduler is None or (isinstance(scheduler, str) and not scheduler.strip()):
        raise UsageError("the dask executor needs a scheduler address "
                         "(--scheduler tcp://HOST:8786)")
    if isinstance(scheduler, distributed.Client):
        return scheduler, False
    address = getattr(scheduler, "scheduler_address", scheduler)
    try:
        return distributed.Client(address, timeout="10s", set_as_default=False), True
    except (OSError, TimeoutError, ValueError) as exc:
        raise UsageError(f"cannot reach the Dask scheduler at {address}: "
                         f"{' '.join(str(exc).split()) or type(exc).__name__}") from None


def host_threads(client) -> dict:
    """Host -> Dask worker threads on it, over all the cluster's workers."""
    out: dict = {}
    try:
        workers = client.scheduler_info(n_workers=-1)["workers"]  # all (the default: 5)
    except TypeError:  # distributed before 2025: always all of them
        workers = client.scheduler_info()["workers"]
    for info in workers.values():
        out[info["host"]] = out.get(info["host"], 0) + int(info["nthreads"])
    return out


def _on_dask_worker(render, task, threads_on_host: dict):
    """In a Dask worker: cap a render's threads at the host's cores divided by the Dask
    worker threads on that host (all its workers'), so that tasks x threads <= cores on
    every machine -- unless ``STYLEKIT_THREADS`` is set there -- then ``render(task)``."""
    if not _OWN_THREADS:  # the worker's owner did not set it
        from distributed import get_worker
        from distributed.comm import get_address_host
        worker = get_worker()
        here = threads_on_host.get(get_address_host(worker.address), worker.state.nthreads)
        os.environ["STYLEKIT_THREADS"] = str(max(1, (os.cpu_count() or 1) // max(1, here)))
    return render(task)


def run_dask(todo: list, render, scheduler, timeout, finish) -> None:
    """Render ``todo`` on the Dask cluster at ``scheduler`` (see :func:`connect`); the
    results stream back (``distributed.as_completed``) in the order they finish and
    ``finish(*item, outcome)`` runs here for each.

    At most as many tasks as the cluster has worker threads are in flight (twice as
    many without a timeout, to keep the workers busy), topped up as results arrive, so
    that a task's clock starts about when a worker takes it.  A task whose worker died is
    retried by Dask on another worker, and recorded as failed (``KilledWorker``) when
    workers keep dying on it.

    :param timeout: per-task limit, s, or None; see the module docstring.
    """
    if not todo:
        return
    distributed = _distributed()
    client, own = connect(scheduler)
    try:
        pending = list(reversed(todo))
        flight: dict = {}  # future -> (item, deadline)
        results = distributed.as_completed(loop=client.loop)
        per_host = host_threads(client)

        def top_up():
            threads = sum(client.nthreads().values()) or 1  # the cluster may have scaled
            room = threads if timeout is not None else 2 * threads
            while pending and len(flight) < room:
                item = pending.pop()
                # pure=False: the same task again (after --force) is rendered again
                fut = client.submit(_on_dask_worker, render, item[0], per_host, pure=False)
                flight[fut] = (item, None if timeout is None else time.monotonic() + timeout)
                results.add(fut)

        def arrived(fut):
            if fut not in flight:  # timed out and cancelled before
                return
            item, _ = flight.pop(fut)
            try:
                outcome = fut.result()
            except asyncio.CancelledError as exc:  # not an Exception: a BaseException
                outcome = ChildProcessError(f"the Dask task was cancelled ({exc})")
            except Exception as exc:  # noqa: BLE001 -- KilledWorker, the render's error
                outcome = exc
            finish(*item, outcome)

        top_up()
        if timeout is None:
            for fut in results:  # blocks until the next result: no polling delay
                arrived(fut)
                top_up()
            return
        while flight:
            # a running Dask task cannot be waited on with a deadline here: look often
            ready = results.next_batch(block=False)
            for fut in ready:
                arrived(fut)
            now = time.monotonic()
            for fut in [f for f, (_, d) in flight.items() if d <= now]:
                item, _ = flight.pop(fut)
                fut.cancel()
                finish(*item, _late(timeout))
            top_up()
            if not ready:
                time.sleep(0.02)
    finally:
        if own:
            client.close()
