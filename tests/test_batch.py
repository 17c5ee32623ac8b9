"""stylekit batch: mirrored outputs, failures recorded, resuming, workers, sidecars."""
from __future__ import annotations

import io
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest
import trimesh
from helpers import DATA

from stylekit.batching import BatchProgress, batch, safe_output
from stylekit.cli import main
from stylekit.dsl.load import builtin_styles

UNICODE = "sub/ü ber model.obj"


@pytest.fixture
def library(tmp_path):
    """cow.obj, a box with spaces and unicode in a subfolder, a sphere STL, a broken OFF."""
    lib = tmp_path / "lib"
    (lib / "sub").mkdir(parents=True)
    shutil.copy(DATA / "cow.obj", lib / "cow.obj")
    trimesh.creation.box().export(lib / UNICODE)
    trimesh.creation.icosphere(1).export(lib / "ball.stl")
    (lib / "broken.off").write_text("garbage\n")
    return lib


def run(lib, out, *extra, style="ink"):
    return main(["batch", str(lib), "-s", str(style), "-o", str(out), "-q", *extra])


def manifest(out) -> dict:
    return {m["model"]: m for m in json.loads((out / "manifest.json").read_text())["models"]}


def svgs(out) -> dict:
    return {p.relative_to(out).as_posix(): p.read_bytes() for p in sorted(out.rglob("*.svg"))}


def test_batch_renders_good_models_and_records_the_broken_one(library, tmp_path):
    out = tmp_path / "out"
    assert run(library, out, "--jobs", "1") == 6
    assert set(svgs(out)) == {"cow.obj.svg", "ball.stl.svg", f"{UNICODE}.svg"}
    m = manifest(out)
    assert list(m) == sorted(m) == ["ball.stl", "broken.off", "cow.obj", UNICODE]
    assert m["broken.off"]["status"] == "failed" and "OFF" in m["broken.off"]["error"]
    assert m["broken.off"]["output"] is None
    for name in ("ball.stl", "cow.obj", UNICODE):
        e = m[name]
        assert e["status"] == "ok" and e["error"] is None and e["faces"] > 0
        assert e["output"] == f"{name}.svg" and e["seconds"] > 0
        assert set(e["hashes"]) == {"model", "style", "params", "version", "output"}
    assert m["cow.obj"]["faces"] == 5804
    assert not list(out.rglob("*.tmp"))
    # the contact sheet parses and links every SVG relatively
    srcs = []

    class P(HTMLParser):
        def handle_starttag(self, tag, attrs):
            if tag == "img":
                srcs.append(dict(attrs)["src"])
    P().feed((out / "index.html").read_text())
    from urllib.parse import unquote
    assert sorted(unquote(s) for s in srcs) == sorted(svgs(out))

    # a second run skips everything it rendered and rewrites none of it
    mtimes = {p: p.stat().st_mtime_ns for p in out.rglob("*.svg")}
    assert run(library, out, "--jobs", "1") == 6
    assert {p: p.stat().st_mtime_ns for p in out.rglob("*.svg")} == mtimes
    m2 = manifest(out)
    assert {k: v["status"] for k, v in m2.items()} == {
        "ball.stl": "skipped", "broken.off": "failed", "cow.obj": "skipped", UNICODE: "skipped"}
    assert all(m2[k]["hashes"] == m[k]["hashes"] for k in m)

    # --force renders again, to the same bytes
    before = svgs(out)
    assert run(library, out, "--jobs", "1", "--force") == 6
    assert manifest(out)["cow.obj"]["status"] == "ok" and svgs(out) == before


def test_all_good_exits_0_and_prints_progress(library, tmp_path, capsys):
    (library / "broken.off").unlink()
    assert main(["batch", str(library), "-s", "ink", "-o", str(tmp_path / "o"),
                 "--jobs", "1"]) == 0
    err = capsys.readouterr().err
    assert "[1/3] ball.stl ok" in err and " s\n" in err
    assert "failed        0" in err and "ok            3" in err


class FakeTerminal(io.StringIO):
    def isatty(self):
        return True


def test_progress_bar_on_a_terminal_and_lines_in_a_log(library, tmp_path):
    """A terminal gets one bar redrawn in place (count, rate, ETA), a log one plain line
    per model, and -q nothing but the summary."""
    tty = FakeTerminal()
    progress = BatchProgress(tty)
    batch(library, "ink", tmp_path / "a", jobs=1, progress=progress)
    progress.close()
    text = tty.getvalue()
    frames = text.split("\r")
    assert len(frames) > 4 and "\n[" not in text  # redrawn in place, not one line each
    last = frames[-1]
    assert "4/4" in last and "model/s" in last and "100%" in last
    assert re.search(r"<\d\d:\d\d", frames[-2])  # tqdm's ETA, while models remain
    assert "broken.off: failed: " in text  # a failure is printed above the bar

    log = io.StringIO()
    batch(library, "ink", tmp_path / "b", jobs=1, progress=BatchProgress(log))
    lines = log.getvalue().splitlines()
    assert len(lines) == 4 and "\r" not in log.getvalue()
    assert re.fullmatch(r"\[4/4\] \S.* ok \d+\.\d\d s \(\d+\.\d\d models/s, ETA 0:00\)",
                        lines[-1])
    assert re.match(r"\[1/4\] ball\.stl ok .*ETA \d+:\d\d\)$", lines[0])


def test_a_models_warnings_reach_the_manifest_and_the_log(library, tmp_path):
    # a box with one face twice: the loader removes it and warns; the warning comes back
    # from the worker process into the manifest and the log, and a skipped model keeps it
    box = trimesh.creation.box()
    trimesh.Trimesh(box.vertices, np.vstack([box.faces, box.faces[:1]]),
                    process=False).export(library / "twice.off")
    logs = []
    for _ in range(2):
        log = io.StringIO()
        batch(library, "ink", tmp_path / "o", jobs=2, progress=BatchProgress(log))
        logs.append(log.getvalue())
    entry = manifest(tmp_path / "o")["twice.off"]
    assert entry["status"] == "skipped"
    assert len(entry["warnings"]) == 1 and "removed 1 duplicate faces" in entry["warnings"][0]
    assert manifest(tmp_path / "o")["cow.obj"]["warnings"] == []
    first = logs[0].splitlines()
    at = next(k for k, line in enumerate(first) if "] twice.off ok" in line)
    assert first[at + 1].startswith("  twice.off: ") and "duplicate faces" in first[at + 1]
    assert "duplicate faces" not in logs[1]  # shown once, when it was rendered


def test_quiet_prints_the_summary_only(library, tmp_path, capsys):
    assert run(library, tmp_path / "o", "--jobs", "1") == 6
    err = capsys.readouterr().err
    assert "[" not in err and "model" not in err and "failed        1" in err


def test_bad_arguments_fail_the_whole_batch(library, tmp_path):
    assert run(tmp_path / "nope", tmp_path / "o") == 3  # INPUT_ERROR
    assert run(library, tmp_path / "o", "--jobs", "0") == 2  # USAGE_ERROR
    assert run(library, tmp_path / "o", style="no-such-style") == 4  # STYLE_ERROR
    assert run(library, tmp_path / "o", "--set", "nosuch=1px") == 4
    (tmp_path / "file").write_text("")
    assert run(library, tmp_path / "file" / "o") == 7  # OUTPUT_ERROR
    assert not (tmp_path / "o" / "cow.obj.svg").exists()


def test_two_workers_give_the_same_bytes(library, tmp_path):
    assert run(library, tmp_path / "one", "--jobs", "1") == 6
    assert run(library, tmp_path / "two", "--jobs", "2") == 6
    assert svgs(tmp_path / "one") == svgs(tmp_path / "two")
    one, two = manifest(tmp_path / "one"), manifest(tmp_path / "two")
    assert {k: v["hashes"] for k, v in one.items()} == {k: v["hashes"] for k, v in two.items()}


def test_a_sidecar_changes_its_model_only(library, tmp_path):
    out = tmp_path / "out"
    run(library, out, "--jobs", "1")
    before = svgs(out)
    (library / "cow.obj.stylekit.toml").write_text(
        'eye = [3.0, 1.0, 2.0]\nsize = [400, 300]\n[params]\nwidth = "3px"\n')
    report = batch(library, "ink", out, jobs=1)
    status = {r.model: r.status for r in report.results}
    assert status == {"ball.stl": "skipped", "broken.off": "failed", "cow.obj": "ok",
                      UNICODE: "skipped"}
    cow = (out / "cow.obj.svg").read_text()
    assert cow != before["cow.obj.svg"].decode()
    assert 'width="400"' in cow and 'stroke-width="3"' in cow
    # the model's job is a RenderJob with the sidecar's camera: the same bytes as
    # rendering that job directly (and as stylekit render --eye 3,1,2 --size 400x300)
    import stylekit
    job = stylekit.RenderJob(str(library / "cow.obj"), "ink", eye=(3, 1, 2), size=(400, 300),
                             overrides={"width": "3px"})
    assert stylekit.render_job(job).svg == cow
    # a sidecar with a wrong value fails that model alone, with the reason
    (library / "cow.obj.stylekit.toml").write_text('fov = "wide"\n')
    r = {r.model: r for r in batch(library, "ink", out, jobs=1).results}
    assert r["cow.obj"].status == "failed" and "fov" in r["cow.obj"].error
    assert r["ball.stl"].status == "skipped"


def test_changing_the_style_file_renders_again(library, tmp_path):
    style = tmp_path / "mine.style"
    text = builtin_styles()["ink"].read_text()
    style.write_text(text)
    out = tmp_path / "out"
    assert batch(library, style, out, jobs=1).count("ok") == 3
    assert batch(library, style, out, jobs=1).count("skipped") == 3
    style.write_text(text.replace("param width = 1px", "param width = 2px"))
    report = batch(library, style, out, jobs=1)
    assert report.count("ok") == 3 and report.count("skipped") == 0
    assert 'stroke-width="2"' in (out / "cow.obj.svg").read_text()


def _recorded(out) -> bool:
    """Whether ``out``'s manifest records a model rendered (readable mid-run: it is
    written atomically)."""
    import json
    try:
        entries = json.loads((out / "manifest.json").read_text())
    except (OSError, ValueError):
        return False
    return any(e.get("status") == "ok" for e in entries.get("models", []))


def test_a_killed_run_resumes_to_the_same_outputs(library, tmp_path):
    (library / "broken.off").unlink()
    for i in range(4):  # enough work that the kill lands midway
        shutil.copy(DATA / "cow.obj", library / f"cow{i}.obj")
    ref = tmp_path / "ref"
    assert run(library, ref, "--jobs", "1") == 0
    out = tmp_path / "out"
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[1])}
    proc = subprocess.Popen([sys.executable, "-m", "stylekit", "batch", str(library), "-s",
                             "ink", "-o", str(out), "--jobs", "1", "-q"], env=env,
                            stderr=subprocess.DEVNULL)
    try:
        # killed once the manifest records a finished model and an SVG is on disk (the
        # entry is written just before its SVG, so either can be seen alone first; an SVG
        # written but not yet recorded is rendered again on resume, as it should be)
        deadline = time.monotonic() + 60
        while not (_recorded(out) and any(out.rglob("*.svg"))) and \
                time.monotonic() < deadline:
            time.sleep(0.01)
        proc.send_signal(signal.SIGKILL)
    finally:
        proc.wait()
    assert proc.returncode == -signal.SIGKILL
    written = set(svgs(out))
    assert 0 < len(written) < len(svgs(ref))  # killed midway, no partial SVG among them
    assert all(svgs(out)[k] == svgs(ref)[k] for k in written)
    report = batch(library, "ink", out, jobs=1)
    assert report.count("ok") + report.count("skipped") == len(svgs(ref))
    assert report.count("ok") < len(svgs(ref))  # what was done is not done again
    assert svgs(out) == svgs(ref)
    assert not [p for p in out.rglob("*") if p.name.endswith(".tmp")]


def test_symlinks_out_of_the_library_are_not_followed(library, tmp_path):
    outside = tmp_path / "outside"
    outside.mkdir()
    trimesh.creation.box().export(outside / "secret.obj")
    (library / "link.obj").symlink_to(outside / "secret.obj")
    (library / "linkdir").symlink_to(outside, target_is_directory=True)
    (library / "inner.obj").symlink_to(library / "ball.stl")  # inside: used
    os.rename(library / "inner.obj", library / "inner.stl")
    out = tmp_path / "out"
    report = batch(library, "ink", out, jobs=1)
    models = {r.model for r in report.results}
    assert "link.obj" not in models and not any(m.startswith("linkdir") for m in models)
    assert "inner.stl" in models
    assert all(p.resolve().is_relative_to(out.resolve()) for p in out.rglob("*"))


def test_output_names_never_escape():
    taken: set = set()
    assert safe_output("../x.obj", taken) == "_../x.obj.svg"
    assert safe_output("a/..", taken) == "a/_...svg"
    assert safe_output('we:ird*"name".obj', taken) == "we_ird__name_.obj.svg"
    assert safe_output("Cow.obj", taken) == "Cow.obj.svg"
    assert safe_output("cow.obj", taken) == "cow.obj~2.svg"  # one name on macOS/Windows


def test_a_model_over_the_timeout_fails_and_the_batch_goes_on(library, tmp_path):
    # the clock includes a spawned worker's start-up, far over 1 ms
    report = batch(library, "ink", tmp_path / "out", jobs=2, timeout=0.001)
    assert report.count("ok") == 0 and len(report.failed) == 4
    assert all("longer than" in r.error for r in report.failed if r.model != "broken.off")


BOOM = '''
from stylekit import hookimpl
from stylekit.registry import Algorithm
from stylekit.plugins.contours.edges import border

def boom(ctx, data):
    if len(ctx.scene.faces) > 1000:  # the cow, not the box or the sphere
        raise ValueError("too many faces for boom")
    return border(ctx, data)

@hookimpl
def stylekit_register_algorithms():
    return [Algorithm("contours", "boom", boom, (), "Borders; fails on big meshes.")]
'''


def test_a_plugin_exception_fails_its_model_only(library, tmp_path):
    import stylekit
    plugin = tmp_path / "boomplug.py"
    plugin.write_text(BOOM)
    style = tmp_path / "boom.style"
    style.write_text('style "boom"\npipeline {\n  contours: boom\n  visibility: ray\n'
                     '  chaining: chain\n}\nlayer ink {\n  select kind in {border}\n'
                     '  stroke color #000000 width 1px\n}\n')
    (library / "broken.off").unlink()
    # the library API: stylekit.batch(...) without importing a submodule first
    report = stylekit.batch(library, style, tmp_path / "out", jobs=2, plugins=[plugin])
    status = {r.model: r.status for r in report.results}
    assert status == {"ball.stl": "ok", "cow.obj": "failed", UNICODE: "ok"}
    assert "boom" in report.failed[0].error and "too many faces" in report.failed[0].error


@pytest.mark.slow
def test_acceptance_two_workers_broken_unicode_kill_and_resume(library, tmp_path):
    """The issue's acceptance run, on tests/data models: --jobs 2 over a library with a
    broken file and a name with spaces and unicode; then a second run; then a run
    SIGKILLed midway (its worker processes die with it) and resumed."""
    for i in range(3):  # enough work that the kill lands midway
        shutil.copy(DATA / "cow.obj", library / "sub" / f"cöw {i}.obj")
    ref = tmp_path / "ref"
    assert run(library, ref, "--jobs", "2") == 6
    m = manifest(ref)
    good = sorted(k for k in m if k != "broken.off")
    assert sorted(svgs(ref)) == sorted(f"{k}.svg" for k in good)
    assert m["broken.off"]["status"] == "failed" and m["broken.off"]["error"]
    assert all(m[k]["status"] == "ok" and m[k]["output"] == f"{k}.svg" for k in good)
    assert json.loads((ref / "manifest.json").read_text())["version"] == 2
    assert run(library, ref, "--jobs", "2") == 6
    assert {k: v["status"] for k, v in manifest(ref).items() if k != "broken.off"} == \
        dict.fromkeys(good, "skipped")

    psutil = pytest.importorskip("psutil")
    out = tmp_path / "out"
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[1])}
    proc = subprocess.Popen([sys.executable, "-m", "stylekit", "batch", str(library), "-s",
                             "ink", "-o", str(out), "--jobs", "2", "-q"], env=env,
                            stderr=subprocess.DEVNULL)
    workers = []
    try:
        deadline = time.monotonic() + 90
        while len(svgs(out) if out.is_dir() else {}) < 2 and time.monotonic() < deadline:
            workers = psutil.Process(proc.pid).children(recursive=True) or workers
            time.sleep(0.01)
        proc.send_signal(signal.SIGKILL)
    finally:
        proc.wait()
    assert proc.returncode == -signal.SIGKILL and workers
    gone, alive = psutil.wait_procs(workers, timeout=20)
    assert not alive  # no worker process outlives the killed batch
    written = svgs(out)
    assert 0 < len(written) < len(good)  # killed midway; every SVG there is whole
    assert all(written[k] == svgs(ref)[k] for k in written)
    report = batch(library, "ink", out, jobs=2)
    assert report.count("skipped") == len(written)  # done work is not done again
    assert report.count("ok") == len(good) - len(written)
    assert svgs(out) == svgs(ref)
    assert {k: v["hashes"] for k, v in manifest(out).items()} == \
        {k: v["hashes"] for k, v in manifest(ref).items()}
    assert not [p for p in out.rglob("*") if p.name.endswith(".tmp")]


@pytest.mark.parametrize("after", [False, True])
def test_a_killed_run_resumes_with_what_is_on_disk_and_nothing_more(library, tmp_path,
                                                                    monkeypatch, after):
    """The manifest records a model just before its output is written.  Killed between the
    two (``after`` False), the next run finds that output missing and renders it again;
    killed right after the output (True), it skips it.  The other order lost the record
    of an output already written, and the resumed run rendered it again (the
    kill-and-resume acceptance test failed so at load 3)."""
    import stylekit.batching as B
    out = tmp_path / "out"
    real, writes = B.write_output, []

    def killed_at_the_second(target, data):
        writes.append(target)
        if len(writes) == 2 and after:
            real(target, data)
        if len(writes) == 2:
            raise KeyboardInterrupt  # the process dies here
        real(target, data)
    monkeypatch.setattr(B, "write_output", killed_at_the_second)
    with pytest.raises(KeyboardInterrupt):
        batch(library, "ink", out, jobs=1)
    monkeypatch.setattr(B, "write_output", real)
    written = svgs(out)
    assert len(written) == (2 if after else 1)
    report = batch(library, "ink", out, jobs=1)
    assert report.count("skipped") == len(written)  # done work is not done again
    assert report.count("ok") == 3 - len(written)
