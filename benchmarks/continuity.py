"""Continuity of strokes and ribbons (issue 21): how many pieces the outline and the
ribboned contours are drawn in, against Blender Freestyle, and how they hold over frames.

Views: every shared model (``UP`` in common.py) x the two Freestyle harness cameras
(autocam's default and ``--dir -1,1.6,0.8``; ``--fov 35``, 1024x768), framed as
``fidelity.py`` frames them.  Ground truth: the oracle's ``outline.npy`` (pixels where
the object's image meets the background, 3x supersampled).  Measures (each a function
below whose docstring says exactly what it counts):

- outline: strokes along the outline per 1000 px of outline (stylekit ``--style``,
  default ``default``; Freestyle's defaults);
- strokes: stroke counts, stylekit / Freestyle, and the share of drawn length in strokes
  shorter than 20 px;
- ribbons (``--ribbon-style``, default the built-in ``inside-outside``): outside-ribbon
  pieces along the outline per 1000 px of outline, ribbon pieces per 1000 px of ribboned
  contour, polygons under 4 px^2 as a share of pieces, and same-side overlap
  (``ribbon_overlap.overlap``);
- temporal (``--temporal``, on by default): on coherence.py's sequences, rendered with
  the ribbon style, ribbon pieces per frame (coefficient of variation) and the share of
  outline length that keeps its chain from one frame to the next (and, a diagnostic, the
  share drawn by chains that drew outline in the frame before, by identity alone).

Oracle references and Freestyle SVGs are cached under ``benchmarks/out/continuity/``
(or ``$SK_CONTINUITY_CACHE``, which several checkouts may share; keyed by camera, and for
frames by mesh + camera); stylekit is rendered every run, into
``benchmarks/out/continuity-renders/``.
Writes ``benchmarks/out/continuity.json`` and prints one Markdown table per measure.

    python benchmarks/continuity.py [--models a.off,b.obj] [--no-freestyle] [--style NAME]
        [--ribbon-style NAME] [--temporal | --no-temporal] [--frames 60]
        [--sequences faerie,...] [--jobs 1]
"""
from __future__ import annotations

import argparse
import hashlib
import json
import math
import os
import re
import statistics
import sys
import time
import xml.etree.ElementTree as ET
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from types import SimpleNamespace

import numpy as np
from scipy import ndimage
from scipy.spatial import cKDTree

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import MODELS, ROOT, UP, autocam, table  # noqa: E402
from fidelity import DIRS  # noqa: E402
from ribbon_overlap import overlap  # noqa: E402
from vs_freestyle import HARNESS, ORACLE, SIZE, run  # noqa: E402

OUT = ROOT / "benchmarks" / "out"
#: oracle references and Freestyle SVGs (slow to make; may be shared by several checkouts)
CACHE = Path(os.environ.get("SK_CONTINUITY_CACHE", OUT / "continuity"))
#: stylekit's renders, made every run (never shared: each checkout draws its own)
RENDERS = OUT / "continuity-renders"
TOL = 1.5          # px: "lies within 1.5 px of the outline pixels"
MIN_ALONG = 5.0    # px: a piece counts along the outline with at least this much there
SHORT = 20.0       # px: "strokes shorter than 20 px"
SMALL_AREA = 4.0   # px^2: "polygons under 4 px^2"
STEP = 0.25        # px: polylines are measured in pieces at most this long
MATCH_TOL = 2.0    # px: temporal matching radius (after advection)
TEMPORAL_SIZE = (1024, 1024)  # coherence.py's default size
SVG_NS = "{http://www.w3.org/2000/svg}"
_TOKEN = re.compile(r"[MmLlHhVvCcZz]|[-+]?(?:\d*\.\d+|\d+\.?)(?:[eE][-+]?\d+)?")


# -- SVG reading ------------------------------------------------------------------------

def _cubic(p0, p1, p2, p3, n=8):
    t = np.linspace(0, 1, n + 1)[1:, None]
    return ((1 - t) ** 3 * p0 + 3 * (1 - t) ** 2 * t * p1 + 3 * (1 - t) * t ** 2 * p2
            + t ** 3 * p3)


def parse_d(d: str) -> list:
    """Subpaths of an SVG path ``d``: [(points (N, 2), closed)].  M/L/H/V/C/Z, absolute and
    relative, with implicit repeats (Freestyle writes ``M x, y x, y ...``); cubic Beziers
    are flattened into 8 segments each (stylekit writes only M/L/Z today)."""
    toks = _TOKEN.findall(d)
    subs, cur, cmd, i = [], [], None, 0
    pos = np.zeros(2)
    start = pos

    def num(k):
        return float(toks[i + k])
    while i < len(toks):
        if toks[i].isalpha():
            cmd = toks[i]
            i += 1
            if cmd in "Zz":
                if cur:
                    subs.append((np.array(cur), True))
                cur, pos = [], start
                continue
        rel = cmd.islower()
        base = pos if rel else np.zeros(2)
        c = cmd.upper()
        if c in "ML":
            p = base + (num(0), num(1))
            i += 2
            if c == "M":
                if cur:
                    subs.append((np.array(cur), False))
                cur, start = [p], p
                cmd = "l" if rel else "L"  # implicit repeats after M are line-tos
            else:
                cur.append(p)
            pos = p
        elif c in "HV":
            p = pos.copy()
            k = 0 if c == "H" else 1
            p[k] = (pos[k] if rel else 0) + num(0)
            i += 1
            cur.append(p)
            pos = p
        elif c == "C":
            p1, p2, p3 = (base + (num(2 * k), num(2 * k + 1)) for k in range(3))
            i += 6
            cur.extend(_cubic(pos, p1, p2, p3))
            pos = p3
        else:
            raise ValueError(f"unsupported path command {cmd!r}")
    if cur:
        subs.append((np.array(cur), False))
    return subs


def read_svg(path) -> list:
    """Every drawn element of an SVG as a SimpleNamespace: ``kind`` (data-kind, "" if
    none), ``source`` (data-source-kind), ``chain`` (data-chain as an int, None if none:
    stylekit tags an animation's strokes and ribbons with the chain they are drawn
    from), ``layer`` (the enclosing ``<g id>``, without
    stylekit's ``layer-`` prefix), ``subpaths`` ([(points, closed)]), and ``role``:
    ``ribbon`` (data-kind ribbon-*), ``region`` (data-kind region or Freestyle's
    ``fills`` group) or ``stroke`` (everything else: stylekit's contour kinds, Freestyle's
    strokes)."""
    out = []

    def walk(el, layer):
        for ch in el:
            tag = ch.tag.replace(SVG_NS, "")
            if tag == "g":
                gid = ch.get("id", "")
                walk(ch, gid[6:] if gid.startswith("layer-") else (gid or layer))
                continue
            if tag == "path":
                subs = parse_d(ch.get("d", ""))
            elif tag in ("polygon", "polyline"):
                xy = np.array([float(v) for v in re.split(r"[\s,]+", ch.get("points", "")
                                                          .strip()) if v]).reshape(-1, 2)
                subs = [(xy, tag == "polygon")]
            elif tag == "line":
                subs = [(np.array([[float(ch.get("x1")), float(ch.get("y1"))],
                                   [float(ch.get("x2")), float(ch.get("y2"))]]), False)]
            else:
                continue
            kind = ch.get("data-kind", "")
            role = ("ribbon" if kind.startswith("ribbon-") else
                    "region" if kind == "region" or layer == "fills" else "stroke")
            chain = ch.get("data-chain")
            out.append(SimpleNamespace(kind=kind, source=ch.get("data-source-kind", ""),
                                       chain=None if chain is None else int(chain),
                                       layer=layer, subpaths=subs, role=role))
    walk(ET.parse(path).getroot(), "")
    return out


def _rings(el) -> list:
    """The element's polylines, closed ones with their first point repeated."""
    return [np.vstack([p, p[:1]]) if closed and len(p) > 1 else p for p, closed in
            el.subpaths if len(p)]


def pieces(polylines, step: float = STEP):
    """(midpoints (N, 2), lengths (N,)): the polylines cut into pieces <= ``step`` px."""
    mids, ws = [np.zeros((0, 2))], [np.zeros(0)]
    for p in polylines:
        if len(p) < 2:
            continue
        a, b = p[:-1], p[1:]
        seg = np.linalg.norm(b - a, axis=1)
        n = np.maximum(np.ceil(seg / step).astype(int), 1)
        k = np.repeat(np.arange(len(seg)), n)
        t = (np.arange(n.sum()) - np.repeat(np.cumsum(n) - n, n) + 0.5) / n[k]
        mids.append(a[k] + t[:, None] * (b - a)[k])
        ws.append(seg[k] / n[k])
    return np.concatenate(mids), np.concatenate(ws)


def length(el) -> float:
    """Drawn length of an element, px (closed subpaths include the closing segment)."""
    return float(sum(np.linalg.norm(np.diff(p, axis=0), axis=1).sum() for p in _rings(el)))


# -- the oracle's outline ---------------------------------------------------------------

class Outline:
    """The oracle's outline pixels of one view (``outline.npy``), as a KD-tree of pixel
    centres (i + 0.5, j + 0.5)."""

    def __init__(self, ref: Path):
        self.ref = Path(ref)
        self.mask = np.load(self.ref / "outline.npy")
        rows, cols = np.nonzero(self.mask)
        self.tree = cKDTree(np.column_stack([cols + 0.5, rows + 0.5]))

    def near(self, pts: np.ndarray, tol: float = TOL) -> np.ndarray:
        """Which points lie within ``tol`` px of an outline pixel centre."""
        if len(pts) == 0 or self.tree.n == 0:
            return np.zeros(len(pts), bool)
        d, _ = self.tree.query(pts, distance_upper_bound=tol + 1e-9)
        return d <= tol

    def along(self, polylines, tol: float = TOL) -> float:
        """Length of the polylines within ``tol`` px of outline pixels, px (each piece of
        at most 0.25 px counts by its midpoint)."""
        mids, w = pieces(polylines)
        return float(w[self.near(mids, tol)].sum())


def outline_length(ref: Path) -> dict:
    """Length of the object's outline in one view, px, two ways.

    ``pixels``: the number of outline pixels (``outline.npy``).  It depends on direction
    (a 1-px trace counts between 1 and about 1.4 pixels per px of length, more where
    the supersampled marks spread over two pixels).
    ``length``: the perimeter of the object's image (every boundary between hit and
    background, holes included, not along the image border), by the Cauchy-Crofton
    formula on the oracle's supersampled hit mask (``faceid_ss.npy >= 0``): transitions
    counted along rows, columns and both diagonals, L = pi/8 * (h (n0 + n90) +
    h / sqrt 2 (n45 + n135)), h = 1/ss px; within +-5 % of the true length of a straight
    edge whatever its direction.  The tables normalise by ``length``."""
    m = np.load(Path(ref) / "faceid_ss.npy") >= 0
    ss = json.loads((Path(ref) / "meta.json").read_text())["ss"]
    h = 1.0 / ss
    n0 = np.count_nonzero(m[:, 1:] != m[:, :-1])
    n90 = np.count_nonzero(m[1:, :] != m[:-1, :])
    n45 = np.count_nonzero(m[1:, 1:] != m[:-1, :-1])
    n135 = np.count_nonzero(m[1:, :-1] != m[:-1, 1:])
    crofton = math.pi / 8 * (h * (n0 + n90) + h / math.sqrt(2) * (n45 + n135))
    return {"pixels": int(np.load(Path(ref) / "outline.npy").sum()), "length": crofton}


# -- measures ---------------------------------------------------------------------------

def strokes_along_outline(elements, outline: Outline) -> dict:
    """Strokes along the outline.  A stroke is one SVG element of role ``stroke`` (for
    stylekit: every <path> of the style's contour layers, i.e. not ribbons or regions;
    for Freestyle: every path outside ``fills``).  It counts when at least 5 px of its
    length lies within 1.5 px of an outline pixel centre (measured on pieces <= 0.25 px).
    Returns the count and the stroke length so found along the outline."""
    n, along = 0, 0.0
    for el in elements:
        if el.role != "stroke":
            continue
        a = outline.along(_rings(el))
        if a >= MIN_ALONG:
            n += 1
            along += a
    return {"strokes": n, "along_px": along}


def stroke_stats(elements) -> dict:
    """Strokes (role ``stroke``, as in :func:`strokes_along_outline`): their number,
    total drawn length (px, every subpath), the share of that length in strokes
    shorter than 20 px, and ``doubled_px`` (:func:`doubled_length`)."""
    lens = np.array([length(el) for el in elements if el.role == "stroke"])
    total = float(lens.sum())
    return {"strokes": int(len(lens)), "length_px": total,
            "short_share": float(lens[lens < SHORT].sum() / total) if total else float("nan"),
            "doubled_px": doubled_length(elements)}


def doubled_length(elements) -> float:
    """Length of stroke segments drawn again, px: a segment whose two ends (to 1/100 px)
    another stroke segment already has, either way round (each repeat counts once more).
    A line drawn there and back, or by two strokes, looks like one, so the other measures
    do not see it; it is always a defect (a loop collapsed onto one segment)."""
    seen, doubled = set(), 0.0
    for el in elements:
        if el.role != "stroke":
            continue
        for p in _rings(el):
            q = np.round(np.asarray(p, float), 2)
            for a, b, w in zip(map(tuple, q[:-1]), map(tuple, q[1:]),
                               np.linalg.norm(np.diff(p, axis=0), axis=1).tolist()):
                key = (a, b) if a <= b else (b, a)
                if a == b:
                    continue
                if key in seen:
                    doubled += w
                seen.add(key)
    return doubled


def ribbons_along_outline(elements, outline: Outline, kind: str = "ribbon-outside") -> dict:
    """Ribbon pieces along the outline.  A piece is one SVG element of data-kind
    ``kind`` (one polygon: stylekit writes one closed M/L/Z path per ribbon piece).  It
    counts along the outline when at least 5 px of its boundary (the closed ring, core
    edge, offset edge and end caps) lies within 1.5 px of an outline pixel centre.  Since
    the offset edge is the ribbon width away (6 px), this is in practice the core edge
    lying on the outline.  Returns the pieces so counted and all pieces of ``kind``, and
    (``outline_own``, a diagnostic) those of them with at least a quarter of their
    boundary -- half the core edge -- along the outline (the rest only touch it)."""
    els = [el for el in elements if el.kind == kind]
    along = [(outline.along(_rings(el)), length(el)) for el in els]
    n = sum(a >= MIN_ALONG for a, _ in along)
    # a diagnostic, not the measure: pieces drawn along the outline (their core edge, about
    # half their boundary, on it), as against pieces that only touch it (an inner ribbon's
    # end at a T-junction, a few px of its cap on the outline)
    own = sum(a >= MIN_ALONG and a >= 0.25 * per for a, per in along)
    return {"pieces": int(n), "all": len(els), "outline_own": int(own)}


def ribboned_contour(elements) -> dict:
    """Ribboned contour length, px: the total length of the drawn strokes whose data-kind
    is a data-source-kind of some ribbon piece (for ``inside-outside``: the silhouette and
    intersection strokes of the ink layer, the curves its ribbon layer selects).  If the
    style draws no such strokes, half the summed perimeter of the outside pieces (for a
    piece of length L and width w: L + w).  Both are returned (``strokes_px``,
    ``half_perimeter_px``) and ``length_px`` is the one used."""
    sources = {el.source for el in elements if el.role == "ribbon" and el.source}
    strokes = sum(length(el) for el in elements if el.role == "stroke" and el.kind in sources)
    half = 0.5 * sum(length(el) for el in elements if el.kind == "ribbon-outside")
    return {"strokes_px": strokes, "half_perimeter_px": half,
            "length_px": strokes if strokes > 0 else half, "source_kinds": sorted(sources)}


def ribbon_pieces(elements) -> dict:
    """Ribbon pieces per side: the number of SVG elements of data-kind ribbon-outside and
    ribbon-inside (each one polygon)."""
    return {side: sum(el.kind == f"ribbon-{side}" for el in elements)
            for side in ("outside", "inside")}


def _polygons(elements, kind=None):
    """Each ribbon element as a shapely Polygon: its first subpath the outline, the rest
    holes (a ribbon round a closed loop is one path of two rings, filled even-odd)."""
    import shapely
    return [shapely.Polygon(el.subpaths[0][0], [p for p, _ in el.subpaths[1:] if len(p) >= 3]
                            or None)
            for el in elements if el.role == "ribbon" and
            (kind is None or el.kind == kind) and el.subpaths and len(el.subpaths[0][0]) >= 3]


def small_polygons(elements) -> dict:
    """Ribbon polygons (both sides; each ribbon element as a shapely Polygon, its further
    subpaths holes) with shapely area under 4 px^2: their number and their share of all ribbon
    pieces, overall and per side."""
    import shapely
    out = {}
    for key, kind in (("all", None), ("outside", "ribbon-outside"),
                      ("inside", "ribbon-inside")):
        polys = _polygons(elements, kind)
        area = shapely.area(np.array(polys, dtype=object)) if polys else np.zeros(0)
        small = int((area < SMALL_AREA).sum())
        out[key] = {"small": small, "pieces": len(polys),
                    "share": small / len(polys) if polys else float("nan")}
    return out


def same_side_overlap(elements) -> dict:
    """Same-side overlap, as ``benchmarks/ribbon_overlap.py`` measures it (its ``overlap``
    function, on the SVG's polygons): per side, the area covered by more than one of its
    polygons (sum of areas minus the area of their union) as a share of the sum."""
    items = [SimpleNamespace(kind=el.kind, points=el.subpaths[0][0],
                             holes=tuple(p for p, _ in el.subpaths[1:] if len(p) >= 3))
             for el in elements
             if el.role == "ribbon" and el.subpaths and len(el.subpaths[0][0]) >= 3]
    drawing = SimpleNamespace(layers=[SimpleNamespace(items=items)])
    out = {}
    for side in ("outside", "inside"):
        o, t, n, bad = overlap(drawing, f"ribbon-{side}")
        out[side] = {"overlap_px2": o, "area_px2": t, "share": o / t if t else float("nan"),
                     "polygons": n, "invalid": bad}
    return out


#: a ribbon ring's vertex turning more than this is a corner, degrees
CORNER_TURN = 60.0
#: ... and one farther than this from the ribbon's curves is on its outer edge, px
OFF_LINE = 1.5
#: ... unless another ribbon piece's border is this close, px (a border two pieces share)
SHARED = 0.5


def edge_corners(elements) -> dict:
    """Corners on the ribbons' outer edges, per side: vertices of a ribbon piece's rings
    that turn by more than CORNER_TURN degrees, lie more than OFF_LINE px from every
    drawn stroke (so the inner edge, which lies on the curve, a taper's tip and an edge
    along a line drawn through the ribbon do not count) and more than SHARED px from every other
    ribbon piece (a border two pieces share is no edge of the ribbons: it is drawn
    nowhere).  A strip whose outer edge steps out and back at every zig-zag of its curve
    (a row of blocks) has two such corners per block; a smooth strip has them only at its
    butt ends and where trimming cuts it."""
    import shapely
    mids, _ = pieces([p for el in elements if el.role == "stroke" for p in _rings(el)], 0.5)
    tree = cKDTree(mids) if len(mids) else None
    ribbons = [el for el in elements if el.role == "ribbon"]
    shapes = [shapely.MultiLineString([r for r, _ in el.subpaths if len(r) >= 2])
              for el in ribbons]
    index = shapely.STRtree(shapes)
    out = {}
    for side in ("outside", "inside"):
        n = 0
        for k, el in enumerate(ribbons):
            if el.kind != f"ribbon-{side}":
                continue
            for ring, _ in el.subpaths:
                r = np.asarray(ring, float)
                if len(r) < 3:
                    continue
                a, b = r - np.roll(r, 1, axis=0), np.roll(r, -1, axis=0) - r
                la, lb = np.linalg.norm(a, axis=1), np.linalg.norm(b, axis=1)
                ok = (la > 1e-9) & (lb > 1e-9)
                cos = np.einsum("ij,ij->i", a, b) / np.maximum(la * lb, 1e-300)
                sharp = ok & (cos < np.cos(np.radians(CORNER_TURN)))
                if not sharp.any():
                    continue
                far = np.ones(int(sharp.sum()), bool) if tree is None else \
                    tree.query(r[sharp])[0] > OFF_LINE
                pts = shapely.points(r[sharp][far])
                # (point, piece) pairs within SHARED px: a point near another piece is
                # on a border two pieces share
                i, j = index.query(pts, predicate="dwithin", distance=SHARED)
                shared = np.zeros(len(pts), bool)
                shared[i[j != k]] = True
                n += int((~shared).sum())
        out[side] = n
    return out


#: px between the samples along a ribboned stroke at which the notch test measures
NOTCH_STEP = 1.0
#: px: a narrowing at most this long along the curve is a notch (longer: a gap between
#: two parts, a trimmed stretch)
NOTCH_LEN = 4.0
#: px: samples this close to a stroke's end are not tested (tapers, T-junction cuts)
NOTCH_END = 6.0


def _ribbon_thickness(pts, normals, union, reach: float) -> np.ndarray:
    """(N,) px: how far the ribbon union reaches from each curve point along its normal,
    on the side it lies (the larger of the two): the length of the first stretch of the
    normal segment inside ``union`` that starts within 0.75 px of the point."""
    import shapely
    out = np.zeros(len(pts))
    if union.is_empty or len(pts) == 0:
        return out
    shapely.prepare(union)
    for sign in (1.0, -1.0):
        tips = pts + sign * reach * normals
        lines = shapely.linestrings(np.stack([pts, tips], axis=1))
        parts, of = shapely.get_parts(shapely.intersection(lines, union), return_index=True)
        line = (shapely.get_type_id(parts) == 1) & (shapely.length(parts) > 0)
        parts, of = parts[line], of[line]
        if len(parts) == 0:
            continue
        xy, part = shapely.get_coordinates(parts, return_index=True)
        d = np.linalg.norm(xy - pts[of[part]], axis=1)  # each vertex to its curve point
        near = np.full(len(parts), np.inf)
        far = np.zeros(len(parts))
        np.minimum.at(near, part, d)
        np.maximum.at(far, part, d)
        starts = near <= 0.75  # the stretch that leaves the curve point
        np.maximum.at(out, of[starts], far[starts])
    return out


def ribbon_notches(elements) -> dict:
    """Notches in the ribbons, per side: short narrowings of a strip along its curve.

    Along every drawn stroke whose kind the ribbons come from (their data-source-kind),
    every NOTCH_STEP px and at least NOTCH_END px from its ends, the thickness of the
    side's ribbon union is measured along the stroke's normal (:func:`_ribbon_thickness`,
    reaching up to twice the view's widest).  With W the median thickness of the view's
    ribboned samples, a notch is a run of samples thinner than W / 2, at most NOTCH_LEN px
    long, whose neighbours on both sides are at least 0.8 W: a slit across a strip, a
    short pinch.  Where a strip pinches to nothing over longer stretches (a scan border's
    teeth) the runs are longer: ``thin_share``, the share of all tested samples thinner
    than W / 2, counts those (and the stretches trimmed where two parts come close, which
    the same-side overlap keeps honest).  Returns, per side, the notches, ``thin_share``,
    the number of samples and W."""
    import shapely
    sources = {el.source for el in elements if el.role == "ribbon" and el.source}
    strokes = [np.asarray(r, float) for el in elements
               if el.role == "stroke" and el.kind in sources for r in _rings(el)]
    out = {}
    for side in ("outside", "inside"):
        polys = [shapely.make_valid(p) for p in _polygons(elements, f"ribbon-{side}")]
        union = shapely.union_all(polys) if polys else shapely.Polygon()
        runs = []
        for r in strokes:
            seg = np.linalg.norm(np.diff(r, axis=0), axis=1)
            total = float(seg.sum())
            if total < 2 * NOTCH_END + 3 * NOTCH_STEP:
                continue
            s = np.r_[0.0, np.cumsum(seg)]
            at = np.arange(NOTCH_END, total - NOTCH_END, NOTCH_STEP)
            xy = np.stack([np.interp(at, s, r[:, 0]), np.interp(at, s, r[:, 1])], axis=1)
            ahead = np.stack([np.interp(at + 0.5, s, r[:, 0]),
                              np.interp(at + 0.5, s, r[:, 1])], axis=1)
            back = np.stack([np.interp(at - 0.5, s, r[:, 0]),
                             np.interp(at - 0.5, s, r[:, 1])], axis=1)
            t = ahead - back
            t /= np.maximum(np.linalg.norm(t, axis=1, keepdims=True), 1e-12)
            runs.append((xy, np.stack([-t[:, 1], t[:, 0]], axis=1)))
        if not runs or union.is_empty:
            out[side] = {"notches": 0, "median_px": float("nan"), "thin_share": float("nan"),
                         "samples": 0}
            continue
        reach = 2.0 * max(float(np.sqrt(shapely.area(union) / max(union.length, 1e-9)))
                          * 4.0, 2.0)
        every = _ribbon_thickness(np.concatenate([xy for xy, _ in runs]),
                                  np.concatenate([n for _, n in runs]), union, reach)
        thick = np.split(every, np.cumsum([len(xy) for xy, _ in runs])[:-1])
        W = float(np.median(every[every > 0])) if np.any(every > 0) else float("nan")
        n_notch = 0
        for th in thick:
            thin = th < 0.5 * W
            edges = np.flatnonzero(np.diff(np.r_[0, thin.astype(np.int8), 0]))
            for a, b in zip(edges[::2], edges[1::2]):  # thin samples a..b-1
                if a == 0 or b == len(th) or (b - a) * NOTCH_STEP > NOTCH_LEN:
                    continue
                if th[a - 1] >= 0.8 * W and th[b] >= 0.8 * W:
                    n_notch += 1
        out[side] = {"notches": n_notch, "median_px": W, "samples": len(every),
                     "thin_share": float(np.mean(every < 0.5 * W))}
    return out


#: px: a hole among the ribbons narrower than this across (inscribed circle) is a gap
#: two facing ribbons should have covered (1.5 widths of inside-outside's 6 px)
GAP_ACROSS = 9.0


def ribbon_gaps(elements, ref: Path) -> dict:
    """White gaps inside the ribbons: holes of the union of all ribbon pieces narrower
    than GAP_ACROSS px across (twice the distance from the hole's pole of inaccessibility
    to its border) where the object covers the pole (the oracle's ``coverage.npy``: not
    the background seen between two parts), less those whose border lies mostly (90 %)
    within 0.6 px of drawn strokes (a small closed loop's inside, which no ribbon faces).
    Returns their number and summed area (px^2)."""
    import shapely
    from shapely.ops import polylabel
    cover = np.load(Path(ref) / "coverage.npy") > 0.5
    polys = [shapely.make_valid(shapely.Polygon(el.subpaths[0][0],
                                                [p for p, _ in el.subpaths[1:] if len(p) >= 3]
                                                or None))
             for el in elements if el.role == "ribbon" and len(el.subpaths[0][0]) >= 3]
    union = shapely.union_all(polys) if polys else shapely.Polygon()
    mids, _ = pieces([p for el in elements if el.role == "stroke" for p in _rings(el)], 0.25)
    tree = cKDTree(mids) if len(mids) else None
    n, area = 0, 0.0
    for g in getattr(union, "geoms", [union]):
        for ring in (g.interiors if g.geom_type == "Polygon" else []):
            hole = shapely.Polygon(ring)
            if hole.area < SMALL_AREA / 4 or not hole.is_valid:
                continue
            pole = polylabel(hole, 0.1)
            x, y = pole.coords[0]
            r, c = int(y), int(x)
            if 2 * hole.exterior.distance(pole) >= GAP_ACROSS or not (
                    0 <= r < cover.shape[0] and 0 <= c < cover.shape[1] and cover[r, c]):
                continue
            if tree is not None:
                m, w = pieces([np.asarray(ring.coords)], 0.25)
                if w[tree.query(m)[0] <= 0.6].sum() >= 0.9 * w.sum():
                    continue
            n += 1
            area += hole.area
    return {"gaps": n, "area_px2": area}


# -- views ------------------------------------------------------------------------------

def _stamp_ok(folder: Path, key: str, needed: str) -> bool:
    stamp = folder / "key.txt"
    return (folder / needed).exists() and stamp.exists() and stamp.read_text() == key


def reference(path: Path, cam: list, out: Path, size: str = SIZE, extra=()) -> Path:
    """The oracle's reference for one view, cached in ``out`` (keyed by the arguments)."""
    args = [str(path), *cam, "--size", size, *extra]
    key = json.dumps(args)
    if not _stamp_ok(out, key, "meta.json"):
        run([sys.executable, str(ORACLE / "reference.py"), *args, "--out", str(out)])
        (out / "key.txt").write_text(key)
    return out


def freestyle_svg(path: Path, cam: list, prefix: Path, env: dict) -> Path:
    """Freestyle's SVG for one view (harness defaults), cached (keyed by the camera)."""
    key = json.dumps([str(path), *cam, SIZE])
    svg, stamp = Path(f"{prefix}.svg"), Path(f"{prefix}.key.txt")
    if not (svg.exists() and stamp.exists() and stamp.read_text() == key):
        run(["bash", str(HARNESS), str(path), str(prefix), *cam, "--size", SIZE],
            env=dict(env, SK_PYTHON=sys.executable))
        stamp.write_text(key)
    return svg


def render(path: Path, cam: list, style: str, svg: Path, env: dict) -> Path:
    """stylekit's SVG for one view (``style`` None: its default style)."""
    run([sys.executable, "-m", "stylekit", "render", str(path), *cam, "--size", SIZE,
         *(["--style", style] if style else []), "-o", str(svg), "-q"], env=env)
    return svg


def measure_view(model: str, d, a, env: dict) -> dict:
    path = MODELS / model
    name = path.stem + ("" if d is None else "_b")
    cam = autocam(path, UP[model], d)
    ref = reference(path, cam, CACHE / f"ref_{name}")
    outline = Outline(ref)
    olen = outline_length(ref)
    row = {"camera": cam, "outline": olen}
    sk = read_svg(render(path, cam, a.style, RENDERS / f"{name}.sk.svg", env))
    row["stylekit"] = dict(stroke_stats(sk), along=strokes_along_outline(sk, outline))
    if not a.no_freestyle:
        fs = read_svg(freestyle_svg(path, cam, CACHE / f"{name}.freestyle", env))
        row["freestyle"] = dict(stroke_stats(fs), along=strokes_along_outline(fs, outline))
    rb = read_svg(render(path, cam, a.ribbon_style, RENDERS / f"{name}.ribbons.svg", env))
    contour = ribboned_contour(rb)
    row["ribbons"] = {"along": ribbons_along_outline(rb, outline), "pieces": ribbon_pieces(rb),
                      "contour": contour, "small": small_polygons(rb),
                      "overlap": same_side_overlap(rb), "doubled_px": doubled_length(rb),
                      "edge_corners": edge_corners(rb), "gaps": ribbon_gaps(rb, ref),
                      "notches": ribbon_notches(rb)}
    print(name, json.dumps({k: v for k, v in row.items() if k != "camera"}), file=sys.stderr)
    return name, row


# -- temporal ---------------------------------------------------------------------------

def _frame_mesh(scene):
    vs, fs, off = [], [], 0
    for m in scene.meshes:
        vs.append(np.asarray(m.vertices, float))
        fs.append(np.asarray(m.faces, np.int64) + off)
        off += len(m.vertices)
    return np.concatenate(vs), np.concatenate(fs)


def _cam_args(cam) -> list:
    def v(x):
        return ",".join(f"{float(c):.9g}" for c in x)
    return [f"--eye={v(cam.eye)}", f"--target={v(cam.target)}", f"--up={v(cam.up)}",
            f"--fov={float(cam.fov):.9g}"]


class FrameRef:
    """One frame of a sequence: its mesh (V, F as stylekit rendered it) and the oracle's
    buffers (outline, face id, depth, camera) at 1 sample per pixel."""

    def __init__(self, ref: Path, V: np.ndarray, F: np.ndarray):
        self.outline = Outline(ref)
        self.V, self.F = V, F
        self.fid = np.load(ref / "faceid.npy")
        self.depth = np.load(ref / "depth.npy").astype(np.float64)
        c = json.loads((ref / "meta.json").read_text())["camera"]
        self.eye, self.f, self.r, self.u = (np.array(c[k], float) for k in ("eye", "f", "r", "u"))
        self.Fpx, self.W, self.H = c["F"], c["width"], c["height"]
        self._near = None

    def project(self, P: np.ndarray) -> np.ndarray:
        d = P - self.eye
        z = d @ self.f
        return np.column_stack([self.W / 2 + self.Fpx * (d @ self.r) / z,
                                self.H / 2 - self.Fpx * (d @ self.u) / z])

    def surface(self, pts: np.ndarray):
        """(face, barycentric (s, t), pixel-centre offset) of the nearest hit pixel of each
        image point: the 3D point seen at that pixel centre (eye + depth * ray)."""
        if self._near is None:
            self._near = ndimage.distance_transform_edt(self.fid < 0, return_distances=False,
                                                        return_indices=True)
        col = np.clip(np.floor(pts[:, 0]).astype(int), 0, self.W - 1)
        row = np.clip(np.floor(pts[:, 1]).astype(int), 0, self.H - 1)
        r0, c0 = self._near[0][row, col], self._near[1][row, col]
        centre = np.column_stack([c0 + 0.5, r0 + 0.5])
        ray = (self.f + np.outer((centre[:, 0] - self.W / 2) / self.Fpx, self.r)
               + np.outer((self.H / 2 - centre[:, 1]) / self.Fpx, self.u))
        P = self.eye + self.depth[r0, c0][:, None] * ray
        face = self.fid[r0, c0]
        A, B, C = (self.V[self.F[face, k]] for k in range(3))
        e1, e2, q = B - A, C - A, P - A
        d11, d12, d22 = (np.einsum("ij,ij->i", x, y) for x, y in ((e1, e1), (e1, e2), (e2, e2)))
        q1, q2 = np.einsum("ij,ij->i", q, e1), np.einsum("ij,ij->i", q, e2)
        det = d11 * d22 - d12 ** 2
        det = np.where(np.abs(det) > 0, det, 1.0)
        s, t = (d22 * q1 - d12 * q2) / det, (d11 * q2 - d12 * q1) / det
        return face, s, t, pts - centre


def outline_samples(elements, outline: Outline):
    """The outline part of each stroke: pieces (<= 0.25 px) of role-``stroke`` elements
    within 1.5 px of outline pixels; (midpoints, lengths, stroke index, chain id: the
    stroke's data-chain, -1 where it has none)."""
    pts, ws, ids, chains = [np.zeros((0, 2))], [np.zeros(0)], [np.zeros(0, int)], \
        [np.zeros(0, int)]
    for k, el in enumerate(e for e in elements if e.role == "stroke"):
        m, w = pieces(_rings(el))
        near = outline.near(m)
        pts.append(m[near])
        ws.append(w[near])
        ids.append(np.full(int(near.sum()), k))
        chains.append(np.full(int(near.sum()), -1 if el.chain is None else el.chain))
    return (np.concatenate(pts), np.concatenate(ws), np.concatenate(ids),
            np.concatenate(chains))


def advect(pts: np.ndarray, a: FrameRef, b: FrameRef) -> np.ndarray:
    """Image points of frame a carried to frame b through the mesh motion: the surface
    point seen at the nearest hit pixel of a (face + barycentrics; the topology is the
    same in every frame) moved with its face and projected with b's camera, plus the
    point's offset from that pixel centre."""
    if len(pts) == 0:
        return pts
    face, s, t, off = a.surface(pts)
    A, B, C = (b.V[b.F[face, k]] for k in range(3))
    return b.project(A + s[:, None] * (B - A) + t[:, None] * (C - A)) + off


def chain_keeping(prev, prev_adv: np.ndarray, cur) -> dict:
    """Share of frame t+1's outline length that keeps its chain from frame t.

    Outline samples (:func:`outline_samples`) of frame t are advected to t+1
    (:func:`advect`).  Each sample q of t+1 takes as predecessor the nearest advected
    sample of t within 2 px (``tracked`` if it has one).  For each pair (stroke S of t,
    stroke S' of t+1) the shared length is the length of the samples of S' whose
    predecessor lies on S.  Strokes are matched one to one, greedily by shared length
    (largest first), so a chain that splits keeps only its largest continuation and
    two chains that merge keep only the larger.  ``kept`` = shared length of the
    matched pairs / tracked length; ``tracked`` = tracked length / t+1's outline sample
    length (outline that appears, e.g. disoccluded, has no predecessor).  That is
    ``kept_strokes``: the stroke (SVG path) stands for the chain.  Where every sample of
    both frames has a chain id (stylekit's data-chain), ``kept`` is instead the tracked
    length of t+1 whose predecessor has the sample's own chain id / tracked length (the
    id says which chain continues which; several strokes of one chain count as one);
    otherwise ``kept`` = ``kept_strokes``."""
    pts, w, ids, chains = cur
    if len(pts) == 0 or len(prev_adv) == 0:
        return {"kept": float("nan"), "kept_strokes": float("nan"), "tracked": 0.0,
                "length_px": float(w.sum())}
    d, j = cKDTree(prev_adv).query(pts, distance_upper_bound=MATCH_TOL)
    ok = np.isfinite(d)
    pair = prev[2][j[ok]].astype(np.int64) * (ids.max() + 1) + ids[ok]
    keys, inv = np.unique(pair, return_inverse=True)
    shared = np.bincount(inv, weights=w[ok])
    used_a, used_b, kept = set(), set(), 0.0
    for k in np.argsort(-shared):
        sa, sb = divmod(int(keys[k]), int(ids.max() + 1))
        if sa not in used_a and sb not in used_b:
            used_a.add(sa)
            used_b.add(sb)
            kept += shared[k]
    tracked = float(w[ok].sum())
    by_id = kept
    if np.all(chains >= 0) and np.all(prev[3] >= 0):
        by_id = float(w[ok][prev[3][j[ok]] == chains[ok]].sum())
    # a diagnostic beside it, by identity alone: t+1's outline length drawn by chains
    # that drew outline in t too (no 2 px correspondence: keyframes far apart move a
    # silhouette farther over its surface than that)
    going_on = float(w[np.isin(chains, prev[3][prev[3] >= 0]) & (chains >= 0)].sum())
    return {"kept": by_id / tracked if tracked else float("nan"),
            "kept_strokes": kept / tracked if tracked else float("nan"),
            "tracked": tracked / float(w.sum()), "length_px": float(w.sum()),
            "kept_px": by_id, "kept_strokes_px": kept, "tracked_px": tracked,
            "continuing_px": going_on,
            "by_chain_id": bool(np.all(chains >= 0) and np.all(prev[3] >= 0))}


def measure_sequence(name: str, kw: dict, style: str, jobs: int) -> dict:
    """Ribbon pieces per frame (both sides; coefficient of variation: population std /
    mean over the frames; ``step_change``: mean |pieces(t+1) - pieces(t)| over the pairs
    of distinct consecutive frames / mean pieces, which a slow trend does not inflate)
    and chain keeping (:func:`chain_keeping`, over consecutive frame pairs) of
    one coherence.py sequence, rendered with ``style`` at 1024x1024 (coherence.py's
    size and light); the oracle's reference per frame at ``--ss 1``.  Pairs of identical
    consecutive frames (same mesh and camera: coherence.py's faerie loop plays its last
    keyframe twice where it turns back) are left out of chain keeping and counted as
    ``static_pairs``."""
    import stylekit
    folder = CACHE / "temporal" / name
    meshes = []

    def on_frame(i, scene, result):
        meshes.append(_frame_mesh(scene))
    t0 = time.perf_counter()
    res = stylekit.animate(out_dir=RENDERS / "temporal" / name, style=style, lights=[(-1, 1, 1)],
                           size=TEMPORAL_SIZE, on_frame=on_frame, **kw)
    render_s = time.perf_counter() - t0

    def ref_of(i):
        import trimesh
        V, F = meshes[i]
        cam = _cam_args(res.cameras[i])
        out = folder / f"ref_{i:04d}"
        key = json.dumps([hashlib.sha1(V.tobytes() + F.tobytes()).hexdigest(), cam])
        if not _stamp_ok(out, key, "meta.json"):
            out.mkdir(parents=True, exist_ok=True)
            mesh_file = out / "mesh.ply"
            trimesh.Trimesh(V, F, process=False).export(mesh_file)
            reference(mesh_file, cam, out, "x".join(map(str, TEMPORAL_SIZE)),
                      ("--ss", "1", "--intersections", "components"))
            (out / "key.txt").write_text(key)
            mesh_file.unlink()
        return FrameRef(out, V, F)
    t0 = time.perf_counter()
    with ThreadPoolExecutor(max(jobs, 1)) as ex:
        refs = list(ex.map(ref_of, range(len(meshes))))
    oracle_s = time.perf_counter() - t0
    counts, outside, pairs, samples, steps, static = [], [], [], [], [], 0
    for i, svg in enumerate(res.frames):
        els = read_svg(svg)
        p = ribbon_pieces(els)
        counts.append(p["outside"] + p["inside"])
        outside.append(p["outside"])
        samples.append(outline_samples(els, refs[i].outline))
        if i and np.array_equal(meshes[i - 1][0], meshes[i][0]) and \
                _cam_args(res.cameras[i - 1]) == _cam_args(res.cameras[i]):
            static += 1  # the same frame twice: no motion to keep a chain through
        elif i:
            steps.append(abs(counts[i] - counts[i - 1]))
            pairs.append(chain_keeping(samples[i - 1], advect(samples[i - 1][0], refs[i - 1],
                                                              refs[i]), samples[i]))

    def cv(xs):
        m = statistics.fmean(xs)
        return statistics.pstdev(xs) / m if m else float("nan")
    kept = sum(p.get("kept_px", 0.0) for p in pairs)
    going_on = sum(p.get("continuing_px", 0.0) for p in pairs)
    kept_strokes = sum(p.get("kept_strokes_px", 0.0) for p in pairs)
    tracked = sum(p.get("tracked_px", 0.0) for p in pairs)
    total = sum(p["length_px"] for p in pairs)
    per_pair = [p["kept"] for p in pairs if not math.isnan(p["kept"])]
    return {"frames": len(res.frames), "pieces": counts, "outside_pieces": outside,
            "pieces_mean": statistics.fmean(counts), "pieces_cv": cv(counts),
            "outside_cv": cv(outside),
            "step_change": statistics.fmean(steps) / statistics.fmean(counts) if steps
            else float("nan"), "kept": kept / tracked if tracked else float("nan"),
            "kept_strokes": kept_strokes / tracked if tracked else float("nan"),
            "kept_min": min(per_pair) if per_pair else float("nan"),
            "tracked": tracked / total if total else float("nan"), "pairs": pairs,
            "continuing": going_on / total if total else float("nan"),
            "static_pairs": static,
            "render_s": render_s, "oracle_s": oracle_s}


# -- tables -----------------------------------------------------------------------------

def _fmt(x, spec):
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "—"
    if spec == "d" and isinstance(x, float):  # a median of counts
        spec = ".0f" if x.is_integer() else ".1f"
    return format(x, spec)


def _summary(rows, specs):
    """min / median / max rows of the numeric columns (``specs``: one format per column
    after the name, None for a column left out)."""
    out = []
    for label, fn in (("**min**", min), ("**median**", statistics.median), ("**max**", max)):
        cells = [label]
        for k, spec in enumerate(specs):
            vals = [r[k + 1] for r in rows if isinstance(r[k + 1], (int, float))
                    and not (isinstance(r[k + 1], float) and math.isnan(r[k + 1]))]
            cells.append(_fmt(fn(vals), spec) if spec and vals else "")
        out.append(cells)
    return out


def print_table(title, header, rows, specs):
    print(f"\n{title}\n")
    body = [[r[0]] + [_fmt(v, s) if s else str(v) for v, s in zip(r[1:], specs)] for r in rows]
    print(table(header, body + _summary(rows, specs)))


def per1000(n, length_px):
    return 1000.0 * n / length_px if length_px else float("nan")


def view_tables(views: dict, freestyle: bool) -> None:
    nan = float("nan")
    rows = []
    for name, v in views.items():
        L, px = v["outline"]["length"], v["outline"]["pixels"]
        sk = v["stylekit"]["along"]["strokes"]
        fs = v["freestyle"]["along"]["strokes"] if freestyle else None
        rows.append([name, L, px, sk, per1000(sk, L), per1000(sk, px),
                     fs, per1000(fs, L) if freestyle else nan,
                     per1000(fs, px) if freestyle else nan])
    print_table("Strokes along the outline per 1000 px of outline (a stroke counts with >= 5 "
                "px within 1.5 px of the oracle's outline pixels; 'length' = Crofton "
                "perimeter, 'pixels' = outline pixel count):",
                ["view", "outline length px", "outline pixels", "stylekit strokes",
                 "stylekit /1000 px length", "stylekit /1000 pixels", "Freestyle strokes",
                 "Freestyle /1000 px length", "Freestyle /1000 pixels"],
                rows, [".0f", "d", "d", ".1f", ".1f", "d", ".1f", ".1f"])
    rows = []
    for name, v in views.items():
        s = v["stylekit"]
        f = v["freestyle"] if freestyle else {"strokes": None, "short_share": nan}
        rows.append([name, s["strokes"], f["strokes"],
                     s["strokes"] / f["strokes"] if freestyle and f["strokes"] else nan,
                     100 * s["short_share"], 100 * f["short_share"],
                     s.get("doubled_px", nan), v["ribbons"].get("doubled_px", nan),
                     f.get("doubled_px", nan)])
    print_table("Strokes: counts, stylekit / Freestyle, % of drawn length in strokes "
                "< 20 px, and px of stroke segments drawn twice (the ribbon style's core "
                "lines too):", ["view", "stylekit strokes", "Freestyle strokes", "ratio sk/fs",
                                "stylekit % length < 20 px", "Freestyle % length < 20 px",
                                "stylekit px drawn twice", "ribbon style px drawn twice",
                                "Freestyle px drawn twice"],
                rows, ["d", "d", ".2f", ".1f", ".1f", ".1f", ".1f", ".1f"])
    rows = []
    for name, v in views.items():
        r = v["ribbons"]
        own = r["along"].get("outline_own", nan)
        rows.append([name, r["along"]["pieces"], r["along"]["all"],
                     per1000(r["along"]["pieces"], v["outline"]["length"]),
                     per1000(r["along"]["pieces"], v["outline"]["pixels"]), own,
                     per1000(own, v["outline"]["length"])])
    print_table("Outside-ribbon pieces along the outline per 1000 px of outline (stylekit "
                "ribbon style; Freestyle draws no ribbons; 'drawn along' (a diagnostic): "
                "pieces with a quarter of their boundary on the outline, not just touching "
                "it):",
                ["view", "pieces along outline", "outside pieces", "/1000 px length",
                 "/1000 pixels", "drawn along", "drawn along /1000 px"], rows,
                ["d", "d", ".1f", ".1f", "d", ".1f"])
    rows = []
    for name, v in views.items():
        r = v["ribbons"]
        L = r["contour"]["length_px"]
        c = r.get("edge_corners", {"outside": nan, "inside": nan})
        rows.append([name, L, r["pieces"]["outside"], r["pieces"]["inside"],
                     per1000(r["pieces"]["outside"], L), per1000(r["pieces"]["inside"], L),
                     per1000(c["outside"], L), per1000(c["inside"], L)])
    print_table("Ribbon pieces per 1000 px of ribboned contour (length of the drawn strokes "
                "of the kinds the ribbons come from), and corners on the ribbons' outer "
                "edges per 1000 px of it (edge_corners: a blocky strip has two per block):",
                ["view", "ribboned contour px", "outside pieces", "inside pieces",
                 "outside /1000 px", "inside /1000 px", "outer-edge corners outside /1000 px",
                 "outer-edge corners inside /1000 px"], rows,
                [".0f", "d", "d", ".1f", ".1f", ".1f", ".1f"])
    rows = []
    for name, v in views.items():
        s, o = v["ribbons"]["small"], v["ribbons"]["overlap"]
        gp = v["ribbons"].get("gaps", {"gaps": nan, "area_px2": nan})
        rows.append([name, s["all"]["pieces"], s["all"]["small"], 100 * s["all"]["share"],
                     100 * s["outside"]["share"], 100 * s["inside"]["share"],
                     100 * o["outside"]["share"], 100 * o["inside"]["share"], gp["gaps"],
                     gp["area_px2"]])
    print_table("Ribbon polygons under 4 px^2 as % of pieces, same-side overlap "
                "(ribbon_overlap.overlap) as % of side area, and white gaps inside the "
                "ribbons on the object (ribbon_gaps):",
                ["view", "pieces", "< 4 px^2", "% small", "% small outside", "% small inside",
                 "overlap % outside", "overlap % inside", "gaps", "gap area px^2"],
                rows, ["d", "d", ".1f", ".1f", ".1f", ".2f", ".2f", "d", ".0f"])
    rows = []
    for name, v in views.items():
        r = v["ribbons"]
        nt = r.get("notches")
        if nt is None:
            continue
        L = r["contour"]["length_px"]
        rows.append([name, 100 * nt["outside"]["thin_share"], 100 * nt["inside"]["thin_share"],
                     per1000(nt["outside"]["notches"], L), per1000(nt["inside"]["notches"], L)])
    if rows:
        print_table("Ribbons thinner than half their usual width along the ribboned strokes "
                    "(ribbon_notches: % of samples every 1 px), and notches (runs of at most "
                    "4 px thinner than half, full width either side) per 1000 px:",
                    ["view", "thin % outside", "thin % inside", "notches outside /1000 px",
                     "notches inside /1000 px"], rows, [".1f", ".1f", ".1f", ".1f"])


def temporal_table(temporal: dict) -> None:
    rows = [[n, t["frames"], t["pieces_mean"], 100 * t["pieces_cv"], 100 * t["outside_cv"],
             100 * t["step_change"], 100 * t["kept"], 100 * t["kept_min"],
             100 * t["kept_strokes"], 100 * t["tracked"],
             100 * t.get("continuing", float("nan"))] for n, t in temporal.items()]
    print_table("Temporal (stylekit ribbon style, coherence.py sequences, 1024x1024): ribbon "
                "pieces per frame, their coefficient of variation and mean change from frame "
                "to frame; % of tracked outline length keeping its chain (data-chain where "
                "the SVG has it; all frame pairs; worst pair), the same with the stroke as "
                "the chain; % of outline tracked; % of the outline drawn by chains that "
                "drew outline in the frame before (by data-chain alone, a diagnostic):",
                ["sequence", "frames", "pieces/frame", "CV %", "CV % outside", "step change %",
                 "keeps chain %", "worst pair %", "keeps stroke %", "tracked %",
                 "in continuing chains %"],
                rows, ["d", ".1f", ".1f", ".1f", ".1f", ".1f", ".1f", ".1f", ".1f", ".1f"])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--models", default=",".join(UP), help="comma-separated model files")
    ap.add_argument("--no-freestyle", action="store_true")
    ap.add_argument("--style", default=None,
                    help="stylekit style of the stroke measures (default: its default style)")
    ap.add_argument("--ribbon-style", default="inside-outside",
                    help="stylekit style of the ribbon and temporal measures")
    ap.add_argument("--temporal", action=argparse.BooleanOptionalAction, default=True)
    ap.add_argument("--frames", type=int, default=60, help="frames of the procedural sequences")
    ap.add_argument("--sequences", default="faerie,elephant-twist,elephant-bend,knot2-turntable")
    ap.add_argument("--jobs", type=int, default=1, help="oracle runs side by side (temporal)")
    a = ap.parse_args(argv)
    t_start = time.perf_counter()
    CACHE.mkdir(parents=True, exist_ok=True)
    RENDERS.mkdir(parents=True, exist_ok=True)
    env = dict(os.environ, STYLEKIT_DISABLE_PLUGIN_AUTOLOAD="1")
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(ROOT), env.get("PYTHONPATH")) if p)
    models = [m for m in a.models.split(",") if m]  # --models '': the temporal part only
    views = dict(measure_view(m, d, a, env) for m in models for d in DIRS)
    views_s = time.perf_counter() - t_start
    temporal = {}
    if a.temporal:
        from coherence import sequences
        seqs = sequences(a.frames)
        for name in a.sequences.split(","):
            temporal[name] = measure_sequence(name, seqs[name], a.ribbon_style, a.jobs)
            print(name, json.dumps({k: v for k, v in temporal[name].items() if k != "pairs"}),
                  file=sys.stderr)
    total_s = time.perf_counter() - t_start
    result = {"settings": {"style": a.style, "ribbon_style": a.ribbon_style,
                           "freestyle": not a.no_freestyle, "size": SIZE, "tol_px": TOL,
                           "min_along_px": MIN_ALONG, "short_px": SHORT,
                           "small_area_px2": SMALL_AREA, "match_tol_px": MATCH_TOL,
                           "frames": a.frames},
              "views": views, "temporal": temporal,
              "seconds": {"views": views_s, "total": total_s}}
    (OUT / "continuity.json").write_text(json.dumps(result, indent=2, sort_keys=True))
    print(f"Continuity (issue 21): {len(views)} views ({SIZE}, camera '_b' is --dir "
          f"-1,1.6,0.8), stylekit style '{a.style or 'default'}', ribbons '{a.ribbon_style}'"
          + ("" if not a.no_freestyle else ", without Freestyle"))
    if views:
        view_tables(views, not a.no_freestyle)
    if temporal:
        temporal_table(temporal)
    print(f"\nRun time: {total_s:.0f} s (views {views_s:.0f} s).")
    return 0


if __name__ == "__main__":
    sys.exit(main())
