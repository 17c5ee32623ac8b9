"""examples/plugin-example is a real plugin: installed with pip into a temporary folder it
shows in `stylekit plugins` with its distribution and version, renders with its style,
passes its own tests (stylekit.testing's contract suite), and is gone once removed."""
from __future__ import annotations

import importlib.util
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "plugin-example"


def _can_build_without_isolation() -> str | None:
    """Why pip cannot build the example offline here, or None: setuptools before 70.1
    needs the wheel package for its bdist_wheel command."""
    import setuptools
    major, minor = (int(x) for x in setuptools.__version__.split(".")[:2])
    if (major, minor) >= (70, 1) or importlib.util.find_spec("wheel") is not None:
        return None
    return (f"setuptools {setuptools.__version__} without the wheel package cannot build a "
            f"wheel offline (pip install wheel)")


def _env(site: Path) -> dict:
    env = {k: v for k, v in os.environ.items() if k != "STYLEKIT_DISABLE_PLUGIN_AUTOLOAD"}
    env["PYTHONPATH"] = str(site)  # the "environment" the example is installed into
    return env


def _run(*args, cwd, env, timeout=120):
    return subprocess.run([sys.executable, *map(str, args)], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=timeout)


@pytest.mark.slow  # pip install and three stylekit runs
def test_the_example_plugin_installs_lists_renders_passes_its_tests_and_uninstalls(tmp_path):
    why = _can_build_without_isolation()
    assert why is None, why + " -- the test extra declares wheel, so the setup is broken"
    # a copy: pip builds in the source folder (build/, *.egg-info), which stays clean
    src = tmp_path / "src"
    shutil.copytree(EXAMPLE, src, ignore=shutil.ignore_patterns(
        "build", "*.egg-info", "__pycache__", ".pytest_cache"))
    site = tmp_path / "site"
    r = _run("-m", "pip", "install", "--no-deps", "--no-build-isolation", "--no-index",
             "--disable-pip-version-check", "-q", "--target", site, src, cwd=tmp_path,
             env=dict(os.environ))
    assert r.returncode == 0, r.stdout + r.stderr
    assert (site / "stylekit_example-0.1.0.dist-info" / "entry_points.txt").is_file()
    work = tmp_path / "work"  # not the source folder: stylekit_example comes from site
    work.mkdir()
    env = _env(site)

    r = _run("-m", "stylekit", "plugins", "--json", cwd=work, env=env)
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)
    algo = {a["name"]: a for a in doc["stages"]["contours"]}["elevation"]
    assert algo["source"] == "stylekit-example==0.1.0 (example)"
    assert [p["name"] for p in algo["params"]] == ["lines", "axis"]
    assert doc["broken"] == []
    r = _run("-m", "stylekit", "plugins", "contours", cwd=work, env=env)
    assert "elevation" in r.stdout and "stylekit-example==0.1.0" in r.stdout

    style = site / "stylekit_example" / "styles" / "elevation.style"
    out = work / "demo.svg"
    r = _run("-m", "stylekit", "render", "--demo", "--style", style, "--set", "lines=8",
             "-o", out, cwd=work, env=env)
    assert r.returncode == 0, r.stderr
    svg = out.read_text()
    assert 'id="layer-elevation"' in svg and svg.count('data-kind="isophote"') > 10

    # its own tests, run as its author runs them (stylekit.testing, the contract suite)
    r = _run("-m", "pytest", "-q", "-p", "no:cacheprovider", "--rootdir", src,
             "-c", src / "pyproject.toml", src / "tests", cwd=work, env=env, timeout=300)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-2000:]
    assert " passed" in r.stdout and "failed" not in r.stdout

    shutil.rmtree(site)  # "uninstalled": the entry point is gone with its folder
    r = _run("-m", "stylekit", "plugins", "--json", cwd=work, env=env)
    assert r.returncode == 0
    assert "elevation" not in {a["name"] for a in json.loads(r.stdout)["stages"]["contours"]}
    r = _run("-m", "stylekit", "render", "--demo", "--style", style, "-o", out, cwd=work,
             env=env)
    assert r.returncode == 4 and "no such style file" in r.stderr


def test_the_example_imports_only_the_public_modules():
    import re
    pattern = re.compile(r"^\s*(?:from|import) (stylekit(?:\.\w+)*)(?![\w.])", re.M)
    for path in sorted(EXAMPLE.rglob("*.py")):
        imports = set(pattern.findall(path.read_text()))
        allowed = {"stylekit.plugin"} | ({"stylekit.testing"} if "tests" in path.parts else
                                          set())
        assert imports <= allowed and imports, (path, imports)
