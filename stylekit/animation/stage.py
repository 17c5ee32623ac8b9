"""Animation from a USD stage: its time codes as the frames of a mesh sequence, its camera
per frame.

A stage with a time range (``startTimeCode`` .. ``endTimeCode``) is a sequence: frame k
is the stage read at time code ``start + k`` (or the ``A:B[:STEP]`` selection), through
the same reader as a still (:func:`stylekit.io.meshes.load_mesh` with ``time``), so
time-sampled points and transforms both move it.  The topology must stay the same per
prim, as for a mesh sequence, and the frames are then welded, velocities and coherence
computed exactly as for per-frame mesh files: the same frames written as OBJ files give
byte-identical SVGs.  A camera prim is read at every frame's time code, so an animated
camera moves.
"""
from __future__ import annotations

import math

from stylekit.errors import UsageError


def is_stage(path) -> bool:
    """True for a USD file name (``.usd``, ``.usda``, ``.usdc``, ``.usdz``)."""
    from stylekit.io.scenefile import is_usd
    return is_usd(path)


def parse_times(text: str) -> tuple:
    """``A:B[:STEP]`` as ``(A, B, STEP)`` time codes (STEP default 1).

    :raises UsageError: not two or three numbers, STEP <= 0 or B < A.
    """
    parts = text.split(":")
    try:
        nums = [float(p) for p in parts]
    except ValueError:
        nums = []
    if len(nums) not in (2, 3) or not all(math.isfinite(x) for x in nums):
        raise UsageError(f"--frames {text}: give N, or A:B[:STEP] time codes")
    a, b = nums[0], nums[1]
    step = nums[2] if len(nums) == 3 else 1.0
    if step <= 0 or b < a:
        raise UsageError(f"--frames {text}: need A <= B and STEP > 0")
    return a, b, step


def stage_times(path, times=None) -> list:
    """The time codes to render: ``times`` ``(A, B, STEP)``, else the stage's range by 1;
    ``[None]`` (one frame, the stage's defaults) for a stage without a time range.

    :raises UsageError: ``(A, B, STEP)`` selecting more than 100000 frames.
    """
    from stylekit.io.usd import open_stage, time_codes
    if times is not None:
        a, b, step = times
        n = int(math.floor((b - a) / step + 1e-9)) + 1
        if n > 100_000:
            raise UsageError(f"--frames {a:g}:{b:g}:{step:g} selects {n} frames (at most 100000)")
        return [a + k * step for k in range(n)]
    return time_codes(open_stage(path)) or [None]


def stage_cameras(path, name, times: list, size=None) -> list | None:
    """The stage camera ``name`` (or its only one) at every time code, as
    :class:`~stylekit.model.camera.Camera` objects of one size (None: no camera).

    :param size: (width, height) px, or None for the camera's aspect at the first frame.
    """
    from pxr import UsdGeom

    from stylekit.io.scenefile import file_cameras, pick_camera, usd_camera
    from stylekit.io.usd import open_stage, usd_time
    first = pick_camera(file_cameras(path, times[0]), name, str(path))
    if first is None:
        return None
    stage = open_stage(path)
    prim = stage.GetPrimAtPath(first.name)
    out = []
    for t in times:
        ut = usd_time(t)
        cam = usd_camera(path, prim, ut, UsdGeom.XformCache(ut))
        out.append(cam.camera(size if size is not None else first.camera().size))
    return out


def file_camera_frames(path, name, times: list, size=None) -> list | None:
    """Per-frame cameras of a scene file: a USD stage's camera at each time code, a glTF
    file's (static) camera repeated; None without one, or for another format."""
    from stylekit.io.scenefile import file_cameras, is_gltf, pick_camera
    if is_stage(path):
        return stage_cameras(path, name, times, size)
    if is_gltf(path):
        cam = pick_camera(file_cameras(path), name, str(path))
        return None if cam is None else [cam.camera(size)] * len(times)
    if name is not None:
        raise UsageError(f"--camera {name}: {path} is not a USD or glTF file (no cameras)")
    return None
