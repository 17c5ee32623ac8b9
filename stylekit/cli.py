"""The ``stylekit`` command: argument parsing, output and error reporting only; the work
is :mod:`stylekit.api`'s (``stylekit render`` is :func:`stylekit.api.render_scene`).

Library errors (:class:`~stylekit.errors.StylekitError`) become one ``stylekit: error:``
line on stderr and the exit code of :class:`~stylekit.errors.ExitCode`; ``--debug``
shows the traceback instead.  Argument errors are one line too (exit 2), Ctrl-C is
``stylekit: interrupted`` (exit 130), and a Python warning that escapes the library (a
numpy ``RuntimeWarning`` is a bug) is one ``stylekit: warning:`` line, never numpy's own
two.  Modules are imported lazily so that start-up stays short.
"""
from __future__ import annotations

import argparse
import os
import sys
import time
import warnings
from pathlib import Path

from stylekit.errors import ExitCode, StylekitError, UsageError
from stylekit.io.output import OutputSet

#: Exit code after Ctrl-C: 128 + SIGINT, as shells report it.
INTERRUPTED = 130


class _ArgumentError(Exception):
    """A command-line argument argparse rejected; :func:`main` reports it in one line."""


class _Parser(argparse.ArgumentParser):
    """argparse, but an error is one line (``stylekit: error: ...`` with a ``--help``
    hint) rather than the usage block and the message, and it returns from :func:`main`
    instead of exiting the interpreter."""

    def error(self, message):
        raise _ArgumentError(f"{message} (see '{self.prog} --help')")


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


def _fov(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected degrees, got '{text}'") from None
    if not 0 < v < 180:
        raise argparse.ArgumentTypeError(f"fov must be in (0, 180) degrees, got {text}")
    return v


def _join_negative_vectors(argv: list) -> list:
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
    p = _Parser(prog="stylekit", description="Stylized SVG line art from 3D triangle meshes.")
    p.add_argument("--version", action="version", version=_version())
    sub = p.add_subparsers(dest="command", metavar="COMMAND")  # subparsers are _Parser too

    common = _Parser(add_help=False)
    common.add_argument("--debug", action="store_true", help="show tracebacks")
    common.add_argument("--plugin", action="append", default=[], metavar="MODULE",
                        help="load a local plugin (module name or .py file); repeatable")
    common.add_argument("--no-plugin", action="append", default=[], metavar="NAME",
                        help="do not load this plugin or entry point; repeatable")

    r = sub.add_parser("render", parents=[common], help="render meshes (or --demo) to SVG",
                       description="Render one scene made of the given mesh files.")
    r.add_argument("meshes", nargs="*", metavar="MESH", help="OBJ, PLY, STL, OFF, GLB or glTF")
    r.add_argument("--demo", action="store_true", help="render the embedded demo scene")
    r.add_argument("-o", "--output", metavar="FILE.svg",
                   help="output file (default: FIRST_MESH_NAME.svg, or demo.svg; - = stdout)")
    r.add_argument("--eye", type=_vector, metavar="X,Y,Z")
    r.add_argument("--target", type=_vector, metavar="X,Y,Z")
    r.add_argument("--up", type=_vector, metavar="X,Y,Z",
                   help="world up (default 0,1,0, or 0,0,1 for the demo)")
    r.add_argument("--fov", type=_fov, default=None, metavar="DEG",
                   help="vertical field of view, degrees (default 35)")
    r.add_argument("--size", type=_size, default=(1024, 768), metavar="WxH",
                   help="image size in pixels (default 1024x768)")
    r.add_argument("--light", type=_vector, action="append", default=[], metavar="X,Y,Z",
                   help="directional light, pointing towards the light; repeatable")
    r.add_argument("--no-weld", action="store_true",
                   help="keep the file's vertices (do not merge bit-identical ones)")
    r.add_argument("--no-repair", action="store_true",
                   help="fail on inconsistent winding instead of re-orienting faces")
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

    ck = sub.add_parser("check", parents=[common], help="validate .style files")
    ck.add_argument("files", nargs="+", metavar="FILE.style")
    ck.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                    help="check with a style parameter overridden, as render would; "
                         "repeatable")

    sub.add_parser("styles", parents=[common], help="list the built-in styles")

    pl = sub.add_parser("plugins", parents=[common], help="list stages, algorithms, plugins")
    pl.add_argument("stage", nargs="?", help="only this stage")
    pl.add_argument("--json", action="store_true", help="machine-readable output")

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

    a = sub.add_parser("animate", parents=[common],
                       help="render a mesh sequence or a moving model to SVG frames",
                       description="Render frames to OUT/frame_0000.svg ... and a flip-book "
                                   "OUT/index.html.  FRAMES: a folder, a glob pattern or "
                                   "mesh files (ordered by the numbers in their names), or "
                                   "one model with a motion or a camera path.")
    a.add_argument("frames", nargs="*", metavar="FRAMES",
                   help="folder, glob pattern or mesh files; one file: a static model")
    a.add_argument("--demo", action="store_true",
                   help="animate the embedded demo scene (default: a 360-degree turntable)")
    a.add_argument("-o", "--output", default=None, metavar="OUT",
                   help="output folder (default: animation, or demo-animation)")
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
    a.add_argument("--frames", dest="n_frames", type=int, default=None, metavar="N",
                   help="frames of a static model's animation (default 48)")
    a.add_argument("--fps", type=float, default=24.0, metavar="FPS",
                   help="frames per second: the time attribute, flip-book, video "
                        "(default 24)")
    a.add_argument("--video", metavar="OUT.mp4|OUT.gif",
                   help="also write a video (needs pip install 'stylekit[video]')")
    a.add_argument("--light", type=_vector, action="append", default=[], metavar="X,Y,Z",
                   help="directional light, pointing towards the light; repeatable")
    a.add_argument("--no-weld", action="store_true",
                   help="keep every file vertex (default: merge those identical in every "
                        "frame)")
    a.add_argument("--no-repair", action="store_true",
                   help="fail on inconsistent winding instead of re-orienting faces")
    a.add_argument("-q", "--quiet", action="store_true", help="no progress and no warnings")
    _style_arguments(a)
    return p


def _version() -> str:
    from stylekit import __version__
    return f"stylekit {__version__}"


def main(argv=None) -> int:
    """Entry point of the ``stylekit`` console script; returns the exit code."""
    debug = False
    try:
        argv = _join_negative_vectors(list(sys.argv[1:] if argv is None else argv))
        debug = "--debug" in argv
        parser = build_parser()
        try:
            args = parser.parse_args(argv)
        except _ArgumentError as exc:
            print(f"stylekit: error: {exc}", file=sys.stderr)
            return int(ExitCode.USAGE_ERROR)
        debug = getattr(args, "debug", False)  # the bare command has no --debug
        if args.command is None:
            print("stylekit: error: missing COMMAND (render, batch, check, styles or plugins; see "
                  "'stylekit --help')", file=sys.stderr)
            return int(ExitCode.USAGE_ERROR)
        if debug:  # Python's own warnings, with their source lines
            return _run(args)
        with warnings.catch_warnings(record=True) as caught:
            try:
                return _run(args)
            finally:
                _report_warnings(caught, quiet=getattr(args, "quiet", False))
    except StylekitError as exc:
        if debug:
            raise
        from stylekit.errors import StyleError
        # a positioned style error already reads "FILE:LINE:COL: error: ..."
        positioned = isinstance(exc, StyleError) and exc.loc is not None
        print(f"stylekit: {exc}" if positioned else f"stylekit: error: {exc}", file=sys.stderr)
        return int(exc.exit_code)
    except KeyboardInterrupt:  # outputs not yet committed were removed on the way here
        if debug:
            raise
        print("stylekit: interrupted", file=sys.stderr)
        return INTERRUPTED
    except BrokenPipeError:  # `stylekit plugins | head`: the reader left, which is fine
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return int(ExitCode.OK)
    except Exception as exc:  # a bug, not bad input: say so, keep the traceback behind --debug
        if debug:
            raise
        text = " ".join(str(exc).split())  # one line, whatever the exception's text
        print(f"stylekit: internal error: {type(exc).__name__}: {text} (run with --debug for "
              f"the traceback)", file=sys.stderr)
        return int(ExitCode.RENDER_FAILED)


def _run(args) -> int:
    if args.command == "render":
        return cmd_render(args)
    if args.command == "check":
        return cmd_check(args)
    if args.command == "styles":
        return cmd_styles(args)
    if args.command == "batch":
        return cmd_batch(args)
    if args.command == "animate":
        return cmd_animate(args)
    return cmd_plugins(args)


def _report_warnings(caught, quiet: bool) -> None:
    """One ``stylekit: warning:`` line per distinct Python warning the run raised (numpy's
    RuntimeWarnings: overflow, invalid value; each is a bug, so say where it came from)."""
    if quiet:
        return
    seen = set()
    for w in caught:
        key = (w.category, str(w.message), w.filename, w.lineno)
        if key in seen:
            continue
        seen.add(key)
        text = " ".join(str(w.message).split())
        print(f"stylekit: warning: {w.category.__name__}: {text} "
              f"({Path(w.filename).name}:{w.lineno}; a bug: --debug shows it in full)",
              file=sys.stderr)


def _manager(args, extra=()):
    from stylekit.manager import load_manager
    mgr = load_manager(plugins=args.plugin, blocked=args.no_plugin, extra_objects=extra)
    for b in mgr.broken:
        print(f"stylekit: warning: plugin {b.line()}", file=sys.stderr)
    return mgr


def load_scene(args):
    """The Scene and loading warnings for parsed ``render`` arguments (meshes or the demo,
    camera, lights): :func:`stylekit.build.build_scene` with the options' values."""
    from stylekit.build import build_scene
    return build_scene(args.meshes, lights=args.light or None, weld=not args.no_weld,
                       repair=not args.no_repair, size=args.size, up=args.up, fov=args.fov,
                       eye=args.eye, target=args.target, demo=args.demo)


def cmd_render(args) -> int:
    """``stylekit render``: the library renders; this writes the files and reports.

    Every output is checked (and its temporary file made) before any work, and all of
    them are renamed into place only when the whole run succeeded."""
    if not args.meshes and not args.demo:
        raise UsageError("render needs MESH files or --demo")
    for opt, value in (("-o", args.output), ("--dump", args.dump)):
        if value is not None and not value.strip():
            raise UsageError(f"{opt} needs a file name (or - for stdout), got '{value}'")
    if args.output == "-" and args.dump == "-":
        raise UsageError("-o - and --dump - would both write to stdout; give one a file name")
    if args.style is not None and not args.style.strip():
        raise UsageError("--style needs a built-in style name or a .style file, got ''")
    if args.set and not args.style:
        raise UsageError("--set needs --style (the built-in default has no parameters)")
    from stylekit import formats
    fmt, scale = formats.check(formats.format_of(args.output or "", args.format), args.scale)
    formats.available(fmt)  # before the render
    if args.plotter:
        from stylekit import plotter
        plotter.available()
    out = args.output or (f"{Path(args.meshes[0]).stem}.{fmt}" if args.meshes
                          else f"demo.{fmt}")
    with OutputSet() as outputs:  # SVG, PNG or PDF and the dump: all written, or none
        svg_out = None if out == "-" else outputs.add(out)
        dump_out = None if args.dump in (None, "-") else outputs.add(args.dump)
        t0 = time.perf_counter()
        scene, warnings = load_scene(args)
        t_load = time.perf_counter() - t0
        observers = []
        profiler = dumper = None
        if args.profile or args.dump:
            from stylekit.plugins.observers import Dumper, Profiler
            if args.profile:
                profiler = Profiler()
                observers.append(profiler)
            if args.dump:
                dumper = Dumper()
                observers.append(dumper)
        mgr = _manager(args, observers)
        from stylekit.api import render_scene
        result = render_scene(scene, args.style, _overrides(args.set), manager=mgr,
                              warnings=warnings)
        t1 = time.perf_counter()
        dump_text = dumper.document(scene.camera) if dumper is not None else None
        svg, plot_stats = result.svg, None
        if args.plotter:
            svg, plot_stats = plotter.plotter_svg(result.frame.drawing)
        data = formats.convert(svg, fmt, scale)
        texts = {svg_out: data} if svg_out is not None else {}
        if dump_out is not None:
            texts[dump_out] = dump_text
        outputs.commit(texts)
        if out == "-":
            if fmt == "svg":
                sys.stdout.write(data)
            else:
                sys.stdout.flush()
                sys.stdout.buffer.write(data)
        if args.dump == "-":
            sys.stdout.write(dump_text)
        t_write = time.perf_counter() - t1
    if not args.quiet:
        for w in result.warnings:
            print(f"stylekit: {w}", file=sys.stderr)
        if plot_stats is not None:
            print(f"stylekit: {plot_stats.line()}", file=sys.stderr)
    if profiler is not None:
        print(profiler.table([("load", t_load), ("write", t_write)]), file=sys.stderr)
    return int(ExitCode.OK)


def _overrides(pairs) -> dict:
    out = {}
    for pair in pairs:
        name, sep, value = pair.partition("=")
        if not sep or not name.strip():
            raise UsageError(f"--set takes NAME=VALUE, got '{pair}'")
        out[name.strip()] = value.strip()
    return out


def cmd_check(args) -> int:
    """Check every file as ``render`` would (with the ``--set`` values, against the
    installed algorithms); print each error; exit 4 when any failed."""
    from stylekit.dsl.load import check_renderable, load_style
    from stylekit.errors import StyleError
    mgr = _manager(args)
    overrides = _overrides(args.set)
    failed = 0
    for f in args.files:
        if not Path(f).is_file():
            what = "is a directory, not a style file" if Path(f).is_dir() else \
                "no such style file"
            print(f"stylekit: error: {f}: {what}", file=sys.stderr)
            failed += 1
            continue
        try:
            style = load_style(f, mgr.registry, overrides)
            for w in check_renderable(style, mgr.registry):
                print(f"{f}: {w}", file=sys.stderr)
            print(f"{f}: ok")
        except StyleError as exc:
            if args.debug:
                raise
            if exc.loc is not None:  # "FILE:LINE:COL: error: ..." with the source line
                print(str(exc), file=sys.stderr)
            elif exc.message.startswith((f"{f}:", f"{Path(f).resolve()}:")):
                print(f"stylekit: error: {exc}", file=sys.stderr)
            else:  # name the file: an unpositioned error (a --set value) may not
                print(f"{f}: error: {exc}", file=sys.stderr)
            failed += 1
    return int(ExitCode.STYLE_ERROR if failed else ExitCode.OK)


def cmd_styles(args) -> int:
    """Built-in styles with their description and parameters."""
    from stylekit.dsl.load import builtin_styles, check_renderable, load_style
    from stylekit.errors import StyleError
    mgr = _manager(args)
    for name, path in builtin_styles().items():
        st = load_style(str(path), mgr.registry)
        print(f"{name:<16} {st.description}")
        try:  # what render would refuse or leave out, said here (the style's first line)
            for w in check_renderable(st, mgr.registry):
                print(f"    (renders its lines only: {w.removeprefix('warning: ')})")
        except StyleError as e:
            print(f"    (cannot render yet: {e.message})")
        from stylekit.dsl.parser import parse
        tree = parse(path.read_text(), str(path))
        for p in tree.params:
            print(f"    --set {p.name}=...  (default: {_source_text(path, p.default.loc)})")
    return int(ExitCode.OK)


def _source_text(path, loc) -> str:
    line = path.read_text().splitlines()[loc.line - 1]
    return line[loc.col - 1:loc.end_col - 1] if loc.end_line == loc.line else line.strip()


def cmd_plugins(args) -> int:
    """``stylekit plugins``: every stage's algorithms with their parameters, the installed
    plugins (wrapper-only ones too) and the broken ones (:mod:`stylekit.listing`)."""
    import json

    from stylekit.listing import plugins_json, plugins_text
    mgr = _manager(args)
    if args.json:
        print(json.dumps(plugins_json(mgr, args.stage), indent=2, sort_keys=True))
        return int(ExitCode.OK)
    sys.stdout.write(plugins_text(mgr, args.stage))  # an unknown stage: UsageError, exit 2
    if args.debug:  # tracebacks go to stderr, like every --debug output
        import traceback
        for b in mgr.broken:
            traceback.print_exception(b.error)
    return int(ExitCode.OK)


def cmd_batch(args) -> int:
    """``stylekit batch``: :func:`stylekit.batch`, a progress line per model on
    stderr (unless ``-q``) and a summary; exit 6 (PARTIAL_BATCH) when any model failed."""
    from stylekit.batching import BatchProgress, batch
    progress = None if args.quiet else BatchProgress(sys.stderr)
    try:
        report = batch(args.library, args.style, args.output, jobs=args.jobs,
                       force=args.force, timeout=args.timeout, overrides=_overrides(args.set),
                       plugins=args.plugin, progress=progress, executor=args.executor,
                       scheduler=args.scheduler, format=args.format, scale=args.scale,
                       plotter=args.plotter)
    finally:
        if progress is not None:
            progress.close()
    rows = [(s, report.count(s)) for s in ("ok", "skipped", "failed")]
    print("\n".join(f"{name:<8} {n:>6}" for name, n in rows)
          + f"\n{'total':<8} {len(report.results):>6}   {report.seconds:.2f} s", file=sys.stderr)
    return int(ExitCode.PARTIAL_BATCH if report.failed else ExitCode.OK)


def cmd_animate(args) -> int:
    """``stylekit animate``: :func:`stylekit.animate` with the options' motions and
    camera, a progress bar (terminal) or lines (log) on stderr unless ``-q``, then a
    summary line."""
    from stylekit.animation import Bend, Orbit, ProgressPrinter, Turntable, Twist, animate
    if not args.frames and not args.demo:
        raise UsageError("animate needs FRAMES (a folder, a glob or mesh files) or --demo")
    if args.style is not None and not args.style.strip():
        raise UsageError("--style needs a built-in style name or a .style file, got ''")
    if args.set and not args.style:
        raise UsageError("--set needs --style (the built-in default has no parameters)")
    if args.camera_json and any(v is not None for v in (args.eye, args.target)):
        raise UsageError("--camera-json gives the camera; do not combine it with --eye or "
                         "--target")
    motions = []
    for value, kind in ((args.turntable, Turntable), (args.orbit, Orbit),
                        (args.twist, Twist), (args.bend, Bend)):
        if value is not None:
            if value != value or abs(value) == float("inf"):
                raise UsageError(f"--{kind.__name__.lower()} needs finite degrees")
            motions.append(kind(value))
    frames = args.frames
    frames = None if args.demo and not frames else frames[0] if len(frames) == 1 else frames
    result = animate(frames, args.output or ("demo-animation" if args.demo else "animation"),
                     style=args.style, camera=args.camera_json, motion=motions or None,
                     fps=args.fps, frames=args.n_frames, lights=args.light or None,
                     overrides=_overrides(args.set), plugins=args.plugin,
                     weld=not args.no_weld, repair=not args.no_repair, size=args.size,
                     up=args.up, fov=args.fov, eye=args.eye, target=args.target,
                     demo=args.demo, video=args.video,
                     progress=None if args.quiet else ProgressPrinter(sys.stderr))
    if not args.quiet:
        for w in result.warnings:
            print(f"stylekit: {w}", file=sys.stderr)
        t = result.frame_seconds
        later = sorted(t[1:])
        median = f", later frames {later[len(later) // 2]:.2f} s (median)" if later else ""
        video = f" and {result.video}" if result.video else ""
        print(f"{len(t)} frames in {result.seconds:.2f} s (frame 1 {t[0]:.2f} s{median}): "
              f"{result.index}{video}", file=sys.stderr)
    return int(ExitCode.OK)


if __name__ == "__main__":
    sys.exit(main())
