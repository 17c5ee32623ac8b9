"""The ``stylekit`` command: argument parsing (``stylekit.cli.parser``), the commands
(``stylekit.cli.commands``), output and error reporting only; the work is
:mod:`stylekit.api`'s (``stylekit render`` is :func:`stylekit.api.render_scene`).

Library errors (:class:`~stylekit.errors.StylekitError`) become one ``stylekit: error:``
line on stderr and the exit code of :class:`~stylekit.errors.ExitCode`; ``--debug``
shows the traceback instead.  Argument errors are one line too (exit 2), Ctrl-C is
``stylekit: interrupted`` (exit 130), and a Python warning that escapes the library (a
numpy ``RuntimeWarning`` is a bug) is one ``stylekit: warning:`` line, never numpy's own
two.  Modules are imported lazily so that start-up stays short.
"""
from __future__ import annotations

import os
import sys
import warnings
from pathlib import Path

from stylekit.cli.commands import (cmd_animate, cmd_batch, cmd_check, cmd_plugins,
                                   cmd_render, cmd_styles, cmd_watch, load_scene)
from stylekit.cli.parser import ArgumentError, build_parser, join_negative_vectors
from stylekit.errors import ExitCode, StylekitError

__all__ = ["build_parser", "load_scene", "main"]

#: Exit code after Ctrl-C: 128 + SIGINT, as shells report it.
INTERRUPTED = 130


def main(argv=None) -> int:
    """Entry point of the ``stylekit`` console script; returns the exit code."""
    debug = False
    from stylekit.heap import return_freed_arrays
    return_freed_arrays()  # peak memory follows the live arrays (see stylekit.heap)
    try:
        argv = join_negative_vectors(list(sys.argv[1:] if argv is None else argv))
        debug = "--debug" in argv
        parser = build_parser()
        try:
            args = parser.parse_args(argv)
        except ArgumentError as exc:
            print(f"stylekit: error: {exc}", file=sys.stderr)
            return int(ExitCode.USAGE_ERROR)
        debug = getattr(args, "debug", False)  # the bare command has no --debug
        if args.command is None:
            print("stylekit: error: missing COMMAND (render, animate, batch, watch, check, styles "
                  "or plugins; see 'stylekit --help')", file=sys.stderr)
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
        from stylekit.errors import PluginFailed, report_text
        # a positioned style error already reads "FILE:LINE:COL: error: ..."
        text = report_text(exc)
        if isinstance(exc, PluginFailed):  # the plugin's traceback is one flag away
            text += " (run with --debug for the traceback)"
        print(text, file=sys.stderr)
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
    if args.command == "watch":
        return cmd_watch(args)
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


