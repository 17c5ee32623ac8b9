"""ruff over the whole tree (undefined names, unused variables, bugbear, cyclomatic complexity
at most 25 in the package), as in CI, and no package function longer than 80 lines."""
from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_ruff_is_clean():
    r = subprocess.run([sys.executable, "-m", "ruff", "check", "stylekit", "tests",
                        "benchmarks", "docs"], cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr


#: the longest function (lines, docstring included) a maintainer can hold in their head
MAX_FUNCTION_LINES = 80


def test_no_package_function_is_longer_than_80_lines():
    long = []
    for path in sorted((ROOT / "stylekit").rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                lines = node.end_lineno - node.lineno + 1
                if lines > MAX_FUNCTION_LINES:
                    long.append(f"{path.relative_to(ROOT)}:{node.lineno} {node.name} ({lines})")
    assert not long, long
