"""The ribbons' look, for an artist's review (issue 21, "Look"): ``python docs/ribbon_look.py``
(needs CairoSVG and the shared models, ``../shared/models``).

Every built-in ribbon style (a style with a ``ribbon`` statement) on cow, bunny00,
elephant, man and face000, framed as the benchmarks frame them (``benchmarks/common.py``:
the Freestyle harness's autocam default view, ``--fov 35``, 1024x768), and the demo
animation (``stylekit animate --demo``, inside-outside and outside-ribbon), rendered,
rasterised with CairoSVG to ``OUT/<code>/<style>/<model>.png`` and cut into 4x zoom crops
(a 96x72 px box drawn at 384x288) at points of interest found in the drawing itself:

- ``tjunction``: an end of a visible contour stroke (the ``ink`` layer) within 1.5 px of
  another stroke's interior (4 px or more from its ends), or where three stroke ends meet;
- ``cusp``: a free end of a silhouette stroke (nothing else within 3 px: the silhouette
  turns away hidden), or a turn of more than 75 degrees within 3 px along a silhouette;
- ``thin``: a silhouette point with another stroke (or its own, 40 px or more away along
  it) within 10 px across: a leg, a horn, an ear, a gap between two parts;
- ``notch`` (per style): along the silhouette strokes, where the ribbon drawn beside the
  curve (ribbon layers only, measured across the curve on the raster) is under half its
  usual thickness for 2 px or more: a gap, a notch or a taper in the middle of a contour.

The first three come from the ``ink`` style's strokes (the same for every ribbon style on
a model); points closer than 48 px are merged (the higher score kept) and at most
``--per-kind`` of each kind kept, the most marked first.  Crops are written as
``OUT/<code>/<style>/<model>/<kind>-<x>-<y>.png`` and one contact sheet per style and
model, ``OUT/<code>/<style>/<model>-sheet.png``; the points as ``OUT/points.json``.

``--before REV`` renders a second code tree too (``git archive REV`` into a temporary
folder, or a path to a checkout) with the same cameras and the same crops, and writes
side-by-side sheets ``OUT/pairs/<style>/<model>-pairs.png``.  The before/after crops of
the ribbons page (``docs/images/ribbons/``) are the pairs listed in ``DOC_PAIRS``:
``--doc-images`` (re)writes them (needs ``--before``).

    python docs/ribbon_look.py [--out benchmarks/out/ribbon_look] [--before 0750de4]
        [--styles inside-outside,...] [--models cow.obj,...] [--no-demo] [--doc-images]
        [--pairs doc|seventh|eighth]
"""
from __future__ import annotations

import argparse
import io
import json
import math
import os
import re
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET
from pathlib import Path

import cairosvg
import numpy as np
from PIL import Image, ImageDraw
from scipy.spatial import cKDTree

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(ROOT / "benchmarks"))
from common import MODELS, UP, autocam  # noqa: E402

SIZE = (1024, 768)
MODELS_LOOKED_AT = ("cow.obj", "bunny00.off", "elephant.off", "man.off", "face000.ply")
ZOOM = 4
BOX = (96, 72)           # px of the drawing in one crop (drawn ZOOM x bigger)
MERGE = 48.0             # px: points of interest closer than this are one
DEMO_STYLES = ("inside-outside", "outside-ribbon")
DEMO_FRAMES = 8          # frames of the demo turntable (360 degrees)
DEMO_LOOK = (0, 2, 5)    # frames of it that are cropped
SVG = "{http://www.w3.org/2000/svg}"
_NUM = re.compile(r"[-+]?(?:\d*\.\d+|\d+\.?)(?:[eE][-+]?\d+)?")

#: The ribbons page's before/after crops: (style, model, (x, y) centre in px of the
#: 1024x768 drawing, file name, caption).  Chosen by looking (see the page).
DOC_PAIRS = [
    ("inside-outside", "cow.obj", (497, 272), "io-cow-back",
     "cow's back: butt-ended pieces with steps become one strip, but a pinched notch "
     "(two tapers meeting) stays where two chains join"),
    ("inside-outside", "bunny00.off", (298, 239), "io-bunny-ear",
     "bunny's ear tip: the broken, shingled tip closes into one strip"),
    ("inside-outside", "bunny00.off", (561, 413), "io-bunny-pinch",
     "bunny's neck: a continuous strip before, pinched to nothing at a run boundary after"),
    ("inside-outside", "man.off", (449, 205), "io-man-shoulder",
     "man's shoulder: a dozen stepped pieces become a few long ones"),
    ("inside-outside", "man.off", (453, 319), "io-man-armpit",
     "man's arm against the torso: the inner ribbon now fills the narrow gap as a black wedge"),
    ("inside-outside", "face000.ply", (603, 179), "io-face-border",
     "face000's scan border: bare ink before (borders drew no ribbon), a saw-toothed chain "
     "of blocks after"),
    ("inside-outside", "elephant.off", (297, 499), "io-elephant-foot",
     "elephant's foot: still notched along the sole's outline"),
    ("outside-ribbon", "man.off", (537, 345), "or-man-lens",
     "outside-ribbon, man's arm: a straight strip becomes a lens pinched at both ends"),
    ("camera-glow", "bunny00.off", (427, 307), "cg-bunny-chin",
     "camera-glow: solid butt-ended slabs become a fade, still in separate wedge-cut pieces"),
    ("wave", "bunny00.off", (387, 274), "wave-bunny",
     "wave: a saw-tooth (a wave per chain's u) becomes a 60 px swell"),
    ("shadow-edges", "elephant.off", (297, 499), "se-elephant-foot",
     "shadow-edges: zig-zag shadow boundary and stray lozenges, before and after alike"),
    ("inside-outside", "demo05", (417, 345), "io-demo-knot",
     "demo, frame 5: the torus hole fills with a black knot of inner ribbons"),
]

#: The seventh round's crops (``--doc-images --pairs seventh --before 06ae412``): width
#: edges at concave corners no longer cut by the medial axis's own branch.
SEVENTH_PAIRS = [
    ("inside-outside", "cow.obj", (552, 466), "io-cow-crotch",
     "the cow's front-leg crotch: the white wedges at both corners are filled"),
    ("inside-outside", "face000.ply", (477, 285), "io-face-teeth",
     "face000's scan border: the strip no longer pinches to nothing at each tooth"),
    ("inside-outside", "pig.stl", (488, 258), "io-pig-loop",
     "the pig's ear: the white keyhole inside its ribbon is gone"),
]
#: The eighth round's crops (``--doc-images --pairs eighth --before 138cdcb``): the outline
#: found twice on one image line cut out of the shorter copy before linking, and a
#: second curve of a kind beside a longer one dropped where it doubles it.
EIGHTH_PAIRS = [
    ("inside-outside", "face000.ply", (664, 352), "io-face-rim",
     "face000's rim: bare outline where the scan border ran beside the silhouette, now one "
     "strip through the fork"),
    ("inside-outside", "man.off", (462, 162), "io-man-chin",
     "the man's chin: the notch where two copies of the outline met is gone"),
    ("inside-outside", "bunny00.off", (440, 556), "io-bunny-paw",
     "bunny00's paw: two silhouettes of one fold 1 px apart, a bare line and a wedge, now "
     "one strip"),
]
PAIRS = {"doc": DOC_PAIRS, "seventh": SEVENTH_PAIRS, "eighth": EIGHTH_PAIRS}


# -- rendering ----------------------------------------------------------------------------

def ribbon_styles(code: Path) -> list:
    """The built-in styles of a code tree that draw ribbons (a ``ribbon`` statement)."""
    d = code / "stylekit" / "styles"
    return sorted(p.stem for p in d.glob("*.style")
                  if re.search(r"^\s*ribbon\s+(inside|outside|both)\b", p.read_text(), re.M))


def stylekit(code: Path, *args):
    env = dict(os.environ, PYTHONPATH=str(code))
    r = subprocess.run([sys.executable, "-m", "stylekit", *args], env=env, cwd=code,
                       capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(f"stylekit {' '.join(args[:3])} failed: {r.stderr[-600:]}")


def render(code: Path, model: str, style: str, svg: Path):
    if svg.exists():
        return
    svg.parent.mkdir(parents=True, exist_ok=True)
    cam = autocam(MODELS / model, UP[model])
    stylekit(code, "render", str(MODELS / model), *cam, "--size", "x".join(map(str, SIZE)),
             "--style", style, "-o", str(svg), "-q")


def animate(code: Path, style: str, out: Path):
    if (out / f"frame_{DEMO_FRAMES - 1:04d}.svg").exists():
        return
    stylekit(code, "animate", "--demo", "--style", style, "--frames", str(DEMO_FRAMES),
             "--size", "x".join(map(str, SIZE)), "-o", str(out), "-q")


def raster(svg_text: str, scale: float = 1.0) -> Image.Image:
    png = cairosvg.svg2png(bytestring=svg_text.encode(), background_color="white",
                           scale=scale)
    return Image.open(io.BytesIO(png)).convert("RGB")


def ribbons_only(svg_text: str) -> str:
    """The SVG with every element that is not a ribbon polygon removed."""
    root = ET.fromstring(svg_text)
    for parent in list(root.iter()):
        for el in list(parent):
            if el.tag == SVG + "path" and not el.get("data-kind", "").startswith("ribbon"):
                parent.remove(el)
    return ET.tostring(root, encoding="unicode")


# -- reading strokes ----------------------------------------------------------------------

def polylines(svg_text: str, kinds=None) -> list:
    """[(kind, points (N, 2))] of the SVG's stroked paths (M/L only; stylekit writes those)."""
    out = []
    for el in ET.fromstring(svg_text).iter(SVG + "path"):
        kind = el.get("data-kind", "")
        if kind.startswith("ribbon") or (kinds and kind not in kinds):
            continue
        for sub in re.split(r"(?=[Mm])", el.get("d", "")):
            xy = [float(v) for v in _NUM.findall(sub)]
            if len(xy) >= 4:
                out.append((kind, np.array(xy).reshape(-1, 2)))
    return out


def resample(p: np.ndarray, step: float = 1.0) -> np.ndarray:
    seg = np.linalg.norm(np.diff(p, axis=0), axis=1)
    s = np.concatenate([[0], np.cumsum(seg)])
    if s[-1] < step:
        return p[[0, -1]]
    t = np.arange(0, s[-1], step)
    return np.column_stack([np.interp(t, s, p[:, 0]), np.interp(t, s, p[:, 1])])


def _interior_tree(lines):
    pts, owner, arc, end_dist = [], [], [], []
    for i, (_, p) in enumerate(lines):
        q = resample(p, 0.5)
        s = np.arange(len(q)) * 0.5
        pts.append(q)
        owner.append(np.full(len(q), i))
        arc.append(s)
        end_dist.append(np.minimum(s, s[-1] - s))
    return (cKDTree(np.concatenate(pts)), np.concatenate(owner), np.concatenate(arc),
            np.concatenate(end_dist))


def points_of_interest(svg_text: str) -> list:
    """[{kind, x, y, score}] T-junctions, cusps and thin parts of the drawing's strokes."""
    lines = [(k, p) for k, p in polylines(svg_text, {"silhouette", "crease", "border",
                                                     "intersection"})
             if np.linalg.norm(np.diff(p, axis=0), axis=1).sum() > 3]
    if not lines:
        return []
    tree, owner, arc, end_dist = _interior_tree(lines)
    ends = np.array([p[j] for _, p in lines for j in (0, -1)])
    end_owner = np.repeat(np.arange(len(lines)), 2)
    etree = cKDTree(ends)
    found = []
    for _e, (xy, i) in enumerate(zip(ends, end_owner)):
        near = [j for j in tree.query_ball_point(xy, 1.5) if owner[j] != i]
        interior = [j for j in near if end_dist[j] >= 4]
        meeting = {end_owner[j] for j in etree.query_ball_point(xy, 1.5)} - {i}
        if interior or len(meeting) >= 2:
            found.append(dict(kind="tjunction", x=xy[0], y=xy[1],
                              score=1.0 + len(meeting) + bool(interior)))
        elif lines[i][0] == "silhouette" and not [j for j in tree.query_ball_point(xy, 3.0)
                                                   if owner[j] != i]:
            found.append(dict(kind="cusp", x=xy[0], y=xy[1], score=1.0))
    for i, (kind, p) in enumerate(lines):
        if kind != "silhouette":
            continue
        q = resample(p, 1.0)
        if len(q) >= 7:  # sharp turns: the angle between the tangents 3 px before and after
            a, b = q[3:-3] - q[:-6], q[6:] - q[3:-3]
            cos = (a * b).sum(1) / (np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1)
                                    + 1e-9)
            ang = np.degrees(np.arccos(np.clip(cos, -1, 1)))
            for j in np.flatnonzero(ang > 75):
                found.append(dict(kind="cusp", x=q[j + 3, 0], y=q[j + 3, 1],
                                  score=ang[j] / 90))
        s = np.arange(len(q))
        for j in range(0, len(q), 2):  # thin parts
            best = None
            for k in tree.query_ball_point(q[j], 10.0):
                if owner[k] == i and abs(arc[k] - s[j]) < 40:
                    continue
                d = np.linalg.norm(tree.data[k] - q[j])
                if d > 2.0 and (best is None or d < best):
                    best = d
            if best is not None:
                found.append(dict(kind="thin", x=q[j, 0], y=q[j, 1], score=10.0 / best))
    return found


def notches(svg_text: str, strokes_svg: str) -> list:
    """[{kind: notch, x, y, score}] where the ribbon beside a silhouette stroke of
    ``strokes_svg`` is under half its usual thickness (measured on the ribbons-only
    raster, across the curve, 0.5 px steps out to 16 px on both sides)."""
    im = np.asarray(raster(ribbons_only(svg_text)).convert("L"), float)
    ink = im < 200
    samples = []
    for _kind, p in polylines(strokes_svg, {"silhouette"}):
        q = resample(p, 1.0)
        if len(q) < 8:
            continue
        t = np.gradient(q, axis=0)
        t /= np.linalg.norm(t, axis=1, keepdims=True) + 1e-9
        n = np.column_stack([-t[:, 1], t[:, 0]])
        off = np.arange(-16, 16.5, 0.5)
        xy = q[:, None, :] + off[None, :, None] * n[:, None, :]
        xi = np.clip(np.round(xy[..., 0]).astype(int), 0, SIZE[0] - 1)
        yi = np.clip(np.round(xy[..., 1]).astype(int), 0, SIZE[1] - 1)
        hit = ink[yi, xi]
        # thickness: the run of ribbon through (or next to) the curve, either side
        c = len(off) // 2
        thick = np.zeros(len(q))
        for side in (slice(c, None), slice(c, None, -1)):
            h = hit[:, side]
            run = np.argmin(np.concatenate([h, np.zeros((len(q), 1), bool)], 1), axis=1)
            thick += run * 0.5
        samples.append((q, thick))
    if not samples:
        return []
    usual = np.median(np.concatenate([t for _, t in samples]))
    out = []
    for q, thick in samples:
        low = thick < 0.5 * usual
        j = 0
        while j < len(low):
            if not low[j]:
                j += 1
                continue
            k = j
            while k < len(low) and low[k]:
                k += 1
            if k - j >= 2 and j > 0 and k < len(low):  # not at the stroke's own ends
                m = (j + k) // 2
                out.append(dict(kind="notch", x=q[m, 0], y=q[m, 1],
                                score=(k - j) * (1 - thick[j:k].mean() / max(usual, 1e-9))))
            j = k
    return out


def select(points: list, per_kind: int) -> list:
    """At most ``per_kind`` of each kind, greedily by score, none within MERGE px of one
    already taken (of any kind)."""
    taken = []
    for kind in ("tjunction", "cusp", "thin", "notch"):
        n = 0
        for p in sorted((p for p in points if p["kind"] == kind), key=lambda p: -p["score"]):
            if n == per_kind:
                break
            if all(math.hypot(p["x"] - t["x"], p["y"] - t["y"]) >= MERGE for t in taken):
                taken.append(dict(p, x=round(float(p["x"])), y=round(float(p["y"])),
                                  score=round(float(p["score"]), 2)))
                n += 1
    return taken


# -- crops --------------------------------------------------------------------------------

def crop(big: Image.Image, x: float, y: float) -> Image.Image:
    """The ZOOM x raster's box of BOX px of the drawing centred on (x, y)."""
    w, h = BOX
    x0 = min(max(x - w / 2, 0), SIZE[0] - w)
    y0 = min(max(y - h / 2, 0), SIZE[1] - h)
    return big.crop(tuple(round(v * ZOOM) for v in (x0, y0, x0 + w, y0 + h)))


def label(im: Image.Image, text: str) -> Image.Image:
    im = im.copy()
    d = ImageDraw.Draw(im)
    d.rectangle((0, 0, 7 * len(text) + 6, 14), fill="white")
    d.text((3, 1), text, fill=(200, 0, 0))
    return im


def sheet(tiles: list, cols: int = 3) -> Image.Image:
    w, h = tiles[0].size
    rows = -(-len(tiles) // cols)
    out = Image.new("RGB", (cols * (w + 4), rows * (h + 4)), (120, 120, 120))
    for i, t in enumerate(tiles):
        out.paste(t, ((i % cols) * (w + 4), (i // cols) * (h + 4)))
    return out


def save_small(im: Image.Image, path: Path):
    """PNG in 64 grey levels, or 64 colours (the drawings are grey or a few colours on
    white): small files."""
    path.parent.mkdir(parents=True, exist_ok=True)
    a = np.asarray(im.convert("RGB")).astype(int)
    if (a == a[..., :1]).all():
        g = a[..., 0]
        Image.fromarray(np.where(g >= 250, 255, g // 4 * 4).astype(np.uint8), "L").save(
            path, optimize=True)
    else:
        im.convert("RGB").quantize(64).save(path, optimize=True)


# -- the review ---------------------------------------------------------------------------

def code_tree(rev: str, tmp: Path) -> Path:
    """A path to a checkout of ``rev``: itself if it is a folder, else ``git archive``."""
    if Path(rev).is_dir():
        return Path(rev).resolve()
    dest = tmp / rev
    dest.mkdir(parents=True)
    arch = subprocess.run(["git", "-C", str(ROOT), "archive", rev], check=True,
                          capture_output=True).stdout
    subprocess.run(["tar", "-x", "-C", str(dest)], input=arch, check=True)
    return dest


def views(styles, models, demo: bool) -> list:
    """[(style, view name, kind, what)]: a model render or a demo animation frame."""
    out = [(s, Path(m).stem, "model", m) for s in styles for m in models]
    if demo:
        out += [(s, f"demo{f:02d}", "demo", f) for s in DEMO_STYLES if s in styles
                for f in DEMO_LOOK]
    return out


def svg_of(code: Path, base: Path, style: str, name: str, kind: str, what) -> Path:
    if kind == "model":
        svg = base / style / f"{name}.svg"
        render(code, what, style, svg)
        return svg
    animate(code, style, base / style / "demo")
    return base / style / "demo" / f"frame_{what:04d}.svg"


def review(codes: dict, styles, models, demo, out: Path, per_kind: int) -> dict:
    """Render, rasterise and crop every view for every code tree; the points of interest
    come from the first tree (the one under review)."""
    first = next(iter(codes))
    pts_file = out / "points.json"
    points = json.loads(pts_file.read_text()) if pts_file.exists() else {}
    vs = views(styles, models, demo)
    geo = {}
    for style, name, kind, what in vs:
        key = f"{style}/{name}"
        if key not in points:
            base = out / first
            if kind == "model":
                if name not in geo:
                    ink = base / "ink" / f"{name}.svg"
                    render(codes[first], what, "ink", ink)
                    geo[name] = (ink.read_text(), points_of_interest(ink.read_text()))
                strokes, found = geo[name]
                svg = svg_of(codes[first], base, style, name, kind, what).read_text()
            else:
                svg = svg_of(codes[first], base, style, name, kind, what).read_text()
                strokes, found = svg, points_of_interest(svg)
            points[key] = select(found + notches(svg, strokes), per_kind)
            pts_file.parent.mkdir(parents=True, exist_ok=True)
            pts_file.write_text(json.dumps(points, indent=1))
        for tag, code in codes.items():
            base = out / tag
            svg = svg_of(code, base, style, name, kind, what)
            text = svg.read_text()
            whole = base / style / f"{name}.png"
            if not whole.exists():
                raster(text).save(whole, optimize=True)
            big = raster(text, ZOOM)
            tiles = []
            for p in points[key]:
                c = crop(big, p["x"], p["y"])
                save_small(c, base / style / name / f"{p['kind']}-{p['x']}-{p['y']}.png")
                tiles.append(label(c, f"{p['kind']} {p['x']},{p['y']} {tag}"))
            if tiles:
                sheet(tiles).save(base / style / f"{name}-sheet.png", optimize=True)
            print(f"{tag} {key}: {len(tiles)} crops", file=sys.stderr)
    if len(codes) == 2:
        after, before = codes
        for style, name, _, _ in vs:
            tiles = []
            for p in points[f"{style}/{name}"]:
                f = f"{p['kind']}-{p['x']}-{p['y']}.png"
                b = Image.open(out / before / style / name / f).convert("RGB")
                a = Image.open(out / after / style / name / f).convert("RGB")
                tiles += [label(b, f"{p['kind']} {p['x']},{p['y']} {before}"),
                          label(a, f"{after}")]
            if tiles:
                (out / "pairs" / style).mkdir(parents=True, exist_ok=True)
                sheet(tiles, cols=4).save(out / "pairs" / style / f"{name}-pairs.png",
                                          optimize=True)
    return points


def doc_images(codes: dict, out: Path, pairs=DOC_PAIRS):
    """docs/images/ribbons/<file>.png: before | after, side by side, for ``pairs``."""
    after, before = codes
    dest = HERE / "images" / "ribbons"
    for style, model, (x, y), fname, _ in pairs:
        name = Path(model).stem if "." in model else model
        pair = []
        for tag in (before, after):
            big = raster((out / tag / style / f"{name}.svg").read_text()
                         if not name.startswith("demo") else
                         (out / tag / style / "demo" /
                          f"frame_{int(name[4:]):04d}.svg").read_text(), ZOOM)
            pair.append(crop(big, x, y))
        w, h = pair[0].size
        im = Image.new("RGB", (2 * w + 6, h), (150, 150, 150))
        im.paste(pair[0], (0, 0))
        im.paste(pair[1], (w + 6, 0))
        save_small(im, dest / f"{fname}.png")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "out" / "ribbon_look"))
    ap.add_argument("--before", help="a git revision or a checkout's folder to compare with")
    ap.add_argument("--styles", help="comma-separated (default: every built-in ribbon style)")
    ap.add_argument("--models", default=",".join(MODELS_LOOKED_AT))
    ap.add_argument("--per-kind", type=int, default=3, help="crops per kind and view")
    ap.add_argument("--no-demo", action="store_true", help="leave out the demo animation")
    ap.add_argument("--doc-images", action="store_true",
                    help="write docs/images/ribbons/ from DOC_PAIRS (needs --before)")
    ap.add_argument("--pairs", choices=sorted(PAIRS), default="doc",
                    help="which crops --doc-images writes (seventh: SEVENTH_PAIRS, eighth: "
                    "EIGHTH_PAIRS)")
    a = ap.parse_args(argv)
    out = Path(a.out)
    styles = a.styles.split(",") if a.styles else ribbon_styles(ROOT)
    with tempfile.TemporaryDirectory() as tmp:
        codes = {"after": ROOT}
        if a.before:
            codes["before"] = code_tree(a.before, Path(tmp))
        review(codes, styles, a.models.split(","), not a.no_demo, out, a.per_kind)
        if a.doc_images:
            if not a.before:
                ap.error("--doc-images needs --before")
            doc_images(codes, out, PAIRS[a.pairs])


if __name__ == "__main__":
    main()
