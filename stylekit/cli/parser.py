"""The ``stylekit`` argument parser: commands, options and their value types."""
from __future__ import annotations

import argparse

class ArgumentError(Exception):
    """A command-line argument argparse rejected; :func:`main` reports it in one line."""


class _Parser(argparse.ArgumentParser):
    """argparse, but an error is one line (``stylekit: error: ...`` with a ``--help``
    hint) rather than the usage block and the message, and it returns from :func:`main`
    instead of exiting the interpreter."""

    def error(self, message):
        raise ArgumentError(f"{message} (see '{self.prog} --help')")


def _vector(text: str) -> tuple:
    try:
        parts = [float(x) for x in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected x,y,z numbers, got '{text}'") from None
    if len(parts) != 3 or not all(p == p and abs(p) != float("inf") for p in parts):
        raise argparse.ArgumentTypeError(f"expected three finite numbers x,y,z, got '{text}'")
    return tuple(parts)


def _size(text: str) -> tuple:
    try:
        w, h = (int(x) for x in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected WIDTHxHEIGHT in pixels, got '{text}'") \
            from None
    if not (1 <= w <= 100000 and 1 <= h <= 100000):
        raise argparse.ArgumentTypeError(f"image size must be 1..100000 px, got '{text}'")
    return w, h


def _frames(text: str):
    """``--frames``: a frame count N, or ``A:B[:STEP]`` USD time codes (a tuple)."""
    if ":" in text:
        from stylekit.animation.stage import parse_times
        from stylekit.errors import UsageError
        try:
            return parse_times(text)
        except UsageError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"invalid frame count: '{text}'") from None


def _fov(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected degrees, got '{text}'") from None
    if not 0 < v < 180:
        raise argparse.ArgumentTypeError(f"fov must be in (0, 180) degrees, got {text}")
    return v


def join_negative_vectors(argv: list) -> list:
    """Let ``--eye -1,2,3`` work: argparse would read ``-1,2,3`` as an option."""
    out, i = [], 0
    vec_opts = {"--eye", "--target", "--up", "--light"}
    while i < len(argv):
        a = argv[i]
        if a in vec_opts and i + 1 < len(argv) and argv[i + 1].startswith("-"):
            out.append(f"{a}={argv[i + 1]}")
            i += 2
            continue
        out.append(a)
        i += 1
    return out


def _style_arguments(p) -> None:
    """--style and --set, the same for every command that renders."""
    p.add_argument("--style", metavar="NAME_OR_PATH",
                   help="a .style file or a built-in style (see `stylekit styles`)")
    p.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                   help="override a style parameter, e.g. --set width=2px; repeatable")


def build_parser() -> argparse.ArgumentParser:
    """The ``stylekit`` argument parser: every command and option (the CLI reference page
    is generated from it)."""
    p = _Parser(prog="stylekit", description="Stylized SVG line art from 3D triangle meshes.")
    p.add_argument("--version", action="version", version=_version())
    sub = p.add_subparsers(dest="command", metavar="COMMAND")  # subparsers are _Parser too

    common = _Parser(add_help=False)
    common.add_argument("--debug", action="store_true", help="show tracebacks")
    common.add_argument("--plugin", action="append", default=[], metavar="MODULE",
                        help="load a local plugin (module name or .py file); repeatable")
    common.add_argument("--no-plugin", action="append", default=[], metavar="NAME",
                        help="do not load this plugin or entry point; repeatable")
    for add in (_render_command, _check_command, _styles_command, _plugins_command,
                _batch_command, _animate_command, _watch_command):
        add(sub, common)
    return p


def _render_command(sub, common) -> None:
    """``stylekit render``: one scene to SVG, PNG or PDF."""
    r = sub.add_parser("render", parents=[common], help="render meshes (or --demo) to SVG",
                       description="Render one scene made of the given mesh files.")
    r.add_argument("meshes", nargs="*", metavar="MESH", help="OBJ, PLY, STL, OFF, GLB, glTF or USD")
    r.add_argument("--demo", action="store_true", help="render the embedded demo scene")
    r.add_argument("-o", "--output", metavar="FILE.svg",
                   help="output file (default: FIRST_MESH_NAME.svg, or demo.svg; - = stdout)")
    _camera_arguments(r, "world up (default 0,1,0, or 0,0,1 for the demo; a USD stage's "
                         "up axis)")
    _shot_arguments(r)
    r.add_argument("--profile", action="store_true", help="print per-stage timings to stderr")
    r.add_argument("--dump", metavar="FILE.json",
                   help="write every stage's curves as JSON (- = stdout)")
    r.add_argument("-q", "--quiet", action="store_true", help="no warnings")
    _style_arguments(r)
    r.add_argument("--format", choices=("svg", "png", "pdf"), default=None,
                   help="output format (default: from -o's extension, else svg; png, pdf: "
                        "pip install 'stylekit[formats]')")
    r.add_argument("--scale", type=float, default=None, metavar="S",
                   help="png/pdf canvas factor: S x --size in px (default 1)")
    r.add_argument("--plotter", action="store_true",
                   help="pen-plotter SVG: strokes only (fills hatched), one layer per pen, "
                        "duplicates removed, paths joined and sorted by vpype; reports "
                        "pen-up travel (pip install 'stylekit[plotter]')")


def _camera_arguments(p, up_help: str) -> None:
    """The default camera's options, lights and mesh loading: the same for ``render`` and
    ``watch``."""
    p.add_argument("--eye", type=_vector, metavar="X,Y,Z")
    p.add_argument("--target", type=_vector, metavar="X,Y,Z")
    p.add_argument("--up", type=_vector, metavar="X,Y,Z", help=up_help)
    p.add_argument("--fov", type=_fov, default=None, metavar="DEG",
                   help="vertical field of view, degrees (default 35)")
    p.add_argument("--size", type=_size, default=None, metavar="WxH",
                   help="image size in pixels (default 1024x768; with a file's camera "
                        "1024 wide at its aspect)")
    p.add_argument("--light", type=_vector, action="append", default=[], metavar="X,Y,Z",
                   help="directional light, pointing towards the light; repeatable "
                        "(default: the file's directional lights)")
    p.add_argument("--no-weld", action="store_true",
                   help="keep the file's vertices (do not merge bit-identical ones)")
    p.add_argument("--no-repair", action="store_true",
                   help="fail on inconsistent winding instead of re-orienting faces")


def _shot_arguments(p) -> None:
    """A scene file's own camera and subdivision surfaces (render, watch, animate)."""
    p.add_argument("--camera", dest="file_camera", metavar="PRIM_OR_NODE",
                   help="render through this camera of a USD or glTF file (prim path, "
                        "node name, or its last part; default: the file's only camera)")
    p.add_argument("--subdivide", type=int, default=0, metavar="N",
                   help="refine N levels as a subdivision surface first (Catmull-Clark "
                        "for polygons, Loop for triangles; USD prims by their own scheme)")


def _watch_command(sub, common) -> None:
    """``stylekit watch``: a live style editor in the browser."""
    w = sub.add_parser("watch", parents=[common],
                       help="live style editor: a local page re-rendered on every save",
                       description="Serve a page on 127.0.0.1 showing MESH rendered with "
                                   "--style, rendered again whenever the style file, a file "
                                   "it extends or uses, or MESH changes.  Style errors show "
                                   "on the page; the last good picture stays.  Ctrl-C stops.")
    w.add_argument("mesh", metavar="MESH", help="OBJ, PLY, STL, OFF, GLB, glTF or USD")
    w.add_argument("--style", required=True, metavar="NAME_OR_PATH",
                   help="the .style file to edit (or a built-in style)")
    w.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                   help="override a style parameter, e.g. --set width=2px; repeatable")
    _camera_arguments(w, "world up (default 0,1,0)")
    _shot_arguments(w)
    w.add_argument("--port", type=int, default=0, metavar="N",
                   help="TCP port on 127.0.0.1 (default: a free one)")
    w.add_argument("--open", action="store_true",
                   help="open the page in the web browser, where there is one")
    w.add_argument("-q", "--quiet", action="store_true",
                   help="print only the URL, not a line per render")


def _check_command(sub, common) -> None:
    """``stylekit check``: validate .style files."""
    ck = sub.add_parser(
        "check", parents=[common], help="validate .style files",
        description="Check .style files as render would: an error (exit 4) for what render "
                    "refuses, a positioned warning for what it would leave undrawn or need "
                    "from the command line (a kind no contour generator of the pipeline "
                    "makes; a generator that needs a light the style does not give).")
    ck.add_argument("files", nargs="+", metavar="FILE.style")
    ck.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                    help="check with a style parameter overridden, as render would; "
                         "repeatable")


def _styles_command(sub, common) -> None:
    """``stylekit styles``: the built-in styles."""
    sub.add_parser("styles", parents=[common], help="list the built-in styles")


def _plugins_command(sub, common) -> None:
    """``stylekit plugins``: stages, algorithms, plugins."""
    pl = sub.add_parser("plugins", parents=[common], help="list stages, algorithms, plugins")
    pl.add_argument("stage", nargs="?", help="only this stage")
    pl.add_argument("--json", action="store_true", help="machine-readable output")


def _batch_command(sub, common) -> None:
    """``stylekit batch``: a model library with one style."""
    b = sub.add_parser("batch", help="render every model of a folder with one style",
                       description="Render every mesh file under LIBRARY into OUT (same "
                                   "folders), skipping outputs that are up to date.")
    b.add_argument("library", metavar="LIBRARY", help="folder of mesh files (recursive)")
    b.add_argument("-s", "--style", required=True, metavar="NAME_OR_PATH",
                   help="a .style file or a built-in style")
    b.add_argument("-o", "--output", required=True, metavar="OUT",
                   help="output folder (SVGs, manifest.json, index.html)")
    b.add_argument("--jobs", type=int, default=None, metavar="N",
                   help="worker processes (default: all cores; 1 = in this process)")
    b.add_argument("--force", action="store_true", help="re-render up-to-date outputs too")
    b.add_argument("--timeout", type=float, default=None, metavar="S",
                   help="per-model time limit, seconds (a model over it fails)")
    b.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                   help="override a style parameter for every model; repeatable")
    b.add_argument("--plugin", action="append", default=[], metavar="MODULE",
                   help="load a local plugin (module name or .py file); repeatable")
    b.add_argument("--debug", action="store_true", help="show tracebacks")
    b.add_argument("-q", "--quiet", action="store_true", help="no progress bar or lines")
    b.add_argument("--executor", choices=("local", "dask"), default="local",
                   help="where renders run: local worker processes (default) or a Dask "
                        "cluster (pip install 'stylekit[dask]')")
    b.add_argument("--scheduler", metavar="ADDRESS",
                   help="the Dask scheduler for --executor dask, e.g. tcp://HOST:8786")
    b.add_argument("--format", choices=("svg", "png", "pdf"), default="svg",
                   help="output format (png, pdf: pip install 'stylekit[formats]')")
    b.add_argument("--scale", type=float, default=1.0, metavar="S",
                   help="png/pdf canvas factor: S x the render size in px (default 1)")
    b.add_argument("--plotter", action="store_true",
                   help="pen-plotter SVGs, as render --plotter (pip install "
                        "'stylekit[plotter]')")


def _animate_command(sub, common) -> None:
    """``stylekit animate``: frames and a flip-book."""
    a = sub.add_parser("animate", parents=[common],
                       help="render a mesh sequence or a moving model to SVG frames",
                       description="Render frames to OUT/frame_0000.svg ... and a flip-book "
                                   "OUT/index.html, and with --format lottie / svg-anim the "
                                   "whole animation as one Lottie JSON / animated SVG "
                                   "whose shapes keep their identity from frame to frame "
                                   "(see the ribbons and animation page).  FRAMES: a "
                                   "folder, a glob pattern or "
                                   "mesh files (ordered by the numbers in their names), or "
                                   "one model with a motion or a camera path.")
    a.add_argument("frames", nargs="*", metavar="FRAMES",
                   help="folder, glob pattern or mesh files; one file: a static model")
    a.add_argument("--demo", action="store_true",
                   help="animate the embedded demo scene (default: a 360-degree turntable)")
    a.add_argument("-o", "--output", default=None, metavar="OUT",
                   help="output folder (default: animation, or demo-animation), or one "
                        "FILE.json / FILE.svg with --format lottie / svg-anim")
    a.add_argument("--eye", type=_vector, metavar="X,Y,Z")
    a.add_argument("--target", type=_vector, metavar="X,Y,Z")
    a.add_argument("--up", type=_vector, metavar="X,Y,Z",
                   help="world up, also the motions' axis (default 0,1,0, or 0,0,1 for the "
                        "demo)")
    a.add_argument("--fov", type=_fov, default=None, metavar="DEG",
                   help="vertical field of view, degrees (default 35)")
    a.add_argument("--size", type=_size, default=None, metavar="WxH",
                   help="image size in pixels (default 1024x768)")
    a.add_argument("--camera-json", metavar="FILE",
                   help="camera(s): {eye, target, up, fov, size}, a list of them (one per "
                        "frame, or keyframes with a 'frame' key), or {\"frames\": [...]}")
    a.add_argument("--turntable", type=float, nargs="?", const=360.0, default=None,
                   metavar="DEG", help="turn the model about the up axis by DEG in total "
                                       "(default 360)")
    a.add_argument("--orbit", type=float, nargs="?", const=360.0, default=None,
                   metavar="DEG", help="circle the camera about the up axis by DEG in total "
                                       "(default 360)")
    a.add_argument("--twist", type=float, default=None, metavar="DEG",
                   help="twist the model about the up axis by DEG top to bottom, eased")
    a.add_argument("--bend", type=float, default=None, metavar="DEG",
                   help="bend the model's up axis by DEG, eased")
    a.add_argument("--frames", dest="n_frames", type=_frames, default=None,
                   metavar="N|A:B[:STEP]",
                   help="frames of a static model's animation (default 48); A:B[:STEP]: "
                        "the time codes of a USD stage to render (default: all)")
    a.add_argument("--inbetween", type=int, default=0, metavar="N",
                   help="put N frames between every two frames of a mesh sequence, on a "
                        "spline through their vertex positions (default 0)")
    a.add_argument("--loop", action="store_true",
                   help="play a mesh sequence as a cycle: its last frame runs on into the "
                        "first and the velocities wrap round")
    a.add_argument("--fps", type=float, default=24.0, metavar="FPS",
                   help="frames per second: the time attribute, flip-book, video "
                        "(default 24)")
    a.add_argument("--video", metavar="OUT.mp4|OUT.gif",
                   help="also write a video (needs pip install 'stylekit[video]')")
    a.add_argument("--format", dest="formats", action="append", default=None,
                   choices=("svg", "lottie", "svg-anim"),
                   help="svg: the folder of frames and the flip-book (default); lottie: "
                        "also OUT/animation.json, svg-anim: also OUT/animation.svg (one "
                        "animated SVG); with -o FILE.json / FILE.svg and one of these, "
                        "only that file; repeatable")
    a.add_argument("--light", type=_vector, action="append", default=[], metavar="X,Y,Z",
                   help="directional light, pointing towards the light; repeatable")
    _shot_arguments(a)
    a.add_argument("--no-weld", action="store_true",
                   help="keep every file vertex (default: merge those identical in every "
                        "frame)")
    a.add_argument("--no-repair", action="store_true",
                   help="fail on inconsistent winding instead of re-orienting faces")
    a.add_argument("-q", "--quiet", action="store_true", help="no progress and no warnings")
    _style_arguments(a)


def _version() -> str:
    from stylekit import __version__
    return f"stylekit {__version__}"


