"""The curves that bound filled regions (vector-art paper, section 3.1 and 3.2).

A shading class can change only across one of these, so the planar map of their visible
parts has one class per face:

* the visual contour and open borders (the footprint and the folds inside it), the
  curves where surfaces cross (another surface shows on the other side) and the edges
  where the material changes;
* with smooth normals, the isophotes n.l = t at every band threshold t and n.l = 0 (the
  smooth terminator), n.h = k for a specular class; with creased normals (split at sharp
  edges) the same isophotes, stopping at the sharp edges, and the sharp edges where the
  class differs on their two sides; with flat normals, the mesh edges
  between faces on different sides of each threshold; on an open mesh also the mirrored
  levels n.l = -t, n.h = -k on back faces (seen through a hole, a back face shades with
  its normal turned towards the eye, as in ``shading``);
* with cast shadows, the mesh edges between faces turned towards and away from the light
  (where a shadow can start) and the cast-shadow contours they throw on other surfaces.

Every family is a stage-1 generator or a level set of one, so its points carry true
back-references.  The stage-1 generators among them (silhouette, border, material,
intersection) run through the contours hook (:func:`stylekit.dispatch.run_stage`: the
line stages' own curves when they already ran them, a plugin's replacement if there is
one); the isophotes and cast shadows, which follow the regions' light and thresholds,
are traced with the shared geometry (:mod:`stylekit.geometry.levelsets`,
:mod:`stylekit.geometry.castshadows`).  Visibility is ``exact``, through the visibility
hook (:mod:`.classify`: pieces split at every image-space crossing, so the pieces meet
exactly where curves cross).
"""
from __future__ import annotations

import numpy as np

from stylekit.dispatch import DISPATCH_ADDS, finish_contours, run_stage
from stylekit.geometry.castshadows import cast_shadow_segments
from stylekit.geometry.edgecurves import edge_curves
from stylekit.geometry.levelsets import shading_level_set
from stylekit.geometry.shading import scene_light
from stylekit.geometry.topology import corner_normals, edges, face_normals, sharp_edges
from stylekit.model.curves import Curves
from stylekit.model.scene import Light
from stylekit.model.style import Choice


def half_vector(scene, light: np.ndarray) -> np.ndarray:
    """(3,) unit half vector between the light and the view direction at the model's
    centre (a directional approximation, as the specular class needs one vector)."""
    centre, _ = scene.bounding_sphere()
    v = scene.camera.eye_array - centre
    h = light + v / max(np.linalg.norm(v), 1e-300)
    return h / max(np.linalg.norm(h), 1e-300)


def threshold_edges(scene, field: np.ndarray, value: float, kind: str) -> Curves:
    """Mesh edges between two faces on different sides of ``field`` (F,) = ``value``."""
    et = edges(scene)
    man = np.flatnonzero(et.face_count == 2)
    a, b = field[et.face0[man]] > value, field[et.face1[man]] > value
    return edge_curves(scene, man[a != b], kind)


def _generator(ctx, name: str) -> Curves:
    """Contour generator ``name``'s curves with its default parameters, through the
    contours hook, without the attributes stage 1 adds (:func:`boundary_curves` adds them
    to all its curves together)."""
    algo = ctx.registry.get("contours", name)
    choice = Choice(name, algo.resolve({}, f"regions boundary '{name}'"))
    out = run_stage(ctx, "contours", None, choice)
    return Curves(out.points, out.offsets,
                  {k: v for k, v in out.attrs.items() if k not in DISPATCH_ADDS},
                  {k: v for k, v in out.curve_attrs.items() if k not in DISPATCH_ADDS})


def boundary_curves(ctx, bands, light, smooth: bool, cast_shadows: bool,
                    specular: float | None, intersections: bool,
                    crease: float | None = None) -> Curves:
    """Every candidate boundary curve (world points, stage-1 attributes, ``screen`` px
    and ``depth`` world units), before visibility.  ``crease``: with smooth normals, split
    them at edges whose dihedral angle is below this, degrees (None: never)."""
    scene = ctx.scene
    parts = [_generator(ctx, "silhouette"), _generator(ctx, "border"),
             _generator(ctx, "material")]
    if intersections:
        parts.append(_generator(ctx, "intersection"))
    levels = sorted({0.0, *[float(b) for b in bands]})
    # without a sharp edge the split normals are the vertex normals (and faster so)
    split = smooth and crease is not None and len(sharp_edges(scene, crease)) > 0
    normals = corner_normals(scene, crease) if split else None
    parts += _class_levels(scene, light, levels, specular, smooth, normals)
    mirrored_levels = [-t for t in levels if t != 0.0]
    if _is_open(scene):
        # seen through a hole, a back face shades with its normal turned towards the eye
        # (two-sided, as the oracle), so its band edges are where n . l = -t (n . h = -k)
        mirrored = _class_levels(scene, light, mirrored_levels,
                                 None if specular is None else -specular, smooth, normals)
        parts += [_facing_part(scene, p, front=False) for p in mirrored if p.n_curves]
    if normals is not None:
        parts.append(_split_edges(scene, normals, light, levels + mirrored_levels, specular,
                                  crease))
    if cast_shadows or not smooth:
        # the geometric terminator: where a shadow starts, and the flat n.l = 0 boundary
        parts.append(threshold_edges(scene, face_normals(scene) @ light, 0.0,
                                     "shadow-boundary"))
    if cast_shadows:
        parts.append(_cast_shadow(scene, light))
    return finish_contours(ctx, [_front(scene, p) for p in parts if p.n_curves])


def _class_levels(scene, light, levels, specular, smooth: bool, normals=None) -> list:
    """The curves where the class changes with the normal as the mesh gives it: n . l = t
    for each of ``levels`` and n . h = ``specular`` (isophotes of the vertex normals, or
    of the (F, 3, 3) corner ``normals``; with flat normals the mesh edges between faces
    on either side; the flat n . l = 0 is the shadow boundary)."""
    out = []
    if smooth:
        out += [shading_level_set(scene, light, t, "isophote", normals=normals)
                for t in levels]
        if specular is not None:
            out.append(shading_level_set(scene, half_vector(scene, light), specular,
                                         "isophote", normals=normals))
    else:
        fl = face_normals(scene) @ light
        out += [threshold_edges(scene, fl, t, "isophote") for t in levels if t != 0.0]
        if specular is not None:
            fh = face_normals(scene) @ half_vector(scene, light)
            out.append(threshold_edges(scene, fh, specular, "isophote"))
    return out


def _split_edges(scene, normals, light, levels, specular, crease: float) -> Curves:
    """The sharp edges (dihedral below ``crease`` degrees) where the corner ``normals``
    put a different class on the two sides, or change it along the edge (the isophotes
    of the two sides stop there, at different points): ``levels`` of n . l (both
    orientations, for back faces seen through holes) and the specular n . h = +-k."""
    et = edges(scene)
    sharp = sharp_edges(scene, crease)
    sharp = sharp[et.face_count[sharp] == 2]
    if len(sharp) == 0:
        return Curves.empty()
    F = scene.faces
    h = half_vector(scene, light)
    keys = []
    for f in (et.face0[sharp], et.face1[sharp]):
        for v in (et.vertices[sharp, 0], et.vertices[sharp, 1]):
            n = normals[f, np.argmax(F[f] == v[:, None], axis=1)]
            key = np.searchsorted(np.asarray(sorted(levels), float), n @ light)
            if specular is not None:
                nh = n @ h
                key = key * 3 + (nh >= specular) + 2 * (nh <= -specular)
            keys.append(key)
    keys = np.stack(keys, axis=1)
    differ = np.any(keys != keys[:, :1], axis=1)
    return edge_curves(scene, sharp[differ], "crease")


def _is_open(scene) -> bool:
    """True when the mesh has an edge not shared by exactly two faces (a border): the
    eye may then see back faces (through holes, round an open rim)."""
    et = edges(scene)
    return bool(len(et.face_count)) and bool(np.any(et.face_count != 2))


def _front(scene, curves: Curves) -> Curves:
    """On a closed mesh, drop the curves that lie only on back faces: no ray from the eye
    reaches them, so visibility need not look (about half of every isophote)."""
    if _is_open(scene):
        return curves
    return _facing_part(scene, curves, front=True)


def _facing_part(scene, curves: Curves, front: bool) -> Curves:
    """The curves with a point on a face turned towards (``front``) or away from the eye,
    or off the faces (no ``face`` back-reference)."""
    if "face" not in curves.attrs or len(scene.faces) == 0:
        return curves
    # keyed by the eye: a scene re-rendered from another view (stylekit watch's orbit)
    # must not reuse the first view's front faces
    key = "regions_front_faces-" + repr(tuple(float(x) for x in scene.camera.eye))
    facing = scene.cached(key, lambda: scene.camera.facing(
        scene.vertices[scene.faces[:, 0]], face_normals(scene)) > 0)
    side = facing if front else ~facing
    f, f2 = curves.attrs["face"], curves.attrs.get("face2", np.full(curves.n_points, -1))
    on = side[np.maximum(f, 0)] & (f >= 0) | side[np.maximum(f2, 0)] & (f2 >= 0)
    keep = np.zeros(curves.n_curves, bool)
    np.logical_or.at(keep, curves.curve_of_point(), on | (f < 0))
    return curves.select_curves(keep)


def _cast_shadow(scene, light: np.ndarray) -> Curves:
    """The cast-shadow contours thrown from ``light``, each straight run of landings on
    one face one segment (:func:`~stylekit.geometry.castshadows.cast_shadow_segments`
    with ``runs``, the generator's default spacing and join).  The direction is the
    scene's first light as given when ``light`` is that one, else ``light``, normalised
    as the generator normalises its light."""
    if scene.lights and np.allclose(scene_light(scene), light):
        d = np.asarray(scene.lights[0].direction, float)
    else:
        d = np.asarray(Light(tuple(light.tolist())).direction, float)
    return cast_shadow_segments(scene, d / np.linalg.norm(d), runs=True)
