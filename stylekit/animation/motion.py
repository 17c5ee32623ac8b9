"""Procedural motion of a model and of the camera, and camera paths.

Model motions (:class:`Turntable`, :class:`Twist`, :class:`Bend`) map the vertices of a
frame to new positions, vertex by vertex (count and order kept), as a function of the
animation's progress ``t`` in [0, 1] (first frame 0, last frame 1).  Camera motions
(:class:`Orbit`) and camera paths (:class:`CameraPath`, a list of cameras) give the camera
of each frame.  Angles are degrees; axes are world directions through a world centre (by
default the camera's up through the centre of the first frame's bounding box).

Twist and bend ease in and out: their amount follows smoothstep ``3t^2 - 2t^3`` from 0 at
the first frame to the full angle at the last, so the deformation starts and stops with
zero velocity and the first frame is the model itself.  Turntable and orbit turn at a
constant rate, ``degrees / frames`` per frame, so that a 360-degree turn loops without a
repeated frame.
"""
from __future__ import annotations

import json
import math
from abc import ABC, abstractmethod
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from stylekit.model.camera import DEFAULT_FOV, Camera
from stylekit.errors import UsageError


def ease(t) -> np.ndarray | float:
    """Smoothstep ease-in-out of ``t`` in [0, 1]: 0 and 1 at the ends, zero slope there."""
    t = np.clip(t, 0.0, 1.0)
    return t * t * (3.0 - 2.0 * t)


def rotation(axis, degrees: float) -> np.ndarray:
    """(3, 3) right-handed rotation by ``degrees`` about the unit ``axis`` (3,)."""
    a = np.asarray(axis, float)
    a = a / np.linalg.norm(a)
    th = math.radians(degrees)
    k = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + math.sin(th) * k + (1.0 - math.cos(th)) * (k @ k)


def _frame_axes(up) -> tuple:
    """Unit up and a unit side direction perpendicular to it (the first of x, y, z least
    aligned with up, orthogonalised): the plane a bend happens in."""
    u = np.asarray(up, float)
    u = u / np.linalg.norm(u)
    side = np.eye(3)[int(np.argmin(np.abs(u)))]
    side = side - u * (side @ u)
    return u, side / np.linalg.norm(side)


@dataclass(frozen=True)
class Motion(ABC):
    """Base of the model motions.  ``axis``/``center`` None: the camera's up through the
    first frame's bounding-box centre (filled in by :meth:`bind`)."""

    degrees: float
    axis: tuple | None = None
    center: tuple | None = None

    #: True for motions that move the camera rather than the model.
    moves_camera = False

    def bind(self, axis, center) -> "Motion":
        """This motion with its defaults for ``axis`` (3,) and ``center`` (3,) filled in."""
        return type(self)(self.degrees, tuple(self.axis if self.axis is not None else axis),
                          tuple(self.center if self.center is not None else center))

    @abstractmethod
    def apply(self, vertices: np.ndarray, t: float, n_frames: int) -> np.ndarray:
        """(V, 3) positions at progress ``t`` in [0, 1] of an animation of ``n_frames``."""


@dataclass(frozen=True)
class Turntable(Motion):
    """The model turns about the axis by ``degrees`` in total, at a constant rate
    (``degrees / n_frames`` per frame; the light stays where it is)."""

    def apply(self, vertices, t, n_frames):
        angle = self.degrees * t * (n_frames - 1) / max(n_frames, 1)
        if angle == 0.0:
            return vertices
        c = np.asarray(self.center, float)
        return (vertices - c) @ rotation(self.axis, angle).T + c


@dataclass(frozen=True)
class Orbit(Motion):
    """The camera circles the axis by ``degrees`` in total at a constant rate, looking at
    its target (the model and the light stay)."""

    moves_camera = True

    def camera(self, cam: Camera, t: float, n_frames: int) -> Camera:
        """``cam`` carried round the axis through :attr:`center` at progress ``t``."""
        angle = self.degrees * t * (n_frames - 1) / max(n_frames, 1)
        if angle == 0.0:
            return cam
        c = np.asarray(self.center, float)
        r = rotation(self.axis, angle)
        eye = (np.asarray(cam.eye) - c) @ r.T + c
        target = (np.asarray(cam.target) - c) @ r.T + c
        return Camera(tuple(eye), tuple(target), tuple(np.asarray(cam.up) @ r.T), cam.fov,
                      cam.width, cam.height)

    def apply(self, vertices, t, n_frames):
        return vertices


def _heights(vertices, axis, center):
    u = np.asarray(axis, float)
    u = u / np.linalg.norm(u)
    h = (vertices - np.asarray(center, float)) @ u
    return u, h


@dataclass(frozen=True)
class Twist(Motion):
    """Each vertex turns about the axis by an angle growing linearly with its height along
    the axis: 0 at the lowest vertex, ``ease(t) * degrees`` at the highest (a smooth,
    non-rigid deformation)."""

    def apply(self, vertices, t, n_frames):
        amount = float(ease(t)) * self.degrees
        if amount == 0.0:
            return vertices
        u, h = _heights(vertices, self.axis, self.center)
        lo, hi = float(h.min()), float(h.max())
        frac = (h - lo) / (hi - lo) if hi > lo else np.zeros_like(h)
        th = np.radians(amount) * frac
        c = np.asarray(self.center, float)
        d = vertices - c
        along = np.outer(d @ u, u)
        perp = d - along
        # Rodrigues per vertex: the axis is perpendicular to perp, so u x perp turns it
        return c + along + perp * np.cos(th)[:, None] + np.cross(u, perp) * np.sin(th)[:, None]


@dataclass(frozen=True)
class Bend(Motion):
    """The model's axis bends into a circular arc turning by ``ease(t) * degrees`` from
    its lowest to its highest vertex, in the plane of the axis and a fixed side direction
    (Barr's bend: heights keep their length along the arc; a smooth, non-rigid
    deformation)."""

    def apply(self, vertices, t, n_frames):
        amount = float(ease(t)) * self.degrees
        if amount == 0.0:
            return vertices
        u, side = _frame_axes(self.axis)
        c = np.asarray(self.center, float)
        d = vertices - c
        h = d @ u
        lo, hi = float(h.min()), float(h.max())
        if hi <= lo:
            return vertices
        x = d @ side
        rest = d - np.outer(h, u) - np.outer(x, side)
        k = math.radians(amount) / (hi - lo)  # curvature, radians per world unit
        radius = 1.0 / k
        a = k * (h - lo)
        x2 = radius - (radius - x) * np.cos(a)
        h2 = lo + (radius - x) * np.sin(a)
        return c + rest + np.outer(h2, u) + np.outer(x2, side)


# -- cameras ------------------------------------------------------------------------------

@dataclass(frozen=True)
class CameraKey:
    """One keyframe of a :class:`CameraPath`: ``frame`` (0-based) and its camera."""

    frame: float
    camera: Camera


@dataclass(frozen=True)
class CameraPath:
    """A keyframed camera: eye, target, up and fov interpolated between keyframes by
    monotone cubic (PCHIP) curves, so the camera neither overshoots a key nor stops
    between them; before the first key and after the last it holds.  All keys have one
    image size (a flip-book and a video need it)."""

    keys: tuple

    def __post_init__(self):
        if not self.keys:
            raise UsageError("a camera path needs at least one keyframe")
        keys = tuple(sorted(self.keys, key=lambda k: k.frame))
        frames = [k.frame for k in keys]
        if len(set(frames)) != len(frames):
            raise UsageError(f"camera keyframes repeat a frame number ({frames})")
        sizes = {k.camera.size for k in keys}
        if len(sizes) > 1:
            raise UsageError(f"camera keyframes must have one image size, got "
                             f"{sorted(sizes)}")
        object.__setattr__(self, "keys", keys)

    @property
    def last_frame(self) -> int:
        return int(math.ceil(self.keys[-1].frame))

    def camera(self, frame: float) -> Camera:
        """The camera at ``frame`` (0-based, may be fractional)."""
        keys = self.keys
        if len(keys) == 1 or frame <= keys[0].frame:
            return keys[0].camera
        if frame >= keys[-1].frame:
            return keys[-1].camera
        for k in keys:
            if k.frame == frame:
                return k.camera
        from scipy.interpolate import PchipInterpolator
        x = np.array([k.frame for k in keys], float)
        rows = np.array([[*k.camera.eye, *k.camera.target, *k.camera.up, k.camera.fov]
                         for k in keys])
        v = PchipInterpolator(x, rows, axis=0)(float(frame))
        c0 = keys[0].camera
        return Camera(tuple(v[0:3]), tuple(v[3:6]), tuple(v[6:9]), float(v[9]), c0.width,
                      c0.height)


_CAMERA_KEYS = ("eye", "target", "up", "fov", "size", "frame")


def _size(label: str, value) -> tuple:
    if isinstance(value, str):
        try:
            w, h = (int(x) for x in value.lower().split("x"))
        except ValueError:
            raise UsageError(f"{label}: 'size' must be \"WxH\" or [W, H] pixels, got "
                             f"{value!r}") from None
    elif isinstance(value, list) and len(value) == 2 and all(type(x) is int for x in value):
        w, h = value
    else:
        raise UsageError(f"{label}: 'size' must be \"WxH\" or [W, H] pixels, got {value!r}")
    if not (1 <= w <= 100000 and 1 <= h <= 100000):
        raise UsageError(f"{label}: image size must be 1..100000 px, got {value!r}")
    return w, h


def _vec3(label: str, key: str, value) -> tuple:
    if not (isinstance(value, list) and len(value) == 3 and all(
            isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)
            for x in value)):
        raise UsageError(f"{label}: '{key}' must be a list of 3 finite numbers, got {value!r}")
    return tuple(float(x) for x in value)


def camera_from_dict(d, label: str, defaults: dict) -> tuple:
    """``(frame or None, Camera)`` from one JSON object with the keys eye, target, up,
    fov (degrees), size ("WxH" or [W, H] px) and optionally frame (0-based number).
    ``defaults`` gives up, fov and size where the object has none.

    :raises UsageError: naming ``label``: a missing eye or target, an unknown key, a value
        of the wrong type, or a camera that cannot be (eye == target, ...)."""
    if not isinstance(d, dict):
        raise UsageError(f"{label}: a camera must be an object with eye, target, up, fov, "
                         f"size; got {type(d).__name__}")
    unknown = sorted(set(d) - set(_CAMERA_KEYS))
    if unknown:
        raise UsageError(f"{label}: unknown camera key(s) {', '.join(unknown)} (known: "
                         f"{', '.join(_CAMERA_KEYS)})")
    for key in ("eye", "target"):
        if key not in d:
            raise UsageError(f"{label}: the camera has no '{key}'")
    up = _vec3(label, "up", d["up"]) if "up" in d else defaults.get("up") or (0.0, 1.0, 0.0)
    fov = d.get("fov", defaults.get("fov") or DEFAULT_FOV)
    if isinstance(fov, bool) or not isinstance(fov, (int, float)) or not 0 < fov < 180:
        raise UsageError(f"{label}: 'fov' must be degrees in (0, 180), got {fov!r}")
    size = _size(label, d["size"]) if "size" in d else tuple(defaults.get("size")
                                                             or (1024, 768))
    frame = d.get("frame")
    if frame is not None and (isinstance(frame, bool) or not isinstance(frame, (int, float))
                              or not math.isfinite(frame) or frame < 0):
        raise UsageError(f"{label}: 'frame' must be a frame number >= 0, got {frame!r}")
    try:
        cam = Camera(_vec3(label, "eye", d["eye"]), _vec3(label, "target", d["target"]), up,
                     float(fov), *size)
    except UsageError as exc:
        raise UsageError(f"{label}: {exc}") from None
    return frame, cam


def parse_cameras(doc, label: str = "camera", defaults: dict | None = None):
    """The camera(s) a camera JSON document describes.

    :param doc: one camera object (a fixed camera), a list of them, or
        ``{"frames": [...]}``.  In a list, objects with a ``frame`` key are keyframes of
        a :class:`CameraPath` (all of them must have one); otherwise there is one camera
        per animation frame.
    :param defaults: ``up``, ``fov``, ``size`` for objects that lack them.
    :returns: a :class:`~stylekit.model.camera.Camera`, a list of them, or a
        :class:`CameraPath`.
    :raises UsageError: naming ``label`` and the offending entry.
    """
    defaults = defaults or {}
    if isinstance(doc, dict) and "frames" in doc:
        extra = sorted(set(doc) - {"frames"})
        if extra:
            raise UsageError(f"{label}: beside 'frames' no other key is allowed, got "
                             f"{', '.join(extra)}")
        doc = doc["frames"]
        if not isinstance(doc, list):
            raise UsageError(f"{label}: 'frames' must be a list of cameras")
    if isinstance(doc, dict):
        frame, cam = camera_from_dict(doc, label, defaults)
        return cam
    if not isinstance(doc, list) or not doc:
        raise UsageError(f"{label}: expected a camera object, a non-empty list of them, or "
                         f"{{\"frames\": [...]}}")
    parsed = [camera_from_dict(d, f"{label}: camera {i}", defaults) for i, d in enumerate(doc)]
    keyed = [f is not None for f, _ in parsed]
    if any(keyed) and not all(keyed):
        i = keyed.index(False)
        raise UsageError(f"{label}: camera {i} has no 'frame' but others do (keyframes "
                         f"need a frame number each)")
    if all(keyed):
        return CameraPath(tuple(CameraKey(float(f), c) for f, c in parsed))
    sizes = {c.size for _, c in parsed}
    if len(sizes) > 1:
        raise UsageError(f"{label}: every frame's camera must have one image size, got "
                         f"{sorted(sizes)}")
    return [c for _, c in parsed]


def load_camera_json(path, defaults: dict | None = None):
    """:func:`parse_cameras` of a JSON file.

    :raises UsageError: the file cannot be read or parsed (naming it), or a bad entry."""
    p = Path(path)
    try:
        doc = json.loads(p.read_text(encoding="utf-8"))
    except OSError as exc:
        raise UsageError(f"{path}: cannot read the camera file: {exc.strerror or exc}") \
            from None
    except (UnicodeDecodeError, ValueError) as exc:
        raise UsageError(f"{path}: not a valid JSON camera file ({exc})") from None
    return parse_cameras(doc, str(path), defaults)
