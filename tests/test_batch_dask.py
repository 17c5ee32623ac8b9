"""stylekit batch on a Dask LocalCluster: the same bytes as the local executor, suggestive
contours included, results streamed back and written by the client."""
from __future__ import annotations

import json
import os
import shutil

import pytest
from helpers import DATA

from stylekit.batching import batch
from stylekit.cli import main
from stylekit.errors import UsageError

distributed = pytest.importorskip("distributed")
# one worker runs them all, in this order, with one cluster (see the last test)
pytestmark = pytest.mark.xdist_group("dask")

# suggestive contours (and silhouettes) on three real models: the generator that caches
# curvature and, with pymeshlab, starts processes of its own -- it must work in a worker
SUGGESTIVE = """style "sugg"
pipeline {
  contours: silhouette, suggestive
  visibility: ray
  chaining: chain
}
layer lines {
  stroke color #000000 width 1px
}
"""


@pytest.fixture(scope="module")
def cluster():
    # two worker processes, one thread each: what the test checks is that the renders
    # leave this process and still give the same bytes
    with distributed.LocalCluster(n_workers=2, processes=True, threads_per_worker=1,
                                  dashboard_address=None) as c:
        yield c


@pytest.fixture
def library(tmp_path):
    lib = tmp_path / "lib"
    (lib / "more").mkdir(parents=True)
    shutil.copy(DATA / "cow.obj", lib / "cow.obj")
    shutil.copy(DATA / "fandisk.off", lib / "fandisk.off")
    shutil.copy(DATA / "elephant.off", lib / "more" / "elephant.off")
    (lib / "broken.off").write_text("OFF\n3 1 0\n0 0 0\n")  # truncated
    style = tmp_path / "sugg.style"
    style.write_text(SUGGESTIVE)
    return lib, style


def files(out) -> dict:
    return {p.relative_to(out).as_posix(): p.read_bytes()
            for p in sorted(out.rglob("*")) if p.suffix in (".svg", ".png")}


def statuses(out) -> dict:
    doc = json.loads((out / "manifest.json").read_text())
    return {m["model"]: (m["status"], m["output"], m["hashes"].get("output"))
            for m in doc["models"]}


def test_dask_gives_the_local_executors_bytes(cluster, library, tmp_path):
    lib, style = library
    local = batch(lib, style, tmp_path / "local", jobs=1)
    # pids of the workers: the renders must not run in this process
    with distributed.Client(cluster, set_as_default=False) as client:
        pids = set(client.run(os.getpid).values())
    assert len(pids) == 2 and os.getpid() not in pids
    seen = []
    dask = batch(lib, style, tmp_path / "dask", executor="dask",
                 scheduler=cluster.scheduler_address,
                 progress=lambda done, total, r: seen.append((done, total, r.status)))
    assert [r.status for r in local.results] == [r.status for r in dask.results] == \
        ["failed", "ok", "ok", "ok"]  # broken.off, cow.obj, fandisk.off, more/elephant.off
    assert "broken.off" in dask.failed[0].model and dask.failed[0].error
    out_local, out_dask = files(tmp_path / "local"), files(tmp_path / "dask")
    assert sorted(out_dask) == ["cow.obj.svg", "fandisk.off.svg", "more/elephant.off.svg"]
    assert out_dask == out_local  # byte-identical
    for name, svg in out_dask.items():
        assert svg.count(b'data-kind="suggestive"') > 5, name
    assert statuses(tmp_path / "dask") == statuses(tmp_path / "local")
    # streamed: one progress call per model as it arrived, counting up to the total
    assert [d for d, _, _ in seen] == [1, 2, 3, 4] and {t for _, t, _ in seen} == {4}
    assert not list((tmp_path / "dask").rglob("*.tmp"))

    # each worker's renders used cores // (worker threads on this host) threads
    with distributed.Client(cluster, set_as_default=False) as client:
        # a lambda travels by value and reads the worker's environment (os.environ.get
        # itself would carry this process's os.environ along)
        caps = set(client.run(lambda: os.environ.get("STYLEKIT_THREADS")).values())
    assert caps == {str(max(1, (os.cpu_count() or 1) // 2))}

    # resuming works the same on Dask: nothing to do the second time
    again = batch(lib, style, tmp_path / "dask", executor="dask", scheduler=cluster)
    assert again.count("skipped") == 3 and again.count("ok") == 0


def test_dask_png_through_the_cli(cluster, library, tmp_path):
    """--executor dask --scheduler ADDRESS with --format png: the workers convert, the
    client writes the PNG bytes, the same as the local executor's."""
    lib, style = library
    (lib / "broken.off").unlink()
    common = ["-s", str(style), "--format", "png", "--scale", "0.5", "-q"]
    assert main(["batch", str(lib), "-o", str(tmp_path / "d"), "--executor", "dask",
                 "--scheduler", cluster.scheduler_address, *common]) == 0
    assert main(["batch", str(lib), "-o", str(tmp_path / "l"), "--jobs", "1", *common]) == 0
    d = files(tmp_path / "d")
    assert sorted(d) == ["cow.obj.png", "fandisk.off.png", "more/elephant.off.png"]
    assert d == files(tmp_path / "l")
    assert all(v.startswith(b"\x89PNG") for v in d.values())


@pytest.mark.slow  # the client waits 10 s for the scheduler
def test_dask_without_a_reachable_scheduler_fails_the_batch(library, tmp_path):
    lib, style = library
    with pytest.raises(UsageError, match="scheduler"):
        batch(lib, style, tmp_path / "o", executor="dask")
    # nothing listens there: a usage error (exit 2) naming the address, after the wait
    assert main(["batch", str(lib), "-s", str(style), "-o", str(tmp_path / "o"), "-q",
                 "--executor", "dask", "--scheduler", "tcp://127.0.0.1:9"]) == 2
    assert not list((tmp_path / "o").rglob("*.svg"))


def test_a_model_over_the_timeout_on_dask_fails_and_the_batch_goes_on(cluster, library,
                                                                      tmp_path):
    """The worker cannot be stopped, but the client records the late model and moves on.
    Last in this file: the cancelled renders keep the cluster's workers busy a while."""
    lib, style = library
    report = batch(lib, style, tmp_path / "o", executor="dask", scheduler=cluster,
                   timeout=0.001)
    assert len(report.failed) == 4 and report.count("ok") == 0
    # (broken.off may fail for what it is first: a result that arrived is used)
    assert all("longer than 0.001 s" in r.error for r in report.failed
               if r.model != "broken.off")
    assert not list((tmp_path / "o").rglob("*.svg"))
    doc = json.loads((tmp_path / "o" / "manifest.json").read_text())
    assert [m["status"] for m in doc["models"]] == ["failed"] * 4
