"""One exception hierarchy and one exit-code table for the whole of stylekit.

The library raises these; only :mod:`stylekit.cli` turns them into a one-line message
and an exit code. Nothing in the library prints or calls ``sys.exit``.
"""
from __future__ import annotations

from enum import IntEnum


class ExitCode(IntEnum):
    """Process exit codes of the ``stylekit`` command (documented in docs/cli.md)."""

    OK = 0
    RENDER_FAILED = 1  #: a stage failed on valid input
    USAGE_ERROR = 2  #: bad command-line arguments (argparse uses 2 as well)
    INPUT_ERROR = 3  #: a mesh file is missing, unreadable or invalid
    STYLE_ERROR = 4  #: the style names an unknown algorithm or a bad parameter
    PLUGIN_ERROR = 5  #: a plugin failed to load and the style needs it
    PARTIAL_BATCH = 6  #: a batch finished, but some models failed
    OUTPUT_ERROR = 7  #: the output file could not be written


class StylekitError(Exception):
    """Base of every error stylekit reports to a user."""

    exit_code = ExitCode.RENDER_FAILED


class UsageError(StylekitError):
    """A command-line value is malformed (a vector, a size, a camera)."""

    exit_code = ExitCode.USAGE_ERROR


class MeshError(StylekitError):
    """A mesh file cannot be used; the message names the file and the problem."""

    exit_code = ExitCode.INPUT_ERROR

    def __init__(self, path, problem: str):
        self.path = str(path)
        self.problem = problem
        super().__init__(f"{self.path}: {problem}")

    def __reduce__(self):
        # Exception pickling re-calls the class with self.args (the one message): give the
        # constructor's own arguments, so errors cross process boundaries (render jobs)
        return (type(self), (self.path, self.problem), self.__dict__)


class StyleError(StylekitError):
    """A style names something that does not exist or gives a parameter a bad value.

    With a ``loc`` (a :class:`stylekit.dsl.ast.Loc`) the message reads
    ``FILE:LINE:COL: error: MESSAGE``, then the whole source line, a caret under the span,
    and an optional ``hint:`` line.
    """

    exit_code = ExitCode.STYLE_ERROR

    def __init__(self, message: str, loc=None, hint: str | None = None, source: str | None = None):
        self.message, self.loc, self.hint, self.source = message, loc, hint, source
        super().__init__(message)

    def __reduce__(self):
        # see MeshError.__reduce__: keep loc, hint and source across pickling
        return (type(self), (self.message, self.loc, self.hint, self.source), self.__dict__)

    #: further independent errors found in the same style (other layers), shown after this
    also: tuple = ()

    def with_source(self, sources: dict) -> "StyleError":
        """Attach the text of the file the location points into (for the caret line)."""
        if self.loc is not None and self.source is None:
            self.source = sources.get(self.loc.file)
        for other in self.also:
            other.with_source(sources)
        return self

    def __str__(self) -> str:
        if self.loc is None:
            return self.message
        loc = self.loc
        out = f"{loc.file}:{loc.line}:{loc.col}: error: {self.message}"
        lines = (self.source or "").splitlines()
        if 1 <= loc.line <= len(lines):
            src = lines[loc.line - 1].expandtabs(1)
            end = loc.end_col if loc.end_line == loc.line and loc.end_col > loc.col \
                else loc.col + 1
            out += f"\n    {src}\n    {' ' * (loc.col - 1)}{'^' * max(1, end - loc.col)}"
        if self.hint:
            out += f"\n  hint: {self.hint}"
        for other in self.also:
            out += f"\n{other}"
        return out


class MissingLight(StyleError):
    """A style's contour generator needs a light, and neither the scene (``--light``) nor
    the style (``light from ...``) gives one: a usage error, at the style's line."""

    exit_code = ExitCode.USAGE_ERROR


class StyleSyntaxError(StyleError):
    """The style text does not parse."""


class PluginError(StylekitError):
    """A plugin could not be loaded or registered something invalid."""

    exit_code = ExitCode.PLUGIN_ERROR


class PluginFailed(PluginError):
    """A plugin's algorithm raised an exception while rendering; the message names the
    plugin, the algorithm and the stage.  Exit code PLUGIN_ERROR (5), like every other
    fault of a plugin: the input was fine and stylekit itself did not fail (a built-in
    algorithm's exception stays an internal error, exit 1).  The plugin's own exception,
    with its traceback, is ``__cause__`` (the CLI shows it with ``--debug``, and says so)."""


class BackendUnavailable(StylekitError):
    """An optional backend (for example embree) is not installed."""

    exit_code = ExitCode.RENDER_FAILED


class OutputError(StylekitError):
    """An output file could not be written."""

    exit_code = ExitCode.OUTPUT_ERROR


def report_text(exc: StylekitError) -> str:
    """What ``stylekit`` prints for ``exc`` on stderr: ``stylekit: error: MESSAGE``, or for a
    positioned style error ``stylekit: FILE:LINE:COL: error: MESSAGE`` with the source line
    and a caret under the span (``stylekit watch`` shows the same text on its page)."""
    positioned = isinstance(exc, StyleError) and exc.loc is not None
    return f"stylekit: {exc}" if positioned else f"stylekit: error: {exc}"
