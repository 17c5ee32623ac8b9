"""Make the Blender corpus: a quad "character", a parented arm, a camera, a sun, 12 frames.

    PYTHONPATH=DIR blender -b --factory-startup --python tests/data/blender/make_corpus.py
    python tests/data/blender/make_usd.py      # with usd-core (the usd extra)

DIR holds a numpy for Blender's Python 3.11 (Debian's Blender has none and its glTF
exporter needs it; a copy of a venv's ``numpy`` and ``numpy.libs`` folders does).

Run by hand (never in CI: Blender is not a test dependency).  Writes, next to this file,
``shot.glb`` (Blender's glTF exporter, with the camera and the KHR_lights_punctual sun)
and ``shot.json`` (the same scene's meshes, world matrices per frame, camera and sun),
which ``make_usd.py`` turns into ``shot.usda`` with usd-core: Debian's Blender 3.4 is
built without its USD exporter.  The scene:

* ``Body``: a quad control mesh (a torso with a head and two legs, extruded from a
  cube), no modifiers: the subdivision surface is stylekit's ``--subdivide``;
* ``Arm``: a box parented to the body, turning about its shoulder over the frames;
* ``Camera``: 50 mm lens, 36 mm sensor, 4:3 render size, looking at the body;
* ``Sun``: a sun lamp;
* frames 1..12 at 12 fps, the body moving along x and the arm turning.
"""
import json
import math
import os

import bmesh
import bpy

HERE = os.path.dirname(os.path.abspath(__file__))

bpy.ops.wm.read_factory_settings(use_empty=True)
scene = bpy.context.scene
scene.frame_start, scene.frame_end = 1, 12
scene.render.fps = 12
scene.render.resolution_x, scene.render.resolution_y = 640, 480

# -- the body: a cube with a head and two legs extruded, all quads ----------------------
mesh = bpy.data.meshes.new("Body")
bm = bmesh.new()
bmesh.ops.create_cube(bm, size=1.0)
bm.faces.ensure_lookup_table()
top = [f for f in bm.faces if f.normal.z > 0.9][0]
# the head: inset the top face, extrude it up twice
bmesh.ops.inset_region(bm, faces=[top], thickness=0.2)
ext = bmesh.ops.extrude_face_region(bm, geom=[top])
bmesh.ops.delete(bm, geom=[top], context="FACES")  # the extruded face replaces it
verts = [e for e in ext["geom"] if isinstance(e, bmesh.types.BMVert)]
bmesh.ops.translate(bm, verts=verts, vec=(0, 0, 0.35))
cap = [f for f in ext["geom"] if isinstance(f, bmesh.types.BMFace)]
ext = bmesh.ops.extrude_face_region(bm, geom=cap)
bmesh.ops.delete(bm, geom=cap, context="FACES")
verts = [e for e in ext["geom"] if isinstance(e, bmesh.types.BMVert)]
bmesh.ops.translate(bm, verts=verts, vec=(0, 0, 0.45))
bmesh.ops.scale(bm, verts=verts, vec=(1.3, 1.3, 1.0))
# the legs: split the bottom face in two, extrude each down
bm.faces.ensure_lookup_table()
bottom = [f for f in bm.faces if f.normal.z < -0.9][0]
bmesh.ops.subdivide_edges(bm, edges=[e for e in bottom.edges
                                          if abs(e.verts[0].co.y - e.verts[1].co.y) < 1e-6],
                                cuts=1, use_grid_fill=True)
bm.faces.ensure_lookup_table()
for f in [f for f in bm.faces if f.normal.z < -0.9]:
    bmesh.ops.inset_region(bm, faces=[f], thickness=0.15)
    ext = bmesh.ops.extrude_face_region(bm, geom=[f])
    bmesh.ops.delete(bm, geom=[f], context="FACES")
    verts = [e for e in ext["geom"] if isinstance(e, bmesh.types.BMVert)]
    bmesh.ops.translate(bm, verts=verts, vec=(0, 0, -0.8))
bmesh.ops.recalc_face_normals(bm, faces=bm.faces)
assert all(len(e.link_faces) == 2 for e in bm.edges), "the body must be closed and manifold"
bm.to_mesh(mesh)
bm.free()
body = bpy.data.objects.new("Body", mesh)
scene.collection.objects.link(body)
body.location = (0.0, 0.0, 1.3)

# -- the arm: a box parented to the body, turning about its shoulder -------------------
bpy.ops.mesh.primitive_cube_add(size=1.0, location=(0, 0, 0))
arm = bpy.context.active_object
arm.name = "Arm"
arm.data.name = "Arm"
arm.scale = (0.18, 0.18, 0.7)
bpy.ops.object.transform_apply(location=False, rotation=False, scale=True)
for v in arm.data.vertices:  # the pivot at the shoulder (the box's top)
    v.co.z -= 0.35
arm.parent = body
arm.location = (0.65, 0.0, 0.4)

# -- camera and sun -----------------------------------------------------------------------
cam_data = bpy.data.cameras.new("Camera")
cam_data.lens, cam_data.sensor_width, cam_data.sensor_fit = 50.0, 36.0, "HORIZONTAL"
cam = bpy.data.objects.new("Camera", cam_data)
scene.collection.objects.link(cam)
cam.location = (5.5, -7.0, 3.6)
cam.rotation_euler = (math.radians(72.0), 0.0, math.radians(38.0))
scene.camera = cam
sun_data = bpy.data.lights.new("Sun", "SUN")
sun = bpy.data.objects.new("Sun", sun_data)
scene.collection.objects.link(sun)
sun.rotation_euler = (math.radians(40.0), math.radians(10.0), math.radians(30.0))

# -- 12 frames: the body walks along x, the arm swings --------------------------------
for frame in range(1, 13):
    s = (frame - 1) / 11.0
    body.location = (-0.6 + 1.2 * s, 0.0, 1.3)
    body.keyframe_insert("location", frame=frame)
    arm.rotation_euler = (0.0, math.radians(-10.0 - 60.0 * s), 0.0)
    arm.keyframe_insert("rotation_euler", frame=frame)
for obj in (body, arm):
    for fc in obj.animation_data.action.fcurves:
        for k in fc.keyframe_points:
            k.interpolation = "LINEAR"
scene.frame_set(1)

# Debian's Blender 3.4 is built without USD (no wm.usd_export): the scene's data per
# frame goes to shot.json, and make_usd.py (usd-core) writes shot.usda from it.
def matrix(obj):
    return [list(row) for row in obj.matrix_world]


def polys(obj):
    return {"points": [list(v.co) for v in obj.data.vertices],
            "counts": [len(p.vertices) for p in obj.data.polygons],
            "indices": [i for p in obj.data.polygons for i in p.vertices]}


frames = []
for frame in range(1, 13):
    scene.frame_set(frame)
    frames.append({"frame": frame, "Body": matrix(body), "Arm": matrix(arm),
                   "Camera": matrix(cam), "Sun": matrix(sun)})
scene.frame_set(1)
data = {"fps": scene.render.fps, "frames": frames, "Body": polys(body), "Arm": polys(arm),
        "camera": {"lens": cam_data.lens, "sensor_width": cam_data.sensor_width,
                   "resolution": [scene.render.resolution_x, scene.render.resolution_y],
                   "clip": [cam_data.clip_start, cam_data.clip_end]}}
with open(os.path.join(HERE, "shot.json"), "w") as fh:
    json.dump(data, fh)
bpy.ops.export_scene.gltf(filepath=os.path.join(HERE, "shot.glb"), export_format="GLB",
                          export_cameras=True, export_lights=True, export_animations=True,
                          export_apply=True, export_yup=True)
print("corpus written to", HERE)
