"""The command line: demo, camera options, --profile, --dump, determinism across runs."""
from __future__ import annotations

import json

import numpy as np
from helpers import DATA, run_cli, svg_paths

from stylekit.cli import main
from stylekit.registry import STAGES


def test_demo_renders_every_feature_without_files(tmp_path):
    r = run_cli("render", "--demo", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    text = (tmp_path / "demo.svg").read_text()
    kinds = {k for k, _, _ in svg_paths(text)}
    assert {"silhouette", "crease", "border"} <= kinds


def test_two_runs_give_byte_identical_svg(tmp_path):
    for name in ("a.svg", "b.svg"):
        assert run_cli("render", DATA / "cow.obj", "-o", tmp_path / name).returncode == 0
    assert (tmp_path / "a.svg").read_bytes() == (tmp_path / "b.svg").read_bytes()


def test_camera_options_follow_the_convention(tmp_path):
    # A vertex at the target projects to the image centre; --eye with negative numbers works.
    out = tmp_path / "f.svg"
    code = main(["render", str(DATA / "fandisk.off"), "--eye", "-1.3,-2.07,1.04",
                 "--target", "0,0,0", "--up", "0,0,1", "--fov", "35", "--size", "800x600",
                 "-o", str(out), "--dump", str(tmp_path / "d.json")])
    assert code == 0
    text = out.read_text()
    assert 'width="800"' in text and 'height="600"' in text
    dump = json.loads((tmp_path / "d.json").read_text())
    cam = dump["camera"]
    assert cam["eye"] == [-1.3, -2.07, 1.04] and cam["F"] == 300 / np.tan(np.radians(17.5))


def test_profile_prints_every_stage(tmp_path, capsys):
    assert main(["render", str(DATA / "elephant.off"), "--up", "1,0,0", "-o",
                 str(tmp_path / "e.svg"), "--profile"]) == 0
    err = capsys.readouterr().err
    for stage in STAGES + ("load", "write", "total"):
        assert f"\n{stage} " in "\n" + err, stage


def test_dump_has_every_stage_with_pixel_and_world_coordinates(tmp_path):
    dump = tmp_path / "d.json"
    assert main(["render", str(DATA / "cow.obj"), "-o", str(tmp_path / "c.svg"),
                 "--dump", str(dump)]) == 0
    doc = json.loads(dump.read_text())
    assert [s["stage"] for s in doc["stages"]] == list(STAGES)
    vis = next(s for s in doc["stages"] if s["stage"] == "visibility")["curves"]
    n = len(vis["points"])
    assert n and len(vis["attrs"]["screen"]) == n and len(vis["attrs"]["visibility"]) == n
    assert set(vis["kinds"]) <= {"silhouette", "crease", "border", "intersection"}
    final = next(s for s in doc["stages"] if s["stage"] == "trimming")["curves"]
    assert final["offsets"][-1] == len(final["points"])
    # the dump's final curves are what the SVG draws
    paths = svg_paths((tmp_path / "c.svg").read_text())
    assert len(paths) == len(final["offsets"]) - 1


def test_plugins_lists_stages_algorithms_and_parameters():
    r = run_cli("plugins")
    assert r.returncode == 0
    for stage in STAGES:
        assert f"{stage}:" in r.stdout
    assert "built-in stylekit.plugins.contours.edges" in r.stdout
    assert "angle = 134 deg (float, 0..180 deg)" in r.stdout
    r = run_cli("plugins", "nosuchstage")
    assert r.returncode == 2 and "unknown stage 'nosuchstage'" in r.stderr


def test_usage_errors_exit_2(tmp_path):
    assert run_cli("render").returncode == 2
    r = run_cli("render", DATA / "cow.obj", "--size", "big")
    assert r.returncode == 2 and "WIDTHxHEIGHT" in r.stderr
    r = run_cli("render", DATA / "cow.obj", "--eye", "1,1,1", "--target", "1,1,1")
    assert r.returncode == 2 and "eye and target are the same point" in r.stderr
    r = run_cli("render", DATA / "cow.obj", "--up", "0,0,0")
    assert r.returncode == 2 and "up" in r.stderr


def test_stdout_output(tmp_path):
    r = run_cli("render", DATA / "elephant.off", "--up", "1,0,0", "-o", "-", cwd=tmp_path)
    assert r.returncode == 0 and r.stdout.startswith("<?xml") and not list(tmp_path.iterdir())


def test_styles_marks_what_cannot_render_yet_and_why():
    r = run_cli("styles")
    assert r.returncode == 0, r.stderr
    blocks = {b.split()[0]: b for b in r.stdout.split("\n") if b and not b.startswith(" ")}
    lines = r.stdout.splitlines()
    after = {lines[i].split()[0]: lines[i + 1] for i in range(len(lines) - 1)
             if lines[i] and not lines[i].startswith(" ")}
    # every built-in style renders now (ribbons have trimming, regions a regions stage)
    for name in ("outside-ribbon", "clipart-toon", "ink"):
        assert name in blocks
        assert "cannot render" not in after[name] and "lines only" not in after[name], \
            after[name]
    assert "cannot render" not in r.stdout and "lines only" not in r.stdout, r.stdout


def test_styles_marking_says_why_a_style_cannot_render(manager):
    # what `stylekit styles` prints under a style render would refuse: the checks it uses
    from stylekit.dsl.load import check_renderable, load_style_text
    from stylekit.errors import StyleError
    st = load_style_text('style "r"\npipeline { orientation: projected }\n'
                         'layer r { ribbon outside width 3px }\n', manager.registry)
    try:
        check_renderable(st, manager.registry)
    except StyleError as e:
        assert "ribbons need the trimming stage" in e.message
    else:
        raise AssertionError("a ribbon layer without trimming was accepted")
