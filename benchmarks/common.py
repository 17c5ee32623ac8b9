"""Shared helpers for the benchmark scripts: models, cameras, timing."""
from __future__ import annotations

import statistics
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared"
MODELS = SHARED / "models"
AUTOCAM = SHARED / "peers" / "freestyle" / "autocam.py"

#: Every shared model and its up axis (from shared/models/MANIFEST.md).
UP = {"fandisk.off": "z", "elephant.off": "x", "elephant-with-holes.off": "x",
      "knot2.off": "y", "bunny00.off": "y", "cow.obj": "y", "man.off": "z", "bones.off": "z",
      "pig.stl": "z", "face000.ply": "y"}


def autocam(model: Path, up: str, direction: str | None = None, fov: float = 35) -> list:
    """Camera arguments from the Freestyle harness's autocam.py (same framing as the peer)."""
    cmd = [sys.executable, str(AUTOCAM), str(model), "--up", up, "--fov", str(fov)]
    if direction:
        cmd += ["--dir", direction]
    out = subprocess.check_output(cmd, text=True).split()
    # "--eye=-1,2,3" keeps negative vectors from being read as options
    return [f"{k}={v}" for k, v in zip(out[0::2], out[1::2])]


def median(xs) -> float:
    return statistics.median(xs)


def table(header, rows) -> str:
    """A Markdown table."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(lines)


def compile_package(python: str | None = None) -> None:
    """Write the bytecode of the stylekit that ``python`` imports (default: this one).

    A user's Python caches bytecode (pip compiles at install; an editable install on the
    first run), but a shell with ``PYTHONDONTWRITEBYTECODE`` set never does, and then
    every process compiles the whole package again (0.3 s of a small render on the 2-core
    machine).  Whole-process timings are taken with the bytecode written, as a user runs;
    imports read it even where writing is switched off."""
    python = python or sys.executable
    # -P: the working directory (a checkout) must not shadow the interpreter's stylekit
    folder = subprocess.check_output(
        [python, "-P", "-c", "import os, stylekit; print(os.path.dirname(stylekit.__file__))"],
        text=True).strip()
    subprocess.run([python, "-m", "compileall", "-q", "-j", "0", folder], check=True,
                   stdout=subprocess.DEVNULL)
