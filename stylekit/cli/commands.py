"""The commands of ``stylekit``: each turns parsed arguments into one library call and
its output; nothing here parses arguments or reports errors (:func:`stylekit.cli.main`)."""
from __future__ import annotations

import sys
import time
from pathlib import Path

from stylekit.errors import ExitCode, UsageError
from stylekit.io.output import OutputSet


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
                       eye=args.eye, target=args.target, demo=args.demo,
                       subdivide=args.subdivide, file_camera=args.file_camera)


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
        dropped = formats.dropped_filters(svg, fmt)
        if dropped is not None:
            result.warnings.append(dropped)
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
    from stylekit.dsl.load import check_renderable, check_warnings, load_style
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
            for w in check_warnings(style, mgr.registry):  # positioned: FILE:LINE:COL
                print(w, file=sys.stderr)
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
    out, one_files = _animate_outputs(args)
    result = animate(frames, out, **one_files,
                     style=args.style, camera=args.camera_json, motion=motions or None,
                     fps=args.fps, lights=args.light or None,
                     frames=None if isinstance(args.n_frames, tuple) else args.n_frames,
                     times=args.n_frames if isinstance(args.n_frames, tuple) else None,
                     subdivide=args.subdivide, file_camera=args.file_camera,
                     overrides=_overrides(args.set), plugins=args.plugin,
                     weld=not args.no_weld, repair=not args.no_repair, size=args.size,
                     up=args.up, fov=args.fov, eye=args.eye, target=args.target,
                     demo=args.demo, video=args.video, inbetween=args.inbetween,
                     loop=args.loop,
                     progress=None if args.quiet else ProgressPrinter(sys.stderr))
    if not args.quiet:
        for w in result.warnings:
            print(f"stylekit: {w}", file=sys.stderr)
        t = result.frame_seconds
        later = sorted(t[1:])
        median = f", later frames {later[len(later) // 2]:.2f} s (median)" if later else ""
        written = [p for p in (result.index, result.lottie, result.svg_anim, result.video)
                   if p is not None]
        print(f"{len(t)} frames in {result.seconds:.2f} s (frame 1 {t[0]:.2f} s{median}): "
              f"{' and '.join(map(str, written))}", file=sys.stderr)
    return int(ExitCode.OK)


def _animate_outputs(args) -> tuple:
    """``(output folder or None, {"lottie": ..., "svg_anim": ...})`` of animate's
    ``-o`` and ``--format``: ``-o FILE.json`` with ``--format lottie`` (``FILE.svg`` with
    ``svg-anim``) alone writes only that file; otherwise the folder, with each one-file
    format inside it."""
    formats = args.formats or ["svg"]
    out = args.output or ("demo-animation" if args.demo else "animation")
    suffix = {"lottie": ".json", "svg-anim": ".svg"}
    one = [f for f in formats if f != "svg"]
    if args.output and args.output.lower().endswith((".json", ".svg")):
        if len(set(formats)) != 1 or not one or not args.output.lower().endswith(
                suffix[one[0]]):
            raise UsageError(f"-o {args.output} names one file: give it with exactly one of "
                             f"--format lottie (a .json) or --format svg-anim (a .svg)")
        return None, {"lottie" if one[0] == "lottie" else "svg_anim": args.output}
    return out, {"lottie": "lottie" in one or None, "svg_anim": "svg-anim" in one or None}


def cmd_watch(args) -> int:
    """``stylekit watch``: :func:`stylekit.watch` until Ctrl-C (exit 0).  Prints the URL,
    then (unless ``-q``) one line per render on stderr: its time, or the style error."""
    from stylekit.live import watch
    if not args.style.strip():
        raise UsageError("--style needs a built-in style name or a .style file, got ''")
    if not 0 <= args.port <= 65535:
        raise UsageError(f"--port must be 0..65535, got {args.port}")

    def report(state):
        if state["error"]:
            print(state["error"], file=sys.stderr)
        else:
            total = state["timings"][-1][1]
            print(f"stylekit: render {state['version']}: {total:.2f} s", file=sys.stderr)
    try:
        w = watch(args.mesh, args.style, eye=args.eye, target=args.target, up=args.up,
                  fov=args.fov, size=args.size, lights=args.light or None,
                  overrides=_overrides(args.set), plugins=args.plugin,
                  weld=not args.no_weld, repair=not args.no_repair, port=args.port,
                  open_browser=args.open, on_render=None if args.quiet else report,
                  subdivide=args.subdivide, file_camera=args.file_camera)
    except OSError as exc:  # the port is taken
        raise UsageError(f"cannot listen on 127.0.0.1:{args.port}: "
                         f"{exc.strerror or exc}") from None
    print(f"stylekit: watching {args.style} and {args.mesh} at {w.url} (Ctrl-C stops)",
          flush=True)
    try:
        while True:
            time.sleep(0.2)
    except KeyboardInterrupt:
        pass
    w.stop()
    print("stylekit: stopped", file=sys.stderr)
    return int(ExitCode.OK)
