"""Line fidelity of every visibility algorithm on every shared model, two cameras each,
next to Blender Freestyle on the same cameras (the table of issue 4).

Cameras: autocam.py's default view and ``--dir -1,1.6,0.8`` (``--fov 35``, 1024x768, up
axis from the MANIFEST).  stylekit draws silhouettes, creases, borders and intersection
curves with ``ray``, ``voting`` or ``exact``; Freestyle its defaults.  Scores from
``../shared/oracle`` at 1.5 px and on the fine grid at 0.5 px; per-class recall; and the
number of strokes (fragmentation).  Needs Blender; writes ``benchmarks/out/fidelity.json``.
``--voting-early 0,4`` replaces the ``voting`` column by one column per early-stop sample
count (``voting(early = N)``, 0: every sample at every point), rendered side by side;
``--fragmentation`` takes it too.

``--fragmentation`` measures instead the ribbons paper's Fig. 3 e/f claim on the smooth
models (elephant, bunny00, knot2; both cameras): visible pieces from ``ray`` and from
``voting``, for face-normal silhouettes (plus creases, borders, intersections) and for
smooth silhouettes (``smooth_silhouette``), chained without angle splits so the count is
what visibility breaks; with F1 @1.5 px (against the oracle's face-normal reference, so
for smooth silhouettes only the comparison between the two is meaningful).  Writes
``benchmarks/out/fragmentation.json``.

The oracle's references and Freestyle's SVGs are those of ``continuity.py`` (same
arguments), cached there (``benchmarks/out/continuity/`` or ``$SK_CONTINUITY_CACHE``).

    python benchmarks/fidelity.py [--models a.off,b.obj] [--no-freestyle] [--fragmentation]
        [--voting-early 0,4] [--columns ray,voting,exact]
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from common import MODELS, ROOT, UP, autocam, table  # noqa: E402
from vs_freestyle import ORACLE, SIZE, run, score  # noqa: E402

DIRS = (None, "-1,1.6,0.8")
STYLE = ('style "fidelity-{name}"\npipeline {{\n  contours: silhouette, crease, border, '
         'intersection\n  visibility: {algo}\n}}\nlayer ink {{ stroke width 1px }}\n')


def voting_columns(early: str | None) -> list:
    """[(column name, visibility call)]: ``voting`` with its defaults, or one column per
    early-stop sample count in the comma-separated ``early``."""
    if not early:
        return [("voting", "voting")]
    return [(f"voting-early{int(e)}", f"voting(early = {int(e)})") for e in early.split(",")]


def measure(ref, svg, tag):
    a = score(ref, svg, f"{tag}.json")
    h = score(ref, svg, f"{tag}_hires.json", "--hires")
    pc = a["per_class"]
    return {"P": a["precision"], "R": a["recall"], "F1": a["f1"],
            "hires_F1_0.5": h["tolerance_sweep"]["0.5"]["f1"],
            "recall": {k: pc[k].get("recall") for k in ("occluding", "crease", "intersection")
                       if pc.get(k, {}).get("reference_px")},
            "paths": Path(svg).read_text().count("<path")}


FRAG_MODELS = ("elephant.off", "bunny00.off", "knot2.off")
FRAG_STYLE = ('style "frag"\npipeline {{\n  contours: {contours}\n  visibility: {algo}\n'
              '  chaining: chain(split_angle = 0deg)\n}}\nlayer ink {{ stroke width 1px }}\n')
FRAG_CONTOURS = {"face-normal": "silhouette, crease, border, intersection",
                 "smooth": "smooth_silhouette"}


def fragmentation(out: Path, env: dict, voting: list) -> None:
    """Visible pieces of ray against voting (see the module docstring); ``voting`` as
    from :func:`voting_columns`."""
    tmp = Path(tempfile.mkdtemp())
    results, rows = {}, []
    algos = [("ray", "ray"), *voting]
    for model in FRAG_MODELS:
        for d in DIRS:
            path = MODELS / model
            name = path.stem + ("" if d is None else "_b")
            cam = autocam(path, UP[model], d)
            ref = out / f"fidref_{name}"
            run([sys.executable, str(ORACLE / "reference.py"), str(path), *cam, "--size",
                 SIZE, "--out", str(ref)])
            for label, contours in FRAG_CONTOURS.items():
                cell = {}
                for col, algo in algos:
                    st = tmp / f"{label}-{col}.style"
                    st.write_text(FRAG_STYLE.format(contours=contours, algo=algo))
                    svg = out / f"frag_{name}.{label}.{col}.svg"
                    run(["stylekit", "render", str(path), *cam, "--size", SIZE, "--style",
                         str(st), "-o", str(svg), "-q"], env=env)
                    a = score(ref, svg, out / f"frag_{name}.{label}.{col}.json")
                    cell[col] = {"pieces": svg.read_text().count("<path"), "F1": a["f1"]}
                fewer = {col: 1 - cell[col]["pieces"] / max(cell["ray"]["pieces"], 1)
                         for col, _ in voting}
                results[f"{name}/{label}"] = dict(cell, fewer=fewer["voting"] if
                                                  len(voting) == 1 else fewer)
                row = [name, label, cell["ray"]["pieces"], f"{cell['ray']['F1']:.4f}"]
                for col, _ in voting:
                    row += [cell[col]["pieces"], f"{cell[col]['F1']:.4f}",
                            f"{100 * fewer[col]:.0f} %"]
                rows.append(row)
                print(name, label, json.dumps(results[f"{name}/{label}"]), file=sys.stderr)
    (out / "fragmentation.json").write_text(json.dumps(results, indent=2, sort_keys=True))
    print("Visible pieces (chained, no angle splits) and F1 @1.5 px; camera '_b' is "
          "--dir -1,1.6,0.8:\n")
    print(table(["model", "silhouettes", "ray pieces", "ray F1"] +
                [f"{col} {h}" for col, _ in voting for h in ("pieces", "F1", "fewer")], rows))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--models", default=",".join(UP))
    ap.add_argument("--no-freestyle", action="store_true")
    ap.add_argument("--fragmentation", action="store_true",
                    help="only the ray-vs-voting fragmentation table")
    ap.add_argument("--voting-early", metavar="N,N",
                    help="one voting column per early-stop sample count (0: off), side by "
                         "side; default: one column with voting's default")
    ap.add_argument("--columns", default="ray,voting,exact",
                    help="the visibility columns to render (comma-separated)")
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "out"))
    a = ap.parse_args()
    voting = voting_columns(a.voting_early)
    want = set(a.columns.split(","))
    algos = [c for c in [("ray", "ray"), *voting, ("exact", "exact")]
             if c[0] in want or (c[0].startswith("voting") and "voting" in want)]
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    env = dict(os.environ, STYLEKIT_DISABLE_PLUGIN_AUTOLOAD="1")
    if a.fragmentation:
        return fragmentation(out, env, voting)
    styles = {}
    tmp = Path(tempfile.mkdtemp())
    for col, algo in algos:
        styles[col] = tmp / f"{col}.style"
        styles[col].write_text(STYLE.format(name=col, algo=algo))
    results = {}
    for model in a.models.split(","):
        for d in DIRS:
            path = MODELS / model
            name = path.stem + ("" if d is None else "_b")
            cam = autocam(path, UP[model], d)
            base = out / f"fid_{name}"
            # the oracle's reference and Freestyle's SVG: continuity.py's cache (the same
            # arguments), made once per camera
            from continuity import CACHE, freestyle_svg, reference
            CACHE.mkdir(parents=True, exist_ok=True)
            ref = reference(path, cam, CACHE / f"ref_{name}")
            row = {}
            for col, _ in algos:
                svg = f"{base}.{col}.svg"
                run(["stylekit", "render", str(path), *cam, "--size", SIZE, "--style",
                     str(styles[col]), "-o", svg, "-q"], env=env)
                row[col] = measure(ref, svg, f"{base}.{col}")
            if not a.no_freestyle:
                fs = freestyle_svg(path, cam, CACHE / f"{name}.freestyle", env)
                row["freestyle"] = measure(ref, fs, f"{base}.fs")
            results[name] = row
            print(name, json.dumps(row), file=sys.stderr)
    (out / "fidelity.json").write_text(json.dumps(results, indent=2, sort_keys=True))
    cols = [col for col, _ in algos] + ([] if a.no_freestyle else ["freestyle"])
    rows = []
    for name, row in results.items():
        cells = [name]
        for c in cols:
            r = row[c]
            inter = r["recall"].get("intersection")
            cells.append(f"{r['F1']:.4f} / {r['hires_F1_0.5']:.4f} / {r['paths']}"
                         + ("" if inter is None else f" / {inter:.3f}"))
        rows.append(cells)
    print("Cells: F1 @1.5 px / hires F1 @0.5 px / strokes [/ intersection recall]; camera "
          "'_b' is --dir -1,1.6,0.8:\n")
    print(table(["model"] + cols, rows))
    for c in cols:
        f1 = [results[n][c]["F1"] for n in results]
        hi = [results[n][c]["hires_F1_0.5"] for n in results]
        print(f"\nmean {c}: F1 @1.5 px {sum(f1) / len(f1):.4f}, hires @0.5 px "
              f"{sum(hi) / len(hi):.4f}")


if __name__ == "__main__":
    main()
