"""shot.usda from the Blender scene data make_corpus.py wrote (shot.json), with usd-core.

    python tests/data/blender/make_usd.py

Debian's Blender 3.4 has no USD exporter, so this writes the stage Blender's would: Z up,
``/Shot/Body`` (the quad control mesh, ``subdivisionScheme = catmullClark``) under a
time-sampled transform, ``/Shot/Body/Arm`` parented to it (its transform relative to the
body, per frame; ``subdivisionScheme = none``), ``/Shot/Camera`` (focal length and
horizontal aperture from the lens and sensor, the vertical aperture from the render
size's aspect) and the sun as ``/Shot/Sun``, a ``DistantLight``; time codes 1..12.
"""
import json
from pathlib import Path

import numpy as np
from pxr import Gf, Usd, UsdGeom, UsdLux

HERE = Path(__file__).resolve().parent


def gf(m) -> Gf.Matrix4d:
    """A column-vector (Blender) matrix as USD's row-vector one."""
    return Gf.Matrix4d(np.asarray(m, float).T.tolist())


def main():
    data = json.loads((HERE / "shot.json").read_text())
    stage = Usd.Stage.CreateNew(str(HERE / "shot.usda"))
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.z)
    UsdGeom.SetStageMetersPerUnit(stage, 1.0)
    stage.SetStartTimeCode(1)
    stage.SetEndTimeCode(len(data["frames"]))
    stage.SetTimeCodesPerSecond(data["fps"])
    stage.SetFramesPerSecond(data["fps"])
    UsdGeom.Xform.Define(stage, "/Shot")
    body = UsdGeom.Xform.Define(stage, "/Shot/Body")
    arm = UsdGeom.Xform.Define(stage, "/Shot/Body/Arm")
    cam = UsdGeom.Camera.Define(stage, "/Shot/Camera")
    sun = UsdLux.DistantLight.Define(stage, "/Shot/Sun")
    ops = {name: x.AddTransformOp() for name, x in
           (("Body", body), ("Arm", arm), ("Camera", cam), ("Sun", sun))}
    for f in data["frames"]:
        t = Usd.TimeCode(f["frame"])
        ops["Body"].Set(gf(f["Body"]), t)
        ops["Arm"].Set(gf(np.linalg.inv(f["Body"]) @ np.asarray(f["Arm"])), t)
        ops["Camera"].Set(gf(f["Camera"]), t)
        ops["Sun"].Set(gf(f["Sun"]), t)
    for name, parent, scheme in (("Body", "/Shot/Body", "catmullClark"),
                                 ("Arm", "/Shot/Body/Arm", "none")):
        m = UsdGeom.Mesh.Define(stage, f"{parent}/{name}Mesh")
        src = data[name]
        m.CreatePointsAttr([Gf.Vec3f(*p) for p in src["points"]])
        m.CreateFaceVertexCountsAttr(src["counts"])
        m.CreateFaceVertexIndicesAttr(src["indices"])
        m.CreateSubdivisionSchemeAttr(scheme)
    c = data["camera"]
    w, h = c["resolution"]
    cam.CreateFocalLengthAttr(c["lens"])
    cam.CreateHorizontalApertureAttr(c["sensor_width"])
    cam.CreateVerticalApertureAttr(c["sensor_width"] * h / w)
    cam.CreateClippingRangeAttr(Gf.Vec2f(*c["clip"]))
    stage.GetRootLayer().Save()
    print("wrote", HERE / "shot.usda")


if __name__ == "__main__":
    main()
