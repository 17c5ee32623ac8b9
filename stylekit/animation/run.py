"""``stylekit.animate``: render a mesh sequence or a moving model frame by frame.

Each frame is one :func:`~stylekit.pipeline.render_frame` with the previous frame's result
(temporal coherence), its scene sharing with the previous one everything that depends only
on the topology (the edge table, vertex neighbourhoods, line masks; see
:func:`carry_topology`), and its curves given motion attributes from the mesh and camera
motion (:func:`motion_attributes`).  Outputs: ``OUT/frame_0000.svg`` ..., each written
atomically as soon as it is rendered (never a partial file), ``OUT/index.html`` (the
flip-book) at the end, and optionally a video.  Every frame is loaded and checked before
the first file is written, so a bad frame writes nothing.

Nothing here prints: progress goes through the ``progress`` callback (the CLI's is
:class:`ProgressPrinter`).
"""
from __future__ import annotations

import math
import os
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from stylekit import hookimpl
from stylekit.model.camera import Camera
from stylekit.model.curves import fill_along_curves
from stylekit.errors import BackendUnavailable, OutputError, UsageError
from stylekit.animation.motion import CameraPath, Motion, Turntable, load_camera_json
from stylekit.animation.retime import retime

#: Frames of a procedural animation when ``frames`` is not given (2 s at 24 fps).
DEFAULT_FRAMES = 48
#: Scene caches that depend only on the faces (and masks), never on vertex positions.
TOPOLOGY_CACHES = ("edges", "line_mask")
TOPOLOGY_PREFIXES = ("vertex_reach_",)
#: Video formats and the imageio backend each needs.
VIDEO_FORMATS = {".mp4": "imageio-ffmpeg", ".gif": "pillow"}


@dataclass
class AnimationResult:
    """What :func:`animate` wrote and measured.

    :param out: the output folder (None: no folder was written, only one-file outputs).
    :param frames: the SVG files, in frame order.
    :param index: the flip-book ``index.html`` (None without a folder).
    :param video: the video file, or None.
    :param cameras: the camera of every frame.
    :param frame_seconds: render wall time of every frame, s (frame 1 pays for building
        what later frames reuse).
    :param reused: names of the scene caches carried from frame to frame.
    :param fps: frames per second.
    :param warnings: one-line messages.
    :param seconds: wall time of the whole call, s.
    """

    out: Path
    frames: list
    index: Path
    video: Path | None
    cameras: list
    frame_seconds: list
    reused: list
    fps: float
    warnings: list = field(default_factory=list)
    seconds: float = 0.0
    #: the Lottie JSON file, or None (see :mod:`stylekit.animation.lottie`)
    lottie: Path | None = None
    #: the animated SVG file, or None (see :mod:`stylekit.animation.svganim`)
    svg_anim: Path | None = None

    @property
    def files(self) -> list:
        """Every file written: the frames, the index, the one-file outputs and the
        video."""
        return self.frames + [p for p in (self.index, self.lottie, self.svg_anim, self.video)
                              if p is not None]


# -- per-frame motion attributes ---------------------------------------------------------

def _surface_points(positions: np.ndarray, faces: np.ndarray, face: np.ndarray,
                    bary: np.ndarray) -> np.ndarray:
    """(N, 3) world points at ``bary`` in ``face`` of a frame whose vertices are
    ``positions``."""
    return np.einsum("ij,ijk->ik", bary, positions[faces[face]])


def motion_attributes(curves, faces: np.ndarray, before: tuple, after: tuple, span: float,
                      time_s: float) -> dict:
    """Per-point motion attributes of a frame's curves.

    Each point's position in the neighbouring frames is its ``face`` + ``bary``
    back-reference evaluated on those frames' vertices; the central difference over them
    (one-sided at the first and last frame) is its velocity.

    :param faces: (F, 3) global faces (one topology for every frame).
    :param before: ``(positions (V, 3), Camera)`` of the earlier frame used.
    :param after: ``(positions, Camera)`` of the later frame used.
    :param span: frames between them (2 central, 1 at an end, 0 for a single frame:
        zero velocity).
    :param time_s: the frame's time, s.
    :returns: ``velocity`` (N, 2) px per frame (screen, y down), ``speed`` (N,) px per
        frame, ``world_velocity`` (N, 3) world units per frame, ``time`` (N,) s.
    """
    n = curves.n_points
    out = {"time": np.full(n, float(time_s))}
    if n == 0 or span == 0 or "face" not in curves.attrs or "bary" not in curves.attrs:
        out.update(velocity=np.zeros((n, 2)), speed=np.zeros(n),
                   world_velocity=np.zeros((n, 3)))
        return out
    face = curves.attrs["face"]
    bary = curves.attrs["bary"]
    ok = (face >= 0) & np.all(np.isfinite(bary), axis=1)
    f = np.where(ok, face, 0)
    b = np.where(ok[:, None], bary, 0.0)
    (pos_a, cam_a), (pos_b, cam_b) = before, after
    pa, pb = _surface_points(pos_a, faces, f, b), _surface_points(pos_b, faces, f, b)
    sa, za = cam_a.project(pa)
    sb, zb = cam_b.project(pb)
    ok &= (za > 0) & (zb > 0)  # behind the eye a point has no screen position
    with np.errstate(invalid="ignore", over="ignore"):
        vel = (sb - sa) / span
    ok &= np.all(np.isfinite(vel), axis=1)
    world = fill_along_curves(curves, (pb - pa) / span, ok)
    vel = fill_along_curves(curves, np.where(ok[:, None], vel, 0.0), ok)
    out.update(velocity=vel, speed=np.linalg.norm(vel, axis=1), world_velocity=world)
    return out


class MotionHook:
    """A hook wrapper around the last curve stage (trimming) that adds
    :func:`motion_attributes` to the frame's curves, so that stylize (``speed``) and any
    later stage see them.  :attr:`frame` is set by the render loop before each frame."""

    def __init__(self):
        self.frame = None  # (scene, kwargs for motion_attributes)

    @hookimpl(wrapper=True)
    def stylekit_run_trimming(self, ctx):
        curves = yield
        if self.frame is None or self.frame[0] is not ctx.scene:
            return curves  # a render that is not this animation's frame
        curves.attrs.update(motion_attributes(curves, ctx.scene.faces, **self.frame[1]))
        return curves


# -- topology reuse ----------------------------------------------------------------------

def carry_topology(old, new) -> list:
    """Give scene ``new`` the caches of ``old`` that depend only on the topology (same
    faces and masks, other vertex positions), so they are not rebuilt.

    :returns: names of the carried caches.  The ray-casting BVH is not among them:
        embreex exposes no refit (a new vertex buffer means a new BVH).
    """
    if old is None or old.faces.shape != new.faces.shape or not (
            old.faces is new.faces or np.array_equal(old.faces, new.faces)):
        return []
    old_key, new_key = old.geometry_key(), new.geometry_key()
    names = []
    for key, value in list(old._cache.items()):
        if not (isinstance(key, tuple) and key[1] == old_key):
            continue
        name = key[0]
        if name in TOPOLOGY_CACHES or name.startswith(TOPOLOGY_PREFIXES):
            new._cache.setdefault((name, new_key), value)
            names.append(name)
    return sorted(names)


# -- progress ------------------------------------------------------------------------------

class ProgressPrinter:
    """``progress`` callback for a terminal or a log: on a terminal (``stream.isatty()``)
    one bar redrawn in place with the frame count, the rate and the ETA; elsewhere one
    plain line per frame."""

    def __init__(self, stream=None, width: int = 28):
        self.stream = sys.stderr if stream is None else stream
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.width = width
        self.start = time.perf_counter()

    def __call__(self, done: int, total: int, seconds: float) -> None:
        if done == 1:  # the rate counts rendering only, not the loading before frame 1
            self.start = time.perf_counter() - seconds
        elapsed = max(time.perf_counter() - self.start, 1e-9)
        rate = done / elapsed
        eta = (total - done) / rate if rate > 0 else 0.0
        if self.tty:
            fill = int(round(self.width * done / max(total, 1)))
            bar = "#" * fill + "-" * (self.width - fill)
            self.stream.write(f"\r[{bar}] {done}/{total} frames  {rate:.1f} frames/s  "
                              f"ETA {_clock(eta)} ")
            if done == total:
                self.stream.write("\n")
        else:
            self.stream.write(f"frame {done}/{total} {seconds:.2f} s ({rate:.2f} frames/s, "
                              f"ETA {_clock(eta)})\n")
        self.stream.flush()


def _clock(seconds: float) -> str:
    s = int(round(seconds))
    return f"{s // 60}:{s % 60:02d}"


# -- video -------------------------------------------------------------------------------

class VideoWriter:
    """Frames rasterised with CairoSVG (on white) into an MP4 (imageio-ffmpeg, H.264) or
    a GIF (imageio's pillow plugin), written to a temporary file beside the target and
    renamed into place by :meth:`close`; :meth:`abort` removes it."""

    def __init__(self, path, fps: float, size: tuple):
        self.path = Path(path)
        ext = self.path.suffix.lower()
        if ext not in VIDEO_FORMATS:
            raise UsageError(f"{path}: unknown video format '{ext or self.path.name}' "
                             f"(supported: {', '.join(VIDEO_FORMATS)})")
        missing = []
        for module in ("imageio", "cairosvg", "PIL") + (("imageio_ffmpeg",) if ext == ".mp4"
                                                         else ()):
            try:
                __import__(module)
            except Exception:  # noqa: BLE001 -- cairosvg raises OSError without libcairo
                missing.append(module)
        if missing:
            raise BackendUnavailable(
                f"{path}: writing a video needs {', '.join(missing)}: install the extra "
                f"with pip install 'stylekit[video]'")
        folder = self.path.parent
        if not folder.is_dir():
            raise OutputError(f"{path}: folder {folder} does not exist")
        if self.path.is_dir():
            raise OutputError(f"{path}: is a directory, not a file")
        try:
            fd, tmp = tempfile.mkstemp(prefix=f".{self.path.name[:32]}.", suffix=ext,
                                       dir=folder)
            os.close(fd)
        except OSError as exc:
            raise OutputError(f"{path}: cannot write: {exc.strerror or exc}") from exc
        self.tmp, self.ext, self.fps, self.size = tmp, ext, float(fps), tuple(size)
        self.frames, self.writer = [], None

    def add(self, svg: str) -> None:
        """Rasterise one frame's SVG at the video's size and append it."""
        import io

        import cairosvg
        from PIL import Image
        png = cairosvg.svg2png(bytestring=svg.encode("utf-8"), output_width=self.size[0],
                               output_height=self.size[1])
        img = Image.open(io.BytesIO(png)).convert("RGBA")
        white = Image.new("RGBA", img.size, (255, 255, 255, 255))
        rgb = np.asarray(Image.alpha_composite(white, img).convert("RGB"))
        if self.ext == ".gif":
            self.frames.append(rgb)
            return
        if self.writer is None:
            import imageio.v2 as iio
            # yuv420p needs even sizes: macro_block_size 2 pads by at most one pixel
            self.writer = iio.get_writer(self.tmp, format="FFMPEG", fps=self.fps,
                                         codec="libx264", macro_block_size=2,
                                         ffmpeg_log_level="error")
        self.writer.append_data(rgb)

    def close(self) -> Path:
        """Finish the file and rename it into place."""
        try:
            if self.ext == ".gif":
                import imageio.v3 as iio3
                iio3.imwrite(self.tmp, np.stack(self.frames), extension=".gif",
                             duration=1000.0 / self.fps, loop=0)
            elif self.writer is not None:
                self.writer.close()
                self.writer = None
            os.chmod(self.tmp, 0o644)
            os.replace(self.tmp, self.path)
        except OSError as exc:
            self.abort()
            raise OutputError(f"{self.path}: cannot write: {exc.strerror or exc}") from exc
        self.tmp = None
        return self.path

    def abort(self) -> None:
        if self.writer is not None:
            try:
                self.writer.close()
            except Exception:  # noqa: BLE001 -- the file is removed anyway
                pass
            self.writer = None
        if self.tmp is not None:
            try:
                os.unlink(self.tmp)
            except OSError:
                pass
            self.tmp = None


# -- the animation -----------------------------------------------------------------------

class _Bounds:
    """What :func:`stylekit.build.default_camera` needs of a scene: a bounding sphere."""

    def __init__(self, lo, hi):
        self.lo, self.hi = lo, hi

    def bounding_sphere(self):
        return (self.lo + self.hi) / 2.0, float(np.linalg.norm(self.hi - self.lo) / 2.0)


def _motions(motion) -> list:
    if motion is None:
        return []
    items = [motion] if isinstance(motion, Motion) else list(motion)
    for m in items:
        if not isinstance(m, Motion):
            raise TypeError(f"motion must be a stylekit.animation Motion (Turntable, Orbit, "
                            f"Twist, Bend) or a list of them, got {type(m).__name__}")
    return items


def _frame_count(seq_frames: int, camera, motions: list, frames) -> int:
    if frames is not None:
        if isinstance(frames, bool) or int(frames) != frames or frames < 1:
            raise UsageError(f"frames must be a whole number >= 1, got {frames!r}")
        frames = int(frames)
    if seq_frames > 1:
        if frames is not None and frames != seq_frames:
            raise UsageError(f"the sequence has {seq_frames} frames; a frame count "
                             f"(--frames {frames}) applies to a static model only")
        return seq_frames
    if frames is not None:
        return frames
    if isinstance(camera, list):
        return len(camera)
    if isinstance(camera, CameraPath):
        return camera.last_frame + 1
    if motions:
        return DEFAULT_FRAMES
    raise UsageError("one static model and nothing moving: give a sequence of frames, a "
                     "motion (turntable, orbit, twist, bend) or a camera path")


def _union_bounds(positions_of, n: int, used: np.ndarray) -> _Bounds:
    lo = np.full(3, np.inf)
    hi = np.full(3, -np.inf)
    for i in range(n):
        v = positions_of(i)[used]
        lo, hi = np.minimum(lo, v.min(axis=0)), np.maximum(hi, v.max(axis=0))
    return _Bounds(lo, hi)


def _checked_fps(fps) -> float:
    if isinstance(fps, bool) or not isinstance(fps, (int, float)) or not (
            math.isfinite(fps) and 0 < fps <= 1000):
        raise UsageError(f"fps must be a number in (0, 1000], got {fps!r}")
    return float(fps)


def _sequence(frames_or_model, demo: bool, camera, lights, up, motions: list, *,
              weld: bool, repair: bool, fps: float, subdivide: int = 0, times=None) -> tuple:
    """The frames to animate: ``(MeshSequence, lights, up, motions)``.  The demo is one
    static frame; it brings its light, +z up (unless a camera fixes the up) and, with
    nothing moving, a turntable."""
    from stylekit.animation.sequence import MeshSequence, load_sequence
    from stylekit.build import check_subdivide
    check_subdivide(subdivide)
    if not demo:
        if frames_or_model is None:
            raise UsageError("nothing to animate: give frames or a model (or demo=True)")
        seq = load_sequence(frames_or_model, weld=weld, repair=repair, fps=fps,
                            subdivide=subdivide, times=times)
        return seq, lights, up, motions
    if frames_or_model is not None:
        raise UsageError("demo animates the embedded demo scene; give no frames with it")
    from stylekit.demo import demo_lights, demo_meshes
    meshes = demo_meshes()
    seq = MeshSequence(meshes, [np.concatenate([m.vertices for m in meshes])], [""])
    if lights is None:
        lights = demo_lights()
    if up is None and not isinstance(camera, (Camera, list, CameraPath, str, os.PathLike)):
        up = (0.0, 0.0, 1.0)  # the demo is modelled z up
    if not motions and camera is None:
        motions = [Turntable(360.0)]
    return seq, lights, up, motions


def _frames_and_cameras(model, demo, camera, lights, up, motions, frames, fps,
                        **o) -> tuple:
    """``(MeshSequence, _Timeline, per-frame cameras, lights, warnings)`` of
    :func:`animate`'s arguments (``o``: its loading and camera keywords)."""
    seq, lights, up, motions = _sequence(model, demo, camera, lights, up, motions,
                                         weld=o["weld"], repair=o["repair"], fps=fps,
                                         subdivide=o["subdivide"], times=o["times"])
    if o["inbetween"] or o["loop"]:
        if demo or seq.n_frames < 2:
            raise UsageError("inbetween and loop take a mesh sequence of two or more frames")
        seq = retime(seq, o["inbetween"], o["loop"])
    size = o["size"]
    if not demo:  # a USD or glTF file's camera, lights, up axis
        camera, lights, up, size = _from_scene_file(model, o["file_camera"], o["times"],
                                                    camera, lights, up, size=size,
                                                    fov=o["fov"], eye=o["eye"],
                                                    target=o["target"])
    timeline, cameras = _timeline(seq, camera, motions, frames, size=size, up=up,
                                  fov=o["fov"], eye=o["eye"], target=o["target"])
    return seq, timeline, cameras, lights, list(seq.warnings)


def _from_scene_file(model, name, times, camera, lights, up, *, size, fov, eye, target):
    """``(camera, lights, up, size)`` with a single USD or glTF input's own: its camera
    (per time code for a stage; ``size`` is then used up) unless one is given, its
    directional lights unless ``lights``, a stage's up axis unless ``up``."""
    if not isinstance(model, (str, os.PathLike)) or not os.path.isfile(model):
        if name is not None:
            raise UsageError(f"--camera {name} needs a single USD or glTF file to animate")
        return camera, lights, up, size
    from stylekit.animation.stage import file_camera_frames, is_stage, stage_times
    from stylekit.io.scenefile import inputs_lights, inputs_up
    first_time = None
    if is_stage(model):
        codes = stage_times(model, times)
        first_time = codes[0]
    if camera is None and (name is not None or all(v is None for v in (eye, target, up,
                                                                       fov))):
        if name is not None and any(v is not None for v in (eye, target, up, fov)):
            raise UsageError(f"--camera {name} gives the camera; do not combine it with "
                             f"--eye, --target, --up or --fov")
        cams = file_camera_frames(model, name, codes if is_stage(model) else [None], size)
        if cams is not None:
            camera = cams if is_stage(model) else cams[0]
            size = None
    if lights is None:
        lights = inputs_lights(model, first_time) or None
    if up is None and camera is None:
        up = inputs_up(model)
    return camera, lights, up, size


def _given_camera(camera, *, size, up, fov, eye, target):
    """``camera`` with a camera JSON file read (``size``, ``up``, ``fov`` are its
    defaults), checked against the default camera's options."""
    if isinstance(camera, (str, os.PathLike)):
        camera = load_camera_json(camera, {"up": up, "fov": fov, "size": size})
    elif camera is not None and not isinstance(camera, (Camera, CameraPath, list)):
        raise TypeError(f"camera must be None, a Camera, a list of Cameras, a CameraPath or "
                        f"a camera JSON path, got {type(camera).__name__}")
    if camera is not None and any(v is not None for v in (eye, target)) or (
            isinstance(camera, Camera) and any(v is not None for v in (size, up, fov))):
        raise UsageError("eye, target, size, up and fov set up the default camera; with a "
                         "camera given, set them on the camera")
    return camera


def _check_camera_list(camera, n: int) -> None:
    """Per-frame cameras: one per frame, all of one image size."""
    if not isinstance(camera, list):
        return
    if len(camera) != n:
        raise UsageError(f"{len(camera)} cameras for {n} frames: give one per frame (or "
                         f"keyframes with a 'frame' number each)")
    if not all(isinstance(c, Camera) for c in camera):
        raise TypeError("a camera list must hold stylekit.Camera objects")
    if len({c.size for c in camera}) > 1:
        raise UsageError(f"every frame's camera must have one image size (a flip-book and "
                         f"a video need it), got {sorted({c.size for c in camera})}")


def _used_vertices(seq) -> np.ndarray:
    """(V,) bool: the combined vertices some face uses (only they count for bounds)."""
    used = np.zeros(len(seq.positions[0]), bool)
    offset = 0
    for m in seq.meshes:
        used[m.faces.ravel() + offset] = True
        offset += len(m.vertices)
    return used


def _axis_up(up, camera) -> tuple:
    """The unit up that motion axes default to: ``up``, else the given camera's, else
    +y."""
    axis_up = np.asarray(up if up is not None else
                         (camera.up if isinstance(camera, Camera) else
                          camera[0].up if isinstance(camera, list) else
                          camera.keys[0].camera.up if isinstance(camera, CameraPath) else
                          (0.0, 1.0, 0.0)), float)
    if not (axis_up.shape == (3,) and np.all(np.isfinite(axis_up)) and np.any(axis_up)):
        raise UsageError(f"up must be three finite numbers, not all 0, got {up!r}")
    return tuple(axis_up / np.linalg.norm(axis_up))


class _Timeline:
    """Frame ``i`` of ``n``: its combined vertex positions (the sequence's, or its one
    static frame's, moved by the model motions) and its camera (the given one moved by
    the camera motions).  ``motions`` are bound (axes set)."""

    def __init__(self, seq, n: int, motions: list):
        self.seq, self.n = seq, n
        self.model_motions = [m for m in motions if not m.moves_camera]
        self.camera_motions = [m for m in motions if m.moves_camera]

    def progress(self, i: int) -> float:
        """0 at the first frame, 1 at the last."""
        return i / (self.n - 1) if self.n > 1 else 0.0

    def positions(self, i: int, turn: bool = True) -> np.ndarray:
        """(V, 3) world positions of frame ``i`` (without turntables: ``turn=False``)."""
        v = self.seq.positions[i if self.seq.n_frames > 1 else 0]
        for m in self.model_motions:
            if turn or not isinstance(m, Turntable):
                v = m.apply(v, self.progress(i), self.n)
        return v

    def camera(self, camera, i: int) -> Camera:
        """Frame ``i``'s camera from the given one (a Camera, a list, a CameraPath)."""
        cam = camera[i] if isinstance(camera, list) else \
            camera.camera(i) if isinstance(camera, CameraPath) else camera
        for m in self.camera_motions:
            cam = m.camera(cam, self.progress(i), self.n)
        return cam

    def default_camera(self, used: np.ndarray, box0: _Bounds, **options) -> Camera:
        """:func:`stylekit.build.default_camera` of every frame's bounds.  A turn about an
        axis through the box centre keeps the model inside the box's sphere, so only the
        non-rigid motion and the sequence widen the framing (``box0``: the first
        frame's)."""
        from stylekit.build import default_camera
        deforms = self.seq.n_frames > 1 or any(not isinstance(m, Turntable)
                                               for m in self.model_motions)
        box = _union_bounds(lambda i: self.positions(i, turn=False), self.n, used) \
            if deforms else box0
        return default_camera(box, **options)


def _timeline(seq, camera, motions: list, frames, *, size, up, fov, eye, target) -> tuple:
    """``(_Timeline, the camera of every frame)``: the frame count, the motions bound to
    the up axis through the first frame's centre, and the given or default camera."""
    # cameras before the frame count: a camera file may fix it
    camera = _given_camera(camera, size=size, up=up, fov=fov, eye=eye, target=target)
    n = _frame_count(seq.n_frames, camera, motions, frames)
    _check_camera_list(camera, n)
    used = _used_vertices(seq)
    lo0, hi0 = seq.positions[0][used].min(axis=0), seq.positions[0][used].max(axis=0)
    center0 = (lo0 + hi0) / 2.0
    axis_up = _axis_up(up, camera)
    timeline = _Timeline(seq, n, [m.bind(axis_up, tuple(center0)) for m in motions])
    if camera is None:
        camera = timeline.default_camera(used, _Bounds(lo0, hi0), up=up, fov=fov, size=size,
                                         eye=eye, target=target)
    return timeline, [timeline.camera(camera, i) for i in range(n)]


def _output_folder(out_dir) -> Path:
    """The output folder, created, and checked to take files (before any work)."""
    from stylekit.io.output import OutputSet
    out = Path(out_dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"{out}: cannot create the output folder: {exc.strerror}") from None
    with OutputSet() as probe:  # the folder takes files (the temporary file is removed)
        probe.add(out / "index.html")
    return out


@dataclass
class _FrameLoop:
    """What the render loop needs: the frames, their cameras and scene maker, the style
    and manager (with the :class:`MotionHook`), and where every frame goes."""

    timeline: _Timeline
    cameras: list
    scene_of: object  # scene_of(i, positions) -> Scene
    first_scene: object
    style: object
    manager: object
    hook: MotionHook
    out: Path
    names: list
    fps: float
    writer: VideoWriter | None
    warnings: list  # frame warnings are appended, once each
    on_frame: object = None
    progress: object = None
    loop: bool = False  # the last frame runs on into the first (velocities wrap)
    one_file: object = None  # a OneFileWriter, or None

    def run(self) -> tuple:
        """Render, write and report every frame: ``(paths, seconds, reused cache
        names)``.  Positions are kept for the frames next to the current one (the
        motion attributes' central difference) only."""
        from stylekit.io.output import write_atomic
        from stylekit.pipeline import render_frame
        from stylekit.build import check_drawable
        n, cameras, hook = self.timeline.n, self.cameras, self.hook
        written, seconds, reused = [], [], set()
        window = {0: self.timeline.positions(0)}
        prev_scene = prev_frame = None
        for i in range(n):
            # the neighbours of the motion attributes' central difference: wrapped round
            # a loop, else the frame itself at the ends (a one-sided difference)
            a, b = ((i - 1) % n, (i + 1) % n) if self.loop else (max(i - 1, 0),
                                                                  min(i + 1, n - 1))
            for j in (a, i, b):
                if j not in window:
                    window[j] = self.timeline.positions(j)
            for j in [k for k in window if k not in (a, i, b)]:
                del window[j]
            scene = self.first_scene if i == 0 else self.scene_of(i, window[i])
            if i:
                check_drawable(scene)
            reused.update(carry_topology(prev_scene, scene))
            hook.frame = (scene, {"before": (window[a], cameras[a]),
                                  "after": (window[b], cameras[b]),
                                  "span": 2.0 if self.loop else float(b - a),
                                  "time_s": i / self.fps})
            t0 = time.perf_counter()
            result = render_frame(scene, self.style, self.manager, previous=prev_frame,
                                  fps=self.fps)
            dt = time.perf_counter() - t0
            hook.frame = None
            if self.out is not None:
                path = self.out / self.names[i]
                write_atomic(path, result.text)
                written.append(path)
            seconds.append(dt)
            self._report(i, scene, result, dt)
            prev_scene, prev_frame = scene, result
        return written, seconds, reused

    def _report(self, i: int, scene, result, dt: float) -> None:
        """A rendered frame to the video, the warnings and the callbacks."""
        if self.writer is not None:
            self.writer.add(result.text)
        if self.one_file is not None:
            self.one_file.add(result)
        for w in result.warnings:
            line = f"frame {i}: {w}"
            if line not in self.warnings:
                self.warnings.append(line)
        if self.on_frame is not None:
            self.on_frame(i, scene, result)
        if self.progress is not None:
            self.progress(i + 1, self.timeline.n, dt)


def _run_and_finish(loop: _FrameLoop, one_file, writer) -> tuple:
    """Run the frame loop, then write the one-file outputs, the flip-book (linking them)
    and the video: ``(frames, seconds, reused, index, {format: path}, video)``.  A
    failure removes the video's temporary file."""
    from stylekit.animation.flipbook import flipbook_html
    from stylekit.io.output import write_atomic
    index, one_paths, out = None, {}, loop.out
    try:
        written, seconds, reused = loop.run()
        if one_file is not None:
            one_paths, more = one_file.write()
            loop.warnings.extend(more)
        if out is not None:
            index = out / "index.html"
            links = [(fmt, os.path.relpath(p, out)) for fmt, p in one_paths.items()]
            write_atomic(index, flipbook_html(loop.names, loop.fps, loop.cameras[0].size,
                                              links=links))
        video_path = writer.close() if writer is not None else None
    except BaseException:
        if writer is not None:
            writer.abort()
        raise
    return written, seconds, reused, index, one_paths, video_path


def _pipeline_of(plugins, style, overrides, warnings) -> tuple:
    """``(MotionHook, manager, checked style, warnings)`` of an animation: the plugins
    loaded beside the motion hook, their warnings before ``warnings``."""
    from stylekit.api import plugin_warnings, resolve_style
    from stylekit.manager import load_manager
    hook = MotionHook()
    mgr = load_manager(plugins=tuple(plugins), extra_objects=(hook,))
    return hook, mgr, resolve_style(style, mgr.registry, overrides), \
        plugin_warnings(mgr) + warnings


def animate(frames_or_model=None, out_dir="animation", style=None, camera=None, motion=None,
            fps: float = 24.0, *, frames: int | None = None, lights=None,
            overrides: dict | None = None, plugins=(), weld: bool = True, repair: bool = True,
            size=None, up=None, fov=None, eye=None, target=None, demo: bool = False,
            video=None, progress=None, on_frame=None, subdivide: int = 0, file_camera=None,
            times=None, inbetween: int = 0, loop: bool = False, lottie=None,
            svg_anim=None) -> AnimationResult:
    """Render an animation to ``OUT/frame_0000.svg`` ... and a flip-book ``OUT/index.html``,
    and optionally to one Lottie JSON file and one animated SVG.

    :param frames_or_model: the frames: a folder, a glob pattern or a list of mesh files
        (ordered by the numbers in their names), a glTF/GLB file with morph targets or an
        animation (sampled at ``fps``), or a list of in-memory frames (each a Mesh, a
        trimesh.Trimesh or a list of Mesh); or one mesh file / Mesh for a static model
        (then give ``motion``, a camera path, or per-frame cameras).  None with
        ``demo``.
    :param out_dir: output folder (created); None writes no folder (then give a path for
        ``lottie`` or ``svg_anim``).
    :param style: None, a built-in style name, a ``.style`` path or a Style (as
        :func:`stylekit.render`).
    :param camera: None (the default framing of all frames' bounds, with ``size``,
        ``up``, ``fov``, ``eye``, ``target`` as in :func:`stylekit.render`), a
        :class:`~stylekit.model.camera.Camera` (fixed), a list of Cameras (one per frame), a
        :class:`~stylekit.animation.motion.CameraPath` (keyframes), or the path of a
        camera JSON file (see :func:`~stylekit.animation.motion.parse_cameras`).
    :param motion: a :class:`~stylekit.animation.motion.Motion` (``Turntable(360)``,
        ``Orbit(90)``, ``Twist(60)``, ``Bend(45)``; degrees) or a list of them, applied in
        order; axes default to the camera's up through the first frame's centre.
    :param fps: frames per second (the ``time`` attribute, the flip-book, the video).
    :param frames: number of frames of a static model's animation (default 48).
    :param lights: directions towards the light (as :func:`stylekit.render`).
    :param video: a ``.mp4`` or ``.gif`` path to write as well (needs the ``video``
        extra: imageio, imageio-ffmpeg, CairoSVG).
    :param inbetween: frames between every two of a mesh sequence, on a Catmull-Rom
        spline (:func:`~stylekit.animation.retime.retime`); ``loop``: play it as a cycle.
    :param lottie: also write one Lottie JSON (:mod:`stylekit.animation.lottie`): True
        for ``OUT/animation.json``, or a ``.json`` path.
    :param svg_anim: also one animated SVG (:mod:`stylekit.animation.svganim`): True for
        ``OUT/animation.svg``, or a ``.svg`` path; the flip-book links both.
    :param progress: called as ``progress(done, total, seconds)`` after every frame.
    :param on_frame: called as ``on_frame(index, scene, frame_result)`` after every frame
        (the :class:`~stylekit.pipeline.FrameResult`: curves with their motion
        attributes, every stage's output), for measurements across frames.
    :param subdivide: as ``--subdivide``; ``file_camera``, ``times`` (A, B, STEP): docs/input.md.
    :returns: :class:`AnimationResult`.
    :raises StylekitError: MeshError (a bad frame, a topology that differs: nothing is
        written then), StyleError, UsageError, OutputError, BackendUnavailable (video).
    """
    from stylekit.build import check_drawable, checked_lights
    from stylekit.model.scene import Scene
    from stylekit.animation.onefile import one_file_writer

    t_start = time.perf_counter()
    fps = _checked_fps(fps)
    seq, timeline, cameras, lights, warnings = _frames_and_cameras(
        frames_or_model, demo, camera, lights, up, _motions(motion), frames, fps, weld=weld,
        repair=repair, subdivide=subdivide, times=times, file_camera=file_camera, size=size,
        fov=fov, eye=eye, target=target, inbetween=inbetween, loop=loop)
    light_list = checked_lights(lights)

    def scene_of(i: int, pos: np.ndarray) -> Scene:
        return Scene(seq.frame_meshes(pos), cameras[i], light_list, frame=i)

    first_scene = scene_of(0, timeline.positions(0))
    check_drawable(first_scene)
    hook, mgr, st, warnings = _pipeline_of(plugins, style, overrides, warnings)
    # -- outputs, checked before the work
    out = _output_folder(out_dir) if out_dir is not None else None
    one_file = one_file_writer(out, lottie, svg_anim, cameras[0].size, fps)
    names = [f"frame_{i:04d}.svg" for i in range(timeline.n)]
    writer = VideoWriter(video, fps, cameras[0].size) if video is not None else None
    frames_loop = _FrameLoop(timeline, cameras, scene_of, first_scene, st, mgr, hook, out,
                             names, fps, writer, warnings, on_frame, progress, loop=loop,
                             one_file=one_file)
    written, seconds, reused, index, one_paths, video_path = _run_and_finish(
        frames_loop, one_file, writer)
    return AnimationResult(out, written, index, video_path, cameras, seconds, sorted(reused),
                           fps, warnings, time.perf_counter() - t_start,
                           one_paths.get("lottie"), one_paths.get("svg-anim"))
