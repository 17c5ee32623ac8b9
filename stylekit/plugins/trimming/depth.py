"""Trimming (stage 6): ``depth``, width edges cut where they cross a curve in front
(ribbons paper §3.3, Figs. 2c and 5g).

Every width edge carries its curve point's camera depth.  Where it crosses another curve
(any curve, its own too, away from the point itself), the crossing takes that curve's
depth there (interpolated along the crossed segment); the edge is cut at the first
crossing whose depth is nearer than the edge's own plus the threshold, so a ribbon never
reaches over a curve lying in front of it or at about its depth, while a ribbon in front
passes over curves behind it.  A curve at about the same depth (within the threshold)
cuts the edge half way to it instead: the two ribbons share the gap between their curves
(where their medial axis would be) rather than both covering it (the paper cuts at the
curve; with both cut there the gap is covered twice).  Then (``ribbons = on``) a width
edge also ends where it enters the ribbon of a curve clearly in front (more than the
threshold), and a point already under one gets no width: a front ribbon covers what
lies behind it, whatever order the SVG draws them in.  An outline chain's ribbon (with
``chain(outline = on)``) is the exception: no inner curve's ribbon covers it, and it
covers theirs, so where an inner silhouette starts at a T-junction on the outline the
outline's strip goes on unbroken and the inner ribbon gives way.

The paper's threshold is 0.2 world units for its characters.  Here it is a fraction of
the scene's bounding-sphere radius, so it does not depend on the model's units: the
default 0.02 is the paper's 0.2 on a model 20 units tall (radius about 10 units).
"""
from __future__ import annotations

import numpy as np

from stylekit import hookimpl
from stylekit.model.curves import Curves
from stylekit.registry import Algorithm, Param

from stylekit.plugins.trimming import OBSTACLES_PARAM, SIDES, on_obstacles, with_limits
from stylekit.geometry.segments import JOIN, nearest_hit, ray_hits, segment_tree, segments

#: crossings nearer the width edge's start than this are its own point (px)
START = 1e-6


def depth(ctx, curves: Curves, threshold: float, ribbons: bool = True,
          obstacles: str = "drawn") -> Curves:
    """``ribbon_outside`` / ``ribbon_inside`` (N,) px, narrowed at the ``obstacles``
    curves in front (:data:`~stylekit.plugins.trimming.OBSTACLES`: ``drawn``, the curves
    some layer draws, or ``all``); the parameters as :func:`_depth`."""
    return on_obstacles(ctx, curves, obstacles,
                        lambda c: _depth(ctx, c, threshold, ribbons))


def _depth(ctx, curves: Curves, threshold: float, ribbons: bool = True) -> Curves:
    """``ribbon_outside`` / ``ribbon_inside`` (N,) px, narrowed at any of ``curves`` in
    front.

    :param threshold: fraction of the bounding-sphere radius (world units = threshold x
        radius): crossings less than that behind the width edge still cut it.
    :param ribbons: also cut width edges where they enter the ribbons of curves lying
        in front (more than the threshold), as trimmed so far.
    """
    out, reach = with_limits(ctx, curves)
    if curves.n_points == 0:
        return out
    screen, z = curves.attrs["screen"], curves.attrs["depth"]
    sa, sb, sc = segments(curves)
    qi = curves.attrs.get("qi")
    if qi is not None:  # hidden lines are drawn, but they cover nothing
        seen = (qi[sa] == 0) & (qi[sb] == 0)
        sa, sb, sc = sa[seen], sb[seen], sc[seen]
    ok = np.all(np.isfinite(screen[sa]), axis=1) & np.all(np.isfinite(screen[sb]), axis=1)
    sa, sb, sc = sa[ok], sb[ok], sc[ok]
    first, last = screen[curves.offsets[:-1]], screen[np.maximum(curves.offsets[1:] - 1, 0)]
    radius = float(ctx.scene.bounding_sphere()[1])
    thr = threshold * radius
    normal = curves.attrs["normal"]
    tree = segment_tree(screen[sa], screen[sb]) if len(sa) else None
    for name, sign in SIDES:
        ray, seg, t, u = ray_hits(screen, sign * normal, reach, screen[sa], screen[sb],
                                  tree=tree)
        own = (sa[seg] == ray) | (sb[seg] == ray)  # the point's own two segments
        z_hit = z[sa[seg]] + u * (z[sb[seg]] - z[sa[seg]])
        # a curve ending at the point meets it at a junction: the medial axis trims there
        meet = np.minimum(np.linalg.norm(first[sc[seg]] - screen[ray], axis=1),
                          np.linalg.norm(last[sc[seg]] - screen[ray], axis=1)) <= JOIN
        cut = ~own & ~meet & (t > START) & (z[ray] > z_hit - thr)
        # a curve at about the same depth shares the space between the two: each ribbon
        # stops half way (where their medial axis would be), not both at the other curve
        t = np.where(np.abs(z[ray] - z_hit) <= thr, t / 2, t)
        hit = nearest_hit(curves.n_points, ray[cut], t[cut], reach)
        out.attrs[name] = np.minimum(out.attrs[name], hit)
    if ribbons:
        _front_ribbons(ctx, out, sa, sb, thr, reach)
    return out


def _front_ribbons(ctx, out: Curves, sa, sb, thr: float, reach: float) -> None:
    """Cut width edges (in place) where they enter a ribbon of a curve more than ``thr``
    in front: a front curve's ribbon covers what lies behind it, so a ribbon behind
    must not reach into it (nor be drawn over it).  Points already under a front ribbon
    get no width on that side."""
    import shapely

    from stylekit.dsl.env import requested_widths
    screen, z = out.attrs["screen"], out.attrs["depth"]
    normal = out.attrs["normal"]
    cid = out.curve_of_point()
    wants = requested_widths(ctx, out)
    quads, q_owner, q_z = [], [], []
    for (name, sign), want in zip(SIDES, wants):
        w = np.minimum(out.attrs[name], want)
        drawn = (w[sa] > 0) | (w[sb] > 0)
        a, b = sa[drawn], sb[drawn]
        tip = screen + (sign * w)[:, None] * normal
        quads.append(np.stack([screen[a], screen[b], tip[b], tip[a]], axis=1))
        q_owner.append(cid[a])
        q_z.append(np.maximum(z[a], z[b]))  # the quad's farthest depth: clearly in front
    quads = np.concatenate(quads)
    if len(quads) == 0:
        return
    q_owner, q_z = np.concatenate(q_owner), np.concatenate(q_z)
    ok = np.all(np.isfinite(quads.reshape(len(quads), -1)), axis=1)
    quads, q_owner, q_z = quads[ok], q_owner[ok], q_z[ok]
    outline = out.curve_attrs.get("outline")
    outline = np.zeros(out.n_curves, bool) if outline is None else outline.astype(bool)
    covered = _under_front(shapely.polygons(quads), q_owner, q_z, screen, z, cid, thr,
                           outline)
    # edges entering one: the far edge of each quad and its two sides
    edges_a = np.concatenate([quads[:, 3], quads[:, 0], quads[:, 1]])
    edges_b = np.concatenate([quads[:, 2], quads[:, 3], quads[:, 2]])
    e_owner, e_z = np.tile(q_owner, 3), np.tile(q_z, 3)
    edges = segment_tree(edges_a, edges_b)  # one tree for both sides
    for name, sign in SIDES:
        limit = out.attrs[name]
        ray, seg, t, _ = ray_hits(screen, sign * normal, limit, edges_a, edges_b,
                                  tree=edges)
        cut = _covers(cid[ray], e_owner[seg], z[ray] > e_z[seg] + thr, outline) & \
            (t > START)
        hit = nearest_hit(out.n_points, ray[cut], t[cut], reach)
        hit[covered] = 0.0
        out.attrs[name] = np.minimum(limit, hit)


def _covers(point_curve, quad_curve, in_front, outline) -> np.ndarray:
    """Whether a ribbon quad of ``quad_curve`` covers a point of ``point_curve`` (arrays
    of curve indices): another curve's, ``in_front`` (more than the threshold), except
    that an outline chain's ribbon is one strip round the object's image: no other
    curve's ribbon covers it, and it covers theirs (where an inner silhouette starts at
    a T-junction on the outline, its ribbon gives way, not the outline's)."""
    po, qo = outline[point_curve], outline[quad_curve]
    return (point_curve != quad_curve) & ((in_front & (qo | ~po)) | (qo & ~po))


def _under_front(quads, q_owner, q_z, screen, z, cid, thr: float,
                 outline=None) -> np.ndarray:
    """(N,) True for the points lying in a quad (shapely polygons, made valid: a quad
    whose width edges cross is two triangles) of another curve more than ``thr`` in
    front (:func:`_covers`, with ``outline`` (C,) bool: the outline chains).  Only the
    quads some such point's box query finds are made valid (GEOS's MakeValid, costly on
    folded quads; it keeps every vertex, so the boxes are the same), and the test is the
    one STRtree's ``intersects`` query makes: GEOS's prepared-point intersects."""
    import shapely

    covered = np.zeros(len(screen), bool)
    pts = shapely.points(np.nan_to_num(screen))
    pi, qj = shapely.STRtree(quads).query(pts)
    if outline is None:
        outline = np.zeros(int(max(cid.max(initial=-1), q_owner.max(initial=-1))) + 1, bool)
    front = _covers(cid[pi], q_owner[qj], z[pi] > q_z[qj] + thr, outline)
    pi, qj = pi[front], qj[front]
    if len(pi) == 0:
        return covered
    need, which = np.unique(qj, return_inverse=True)
    near = pts[pi]
    shapely.prepare(near)
    inside = shapely.intersects(near, shapely.make_valid(quads[need])[which.ravel()])
    covered[pi[inside]] = True
    return covered


@hookimpl
def stylekit_register_algorithms():
    return [Algorithm("trimming", "depth", depth, (
        Param("threshold", "float", 0.02, "fraction", 0.0, 1.0,
              "a width edge is cut at a curve less than this far behind it (a fraction of "
              "the bounding-sphere radius; the paper's 0.2 world units on a model 20 "
              "units tall)"),
        Param("ribbons", "bool", True, "",
              doc="also cut width edges entering the ribbons of curves in front"),
        OBSTACLES_PARAM,
    ), "Ribbons paper depth trimming: width edges end where they cross a curve lying in "
       "front of them (or at about their depth).", ("ribbon_outside", "ribbon_inside"),
        reads=("screen", "depth", "normal"))]
