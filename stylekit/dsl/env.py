"""The environment a layer's expressions are evaluated in, next to the names they read.

:data:`stylekit.dsl.names.ATTRIBUTES` says what each per-point attribute means;
:func:`point_attrs` computes them (lazily: only those a layer reads) over a frame's
curves, :func:`layer_env` builds a layer's :class:`~stylekit.dsl.evaluate.Env` and its
per-point selection, :func:`requested_widths` evaluates the ribbon widths a style asks
for (the stylize and the trimming stages both read them), :func:`drawn_points` the points
some layer draws (:func:`line_layers`: the trimming stage's obstacles) and :func:`fill_values` a
regions fill's per-region width and opacity.  The messages for a layer whose
environment lacks the 2D normals or ribbon limits live here too, so the checker
(:func:`stylekit.dsl.load.check_renderable`) and the stylize stage say the same thing.
"""
from __future__ import annotations

import numpy as np

from stylekit.dsl import ast as A
from stylekit.dsl.evaluate import Env, evaluate
from stylekit.errors import StyleError
from stylekit.geometry.shading import surface_ndotl
from stylekit.model.curves import fill_along_curves, kind_bit

#: what render says when a layer has ribbons (:func:`stylekit.dsl.load.check_renderable`
#: and the stylize stage share it, so ``check`` refuses exactly what ``render`` refuses)
RIBBON_MESSAGE = ("layer '{layer}': ribbons need the trimming stage, which the style's "
                  "pipeline leaves empty (add `trimming: medial_axis, depth, tjunction`)")
#: what render says when a layer needs 2D normals and the orientation stage is empty
NORMAL_MESSAGE = ("layer '{layer}': {what} needs 2D normals, but the style's orientation "
                  "stage is empty (use `orientation: projected`)")

#: per-curve quantities a second select pass recomputes on the selected runs
PER_RUN = frozenset({"length", "area"})
#: width of a ribbon statement that gives none, px
DEFAULT_RIBBON_WIDTH = 4.0


def point_attrs(ctx, curves) -> dict:
    """name -> zero-argument function computing that attribute per point, (N,) (see
    :data:`stylekit.dsl.names.ATTRIBUTES` for each one's meaning and unit); ``pass`` is
    the caller's (:func:`layer_env`)."""
    n = curves.n_points
    cam = ctx.scene.camera
    cid = curves.curve_of_point()
    attrs = _arc_attrs(curves)
    attrs.update({
        "normal": lambda: _normal_angle(ctx, curves),
        "area": lambda: enclosed_area(ctx, curves, curves.attrs["screen"])[cid],
        "depth": lambda: curves.attrs["depth"],
        "depth01": lambda: _normalised(curves.attrs["depth"], curves),
        "distance01": lambda: _normalised(np.linalg.norm(curves.points - cam.eye_array, axis=1),
                                          curves),
        "screen_size": lambda: _screen_size(ctx, curves)[cid],
        "distance": lambda: np.linalg.norm(curves.points - cam.eye_array, axis=1),
        "visibility": lambda: curves.attrs.get("visibility", np.ones(n)),
        "qi": lambda: curves.attrs.get("qi", np.zeros(n, np.int32)).astype(np.float64),
        "mask": lambda: _mask(ctx, curves),
        "ndotl": lambda: _ndotl(ctx, curves),
        "object": lambda: object_names(ctx, curves)[cid],
        "outline": lambda: curves.curve_attrs.get("outline",
                                                  np.zeros(curves.n_curves, bool))[cid],
        # across a ribbon (0 at the curve): the ribbon stylizer sets it band by band
        "v": lambda: np.zeros(n),
    })
    attrs.update(_time_attrs(ctx, curves))
    held = held_length(ctx, curves)
    if held is not None:
        attrs["length"] = lambda: held[cid]
    return attrs


def held_length(ctx, curves):
    """(C,) px: in an animation (``ctx.fps`` set), each chain's ``held_length`` (its
    length held through frame-to-frame jitter, by chaining), which ``length`` reads for
    a whole curve; None in a single render or without it."""
    if getattr(ctx, "fps", None) is None:
        return None
    return curves.curve_attrs.get("held_length")


def _arc_attrs(curves) -> dict:
    """``u``, ``s`` (px), ``length`` (px) and ``curvature`` (radians per px): measures
    along each curve's screen polyline."""
    screen = curves.attrs["screen"]
    cid = curves.curve_of_point()
    seg = np.r_[0.0, np.linalg.norm(np.diff(screen, axis=0), axis=1)]
    seg[curves.offsets[:-1]] = 0.0  # no length across curve boundaries

    def s():
        c = np.cumsum(seg)
        return c - c[curves.offsets[:-1]][cid]

    def length():
        return np.bincount(cid, weights=seg, minlength=curves.n_curves)[cid]

    def u():
        L = length()
        return np.where(L > 0, s() / np.where(L > 0, L, 1), 0.0)

    def curvature():
        d = np.diff(screen, axis=0)
        ang = np.arctan2(d[:, 1], d[:, 0])
        turn = np.abs((np.diff(ang) + np.pi) % (2 * np.pi) - np.pi)
        k = np.zeros(curves.n_points)
        mid = np.maximum((seg[1:-1] + seg[2:]) / 2, 1e-9)
        k[1:-1] = turn / mid
        first, last = curves.offsets[:-1], curves.offsets[1:] - 1
        k[first] = 0.0
        k[last] = 0.0
        return k

    return {"u": u, "s": s, "length": length, "curvature": curvature}


def _time_attrs(ctx, curves) -> dict:
    """``frame``, ``time`` (s), ``speed`` (px per frame) and ``motion`` (radians):
    the run's, 0 where it gives none (a still)."""
    n = curves.n_points
    frame = float(ctx.scene.frame)
    # time: the animation's per-point attribute; else the frame at the run's frame rate
    # (a single render has none: it is one instant, time 0)
    fps = getattr(ctx, "fps", None)
    return {
        "frame": lambda: np.full(n, frame),
        "time": lambda: curves.attrs["time"] if "time" in curves.attrs else
        np.full(n, frame / fps if fps else 0.0),
        "speed": lambda: curves.attrs.get("speed", np.zeros(n)),
        "motion": lambda: np.arctan2(-curves.attrs["velocity"][:, 1],
                                     curves.attrs["velocity"][:, 0])
        if "velocity" in curves.attrs else np.zeros(n),
    }


def _normal_angle(ctx, curves) -> np.ndarray:
    """(N,) the orientation stage's 2D normal (y down) as an angle, radians: 0 = right,
    pi/2 = up."""
    nrm = curves.attrs.get("normal")
    if nrm is None:
        raise StyleError(f"style '{ctx.style.name}': a layer reads `normal`, but the "
                         f"style's orientation stage is empty (use `orientation: "
                         f"projected`)")
    return np.arctan2(-nrm[:, 1], nrm[:, 0])


def _mask(ctx, curves) -> np.ndarray:
    """(N,) painted line mask, 0..1: the face's group mask or its vertices' painted
    value at the point's barycentric position."""
    n = curves.n_points
    fmask, vmask = ctx.scene.line_mask
    face = curves.attrs.get("face", np.full(n, -1))
    ok = face >= 0
    out = np.zeros(n)
    if ok.any() and len(fmask):
        f = face[ok]
        bary = curves.attrs.get("bary", np.full((n, 3), 1 / 3))[ok]
        painted = np.einsum("ij,ij->i", np.nan_to_num(bary), vmask[ctx.scene.faces[f]])
        out[ok] = np.maximum(fmask[f], np.clip(painted, 0, 1))
        # a curve on the border of a masked group (an edge of a masked face) is masked
        f2 = curves.attrs.get("face2", np.full(n, -1))[ok]
        out[ok] = np.maximum(out[ok], np.where(f2 >= 0, fmask[np.maximum(f2, 0)], 0))
    return out


def object_names(ctx, curves) -> np.ndarray:
    """(C,) object array: the name of the mesh each curve lies on (``mesh``)."""
    names = np.asarray([m.name for m in ctx.scene.meshes] + [""], dtype=object)
    mesh = curves.curve_attrs.get("mesh", np.zeros(curves.n_curves, np.int32))
    return names[np.clip(mesh, 0, len(names) - 1)]


def _ndotl(ctx, curves) -> np.ndarray:
    """(N,) n . l at each point, -1..1 (:func:`stylekit.geometry.shading.surface_ndotl`:
    the regions' light and creased normals); a point on no face takes it along its curve
    from its neighbours'."""
    n = curves.n_points
    face = curves.attrs.get("face", np.full(n, -1))
    bary = curves.attrs.get("bary", np.full((n, 3), 1 / 3))
    v = surface_ndotl(ctx.scene, face, bary, curves.points)
    return fill_along_curves(curves, v, np.isfinite(v))


def _screen_size(ctx, curves) -> np.ndarray:
    """(C,) per curve: the diagonal of its mesh's projected bounding box, px (the part in
    front of the eye; 0 for a mesh wholly behind it)."""
    scene = ctx.scene
    sizes = []
    for m in scene.meshes:
        s, z = scene.camera.project(m.vertices)
        s = s[(z > 0) & np.all(np.isfinite(s), axis=1)]
        sizes.append(float(np.linalg.norm(s.max(axis=0) - s.min(axis=0))) if len(s) else 0.0)
    sizes = np.asarray(sizes + [0.0])
    mesh = curves.curve_attrs.get("mesh", np.zeros(curves.n_curves, np.int32))
    return sizes[np.clip(mesh, 0, len(sizes) - 1)]


def _normalised(z: np.ndarray, curves) -> np.ndarray:
    """(N,) ``z`` mapped to 0..1 over the visible points (qi == 0), clipped (hidden
    points, qi > 0, are clipped into 0..1)."""
    seen = np.isfinite(z) & (curves.attrs.get("qi", np.zeros(len(z))) == 0)
    if not seen.any():
        return np.zeros(len(z))
    lo, hi = float(z[seen].min()), float(z[seen].max())
    if hi <= lo:
        return np.zeros(len(z))
    return np.clip((z - lo) / (hi - lo), 0.0, 1.0)


def enclosed_area(ctx, curves, screen) -> np.ndarray:
    """(C,) area enclosed by each closed curve as a fraction of the image (0 if open)."""
    closed = curves.curve_attrs.get("closed", np.zeros(curves.n_curves, bool))
    x, y = screen[:, 0], screen[:, 1]
    first = curves.offsets[:-1]
    nxt = np.arange(curves.n_points) + 1
    ends = curves.offsets[1:] - 1
    nxt[ends] = first  # close every polygon; open ones are zeroed below
    cross = x * y[nxt] - x[nxt] * y
    cross = np.nan_to_num(cross, nan=0.0, posinf=0.0, neginf=0.0)
    twice = np.add.reduceat(cross, first) if len(first) else np.zeros(0)
    cam = ctx.scene.camera
    return np.where(closed, np.abs(twice) / 2.0 / (cam.width * cam.height), 0.0)


def _curve_identity(curves) -> np.ndarray:
    """(C,) stable id per curve: its mesh and smallest mesh edge, so noise stays put."""
    edge = curves.attrs.get("edge", np.full(curves.n_points, -1))
    first = curves.offsets[:-1]
    low = np.minimum.reduceat(np.where(edge >= 0, edge, 2 ** 40), first) if len(first) else \
        np.zeros(0, np.int64)
    mesh = curves.curve_attrs.get("mesh", np.zeros(curves.n_curves, np.int32)).astype(np.int64)
    return mesh * (2 ** 41) + low


def point_natures(curves) -> np.ndarray:
    """(N,) int32 kind bitmask of every point, what ``kind in {...}`` tests: its curve's
    ``nature``, except on an outline chain (which crosses kinds), where each point has
    its own curve's kinds (``point_nature``; or its own kind, ``point_kind``)."""
    cid = curves.curve_of_point()
    nature = curves.curve_attrs.get("nature", np.zeros(curves.n_curves, np.int32))[cid]
    outline = curves.curve_attrs.get("outline")
    own = curves.attrs.get("point_nature")
    if own is None and "point_kind" in curves.attrs:
        own = np.left_shift(1, curves.attrs["point_kind"].astype(np.int32))
    if outline is None or own is None:
        return nature
    on = outline[cid]
    return np.where(on, own, nature).astype(np.int32)


def layer_env(ctx, curves, prog, pass_index: int = 0):
    """A .style layer's evaluation environment over ``curves`` and its per-point
    selection (N,) bool (``select``, evaluated twice when it reads run measures).
    ``pass_index`` (a ``repeat`` pass) sets ``pass`` and gives the pass its own noise."""
    cid = curves.curve_of_point()
    attrs = point_attrs(ctx, curves)
    attrs["pass"] = np.full(curves.n_points, float(pass_index))
    seed = ctx.style.seed if pass_index == 0 else ctx.style.seed * 1_000_003 + pass_index
    env = Env(attrs, ctx.style.params, _curve_identity(curves)[cid], seed,
              point_natures(curves))
    n = curves.n_points
    keep = np.ones(n, bool) if prog.select is None else \
        np.broadcast_to(np.asarray(evaluate(prog.select, env), bool), (n,)).copy()
    if prog.select is not None and A.names_in(prog.select) & PER_RUN and keep.any():
        # `length` and `area` describe what is drawn: recompute them on the runs the first
        # pass kept and evaluate select again there (a 49 px piece of a 61 px curve fails
        # `length > 60px`); `u` and `s` stay positions along the whole curve
        run_attrs = dict(env.attrs)
        run_attrs.update(_run_measures(ctx, curves, cid, keep))
        env2 = Env(run_attrs, ctx.style.params, env.curve_id, env.seed, env.nature)
        keep &= np.broadcast_to(np.asarray(evaluate(prog.select, env2), bool), (n,))
    return env, keep


def _run_measures(ctx, curves, cid, keep) -> dict:
    """``length`` (px) and ``area`` (fraction of the image) of each run of consecutive kept
    points, per point: what a layer draws of a curve, not the whole curve.  A run is
    closed (has an area) only when it is a whole closed curve."""
    screen = curves.attrs["screen"]
    n = curves.n_points
    brk = np.r_[True, (cid[1:] != cid[:-1]) | ~keep[:-1] | ~keep[1:]]
    run = np.cumsum(brk) - 1
    seg = np.r_[0.0, np.linalg.norm(np.diff(screen, axis=0), axis=1)]
    seg[brk] = 0.0  # no length across run boundaries
    seg = np.nan_to_num(seg, nan=0.0, posinf=0.0, neginf=0.0)
    run_len = np.bincount(run, weights=seg)
    run_size = np.bincount(run)
    whole = run_size[run] == curves.sizes()[cid]
    area = np.where(whole & keep, enclosed_area(ctx, curves, screen)[cid], 0.0)
    length = run_len[run] if n else np.zeros(0)
    held = held_length(ctx, curves)
    if held is not None and n:
        length = np.where(whole, held[cid], length)
    return {"length": length, "area": area}


def prop_values(env, props: dict, name: str, default, n: int, shape=()) -> np.ndarray:
    """(N,) + ``shape`` values of property ``name`` of a statement's ``props`` (its
    expression evaluated in ``env``, or ``default`` when the statement does not give it),
    read-only (a broadcast view)."""
    node = props.get(name)
    if node is None:
        return np.broadcast_to(np.asarray(default, float), (n,) + shape)
    return np.broadcast_to(np.asarray(evaluate(node, env), float), (n,) + shape)


def ribbon_sides(side: str) -> tuple:
    """The sides a ribbon statement draws: ``both`` is outside, then inside."""
    return ("outside", "inside") if side == "both" else (side,)


def requested_widths(ctx, curves) -> tuple[np.ndarray, np.ndarray]:
    """(N,) widest outside and (N,) widest inside ribbon the style's layers ask for at
    each point of ``curves``, px (0 where none): the width edges trimming looks at."""
    n = curves.n_points
    out, ins = np.zeros(n), np.zeros(n)
    if n == 0 or "screen" not in curves.attrs:
        return out, ins
    for layer in ctx.style.layers:
        prog = layer.program
        if prog is None or not prog.ribbons:
            continue
        env, keep = layer_env(ctx, curves, prog)
        for side, props, _ in prog.ribbons:
            w = prop_values(env, props, "width", DEFAULT_RIBBON_WIDTH, n)
            w = np.where(keep & np.isfinite(w), np.clip(w, 0.0, 1e4), 0.0)
            for sd in ribbon_sides(side):
                target = out if sd == "outside" else ins
                np.maximum(target, w, out=target)
    return out, ins


def line_layers(style) -> list:
    """The layers of ``style`` that draw curves: a kind layer, or a .style layer with a
    stroke or a ribbon statement (a regions fill draws none)."""
    return [layer for layer in style.layers if layer.program is None or
            layer.program.stroke or layer.program.ribbons]


def drawn_points(ctx, curves) -> np.ndarray:
    """(N,) bool: the points of ``curves`` some layer of the style draws -- a layer with a
    stroke or a ribbon whose ``select`` keeps them (a kind layer: one of its kinds, at
    least its ``min_length`` px long).  The curves the trimming stage takes as obstacles
    by default (:mod:`stylekit.plugins.trimming`, ``obstacles = drawn``)."""
    n = curves.n_points
    drawn = np.zeros(n, bool)
    if n == 0 or "screen" not in curves.attrs:
        return drawn
    cid = curves.curve_of_point()
    nature = curves.curve_attrs.get("nature", np.zeros(curves.n_curves, np.int32))
    lengths = None
    for layer in line_layers(ctx.style):
        if layer.program is not None:
            drawn |= layer_env(ctx, curves, layer.program)[1]
            continue
        bits = 0  # a kind layer: whole curves of its kinds
        for k in layer.kinds:
            bits |= kind_bit(k)
        if lengths is None:
            lengths = curves.screen_lengths()
        sel = ((nature & bits) != 0) & (lengths >= layer.min_length)
        drawn |= sel[cid]
    return drawn


def fill_values(fill, params: dict, area: np.ndarray, radius: np.ndarray) -> tuple:
    """(R,) outline widths (px) and (R,) opacities of a fill for regions of the given
    ``area`` (px^2) and inscribed ``radius`` (px): constants, or the fill's expressions
    evaluated per region (:data:`stylekit.dsl.names.REGION_ATTRS`)."""
    n = len(area)
    env = Env(attrs={"area": area, "radius": radius}, params=params)
    out = []
    for name, lo in (("width", 0.0), ("opacity", 0.0)):
        v = getattr(fill, name)
        v = evaluate(v, env) if isinstance(v, A.Node) else v
        v = np.broadcast_to(np.asarray(v, float), (n,)).copy()
        out.append(np.clip(v, lo, 1.0) if name == "opacity" else np.maximum(v, lo))
    return tuple(out)
