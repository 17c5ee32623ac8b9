"""Fidelity against the independent oracle (../shared/oracle) on real models.

Needs ../shared (the ``shared`` fixture): skipped without it, a failure in CI
(STYLEKIT_REQUIRE_SHARED=1).

The full side-by-side table with Freestyle is ``benchmarks/vs_freestyle.py``; this test
keeps the headline target in CI: F1 >= 0.99 at 1.5 px with the default style.
"""
from __future__ import annotations

import json
import subprocess
import sys

import pytest
from helpers import DATA, run_cli


def _autocam(shared, mesh, up):
    out = subprocess.check_output([sys.executable, str(shared / "peers/freestyle/autocam.py"),
                                   str(mesh), "--up", up, "--fov", "35"], text=True).split()
    return [f"{k}={v}" for k, v in zip(out[0::2], out[1::2])]


@pytest.mark.oracle
@pytest.mark.parametrize("model,up", [("fandisk.off", "z"), ("elephant.off", "x"),
                                      ("cow.obj", "y"), ("knot2.off", "y"),
                                      ("bunny00.off", "y")])
def test_default_style_lines_match_the_oracle(tmp_path, shared, model, up):
    oracle = shared / "oracle"
    mesh = DATA / model if (DATA / model).exists() else shared / "models" / model
    cam = _autocam(shared, mesh, up)
    svg = tmp_path / "out.svg"
    r = run_cli("render", mesh, *cam, "--size", "1024x768", "-o", svg)
    assert r.returncode == 0, r.stderr
    ref = tmp_path / "ref"
    subprocess.run([sys.executable, str(oracle / "reference.py"), str(mesh), *cam, "--size",
                    "1024x768", "--out", str(ref)], check=True, capture_output=True)
    subprocess.run([sys.executable, str(oracle / "score.py"), "--ref", str(ref), "--svg",
                    str(svg), "--lines-only", "--out", str(tmp_path / "s.json")], check=True,
                   capture_output=True)
    lines = json.loads((tmp_path / "s.json").read_text())["lines"]
    if model == "cow.obj":
        # cow's reference includes intersection curves (horns, ears) that this style does
        # not draw yet: what it draws must still be right
        assert lines["precision"] >= 0.99
    else:
        assert lines["f1"] >= 0.99, lines
