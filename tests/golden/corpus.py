"""The golden corpus: every built-in style (and the default) on three small models and the
demo scene, plus a few command-line cases, each reduced to the SHA-256 of its output.

A refactor must leave every hash as it is (``tests/test_golden.py``).  A change that alters
pictures on purpose regenerates the corpus with one command and says so in its commit:

    python tests/golden/corpus.py --write          # rewrite tests/golden/hashes.json
    python tests/golden/corpus.py --out DIR        # also keep every output in DIR, to diff
"""
from __future__ import annotations

import argparse
import hashlib
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
DATA = HERE.parent / "data"
HASHES = HERE / "hashes.json"
#: The models, small enough that the whole corpus renders in well under a minute.
MODELS = {"cow": "cow.obj", "elephant": "elephant.off", "fandisk": "fandisk.off"}
SIZE = (480, 360)
LIGHT = (-0.5, 0.8, 0.6)  # upper left, towards the viewer: every lit style has a light


def _digest(data) -> str:
    if isinstance(data, str):
        data = data.encode()
    return hashlib.sha256(data).hexdigest()


def _styles() -> list[str]:
    from stylekit.dsl.load import builtin_styles
    return [None] + sorted(builtin_styles())


def api_cases():
    """(case name, thunk returning the SVG text) for every model x style."""
    import stylekit
    from stylekit.demo import demo_lights, demo_meshes
    scenes = {name: ([DATA / f], [LIGHT], None) for name, f in MODELS.items()}
    scenes["demo"] = (demo_meshes(), demo_lights(), (0.0, 0.0, 1.0))
    for model, (meshes, lights, up) in scenes.items():
        for style in _styles():
            def run(meshes=meshes, lights=lights, up=up, style=style):
                return stylekit.render(meshes, style=style, lights=lights, size=SIZE,
                                       up=up).svg
            yield f"{model}/{style or 'default'}", run


def cli_cases(tmp: Path):
    """(case name, argv, output files) for the command-line cases."""
    cow = str(DATA / "cow.obj")
    yield "cli/render-demo", ["render", "--demo", "-o", str(tmp / "demo.svg")], ["demo.svg"]
    yield ("cli/render-demo-regions", ["render", "--demo", "--style", "clipart-toon",
                                       "-o", str(tmp / "toon.svg")], ["toon.svg"])
    yield ("cli/render-set", ["render", cow, "--style", "tapered-ink", "--set", "max_width=4px",
                              "--eye", "0,0.2,3", "--size", "400x300",
                              "-o", str(tmp / "set.svg")], ["set.svg"])
    yield ("cli/render-plotter", ["render", cow, "--plotter", "--size", "400x300",
                                  "-o", str(tmp / "plot.svg")], ["plot.svg"])
    yield ("cli/animate-turntable", ["animate", cow, "--turntable", "30", "--frames", "3",
                                     "--size", "320x240", "--style", "inside-outside", "-q",
                                     "-o", str(tmp / "anim")],
           ["anim/frame_0000.svg", "anim/frame_0001.svg", "anim/frame_0002.svg",
            "anim/index.html"])


def compute(out: Path | None = None, only=None) -> dict:
    """Every case's hash; with ``out``, every output is also written there."""
    hashes = {}
    for name, run in api_cases():
        if only and not any(o in name for o in only):
            continue
        text = run()
        hashes[name] = _digest(text)
        if out:
            dest = out / (name.replace("/", "__") + ".svg")
            dest.parent.mkdir(parents=True, exist_ok=True)
            dest.write_text(text)
    with tempfile.TemporaryDirectory() as t:
        tmp = Path(t)
        env = dict(os.environ, STYLEKIT_DISABLE_PLUGIN_AUTOLOAD="1")
        for name, argv, files in cli_cases(tmp):
            if only and not any(o in name for o in only):
                continue
            proc = subprocess.run([sys.executable, "-m", "stylekit.cli", *argv], env=env,
                                  capture_output=True, text=True, timeout=300)
            if proc.returncode != 0:
                raise RuntimeError(f"{name}: exit {proc.returncode}: {proc.stderr.strip()}")
            for f in files:
                data = (tmp / f).read_bytes()
                hashes[f"{name}/{f}"] = _digest(data)
                if out:
                    dest = out / (name.replace("/", "__") + "__" + f.replace("/", "__"))
                    dest.parent.mkdir(parents=True, exist_ok=True)
                    dest.write_bytes(data)
    return hashes


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--write", action="store_true", help="rewrite hashes.json")
    ap.add_argument("--out", type=Path, help="keep every output in this folder")
    args = ap.parse_args(argv)
    os.environ.setdefault("STYLEKIT_DISABLE_PLUGIN_AUTOLOAD", "1")
    hashes = compute(args.out)
    if args.write:
        HASHES.write_text(json.dumps(hashes, indent=1, sort_keys=True) + "\n")
        print(f"wrote {len(hashes)} hashes to {HASHES}")
        return 0
    want = json.loads(HASHES.read_text())
    bad = sorted(k for k in want.keys() | hashes.keys() if want.get(k) != hashes.get(k))
    for k in bad:
        print(f"differs: {k}")
    print(f"{len(hashes) - len(bad)} of {len(want)} golden outputs identical")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
