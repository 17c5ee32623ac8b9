"""Hand a mesh to an embreex scene without copying it element by element.

embreex's ``TriangleMesh`` copies vertices and faces into Embree's buffers one numpy
element at a time through Python indexing, with the GIL held (0.6 s for 1.2M faces), and
the scene's BVH is then built on the first ``run`` call, again holding the GIL (0.4 s).
Embree itself can read the arrays in place (``rtcSetSharedGeometryBuffer``) and build
while other threads run.  This module does that through ctypes on the Embree library
embreex ships, on the scene embreex made (so ``EmbreeScene.run``'s C loop traces it):
the same vertex layout (float32 x, y, z in 16-byte rows), the same index buffer and the
same scene flags give the same BVH, so every hit is bit-identical to the copying path.

The scene's Embree handle is a private field of embreex's extension type; it is read only
after the type's layout has been checked (object size, the public ``is_committed`` field
at its expected offset, the scene flags embreex sets).  If any check fails, or the library
is not Embree 4, :func:`attach` returns False and the caller copies as before.
"""
from __future__ import annotations

import ctypes
import glob
import os

import numpy as np

_VP = ctypes.c_void_p
_GEOMETRY_TRIANGLE = 0       # RTC_GEOMETRY_TYPE_TRIANGLE
_BUFFER_INDEX, _BUFFER_VERTEX = 0, 1
_FORMAT_UINT3, _FORMAT_FLOAT3 = 0x5003, 0x9003
_SCENE_FLAG_ROBUST = 1 << 2  # what embreex's EmbreeScene(robust=True) sets
# EmbreeScene's instance layout (Cython, no vtable): PyObject head, RTCScene scene_i,
# int is_committed, EmbreeDevice device.
_SCENE_OFFSET, _COMMITTED_OFFSET, _BASICSIZE = 16, 24, 40
_LIB: list = []  # [ctypes library or None], resolved once


def _library():
    if not _LIB:
        _LIB.append(_load())
    return _LIB[0]


def _load():
    try:
        import embreex
        found = sorted(glob.glob(os.path.join(os.path.dirname(embreex.__file__) + ".libs",
                                              "libembree4*.so*")))
        if not found:
            return None
        lib = ctypes.CDLL(found[0])  # the copy embreex has loaded: same handle, same device
    except Exception:  # pragma: no cover - depends on the installation
        return None
    lib.rtcGetSceneDevice.restype = _VP
    lib.rtcGetSceneDevice.argtypes = [_VP]
    lib.rtcGetSceneFlags.restype = ctypes.c_int
    lib.rtcGetSceneFlags.argtypes = [_VP]
    lib.rtcNewGeometry.restype = _VP
    lib.rtcNewGeometry.argtypes = [_VP, ctypes.c_int]
    lib.rtcSetSharedGeometryBuffer.restype = None
    lib.rtcSetSharedGeometryBuffer.argtypes = [_VP, ctypes.c_int, ctypes.c_uint, ctypes.c_int,
                                               _VP, ctypes.c_size_t, ctypes.c_size_t,
                                               ctypes.c_size_t]
    lib.rtcAttachGeometry.restype = ctypes.c_uint
    lib.rtcAttachGeometry.argtypes = [_VP, _VP]
    for name in ("rtcCommitGeometry", "rtcReleaseGeometry", "rtcCommitScene",
                 "rtcReleaseDevice"):
        getattr(lib, name).restype = None
        getattr(lib, name).argtypes = [_VP]
    return lib


def _scene_handle(scene) -> int | None:
    """The RTCScene pointer of an uncommitted embreex ``EmbreeScene``, or None when its
    layout is not the one this module knows."""
    if type(scene).__basicsize__ != _BASICSIZE or scene.is_committed != 0:
        return None
    probe = ctypes.c_int.from_address(id(scene) + _COMMITTED_OFFSET)
    scene.is_committed = 0x5A17C0DE  # the public field must show through at its offset
    seen = probe.value
    scene.is_committed = 0
    if seen != 0x5A17C0DE:
        return None
    return ctypes.c_void_p.from_address(id(scene) + _SCENE_OFFSET).value


def attach(scene, vertices: np.ndarray, faces: np.ndarray) -> tuple | None:
    """Attach one triangle mesh to the new embreex ``scene`` from shared buffers and
    build its BVH (with the GIL released), marking the scene committed.

    :param vertices: (V, 3) vertices in the frame the rays will use (any float dtype;
        rounded to float32 as embreex does).
    :param faces: (F, 3) vertex indices.
    :returns: the buffers Embree now reads (keep them alive as long as the scene), or
        None when this Embree or embreex is not supported; the scene is then untouched.
    """
    lib = _library()
    handle = _scene_handle(scene) if lib is not None else None
    if not handle or lib.rtcGetSceneFlags(handle) != _SCENE_FLAG_ROBUST:
        return None
    rows = np.zeros((len(vertices), 4), np.float32)  # 16-byte rows, as embreex lays them
    rows[:, :3] = vertices
    # one spare element after the last triangle: Embree may read an element with a 16-byte
    # load, 4 bytes past its 12 (the vertex rows are 16 bytes already)
    index = np.zeros(3 * len(faces) + 1, np.uint32)
    index[:-1] = np.asarray(faces).ravel()
    device = lib.rtcGetSceneDevice(handle)  # retained by the call
    geometry = lib.rtcNewGeometry(device, _GEOMETRY_TRIANGLE)
    lib.rtcSetSharedGeometryBuffer(geometry, _BUFFER_VERTEX, 0, _FORMAT_FLOAT3,
                                   rows.ctypes.data, 0, 16, len(rows))
    lib.rtcSetSharedGeometryBuffer(geometry, _BUFFER_INDEX, 0, _FORMAT_UINT3,
                                   index.ctypes.data, 0, 12, len(faces))
    lib.rtcCommitGeometry(geometry)
    lib.rtcAttachGeometry(handle, geometry)
    lib.rtcReleaseGeometry(geometry)
    lib.rtcReleaseDevice(device)
    lib.rtcCommitScene(handle)  # ctypes drops the GIL: other threads go on meanwhile
    scene.is_committed = 1      # so embreex's run does not commit it again
    return rows, index
