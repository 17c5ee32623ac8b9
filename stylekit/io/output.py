"""Writing output files: checked before the work, committed only when all of it succeeded.

A run's outputs (the SVG, the ``--dump`` JSON) form one :class:`OutputSet`.  Adding a path
checks it at once -- the folder exists and is writable, the name is legal, it is not a
directory -- and, for a regular file (or a new one), creates the temporary file next to it
that the text will go to.  :meth:`OutputSet.commit` writes every text to its temporary
file first and only then renames them into place (``os.replace`` within one folder is
atomic on POSIX and Windows), so a run that fails or is interrupted at any point before
leaves every existing file as it was and no temporary file behind.

What a path names decides how it is written:

* a regular file, or nothing: a temporary file in the same folder, renamed over it;
* a symbolic link: followed, and its final target written as above (the link stays);
* a character device or a FIFO (``/dev/null``, a named pipe): opened and written in
  place -- a rename would replace the device node or the pipe with a plain file;
* anything else (a directory, a block device, a socket): an :class:`OutputError`.
"""
from __future__ import annotations

import os
import stat
import tempfile
from dataclasses import dataclass

from stylekit.errors import OutputError

#: At most this many characters of the target's name go into its temporary file's name
#: (``.NAME.<random>.tmp``): a legal 250-character name must not become an illegal one.
TEMP_NAME_CHARS = 32


def _reason(exc: OSError) -> str:
    return exc.strerror or str(exc)


@dataclass
class _Pending:
    """One checked output: where it goes, how, and (for a rename) its temporary file."""

    path: str  # as the user gave it: what messages name
    target: str  # the file finally written (a symlink's target)
    stream: bool  # write in place (character device, FIFO) rather than rename
    tmp: str | None = None
    mode: int = 0o644


class OutputSet:
    """The outputs of one run; use as a context manager.

    >>> with OutputSet() as out:          # doctest: +SKIP
    ...     svg = out.add("a.svg")          # checked now: folder, name, kind of file
    ...     text = render()                 # the long part; an error here writes nothing
    ...     out.commit({svg: text})         # all written, then all renamed into place

    Leaving the ``with`` block without a commit (an exception, Ctrl-C) removes the
    temporary files and touches nothing else.
    """

    def __init__(self):
        self._items: list[_Pending] = []

    def __enter__(self) -> "OutputSet":
        return self

    def __exit__(self, *exc) -> None:
        self.abort()

    def add(self, path) -> int:
        """Check ``path`` (str or path-like) as an output and reserve it.

        :returns: a handle for :meth:`commit`.
        :raises OutputError: empty name, a directory, a missing or unwritable folder, an
            illegal name, a file that is read-only or of a kind that cannot be written.
        """
        item = _check(os.fspath(path))
        for other in self._items:
            if os.path.normcase(os.path.abspath(other.target)) == \
                    os.path.normcase(os.path.abspath(item.target)):
                same = "" if other.path == item.path else f" (as {other.path})"
                raise OutputError(f"{item.path}: named as two outputs{same}: one would "
                                  f"overwrite the other")
        if not item.stream:
            item.tmp = _make_temp(item)
        self._items.append(item)
        return len(self._items) - 1

    def commit(self, texts: dict) -> None:
        """Write ``texts`` (handle -> str, UTF-8 with ``\\n`` line ends, or bytes, as they
        are: a PNG, a PDF): every temporary file first, then every rename, then the
        streams.

        :raises OutputError: a write or rename failed; nothing was renamed then (unless a
            rename itself failed after others succeeded, which a folder that accepted
            the temporary file makes very unlikely).
        """
        try:
            for i, item in enumerate(self._items):
                if not item.stream:
                    _fill(item, texts[i])
            for item in self._items:
                if not item.stream:
                    try:
                        os.replace(item.tmp, item.target)
                    except OSError as exc:
                        raise OutputError(f"{item.path}: cannot write: {_reason(exc)}") \
                            from exc
                    item.tmp = None
            for i, item in enumerate(self._items):
                if item.stream:
                    _stream(item, texts[i])
        finally:
            self.abort()

    def abort(self) -> None:
        """Remove every temporary file not yet renamed (safe to call more than once)."""
        for item in self._items:
            if item.tmp is not None:
                try:
                    os.unlink(item.tmp)
                except OSError:
                    pass
                item.tmp = None


def _check(path: str) -> _Pending:
    """What writing ``path`` means (see the module docstring), checked without writing."""
    if not path:
        raise OutputError("'': an output needs a file name")
    if path.endswith(os.sep) or (os.altsep and path.endswith(os.altsep)):
        raise OutputError(f"{path}: is a folder name (ends with '{path[-1]}'), not a file")
    try:
        st = os.stat(path)  # follows symbolic links
    except FileNotFoundError:
        st = None
    except OSError as exc:  # a name too long, a symlink loop, no permission to look
        raise OutputError(f"{path}: cannot write: {_reason(exc)}") from exc
    if st is not None and (stat.S_ISCHR(st.st_mode) or stat.S_ISFIFO(st.st_mode)):
        if not os.access(path, os.W_OK):
            raise OutputError(f"{path}: cannot write: permission denied")
        return _Pending(path, path, stream=True)
    if st is not None and stat.S_ISDIR(st.st_mode):
        raise OutputError(f"{path}: is a directory, not a file")
    if st is not None and not stat.S_ISREG(st.st_mode):
        kind = "a block device" if stat.S_ISBLK(st.st_mode) else \
            "a socket" if stat.S_ISSOCK(st.st_mode) else "not a regular file"
        raise OutputError(f"{path}: is {kind}; refusing to write")
    # a symlink (or a chain of them, or a dangling one) is replaced at its target
    target = os.path.realpath(path) if os.path.islink(path) else path
    folder = os.path.dirname(target) or "."
    if not os.path.isdir(folder):
        raise OutputError(f"{path}: folder {folder} does not exist")
    if st is not None and not os.access(target, os.W_OK):
        raise OutputError(f"{path}: cannot write: the file is read-only")
    if st is not None:
        mode = stat.S_IMODE(st.st_mode)  # replacing a file keeps its permissions
    else:
        umask = os.umask(0)
        os.umask(umask)
        mode = 0o666 & ~umask
    return _Pending(path, target, stream=False, mode=mode)


def _make_temp(item: _Pending) -> str:
    """Create the (empty) temporary file next to the target: the real test that the
    folder is writable, made before any work."""
    folder = os.path.dirname(item.target) or "."
    name = os.path.basename(item.target)
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{name[:TEMP_NAME_CHARS]}.", suffix=".tmp",
                                   dir=folder)
        os.close(fd)
    except OSError as exc:
        raise OutputError(f"{item.path}: cannot write: cannot create a file in {folder}: "
                          f"{_reason(exc)}") from exc
    return tmp


def _write(path: str, data) -> None:
    """``data``: str (UTF-8, ``\\n`` line ends) or bytes (as they are)."""
    if isinstance(data, bytes):
        with open(path, "wb") as fh:
            fh.write(data)
    else:
        with open(path, "w", encoding="utf-8", newline="\n") as fh:
            fh.write(data)


def _fill(item: _Pending, data) -> None:
    try:
        _write(item.tmp, data)
        os.chmod(item.tmp, item.mode)  # mkstemp makes 0600
    except OSError as exc:
        raise OutputError(f"{item.path}: cannot write: {_reason(exc)}") from exc


def _stream(item: _Pending, data) -> None:
    try:
        _write(item.target, data)
    except OSError as exc:
        raise OutputError(f"{item.path}: cannot write: {_reason(exc)}") from exc


def write_atomic(path, text: str) -> None:
    """Write ``text`` (UTF-8, ``\\n`` line ends) to ``path``: one :class:`OutputSet`, so a
    regular file is replaced through a temporary file in its folder and a rename, a
    symlink's target is written that way, a character device or FIFO is written in place.

    :param path: str or path-like; ``-`` is an ordinary file name here (stdout is the CLI's
        business).
    :raises OutputError: the folder does not exist or the file cannot be written.
    """
    with OutputSet() as out:
        handle = out.add(path)
        out.commit({handle: text})

