"""The pinhole camera, exactly as DESIGN.md fixes it.

f = normalize(target - eye), r = normalize(f x up), u = r x f.  For a world point p,
d = p - eye, xc = d.r, yc = d.u, zc = d.f (the depth, > 0 in front), F = (H/2)/tan(fov/2),
sx = W/2 + F xc/zc, sy = H/2 - F yc/zc.  Screen units are pixels, origin top-left, y down.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from stylekit.constants import MAX_VIEW_DISTANCE
from stylekit.errors import UsageError

#: Default viewing direction (from the target towards the eye) in a frame whose third axis
#: is the up axis: front-right and slightly above, the "three-quarter view" of
#: ``../shared/peers/freestyle/autocam.py``, so that our default matches the peer harness.
DEFAULT_VIEW_DIR = (1.0, -1.6, 0.8)
#: Default vertical field of view, degrees.
DEFAULT_FOV = 35.0
#: The bounding sphere fills the view height divided by this margin.
DEFAULT_MARGIN = 1.1


@dataclass(frozen=True)
class Camera:
    """A perspective camera.

    :param eye: (3,) world position of the centre of projection.
    :param target: (3,) world point the camera looks at.
    :param up: (3,) world up hint; only needs to be non-parallel to the view direction.
    :param fov: full vertical field of view, degrees, in (0, 180).
    :param width: image width, px.
    :param height: image height, px.
    """

    eye: tuple
    target: tuple
    up: tuple
    fov: float
    width: int
    height: int
    _basis: tuple = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        eye = np.asarray(self.eye, dtype=float)
        target = np.asarray(self.target, dtype=float)
        up = np.asarray(self.up, dtype=float)
        for name, v in (("eye", eye), ("target", target), ("up", up)):
            if v.shape != (3,) or not np.all(np.isfinite(v)):
                raise UsageError(f"camera {name} must be three finite numbers, got {self_repr(v)}")
        if not (0.0 < float(self.fov) < 180.0):
            raise UsageError(f"camera fov must be in (0, 180) degrees, got {self.fov}")
        if int(self.width) < 1 or int(self.height) < 1:
            raise UsageError(f"image size must be positive, got {self.width}x{self.height}")
        f = target - eye
        if not np.all(np.isfinite(f)):  # eye 1e308 and target -1e308
            raise UsageError(f"camera eye {self_repr(eye)} and target {self_repr(target)} "
                             f"are too far apart to compute the view direction")
        if not np.any(f):
            raise UsageError("camera eye and target are the same point")
        if not np.any(up):
            raise UsageError("camera up must not be 0,0,0")
        # Directions only: scaled by a power of two before their lengths are taken, so an
        # eye at 1e300 or an up of 1e-300 neither overflows nor underflows; the result is
        # bit for bit what the unscaled vectors give where those do not.
        f = _pow2_unit_scale(f)
        f = f / np.linalg.norm(f)
        up_s = _pow2_unit_scale(up)
        r = np.cross(f, up_s)
        nr = np.linalg.norm(r)
        if nr < 1e-9 * np.linalg.norm(up_s):  # the sine of the angle between them
            raise UsageError(f"camera up {self_repr(up)} is parallel to the view direction "
                             f"(from eye {self_repr(eye)} to target {self_repr(target)})")
        r = r / nr
        u = np.cross(r, f)
        focal = (self.height / 2.0) / math.tan(math.radians(self.fov) / 2.0)
        object.__setattr__(self, "eye", tuple(float(x) for x in eye))
        object.__setattr__(self, "target", tuple(float(x) for x in target))
        object.__setattr__(self, "up", tuple(float(x) for x in up))
        object.__setattr__(self, "width", int(self.width))
        object.__setattr__(self, "height", int(self.height))
        object.__setattr__(self, "_basis", (f, r, u, focal))

    @classmethod
    def look_at(cls, eye, target, up=(0.0, 1.0, 0.0), fov: float = DEFAULT_FOV,
                size=(1024, 768)) -> "Camera":
        """A camera at ``eye`` (3,) looking at ``target`` (3,), world units; ``up`` (3,)
        world up hint; ``fov`` full vertical field of view, degrees; ``size`` (width,
        height) px.  The same as ``Camera(eye, target, up, fov, width, height)``.

        :raises UsageError: eye == target, up parallel to the view, bad fov or size.
        """
        return cls(eye, target, up, fov, size[0], size[1])

    @classmethod
    def framing(cls, meshes_or_scene, up=(0.0, 1.0, 0.0), fov: float = DEFAULT_FOV,
                size=(1024, 768), direction=DEFAULT_VIEW_DIR,
                margin: float = DEFAULT_MARGIN) -> "Camera":
        """The default camera (the CLI's without ``--eye``): :func:`frame_sphere` over the
        bounding sphere of the meshes (centre and half-diagonal of the bounding box of
        the vertices that faces use).

        :param meshes_or_scene: a :class:`~stylekit.model.scene.Scene`, a
            :class:`~stylekit.model.scene.Mesh`, an object with ``.vertices`` (V, 3) and
            ``.faces`` (F, 3) (a trimesh.Trimesh), or a list of those; files are read
            first with :func:`stylekit.load`.
        :param up: (3,) world up.
        :param fov: full vertical field of view, degrees.
        :param size: (width, height) px.
        :param direction: view direction (from the
            target towards the eye) in the frame (e0, e1, up), see :func:`frame_sphere`.
        :param margin: the sphere fills the view height divided by this.
        :raises TypeError: given a path (the data model reads no files).
        """
        if hasattr(meshes_or_scene, "bounding_sphere"):
            center, radius = meshes_or_scene.bounding_sphere()
        else:
            center, radius = bounding_sphere(meshes_or_scene)
        return frame_sphere(center, radius, up=up, fov=fov, size=size, direction=direction,
                            margin=margin)

    @property
    def size(self) -> tuple:
        """(width, height) of the image, px."""
        return (self.width, self.height)

    @property
    def forward(self) -> np.ndarray:
        """(3,) unit view direction f."""
        return self._basis[0]

    @property
    def right(self) -> np.ndarray:
        """(3,) unit image-right direction r."""
        return self._basis[1]

    @property
    def true_up(self) -> np.ndarray:
        """(3,) unit image-up direction u = r x f."""
        return self._basis[2]

    @property
    def focal(self) -> float:
        """Focal length F in pixels."""
        return self._basis[3]

    @property
    def eye_array(self) -> np.ndarray:
        """(3,) eye position as an array."""
        return np.asarray(self.eye)

    def to_camera(self, points: np.ndarray) -> np.ndarray:
        """Camera coordinates (xc, yc, zc) of (N, 3) world points; (N, 3), world units."""
        f, r, u, _ = self._basis
        d = np.asarray(points, dtype=float) - self.eye_array
        return np.stack([d @ r, d @ u, d @ f], axis=-1)

    def project(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Project (N, 3) world points.

        :returns: ``screen`` (N, 2) px and ``depth`` (N,) world units (zc; <= 0 behind).

        >>> cam = Camera((0, 0, 5), (0, 0, 0), (0, 1, 0), 90.0, 200, 100)
        >>> s, z = cam.project(np.array([[0.0, 0.0, 0.0], [1.0, 1.0, 0.0]]))
        >>> s.round(3).tolist(), z.tolist()
        ([[100.0, 50.0], [110.0, 40.0]], [5.0, 5.0])
        """
        c = self.to_camera(points)
        z = c[:, 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            sx = self.width / 2.0 + self.focal * c[:, 0] / z
            sy = self.height / 2.0 - self.focal * c[:, 1] / z
        return np.stack([sx, sy], axis=-1), z

    def facing(self, points: np.ndarray, normals: np.ndarray) -> np.ndarray:
        """n . (eye - p) for (N, 3) points and normals: > 0 where the surface faces the eye."""
        return np.einsum("ij,ij->i", normals, self.eye_array - np.asarray(points))

    def describe(self) -> dict:
        """JSON-ready description (eye, target, up, fov, size, and the derived basis)."""
        f, r, u, focal = self._basis
        return {
            "eye": list(self.eye), "target": list(self.target), "up": list(self.up),
            "fov": self.fov, "width": self.width, "height": self.height,
            "f": f.tolist(), "r": r.tolist(), "u": u.tolist(), "F": focal,
        }


def self_repr(v) -> str:
    """A vector as the command line writes it: ``1,0,0``, ``1e+300,0,0``."""
    v = np.asarray(v, dtype=float).ravel()
    return ",".join(f"{x:.10g}" for x in v)


def _pow2_unit_scale(v: np.ndarray) -> np.ndarray:
    """``v`` (non-zero, finite) divided by the power of two that brings its largest
    component into [0.5, 1): exact, and safe to square."""
    return np.ldexp(v, -int(np.frexp(np.max(np.abs(v)))[1]))


def frame_sphere(center, radius: float, up=(0.0, 0.0, 1.0), fov: float = DEFAULT_FOV,
                 size=(1024, 768), direction=DEFAULT_VIEW_DIR,
                 margin: float = DEFAULT_MARGIN) -> Camera:
    """A camera that frames a bounding sphere from the default three-quarter view.

    ``direction`` is given in a right-handed frame (e0, e1, up) built from ``up``: for an
    axis-aligned up (+z, +y, ...) this is exactly autocam.py's frame, so both tools agree.
    The eye is ``margin * radius / sin(fov / 2)`` away from the centre, so the sphere fits
    the vertical field of view.

    :param center: (3,) world.
    :param radius: world units (> 0).
    :param fov: degrees.
    """
    up = np.asarray(up, dtype=float)
    if up.shape != (3,) or not np.all(np.isfinite(up)):
        raise UsageError(f"camera up must be three finite numbers, got {self_repr(up)}")
    if not np.any(up):
        raise UsageError("camera up must not be 0,0,0")
    up_s = _pow2_unit_scale(up)  # an up of 1e-300 is a direction like any other
    e2 = up_s / np.linalg.norm(up_s)
    k = int(np.argmax(np.abs(e2)))
    e0 = np.zeros(3)
    e0[(k + 1) % 3] = 1.0
    e0 -= e2 * (e0 @ e2)  # orthogonalise for an up that is not axis-aligned
    e0 /= np.linalg.norm(e0)
    e1 = np.cross(e2, e0)
    d = np.asarray(direction, dtype=float)
    w = d[0] * e0 + d[1] * e1 + d[2] * e2
    w /= np.linalg.norm(w)
    radius = float(radius) if radius > 0 else 1.0
    ratio = margin / math.sin(math.radians(fov) / 2.0)
    if not ratio <= MAX_VIEW_DISTANCE:
        raise UsageError(f"a field of view of {fov:g} degrees frames the scene from {ratio:.3g} "
                         f"scene radii away (at most {MAX_VIEW_DISTANCE:g}): give a wider fov")
    dist = margin * radius / math.sin(math.radians(fov) / 2.0)
    center = np.asarray(center, dtype=float)
    return Camera(tuple(center + dist * w), tuple(center), tuple(e2), fov, size[0], size[1])


def bounding_sphere(meshes) -> tuple[np.ndarray, float]:
    """Centre (3,) and radius (world units) of the circumsphere of the bounding box of the
    vertices that faces use, over ``meshes`` (a Mesh, an object with ``.vertices`` and
    ``.faces``, or a list of those): what :meth:`Scene.bounding_sphere
    <stylekit.model.scene.Scene.bounding_sphere>` gives for a scene of them.

    :raises TypeError: given a path or anything without vertices and faces.
    """
    items = [meshes] if hasattr(meshes, "faces") else list(meshes) \
        if isinstance(meshes, (list, tuple)) else None
    if items is None or not all(hasattr(m, "vertices") and hasattr(m, "faces") for m in items):
        raise TypeError(f"Camera.framing takes a Scene or meshes, not "
                        f"{type(meshes).__name__}: read files with stylekit.load(path)")
    lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
    for m in items:
        v, f = np.asarray(m.vertices, np.float64), np.asarray(m.faces, np.int64)
        if len(f):
            used = v[np.unique(f.ravel())]
            lo, hi = np.minimum(lo, used.min(axis=0)), np.maximum(hi, used.max(axis=0))
    if not np.all(np.isfinite(lo)):
        lo = hi = np.zeros(3)
    return (lo + hi) / 2.0, float(np.linalg.norm(hi - lo) / 2.0)


def pixel_targets(camera, screen: np.ndarray, depth) -> np.ndarray:
    """(N, 3) world points on the camera rays through pixels ``screen`` (N, 2) px, at
    camera depth ``depth`` ((N,) or scalar, world units)."""
    z = np.broadcast_to(np.asarray(depth, float), (len(screen),))
    x = (screen[:, 0] - camera.width / 2.0) / camera.focal * z
    y = (camera.height / 2.0 - screen[:, 1]) / camera.focal * z
    return (camera.eye_array + np.outer(x, camera.right) + np.outer(y, camera.true_up)
            + np.outer(z, camera.forward))
