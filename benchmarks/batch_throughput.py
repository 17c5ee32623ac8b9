"""Throughput of ``stylekit batch``: models per second over the shared model library with
``--jobs 1``, ``--jobs 2`` and a Dask LocalCluster (2 worker processes x 1 thread), side
by side in one run, and the per-model overhead beyond the render itself.

The library is a copy of the top-level mesh files of ../shared/models (a batch does not
follow symlinks out of its library).  Every run renders every model (``force``) into a
fresh folder, so the wall time includes what a user waits for: worker start-up (spawned
processes import stylekit once each), pickling, writing the SVGs, the manifest after each
model and the contact sheet.  The Dask cluster is started before its run's clock (a
cluster is already up when one uses it); connecting the client is inside.  The Dask
rows are of warm workers (one untimed batch first: a cluster keeps its worker processes
between batches); the first batch on fresh workers is printed on its own line.

Each executor runs twice: over the N models, and over 2N (the library twice, in two
folders). Overhead per model = batch wall time x workers / models - the mean in-process
render time of the same models (this process, after a warm-up, the same style and
default framing, with the threads each of the batch's renders had: all cores for
``--jobs 1``, half for a 2-worker row), in worker-seconds per model. Over N models it
includes the start-up paid once per worker (spawning, importing stylekit, the first
render's lazy set-up); the *marginal* overhead, from the difference of the two runs
((wall 2N - wall N) x workers / N - the render), is what each further model costs beyond
its render. The shared machine is loaded by other users: compare the rows of one run,
not runs of different days.

    python benchmarks/batch_throughput.py [--style ink] [--repeat 3] [--json FILE]
"""
from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from common import MODELS, median, table  # noqa: E402

from stylekit.batching import _prepare, _render, batch, find_models, style_hash  # noqa: E402
from stylekit.io.meshes import FORMATS  # noqa: E402


def library_copy(dest: Path) -> list:
    """Copy the top-level mesh files of the shared library to ``dest``; their names."""
    dest.mkdir(parents=True)
    names = sorted(p.name for p in MODELS.iterdir()
                   if p.is_file() and p.name.lower().endswith(FORMATS))
    for name in names:
        shutil.copy(MODELS / name, dest / name)
    return names


def in_process_seconds(lib: Path, style: str, repeat: int, threads: int) -> dict:
    """Model -> median in-process render time, s, with ``threads`` render threads (the
    batch's own render function, so loading, rendering and the SVG text are counted,
    nothing else)."""
    os.environ["STYLEKIT_THREADS"] = str(threads)
    base = style_hash(style)
    tasks = [(rel, _prepare(rel, path, style, base, {}, ())[0]) for rel, path in
             find_models(lib)]
    _render(tasks[0][1])  # warm-up: imports, plugin manager
    out = {}
    for rel, task in tasks:
        times = []
        for _ in range(repeat):
            t0 = time.perf_counter()
            _render(task)
            times.append(time.perf_counter() - t0)
        out[rel] = median(times)
    del os.environ["STYLEKIT_THREADS"]
    return out


def run_batch(lib: Path, style: str, out: Path, **kw) -> tuple:
    t0 = time.perf_counter()
    report = batch(lib, style, out, force=True, **kw)
    wall = time.perf_counter() - t0
    failed = [(r.model, r.error) for r in report.failed]
    return wall, report, failed


def both(lib: Path, lib2: Path, style: str, out: Path, repeat: int, **kw) -> tuple:
    """``(wall N, wall 2N, failed, report N)`` of one executor, the walls medians of
    ``repeat`` runs (N and 2N alternating, so a change of the machine's load hits
    both), each into a fresh output folder."""
    walls, walls2, failed = [], [], []
    for i in range(repeat):
        wall, rep, f1 = run_batch(lib, style, out / f"n{i}", **kw)
        wall2, _, f2 = run_batch(lib2, style, out / f"2n{i}", **kw)
        walls.append(wall)
        walls2.append(wall2)
        failed += f1 + f2
    return median(walls), median(walls2), failed, rep


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--style", default="ink")
    ap.add_argument("--repeat", type=int, default=3,
                    help="in-process renders per model, and runs of each batch (medians)")
    ap.add_argument("--json", metavar="FILE", help="also write the numbers as JSON")
    args = ap.parse_args(argv)
    os.environ.setdefault("STYLEKIT_DISABLE_PLUGIN_AUTOLOAD", "1")
    tmp = Path(tempfile.mkdtemp(prefix="stylekit-throughput-"))
    try:
        lib = tmp / "lib"
        names = library_copy(lib)
        lib2 = tmp / "lib2"
        for half in ("a", "b"):  # the library twice: 2N models, the same renders
            shutil.copytree(lib, lib2 / half)
        n = len(names)
        print(f"{n} models from {MODELS}, style {args.style}, {os.cpu_count()} cores; "
              f"load average {' '.join(f'{x:.1f}' for x in os.getloadavg())}",
              file=sys.stderr)
        cores = os.cpu_count() or 1
        ref = in_process_seconds(lib, args.style, args.repeat, cores)  # as --jobs 1
        ref1 = in_process_seconds(lib, args.style, args.repeat, max(1, cores // 2))
        mean_ref = sum(ref.values()) / n
        r = args.repeat
        runs = [("--jobs 1", 1, *both(lib, lib2, args.style, tmp / "j1", r, jobs=1)),
                ("--jobs 2", 2, *both(lib, lib2, args.style, tmp / "j2", r, jobs=2))]
        try:
            import distributed
        except ImportError:
            print("Dask not installed (pip install 'stylekit[dask]'): no Dask row",
                  file=sys.stderr)
        else:
            with distributed.LocalCluster(n_workers=2, processes=True, threads_per_worker=1,
                                          dashboard_address=None, silence_logs=40) as c:
                t0 = time.perf_counter()
                cold, _, _ = run_batch(lib, args.style, tmp / "dask-cold", executor="dask",
                                       scheduler=c.scheduler_address)
                print(f"dask, first batch on fresh workers: {time.perf_counter() - t0:.2f} s "
                      f"wall ({n / cold:.2f} models/s)")
                runs.append(("dask LocalCluster 2x1, warm", 2,
                             *both(lib, lib2, args.style, tmp / "dask", r, executor="dask",
                                   scheduler=c.scheduler_address)))
        base_rate = n / runs[0][2]
        rows, doc = [], {"models": n, "cores": cores, "style": args.style,
                         "load_average": os.getloadavg(), "in_process_s": ref,
                         "in_process_half_threads_s": ref1, "runs": []}
        for name, workers, wall, wall2, failed, rep in runs:
            # against the render with the threads the batch's renders had
            mean = mean_ref if workers == 1 else sum(ref1.values()) / n
            overhead = wall * workers / n - mean
            marginal = (wall2 - wall) * workers / n - mean
            in_worker = sum(r.seconds for r in rep.results if r.status == "ok") / n
            rows.append((name, f"{wall:.2f}", f"{n / wall:.2f}",
                         f"{(n / wall) / base_rate:.2f}x", f"{in_worker:.3f}",
                         f"{overhead * 1000:+.0f}", f"{wall2:.2f}",
                         f"{n / (wall2 - wall):.2f}", f"{marginal * 1000:+.0f}",
                         len(failed)))
            doc["runs"].append({"name": name, "workers": workers, "wall_s": wall,
                                "wall_2n_s": wall2, "models_per_s": n / wall,
                                "marginal_models_per_s": n / (wall2 - wall),
                                "overhead_ms": overhead * 1000,
                                "marginal_overhead_ms": marginal * 1000,
                                "render_in_worker_mean_s": in_worker, "failed": failed})
        print(f"in-process render, mean over the {n} models: {mean_ref:.3f} s with {cores} "
              f"threads (the --jobs 1 reference), {sum(ref1.values()) / n:.3f} s with "
              f"{max(1, cores // 2)} (a worker's, for the 2-worker rows)")
        print(table(("run", "wall s (N)", "models/s", "vs jobs 1", "render in worker, "
                     "mean s", "overhead ms/model", "wall s (2N)", "marginal models/s",
                     "marginal overhead ms/model", "failed"), rows))
        print()
        print(table(("model", f"in-process s, {cores} threads",
                     f"{max(1, cores // 2)} threads"),
                    [(k, f"{v:.3f}", f"{ref1[k]:.3f}") for k, v in ref.items()]))
        if args.json:
            Path(args.json).write_text(json.dumps(doc, indent=2) + "\n")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
