"""Animation: mesh sequences and procedural motion rendered frame by frame
(``stylekit animate``, :func:`stylekit.animate`).

:mod:`~stylekit.animation.sequence` loads frames of one topology,
:mod:`~stylekit.animation.motion` moves a static model or the camera (turntable, orbit,
twist, bend, keyframed camera paths, camera JSON), :mod:`~stylekit.animation.run` renders
the frames (motion attributes, topology reuse, progress, video) and
:mod:`~stylekit.animation.flipbook` writes the ``index.html`` player.
"""
from stylekit.animation.motion import (Bend, CameraKey, CameraPath, Motion, Orbit, Turntable, Twist,
                     load_camera_json, parse_cameras)
from stylekit.animation.run import AnimationResult, ProgressPrinter, animate
from stylekit.animation.sequence import MeshSequence, frame_paths, load_sequence, natural_key

__all__ = ["animate", "AnimationResult", "ProgressPrinter", "Motion", "Turntable", "Orbit",
           "Twist", "Bend", "CameraPath", "CameraKey", "parse_cameras", "load_camera_json",
           "MeshSequence", "load_sequence", "frame_paths", "natural_key"]
