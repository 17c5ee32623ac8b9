"""Filled regions (issue 11): the planar map is a partition of the model's footprint, the
classes match analytic shading on a sphere and an analytic cast shadow, both
classification algorithms agree, the SVG and ``--dump`` carry the regions, the style
language refuses bad region blocks, and the oracle scores the regions.

Independent checks only: footprints are unions of projected triangles (shapely), sphere
areas come from the pinhole formulas of DESIGN.md, shadows from projecting the box's
corners along the light.
"""
from __future__ import annotations

import json
import re
import subprocess
import sys
import xml.etree.ElementTree as ET

import numpy as np
import pytest
import shapely
import trimesh
from helpers import DATA, SVG_NS, run_cli

import stylekit
import stylekit.api
from stylekit.build import build_scene
from stylekit.dsl.load import load_style_text
from stylekit.errors import StyleError

LIGHT = (-1.0, 1.0, 1.0)
MODELS = ("cow.obj", "elephant.off", "fandisk.off")
#: clipart-toon with its regions classified by ``algo`` (the pipeline's other stages kept)
TOON = 'style "t"\nextends "clipart-toon"\npipeline {{ regions: {algo} }}\n'
#: one lit band threshold at n.l = 0.5 (classes lit-0, lit-1, shaded, shadow)
HALF = """style "half"
extends "ink"
pipeline {{ regions: raycast(normals = {normals}) }}
regions {{ bands 0.5  fill lit-1 #ffffff  fill lit-0 #bbbbbb  fill shaded #777777
          fill shadow #333333 }}
"""

# the toon and sphere_renders fixtures: renders once for the module, so on one worker
pytestmark = pytest.mark.xdist_group("regions")


def _registry():
    from stylekit.manager import load_manager
    return load_manager().registry


@pytest.fixture(scope="module")
def registry():
    return _registry()


@pytest.fixture(scope="module")
def toon():
    """model -> RenderResult of clipart-toon with LIGHT at the default camera."""
    return {m: stylekit.render(str(DATA / m), style="clipart-toon", lights=[LIGHT])
            for m in MODELS}


def area_by_class(regions, cls: str) -> float:
    return float(regions.area()[regions.region_class == cls].sum())


def union_of(regions, cls: str):
    return shapely.union_all(regions.polygons[regions.region_class == cls])


def footprint(mesh_path_or_mesh, camera):
    """Union of every projected triangle (px): the model's image-space footprint."""
    scene, _ = build_scene(mesh_path_or_mesh, camera, [LIGHT])
    screen, _ = camera.project(scene.vertices)
    tri = shapely.polygons(screen[scene.faces])
    tri = tri[shapely.area(tri) > 1e-12]  # edge-on triangles add nothing
    return shapely.union_all(shapely.make_valid(tri))


# -- 1. the planar map is a partition of the footprint ------------------------------------

@pytest.mark.parametrize("model", MODELS)
def test_regions_partition_the_footprint(toon, model):
    res = toon[model]
    R = res.frame.regions
    assert len(R) > 3, "a lit model has several regions"
    polys = R.polygons
    assert shapely.is_valid(polys).all()
    assert (shapely.get_type_id(polys) == 3).all(), "every region is one Polygon"
    union = shapely.union_all(polys)
    overlap = float(shapely.area(polys).sum() - union.area)
    assert overlap <= 1e-6 * union.area, f"regions overlap by {overlap:.3g} px^2"

    fp = footprint(str(DATA / model), res.camera)
    drawn = shapely.union_all(polys[R.region_class != "background"])
    covered = shapely.intersection(drawn, fp).area / fp.area
    outside = shapely.difference(drawn, fp).area / fp.area
    assert covered >= 0.995, f"regions cover {covered:.4%} of the footprint"
    assert outside <= 0.001, f"{outside:.4%} of the region area lies off the model"
    # `background` regions are the holes the model encloses on screen: off the model
    bg = union_of(R, "background")
    assert shapely.intersection(bg, fp).area <= 0.001 * max(bg.area, 1.0)


@pytest.mark.parametrize("model", MODELS)
def test_no_sliver_regions(toon, registry, model):
    # near-coincident curves must not leave specks: a region thinner than the `sliver`
    # tolerance (inscribed radius, px) joins its neighbour
    sliver = next(p.default for p in registry.get("regions", "raycast").params
                  if p.name == "sliver")
    R = toon[model].frame.regions
    mic = shapely.maximum_inscribed_circle(R.polygons, 0.01)
    radius = shapely.length(mic)
    thin = np.flatnonzero(radius < sliver - 0.01)
    assert len(thin) == 0, [(R.region_class[i], round(float(radius[i]), 4),
                             R.polygons[i].bounds) for i in thin]


@pytest.mark.parametrize("model", MODELS)
def test_each_region_records_a_sample_inside_it_that_agrees_with_its_class(toon, model):
    R = toon[model].frame.regions
    bands = np.asarray(R.bands)
    assert len(R.curves) == len(R) and all(len(c) > 0 for c in R.curves), \
        "every region knows the curves bounding it"
    for cls, ndotl, point, poly, face, depth in zip(R.region_class, R.ndotl, R.point,
                                                   R.polygons, R.face, R.depth):
        assert poly.contains(shapely.Point(point)), (cls, point)
        if cls == "background":
            assert face < 0 and not np.isfinite(depth)
            continue
        assert face >= 0 and depth > 0
        if cls.startswith("lit-"):
            k = int(cls[4:])
            assert ndotl > 0 and (k == 0 or ndotl >= bands[k - 1]) and \
                (k == len(bands) or ndotl < bands[k]), (cls, ndotl)
        elif cls == "shaded":
            assert ndotl <= 0, ndotl


def test_a_model_larger_than_the_frame_is_covered_inside_the_frame(toon):
    # a close-up: the cow's body crosses the image border, its regions must still fill
    # what the frame shows of it
    c = toon["cow.obj"].camera
    cam = stylekit.Camera(c.eye, c.target, c.up, 12.0, 640, 480)
    R = stylekit.render(str(DATA / "cow.obj"), style="clipart-toon", camera=cam,
                        lights=[LIGHT]).frame.regions
    frame = shapely.box(0, 0, cam.width, cam.height)
    fp = footprint(str(DATA / "cow.obj"), cam).intersection(frame)
    assert fp.area > 0.5 * frame.area, "the close-up fills the frame"
    drawn = shapely.union_all(R.polygons[R.region_class != "background"])
    covered = shapely.intersection(drawn, fp).area / fp.area
    assert covered >= 0.995, f"regions cover {covered:.2%} of the model inside the frame"


# -- 2. analytic sphere -------------------------------------------------------------------

SPHERE_D = 4.0  # eye distance from the centre, in sphere radii
SPHERE_CAM = stylekit.Camera((0, 0, SPHERE_D), (0, 0, 0), (0, 1, 0), 40.0, 600, 600)


@pytest.fixture(scope="module")
def sphere_renders(registry):
    sphere = trimesh.creation.icosphere(subdivisions=5, radius=1.0)
    style = load_style_text(HALF.format(normals="smooth"), registry)
    spec = load_style_text(HALF.format(normals="smooth").replace("bands 0.5", "bands 0.5  "
                                                                 "specular 0.95"), registry)
    out = {name: stylekit.render(sphere, style=style, camera=SPHERE_CAM, lights=[light])
           for name, light in (("front", (0, 0, 1)), ("side", (1, 0, 0)), ("back", (0, 0, -1)))}
    out["specular"] = stylekit.render(sphere, style=spec, camera=SPHERE_CAM, lights=[(0, 0, 1)])
    return out


def disc_area(cos_theta: float) -> float:
    """Screen area (px^2) inside the circle of the unit sphere at polar angle theta about
    the view axis, seen from SPHERE_D on that axis: radius F sin(theta)/(D - cos(theta))."""
    sin = np.sqrt(1.0 - cos_theta ** 2)
    return float(np.pi * (SPHERE_CAM.focal * sin / (SPHERE_D - cos_theta)) ** 2)


#: the visible disc: the tangent cone from the eye, radius F / sqrt(D^2 - 1)
SPHERE_DISC = float(np.pi * SPHERE_CAM.focal ** 2 / (SPHERE_D ** 2 - 1.0))


def test_sphere_lit_from_the_eye_has_a_disc_and_an_annulus(sphere_renders):
    R = sphere_renders["front"].frame.regions
    assert set(R.classes()) == {"lit-0", "lit-1"}, "nothing shaded faces the camera"
    lit1 = R.polygons[R.region_class == "lit-1"]
    lit0 = R.polygons[R.region_class == "lit-0"]
    assert len(lit1) == 1 and len(lit1[0].interiors) == 0, "lit-1 is one disc"
    assert len(lit0) == 1 and len(lit0[0].interiors) == 1, "lit-0 is one annulus"
    # n.l = 0.5 with l along the view axis: the circle at theta = 60 degrees
    want = disc_area(0.5)
    assert lit1[0].area == pytest.approx(want, rel=0.01)
    hole = shapely.Polygon(lit0[0].interiors[0])
    assert hole.symmetric_difference(lit1[0]).area <= 1e-6 * want, "annulus hole = disc"
    # both are centred on the image centre
    c = lit1[0].centroid
    assert abs(c.x - 300) < 0.5 and abs(c.y - 300) < 0.5
    assert lit1[0].area + lit0[0].area == pytest.approx(SPHERE_DISC, rel=0.01)


def test_sphere_lit_from_the_side_is_half_shaded(sphere_renders):
    R = sphere_renders["side"].frame.regions
    # the terminator x = 0 contains the view axis: it projects to the line sx = W/2
    shaded = union_of(R, "shaded")
    assert shaded.area == pytest.approx(SPHERE_DISC / 2, rel=0.02)
    assert shaded.bounds[2] <= 300 + 0.5, "the shaded half is the half away from +x"
    assert area_by_class(R, "shadow") <= 1e-3 * SPHERE_DISC, "a sphere casts no shadow on itself"


def test_sphere_lit_from_behind_is_one_shaded_disc(sphere_renders):
    R = sphere_renders["back"].frame.regions
    assert list(R.region_class) == ["shaded"]
    assert R.polygons[0].area == pytest.approx(SPHERE_DISC, rel=0.01)


def test_sphere_specular_highlight_is_the_analytic_disc(sphere_renders):
    # light along the view axis: the half vector is the view axis too, and n.h >= 0.95 is
    # the circle at cos(theta) = 0.95; it is cut out of lit-1 (the map stays a partition)
    R = sphere_renders["specular"].frame.regions
    assert sorted(R.classes()) == ["lit-0", "lit-1", "specular"]
    spec = R.polygons[R.region_class == "specular"]
    assert len(spec) == 1 and spec[0].area == pytest.approx(disc_area(0.95), rel=0.01)
    assert area_by_class(R, "lit-1") == pytest.approx(disc_area(0.5) - disc_area(0.95),
                                                      rel=0.01)


def test_regions_split_where_the_material_changes(registry):
    # one sphere, its x > 0 half "blue", the rest "red": every region shows one material,
    # so the lit disc facing the camera splits along x = 0
    from stylekit.model.scene import Mesh
    sphere = trimesh.creation.icosphere(subdivisions=4, radius=1.0)
    blue = (sphere.triangles_center[:, 0] > 0).astype(np.int32)
    mesh = Mesh("ball", np.asarray(sphere.vertices), np.asarray(sphere.faces),
                face_material=blue, materials=("red", "blue"))
    R = stylekit.render(mesh, style=load_style_text(HALF.format(normals="smooth"), registry),
                        camera=SPHERE_CAM, lights=[(0, 0, 1)]).frame.regions
    # where each material shows: its camera-facing triangles, projected
    screen, _ = SPHERE_CAM.project(np.asarray(sphere.vertices))
    front = SPHERE_CAM.facing(sphere.triangles_center, sphere.face_normals) > 0
    shows = {f"ball/{name}": shapely.union_all(shapely.polygons(
        screen[sphere.faces[front & (blue == k)]])) for k, name in enumerate(("red", "blue"))}
    for poly, mat in zip(R.polygons, R.material):
        stray = poly.difference(shows[mat]).area
        assert stray <= 0.01 * poly.area, f"{stray:.0f} px^2 of a {mat} region is not {mat}"
    for mat in ("ball/red", "ball/blue"):
        lit1 = R.polygons[(R.region_class == "lit-1") & (R.material == mat)]
        assert sum(p.area for p in lit1) == pytest.approx(disc_area(0.5) / 2, rel=0.02)


# -- 3. cast shadow of a box on a slab ----------------------------------------------------

BOX_LIGHT = np.array([-1.0, 0.6, 1.5]) / np.linalg.norm([-1.0, 0.6, 1.5])
BOX_CAM = stylekit.Camera((3, -6, 5), (0, 0, 0.5), (0, 0, 1), 40.0, 800, 600)


def box_scene(gap: float):
    """A 1 x 1 x 1.5 box whose bottom is ``gap`` above an 8 x 8 slab's top (z = 0)."""
    slab = trimesh.creation.box(extents=(8, 8, 0.2))
    slab.apply_translation((0, 0, -0.1))
    box = trimesh.creation.box(extents=(1, 1, 1.5))
    box.apply_translation((0, 0, 0.75 + gap))
    return trimesh.util.concatenate([slab, box]), box


def analytic_shadow(box) -> shapely.Polygon:
    """The box's shadow on z = 0 (its corners moved along -light to the ground, convex
    hull), in px, minus what the box itself hides from the camera."""
    corners = np.asarray(box.vertices)
    ground = corners - (corners[:, 2:3] / BOX_LIGHT[2]) * BOX_LIGHT
    hull = shapely.MultiPoint(ground[:, :2]).convex_hull
    ring = np.asarray(shapely.segmentize(hull.exterior, 0.01).coords)  # straight in px too
    screen, _ = BOX_CAM.project(np.c_[ring, np.zeros(len(ring))])
    s, _ = BOX_CAM.project(np.asarray(box.vertices))
    box_fp = shapely.union_all(shapely.polygons(s[np.asarray(box.faces)]))
    return shapely.Polygon(screen).difference(box_fp)


@pytest.mark.parametrize("gap", [0.0, 0.02], ids=["standing", "floating"])
def test_box_casts_its_shadow_on_the_slab(registry, gap):
    mesh, box = box_scene(gap)
    # flat normals: a box's vertex normals would shade its faces diagonally
    style = load_style_text(HALF.format(normals="flat"), registry)
    R = stylekit.render(mesh, style=style, camera=BOX_CAM, lights=[tuple(BOX_LIGHT)]) \
        .frame.regions
    want = analytic_shadow(box)
    got = union_of(R, "shadow")
    assert got.area > 0, f"no shadow region (classes: {R.classes()})"
    assert got.area == pytest.approx(want.area, rel=0.05)
    iou = got.intersection(want).area / got.union(want).area
    assert iou >= 0.95, f"the shadow is not where the box throws it (IoU {iou:.3f})"


def test_creased_normals_keep_a_box_flat_and_a_sphere_smooth(registry):
    from stylekit.geometry.topology import corner_normals, face_normals, vertex_normals
    mesh, _ = box_scene(0.3)
    scene = build_scene(mesh, camera=BOX_CAM)[0]
    # at 134 degrees (dihedral) a box's 90-degree edges split its normals: every corner
    # takes its face's normal
    assert np.abs(corner_normals(scene, 134.0) - face_normals(scene)[:, None]).max() < 1e-12
    # so its regions are the flat ones: one class per face, the band edges on its edges
    got = {}
    for normals in ("creased", "flat", "smooth"):
        style = load_style_text(HALF.format(normals=normals), registry)
        got[normals] = stylekit.render(mesh, style=style, camera=BOX_CAM,
                                       lights=[tuple(BOX_LIGHT)]).frame.regions
    classes = set(got["flat"].classes()) | set(got["creased"].classes())
    for c in classes:
        a, b = union_of(got["creased"], c), union_of(got["flat"], c)
        assert a.symmetric_difference(b).area <= 0.002 * max(a.union(b).area, 1.0), c
    # (smooth normals blend across the edges: their bands run diagonally over the faces)
    smooth_vs_flat = sum(union_of(got["smooth"], c).symmetric_difference(
        union_of(got["flat"], c)).area for c in classes)
    assert smooth_vs_flat > 0.05 * sum(union_of(got["flat"], c).area for c in classes)
    # a finely tessellated sphere has no sharp edge: creased is smooth
    sphere = trimesh.creation.icosphere(subdivisions=4, radius=1.0)
    sc = build_scene(sphere, camera=SPHERE_CAM)[0]
    assert np.abs(corner_normals(sc, 134.0) - vertex_normals(sc)[sc.faces]).max() < 1e-12
    areas = []
    for normals in ("creased", "smooth"):
        R = stylekit.render(sphere, style=load_style_text(HALF.format(normals=normals),
                                                          registry),
                            camera=SPHERE_CAM, lights=[(1, 1, 1)]).frame.regions
        areas.append({c: area_by_class(R, c) for c in R.classes()})
    assert areas[0].keys() == areas[1].keys()
    assert all(areas[0][c] == pytest.approx(areas[1][c], rel=1e-6) for c in areas[0])


def grid_plane(half: float, n: int) -> trimesh.Trimesh:
    """An open n x n vertex grid on z = 0, +-half world units, normals +z."""
    xs = np.linspace(-half, half, n)
    x, y = np.meshgrid(xs, xs)
    idx = np.arange(n * n).reshape(n, n)
    a, b, c, d = (idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel(), idx[1:, 1:].ravel(),
                  idx[1:, :-1].ravel())
    return trimesh.Trimesh(np.c_[x.ravel(), y.ravel(), np.zeros(n * n)],
                           np.r_[np.c_[a, b, c], np.c_[a, c, d]], process=False)


def test_a_floating_sphere_casts_an_elliptic_shadow(registry):
    # smooth normals (the default) on a sphere above an open ground grid; the shadow is
    # the sphere's light silhouette (a great circle) moved along -light to z = 0
    sphere = trimesh.creation.icosphere(subdivisions=4, radius=1.0)
    sphere.apply_translation((0, 0, 1.6))
    cam = stylekit.Camera((6, -14, 12), (0, 0, 0.8), (0, 0, 1), 40.0, 800, 600)
    R = stylekit.render(trimesh.util.concatenate([grid_plane(3.0, 41), sphere]),
                        style=load_style_text(HALF.format(normals="smooth"), registry),
                        camera=cam, lights=[tuple(BOX_LIGHT)]).frame.regions
    e1 = np.cross(BOX_LIGHT, (0, 0, 1))
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(BOX_LIGHT, e1)
    u = np.linspace(0, 2 * np.pi, 2000, endpoint=False)[:, None]
    rim = np.array([0, 0, 1.6]) + np.cos(u) * e1 + np.sin(u) * e2
    ground, _ = cam.project(rim - (rim[:, 2:3] / BOX_LIGHT[2]) * BOX_LIGHT)
    s, _ = cam.project(np.asarray(sphere.vertices))
    want = shapely.Polygon(ground).difference(
        shapely.union_all(shapely.polygons(s[np.asarray(sphere.faces)])))
    got = union_of(R, "shadow")
    assert got.area == pytest.approx(want.area, rel=0.02)
    assert got.intersection(want).area / got.union(want).area >= 0.98


def open_bowl() -> trimesh.Trimesh:
    """The lower half (z <= 0) of a unit icosphere, cut at z = 0 and left open."""
    sphere = trimesh.creation.icosphere(subdivisions=5, radius=1.0)
    return trimesh.intersections.slice_mesh_plane(sphere, (0, 0, -1), (0, 0, 0))


@pytest.mark.parametrize("normals", ["smooth", "flat"])
def test_back_faces_seen_into_an_open_bowl_get_their_lit_bands(registry, normals):
    # the lower half of a unit sphere, open at the top, seen from above and lit from
    # above: the eye sees only its inside, back faces, shaded two-sided (normal turned
    # towards the eye: -p).  n.l = -p_z > 0.5 below the circle p_z = -0.5, the bowl's
    # bottom, which the camera sees as a centred disc of radius F sin60 / (D + 0.5)
    style = load_style_text(HALF.format(normals=normals), registry)
    R = stylekit.render(open_bowl(), style=style, camera=SPHERE_CAM,
                        lights=[(0, 0, 1)]).frame.regions
    assert {"lit-0", "lit-1"} <= set(R.classes()) <= {"lit-0", "lit-1", "shaded"}
    # shaded: at most the flat faces cut at the rim, whose normals tilt above the equator
    assert area_by_class(R, "shaded") <= 0.01 * SPHERE_DISC
    want = np.pi * (SPHERE_CAM.focal * np.sqrt(0.75) / (SPHERE_D + 0.5)) ** 2
    got = union_of(R, "lit-1")
    assert got.area == pytest.approx(want, rel=0.02 if normals == "smooth" else 0.05)
    c = got.centroid
    assert abs(c.x - 300) < 1 and abs(c.y - 300) < 1


def bowl_shadow_pixels(light: np.ndarray) -> np.ndarray:
    """(600, 600) bool, the analytic cast shadow inside the open unit half-sphere bowl
    (z <= 0) seen by SPHERE_CAM: a pixel's ray meets the bowl at the sphere's far point p
    (z < 0), whose two-sided normal -p faces the light, and the ray from p towards the
    light leaves the sphere through the wall (exit z < 0), not through the opening."""
    F, D = SPHERE_CAM.focal, SPHERE_D
    j, i = np.mgrid[0:600, 0:600] + 0.5
    d = np.stack([(i - 300) / F, (300 - j) / F, -np.ones_like(i)], axis=-1)
    d /= np.linalg.norm(d, axis=-1, keepdims=True)
    e = np.array([0.0, 0.0, D])
    b = d @ e
    disc = b * b - (D * D - 1.0)
    p = e + (-b + np.sqrt(np.maximum(disc, 0.0)))[..., None] * d  # the far intersection
    s = -2.0 * (p @ light)  # |p + s l| = 1 again
    q = p + s[..., None] * light
    return (disc > 0) & (p[..., 2] < 0) & (p @ light < 0) & (q[..., 2] < 0)


def test_the_rim_of_an_open_bowl_casts_its_shadow_inside(registry):
    # a light slanted 30 degrees: the rim (border edges, a light silhouette of the open
    # surface) throws a shadow onto the bowl's inner, back-facing wall
    bowl = open_bowl()
    light = np.array([np.sin(np.pi / 6), 0.0, np.cos(np.pi / 6)])
    R = stylekit.render(bowl, style=load_style_text(HALF.format(normals="smooth"), registry),
                        camera=SPHERE_CAM, lights=[tuple(light)]).frame.regions
    want = bowl_shadow_pixels(light)
    j, i = np.mgrid[0:600, 0:600] + 0.5
    got = shapely.contains_xy(union_of(R, "shadow"), i, j)
    iou = (got & want).sum() / (got | want).sum()
    assert iou >= 0.98, f"the rim's shadow is not where it falls (IoU {iou:.3f})"


# -- 4. raycast and raster agree ----------------------------------------------------------

@pytest.mark.parametrize("model", ["cow.obj", "fandisk.off"])
def test_raycast_and_raster_classify_alike(toon, registry, model):
    a = toon[model]  # clipart-toon's regions algorithm is the default, raycast
    assert a.frame.stages["regions"] is a.frame.regions
    b = stylekit.render(str(DATA / model), style=load_style_text(
        TOON.format(algo="raster"), registry), lights=[LIGHT]).frame.regions
    A = a.frame.regions
    total = shapely.union_all(A.polygons).area
    same = sum(shapely.intersection(union_of(A, c), union_of(b, c)).area
               for c in set(A.classes()) | set(b.classes()))
    assert same >= 0.99 * total, f"only {same / total:.4%} of the area has the same class"


def test_the_default_regions_algorithm_is_raycast(registry):
    st = load_style_text(TOON.format(algo="raycast"), registry)
    toon_style = stylekit.api.resolve_style("clipart-toon", registry)
    assert [c.name for c in toon_style.choices("regions")] == ["raycast"]
    assert st.regions == toon_style.regions


# -- 6. SVG tagging, determinism, --dump -------------------------------------------------

def region_elements(svg: str):
    """[(layer id, element)] of every data-kind="region" element."""
    root = ET.fromstring(svg)
    out = []
    for g in root.iter(f"{SVG_NS}g"):
        for el in g:
            if el.get("data-kind") == "region":
                out.append((g.get("id"), el))
    return out


def test_region_svg_is_tagged_layered_and_deterministic(toon, tmp_path):
    res = toon["cow.obj"]
    R = res.frame.regions
    els = region_elements(res.svg)
    assert len(els) == res.svg.count('data-kind="region"'), "region paths sit in layers"
    # `elide` merges the specks into their neighbours; every larger region is drawn
    elide = stylekit.api.resolve_style("clipart-toon", _registry()).regions.settings.get(
        "elide", 0.0)
    assert int((R.area() >= elide).sum()) <= len(els) <= len(R)
    for layer, el in els:
        cls = el.get("data-region-class")
        assert el.tag == f"{SVG_NS}path"
        assert cls and re.fullmatch(r"lit(-\d+)?|shaded|shadow|specular|background", cls)
        assert el.get("data-material") is not None
        # clipart-toon has one fill per class: each class is drawn in its own layer
        assert layer == f"layer-regions-{cls}", (layer, cls)
    assert {e.get("data-region-class") for _, e in els} == set(R.region_class)
    # the region layers sit under the ink lines
    ids = [g.get("id") for g in ET.fromstring(res.svg).iter(f"{SVG_NS}g") if g.get("id")]
    assert ids.index("layer-ink") > max(i for i, x in enumerate(ids)
                                        if x.startswith("layer-regions-"))

    # a second, independent render (the CLI, another process) is byte-identical
    svg, dump = tmp_path / "cow.svg", tmp_path / "cow.json"
    r = run_cli("render", DATA / "cow.obj", "--style", "clipart-toon",
                f"--light={','.join(map(str, LIGHT))}", "-o", svg, "--dump", dump, "-q")
    assert r.returncode == 0, r.stderr
    assert svg.read_text() == res.svg

    data = json.loads(dump.read_text())
    entries = [v for k, v in _walk(data) if k == "regions" and isinstance(v, dict)
               and "regions" in v]
    assert entries, f"no regions entry in the dump (keys: {sorted(data)})"
    regions = entries[0]["regions"]
    assert len(regions) == len(R)
    for reg, poly in zip(regions, R.polygons):
        assert reg["rings"] and len(reg["rings"][0]) >= 4
        ring = shapely.Polygon(reg["rings"][0], reg["rings"][1:])
        assert ring.area == pytest.approx(poly.area, rel=1e-3, abs=0.05)
    assert {reg["class"] for reg in regions} == set(R.region_class)


def path_polygon(d: str):
    """The area an SVG path (M/L/C/Z, absolute, even-odd) encloses, Beziers flattened
    at 16 points each; px."""
    toks = re.findall(r"[MLCZ]|-?\d+(?:\.\d+)?(?:e-?\d+)?", d)
    rings, cur, cmd, i = [], None, None, 0
    t = np.linspace(0.0, 1.0, 17)[1:, None]
    while i < len(toks):
        if toks[i] in "MLCZ":
            cmd, i = toks[i], i + 1
        if cmd == "Z":
            rings, cur = rings + [cur], None
            continue
        if cmd == "M":
            if cur:
                rings.append(cur)
            cur, cmd = [(float(toks[i]), float(toks[i + 1]))], "L"
            i += 2
        elif cmd == "L":
            cur.append((float(toks[i]), float(toks[i + 1])))
            i += 2
        else:  # C: three control points
            p0 = np.array(cur[-1])
            p1, p2, p3 = np.array([float(x) for x in toks[i:i + 6]]).reshape(3, 2)
            i += 6
            b = (1 - t) ** 3 * p0 + 3 * (1 - t) ** 2 * t * p1 + 3 * (1 - t) * t ** 2 * p2 \
                + t ** 3 * p3
            cur.extend(map(tuple, b))
    if cur:
        rings.append(cur)
    area = shapely.Polygon()
    for r in rings:
        area = area.symmetric_difference(shapely.make_valid(shapely.Polygon(r)))
    return area


def test_fitted_region_outlines_still_tile_the_model(toon):
    # clipart-toon fits outlines with Beziers (`fit`): an arc shared by two regions is
    # fitted once, so the drawn shapes neither overlap nor open cracks between neighbours
    res = toon["cow.obj"]
    assert res.svg.count(" C") > 0, "the outlines are fitted"
    drawn = np.array([path_polygon(el.get("d")) for _, el in region_elements(res.svg)],
                     dtype=object)
    union = shapely.union_all(drawn)
    overlap = float(shapely.area(drawn).sum() - union.area)
    assert overlap <= 1e-3 * union.area, f"drawn regions overlap by {overlap:.1f} px^2"
    holes = [shapely.Polygon(h) for p in shapely.get_parts(union) for h in p.interiors]
    assert sum(h.area for h in holes) <= 0.01, "cracks between neighbouring regions"
    ref = shapely.union_all(res.frame.regions.polygons)
    assert union.symmetric_difference(ref).area <= 0.005 * ref.area


def _walk(obj, key=None):
    """(key, value) of every dict entry, depth first."""
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield k, v
            yield from _walk(v, k)
    elif isinstance(obj, list):
        for v in obj:
            yield from _walk(v, key)


# -- 7. style errors ----------------------------------------------------------------------

def regions_style(body: str) -> str:
    return f'style "t"\nextends "ink"\nregions {{\n  {body}\n}}\n'


@pytest.mark.parametrize("body,message,col", [
    ("bands 2", "a band threshold is an N.L value in (0, 1) (N.L <= 0 is shaded), got 2", 9),
    ("specular 1.5", "specular is an N.H threshold in (0, 1), got 1.5", 12),
    ("bands 0.5, 0.5", "band threshold 0.5 is given twice", 14),
    ("bands 0.5  bands 0.7", "a regions block gives 'bands' once", 20),
    ("fill lit-01 #f00", "unknown region class 'lit-01'", 8),
    ("fill lit #f00 opacity 2", "opacity is 0..1 (or 0%..100%), got 2", 25),
    ("fill lit-x #eee", "unknown region class 'lit-x'", 8),
    ("fill shadow pattern hach(angle = 30deg)", "unknown fill pattern 'hach'", 23),
    ("fill shadow pattern skeletal()", "pattern 'skeletal' needs path", 23),
    ("grow 500px", "grow = 500px is outside -100px to 100px", 8),
])
def test_bad_regions_blocks_are_refused_with_a_position(registry, body, message, col):
    with pytest.raises(StyleError) as e:
        load_style_text(regions_style(body), registry, file="bad.style")
    assert message in e.value.message
    assert (e.value.loc.line, e.value.loc.col) == (4, col)


def test_check_command_names_line_column_and_hint(tmp_path):
    f = tmp_path / "bad.style"
    f.write_text(regions_style("fill shadow pattern hach(angle = 30deg)"))
    r = run_cli("check", f)
    assert r.returncode != 0
    assert f"{f}:4:23: error: unknown fill pattern 'hach'" in r.stderr
    assert "did you mean 'hatch'?" in r.stderr
    assert "^^^^" in r.stderr  # the caret under the name
    f.write_text(regions_style("bands 0.35, 0.75  specular 0.95  fit 0.5px  elide 4  grow 1px  "
                               "sloppy 1px  fill lit-1 #eee  "
                               "fill shadow pattern hatch(angle = 30deg) color #333"))
    r = run_cli("check", f)
    assert r.returncode == 0, r.stderr


# -- 5. the oracle (../shared/oracle, through the ``shared`` fixture) ----------------------


def oracle_scores(tmp_path, oracle, mesh, up: str) -> tuple[dict, dict]:
    """(bands, merged-lit) region scores of the benchmark's setup on ``mesh``: autocam
    camera, upper-left light, bands 0.35, 0.75, smooth-normal reference; ``oracle``: the
    folder of the oracle's reference.py and score.py."""
    bench = str(DATA.parents[1] / "benchmarks")
    if bench not in sys.path:  # the benchmark's own framing, light and style
        sys.path.insert(0, bench)
    from common import autocam
    from regions import BANDS, STYLE, light_of
    cam = autocam(mesh, up)
    light = ",".join(f"{x:.6f}" for x in light_of(cam))
    style = tmp_path / "bench.style"
    style.write_text(STYLE.format(algo="raycast", normals="smooth"))
    svg, ref = tmp_path / "out.svg", tmp_path / "ref"
    r = run_cli("render", mesh, *cam, "--size", "1024x1024", f"--light={light}", "--style",
                style, "-o", svg, "-q")
    assert r.returncode == 0, r.stderr
    subprocess.run([sys.executable, str(oracle / "reference.py"), str(mesh), *cam, "--size",
                    "1024x1024", f"--light={light}", "--bands", ",".join(map(str, BANDS)),
                    "--smooth-normals", "--out", str(ref)], check=True, capture_output=True)
    out = []
    for merge in ((), ("--merge", "lit-0=lit", "--merge", "lit-1=lit", "--merge", "lit-2=lit")):
        js = tmp_path / f"score{len(merge)}.json"
        subprocess.run([sys.executable, str(oracle / "score.py"), "--ref", str(ref), "--svg",
                        str(svg), "--regions-only", *merge, "--out", str(js)], check=True,
                       capture_output=True)
        out.append(json.loads(js.read_text())["regions"])
    return out[0], out[1]


def iou_of(score: dict, prefix: str) -> float:
    return next(v["iou"] for k, v in score["per_class"].items() if k.startswith(prefix))


@pytest.mark.oracle
def test_elephant_regions_match_the_oracle(tmp_path, shared):
    bands, merged = oracle_scores(tmp_path, shared / "oracle", DATA / "elephant.off", "x")
    assert iou_of(merged, "lit") >= 0.97, merged["per_class"]
    assert iou_of(bands, "shaded") >= 0.97, bands["per_class"]
    assert bands["pixel_agreement"] >= 0.98
    # its cast shadow is small (about 1,000 px): a thin wedge of it once joined the lit
    # region around it (0.81-0.90) until dashed shadow contours were joined to each other
    assert iou_of(bands, "shadow") >= 0.97, bands["per_class"]


@pytest.mark.oracle
def test_knot_cast_shadows_match_the_oracle(tmp_path, shared):
    bands, merged = oracle_scores(tmp_path, shared / "oracle", shared / "models" / "knot2.off",
                                  "y")
    assert iou_of(bands, "shadow") >= 0.97, bands["per_class"]
    assert iou_of(merged, "lit") >= 0.97 and iou_of(bands, "shaded") >= 0.97
    assert bands["pixel_agreement"] >= 0.98


def test_trails_cover_every_segment_and_node_like_the_segments():
    # The overlay is fed a few long trails instead of every segment: they must hold every
    # segment (spurs as there-and-back detours) and node into the same planar network.
    import shapely

    from stylekit.plugins.regions.planarmap import trails
    rng = np.random.default_rng(7)
    pts = rng.integers(0, 12, size=(90, 2, 2)).astype(float)  # shared ends, crossings
    segs = pts[np.any(pts[:, 0] != pts[:, 1], axis=1)]
    lines = trails(segs)
    assert 0 < len(lines) < len(segs)
    edges = set()
    for line in lines:
        c = np.asarray(line.coords)
        edges |= {tuple(sorted((tuple(p), tuple(q)))) for p, q in zip(c[:-1], c[1:])}
    assert edges == {tuple(sorted((tuple(p), tuple(q)))) for p, q in segs}
    ours = shapely.union_all(shapely.multilinestrings(lines), grid_size=0.001)
    raw = shapely.union_all(shapely.linestrings(segs), grid_size=0.001)
    assert ours.symmetric_difference(raw).length < 1e-9
    assert len(shapely.get_parts(shapely.polygonize(shapely.get_parts(ours)))) == \
        len(shapely.get_parts(shapely.polygonize(shapely.get_parts(raw))))
