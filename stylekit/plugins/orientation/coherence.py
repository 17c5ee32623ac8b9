"""Frame-to-frame correspondence of oriented curves, and two measures of orientation.

The ribbons paper (section 3.2) carries the previous frame's curves to the current one by
the mesh motion: a curve point lies on a face at barycentric coordinates (its ``face`` and
``bary`` back-references), so its new world position is those coordinates applied to the
face's current vertices, projected with the current camera (points now hidden behind
another surface are dropped).  Carried points are matched to the current curve points
that lie close on screen, with a similar tangent, on a curve of the same kind; a point
near carried points of both sides (two lines a pixel apart, as at a fold) is left
unmatched.

``mrf`` uses this to copy the previous frame's normal sides (:func:`previous_sides`); the
two measures use it too:

- :func:`side_flip_fraction`: of the curve points matched between consecutive frames, the
  fraction whose normal changed side (a ribbon that jumps to the other side of its line);
- :func:`far_side_fraction`: of the silhouette points, the fraction whose outside
  (``+normal``) lies on the background or on a farther surface, found by a camera ray.

Frames must share the mesh topology (the same faces in the same order), as the frames of
a sequence do.
"""
from __future__ import annotations

import numpy as np

from stylekit.model.curves import Curves, kind_bit
from stylekit.geometry.advection import HIDDEN, advect  # noqa: F401 (this module's API)
from stylekit.geometry.polyline import perpendicular
from stylekit.geometry.raycast import caster
from stylekit.model.camera import pixel_targets

#: Carried points match current points at most this far apart on screen, px.
MATCH_DISTANCE = 2.0
#: ... whose tangents differ by at most this angle (either direction), degrees.
MATCH_ANGLE = 30.0
#: Candidates looked at per current point (the nearest ones within MATCH_DISTANCE).
_CANDIDATES = 4


def tangents(screen: np.ndarray, offsets: np.ndarray, closed=None) -> np.ndarray:
    """(N, 2) unit screen tangents of CSR polylines (px positions ``screen`` (N, 2)): the
    sum of the unit directions of a point's two segments, the one segment at an open
    curve's ends; a zero row where a point has no non-zero segment."""
    n = len(screen)
    prv, nxt = neighbours(offsets, closed, n)
    d_in = _unit(screen - screen[prv])
    d_out = _unit(screen[nxt] - screen)
    t = _unit(d_in + d_out)
    # a full switchback (d_in = -d_out) has no sum: the incoming direction stands for it
    flat = ~np.any(t != 0, axis=1)
    t[flat] = np.where(np.any(d_in[flat] != 0, axis=1, keepdims=True), d_in[flat],
                       d_out[flat])
    return t


def outline_sides(curves: Curves, normal: np.ndarray) -> np.ndarray:
    """(N,) +1 where ``normal`` (N, 2) points to the background side of an outline chain
    (``outline`` curves, oriented by chaining with the background along ``(-dy, dx)`` of
    their direction, screen px, y down), -1 where it points into the object, 0 off the
    outline: the outline's outside is known, no vote needed."""
    out = np.zeros(curves.n_points)
    outline = curves.curve_attrs.get("outline")
    if outline is None or not outline.any():
        return out
    t = tangents(curves.attrs["screen"], curves.offsets, curves.curve_attrs.get("closed"))
    on = outline[curves.curve_of_point()]
    lean = -t[:, 1] * normal[:, 0] + t[:, 0] * normal[:, 1]
    out[on] = np.sign(lean[on])
    return out


def neighbours(offsets: np.ndarray, closed, n: int) -> tuple[np.ndarray, np.ndarray]:
    """(N,) previous and next point of every point along its curve; an open curve's end
    is its own neighbour there, a closed curve wraps around."""
    offsets = np.asarray(offsets, np.int64)
    some = offsets[1:] > offsets[:-1]  # a curve without points has no ends
    starts, ends = offsets[:-1][some], offsets[1:][some] - 1
    prv, nxt = np.arange(n) - 1, np.arange(n) + 1
    prv[starts], nxt[ends] = starts, ends
    if closed is not None and np.any(closed):
        c = np.asarray(closed, bool)[some]
        prv[starts[c]], nxt[ends[c]] = ends[c], starts[c]
    return prv, nxt


def _unit(v: np.ndarray) -> np.ndarray:
    length = np.linalg.norm(v, axis=1, keepdims=True)
    return np.where(length > 0, v / np.maximum(length, 1e-300), 0.0)


def oriented_curves(result) -> Curves | None:
    """The curves with normals of a :class:`~stylekit.pipeline.FrameResult`: its
    orientation stage's output (before trimming moves anything), else its final curves;
    None when it has no normals."""
    stages = getattr(result, "stages", None) or {}
    for c in (stages.get("orientation"), getattr(result, "curves", None)):
        if isinstance(c, Curves) and "normal" in c.attrs:
            return c
    return None


def carried_normals(curves: Curves, scene) -> tuple:
    """``curves`` of an earlier frame, with normals, carried into ``scene``'s frame.

    A carried normal is the perpendicular of the carried tangent nearer the old normal:
    between two frames a normal turns by far less than 90 degrees (and a carried
    polyline that folds back on itself reverses its tangent, not its normal's side).

    :returns: ``screen`` (N, 2) px, unit ``tangent`` (N, 2) and unit ``normal`` (N, 2)
        (y down), and ``ok`` (N,) bool where all three are defined.
    """
    screen, ok = advect(curves, scene)
    closed = curves.curve_attrs.get("closed")
    new_t = tangents(np.where(ok[:, None], screen, 0.0), curves.offsets, closed)
    # a tangent needs both neighbours carried: a dropped one would bend it
    prv, nxt = neighbours(curves.offsets, closed, curves.n_points)
    ok = ok & ok[prv] & ok[nxt] & np.any(new_t != 0, axis=1)
    normal = curves.attrs["normal"]
    perp = perpendicular(new_t)
    toward = np.einsum("ij,ij->i", perp, normal)
    ok &= toward != 0
    return screen, new_t, np.where(toward[:, None] < 0, -perp, perp), ok


def match(screen_from: np.ndarray, tangent_from: np.ndarray, screen_to: np.ndarray,
          tangent_to: np.ndarray, distance: float = MATCH_DISTANCE,
          angle: float = MATCH_ANGLE, kind_from=None, kind_to=None,
          normal_from=None) -> np.ndarray:
    """(M,) index into the ``*_from`` points (N, 2) of each ``*_to`` point's match, -1
    where none.  Candidates lie within ``distance`` px, their unit tangents within
    ``angle`` degrees of the ``to`` point's (in either direction: curves of two frames
    need not run the same way) and, when ``kind_from`` (N,) and ``kind_to`` (M,) are
    given, on a curve of the same kind.  Of those the one with the smallest sum of the
    distance and the tangent difference, each relative to its limit, wins: curve ends at
    a junction share a position, and the tangent tells whose end is whose.  Ties go to
    the lower index (deterministic).

    :param normal_from: (N, 2) normals of the ``from`` points: a ``to`` point whose
        fitting candidates have normals on opposite sides (two lines a pixel apart with
        opposite sides, as at a fold) is left unmatched, since which one continues it is
        a guess."""
    from scipy.spatial import cKDTree  # imported when used: scipy.spatial costs 0.2 s
    m = len(screen_to)
    out = np.full(m, -1, np.int64)
    good = np.all(np.isfinite(screen_from), axis=1)
    if m == 0 or not good.any():
        return out
    idx = np.flatnonzero(good)
    tree = cKDTree(screen_from[idx])
    k = min(_CANDIDATES, len(idx))
    dist, cand = tree.query(screen_to, k=k, distance_upper_bound=distance)
    dist, cand = dist.reshape(m, k), cand.reshape(m, k)
    found = cand < len(idx)
    cand_pts = idx[np.where(found, cand, 0)]
    cos = np.abs(np.einsum("mkj,mj->mk", tangent_from[cand_pts], tangent_to))
    limit = np.cos(np.radians(angle))
    fit = found & (cos >= limit)
    if kind_from is not None and kind_to is not None:
        fit &= np.asarray(kind_from)[cand_pts] == np.asarray(kind_to)[:, None]
    with np.errstate(invalid="ignore", divide="ignore"):
        score = np.where(fit, np.where(found, dist, 0.0) / max(distance, 1e-300)
                         + (1.0 - cos) / max(1.0 - limit, 1e-12), np.inf)
    best = np.argmin(score, axis=1)  # the first of equal scores
    hit = fit[np.arange(m), best]
    if normal_from is not None:
        nb = np.asarray(normal_from)[cand_pts[np.arange(m), best]]
        against = np.einsum("mkj,mj->mk", np.asarray(normal_from)[cand_pts], nb) < 0
        hit &= ~np.any(fit & against, axis=1)
    out[hit] = cand_pts[np.arange(m), best][hit]
    return out


def point_kinds(curves: Curves) -> np.ndarray | None:
    """(N,) the ``kind`` of each point's curve, or None without kinds."""
    kind = curves.curve_attrs.get("kind")
    return None if kind is None else kind[curves.curve_of_point()]


def previous_sides(previous: Curves, scene, screen: np.ndarray, tangent: np.ndarray,
                   base: np.ndarray, distance: float = MATCH_DISTANCE,
                   angle: float = MATCH_ANGLE, kind=None) -> np.ndarray:
    """(N,) side of each current point's matched previous normal relative to its base
    normal ``base`` (N, 2): +1 along it, -1 against it, 0 where nothing matched.

    :param previous: the previous frame's oriented curves (``face``, ``bary``, ``screen``,
        ``normal``).  :param screen: (N, 2) px and :param tangent: (N, 2) unit, of the
        current points; :param kind: (N,) their curves' kinds, or None.  ``distance`` px
        and ``angle`` degrees as in :func:`match`.
    """
    out = np.zeros(len(screen))
    if previous is None or previous.n_points == 0 or "normal" not in previous.attrs:
        return out
    s, t, nrm, ok = carried_normals(previous, scene)
    s[~ok] = np.nan
    j = match(s, t, screen, tangent, distance, angle,
              None if kind is None else point_kinds(previous), kind, nrm)
    hit = j >= 0
    d = np.einsum("ij,ij->i", nrm[j[hit]], base[hit])
    out[np.flatnonzero(hit)] = np.where(d > 0, 1.0, np.where(d < 0, -1.0, 0.0))
    return out


def side_flips(prev_result, cur_result, scene_cur, distance: float = MATCH_DISTANCE,
               angle: float = MATCH_ANGLE, kinds=None) -> tuple[int, int]:
    """``(flipped, matched)``: of the current frame's curve points matched to the
    previous frame's (carried by the mesh motion; close on screen, similar tangent, same
    curve kind, no nearby previous point of the other side: see :func:`match`), how many
    have a normal on the other side than the carried previous normal.

    :param prev_result: the previous :class:`~stylekit.pipeline.FrameResult`.
    :param cur_result: the current one.
    :param scene_cur: the current frame's scene.
    :param distance: px.
    :param angle: degrees.
    :param kinds: curve kind names to count (None: every curve).
    """
    prev, cur = oriented_curves(prev_result), oriented_curves(cur_result)
    if prev is None or cur is None or prev.n_points == 0 or cur.n_points == 0:
        return 0, 0
    s, t, nrm, ok = carried_normals(prev, scene_cur)
    s[~ok] = np.nan
    cur_t = tangents(cur.attrs["screen"], cur.offsets, cur.curve_attrs.get("closed"))
    j = match(s, t, cur.attrs["screen"], cur_t, distance, angle, point_kinds(prev),
              point_kinds(cur), nrm)
    hit = (j >= 0) & of_kinds(cur, kinds)
    flipped = np.einsum("ij,ij->i", nrm[j[hit]], cur.attrs["normal"][hit]) < 0
    return int(flipped.sum()), int(hit.sum())


def side_flip_fraction(prev_result, cur_result, scene_cur, distance: float = MATCH_DISTANCE,
                       angle: float = MATCH_ANGLE, kinds=None) -> float:
    """Fraction (0..1) of matched curve points whose normal flips side between two
    consecutive frames (see :func:`side_flips` for the arguments); NaN when no point
    matched."""
    flipped, matched = side_flips(prev_result, cur_result, scene_cur, distance, angle, kinds)
    return flipped / matched if matched else float("nan")


def of_kinds(curves: Curves, kinds) -> np.ndarray:
    """(N,) bool: the point's curve has one of ``kinds`` among its natures (all: None)."""
    if kinds is None:
        return np.ones(curves.n_points, bool)
    bits = 0
    for k in kinds:
        bits |= kind_bit(k)
    nature = curves.curve_attrs.get("nature", np.zeros(curves.n_curves, np.int32))
    return ((nature & bits) != 0)[curves.curve_of_point()]


def far_side(scene, curves: Curves, offset: float = 2.0, gap: float = 0.01,
             kinds=("silhouette",), decided_only: bool = False) -> tuple[int, int]:
    """``(far, counted)``: of the points of curves of ``kinds``, how many have their
    outside (the point moved ``offset`` px along ``+normal``) on the background or on a
    surface farther from the camera than the point by more than ``gap`` times the
    scene's bounding radius (world units), by one camera ray through that pixel.

    :param decided_only: count only points where one of the two sides is far (where a
        leg meets the body, say, both sides are near and no side is right)."""
    sel = np.flatnonzero(of_kinds(curves, kinds))
    if len(sel) == 0:
        return 0, 0
    cam = scene.camera
    depth = curves.attrs["depth"][sel]
    limit = depth + gap * scene.bounding_sphere()[1]

    def far_at(sign):
        probe = curves.attrs["screen"][sel] + sign * offset * curves.attrs["normal"][sel]
        face, t = caster(scene).first_hit(cam.eye, pixel_targets(cam, probe, depth),
                                          tmax=np.inf)
        return (face < 0) | (t * depth > limit)
    far = far_at(1.0)
    if decided_only:
        counted = far | far_at(-1.0)
        return int(far.sum()), int(counted.sum())
    return int(far.sum()), len(sel)


def far_side_fraction(ctx_or_scene, curves: Curves, offset: float = 2.0, gap: float = 0.01,
                      kinds=("silhouette",), decided_only: bool = False) -> float:
    """Fraction (0..1) of silhouette points whose outside ribbon would lie on the far
    side: the background or a farther surface (see :func:`far_side`); NaN without
    silhouette points.

    :param ctx_or_scene: a :class:`~stylekit.pipeline.FrameContext` or a scene.
    :param curves: oriented curves (``screen``, ``depth``, ``normal``), e.g.
        ``result.frame.stages["orientation"]``.  :param offset: px.
    :param gap: fraction of the scene's bounding radius.
    :param decided_only: see
        :func:`far_side`.
    """
    scene = getattr(ctx_or_scene, "scene", ctx_or_scene)
    far, counted = far_side(scene, curves, offset, gap, kinds, decided_only)
    return far / counted if counted else float("nan")
