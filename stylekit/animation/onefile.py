"""The one-file outputs of :func:`stylekit.animate`: a Lottie JSON
(:mod:`~stylekit.animation.lottie`) and an animated SVG
(:mod:`~stylekit.animation.svganim`), made from every frame's drawing
(:mod:`~stylekit.animation.tracks`).

Their paths are checked before the first frame is rendered and the files are written
(atomically) after the last, so a failed run leaves none behind.
"""
from __future__ import annotations

from pathlib import Path

from stylekit.animation.tracks import result_items, timeline
from stylekit.errors import UsageError

#: the file each format is written to inside the output folder when given as True
DEFAULT_NAMES = {"lottie": "animation.json", "svg-anim": "animation.svg"}
#: the name ending each format's file must have
SUFFIXES = {"lottie": ".json", "svg-anim": ".svg"}


def one_file_paths(out: Path | None, lottie, svg_anim) -> dict:
    """``{format: Path}`` of the one-file outputs asked for: each of ``lottie`` and
    ``svg_anim`` is None/False (not written), True (``OUT/animation.json`` /
    ``OUT/animation.svg``; needs the output folder ``out``) or a path.

    :raises UsageError: True without an output folder, a path with the wrong suffix.
    """
    paths = {}
    for fmt, value in (("lottie", lottie), ("svg-anim", svg_anim)):
        if value is None or value is False:
            continue
        if value is True:
            if out is None:
                raise UsageError(f"{fmt}=True writes into the output folder; give out_dir "
                                 f"or a path for the {fmt} file")
            paths[fmt] = out / DEFAULT_NAMES[fmt]
            continue
        path = Path(value)
        if path.suffix.lower() != SUFFIXES[fmt]:
            raise UsageError(f"{path}: a {fmt} file must end in {SUFFIXES[fmt]}")
        paths[fmt] = path
    return paths


def one_file_writer(out: Path | None, lottie, svg_anim, size: tuple, fps: float):
    """The :class:`OneFileWriter` of :func:`stylekit.animate`'s ``lottie`` and ``svg_anim``
    (see :func:`one_file_paths`), its paths checked, or None when neither is asked for.

    :raises UsageError: no output folder and no one-file path, or a bad path.
    """
    paths = one_file_paths(out, lottie, svg_anim)
    if out is None and not paths:
        raise UsageError("out_dir=None writes no frame folder: give a lottie or svg_anim "
                         "path")
    check_paths(paths)
    return OneFileWriter(paths, size, fps, "stylekit animation") if paths else None


class OneFileWriter:
    """Collects each rendered frame's drawing (:meth:`add`) and writes the one-file
    outputs at the end (:meth:`write`); :attr:`warnings` says what they cannot draw."""

    def __init__(self, paths: dict, size: tuple, fps: float, title: str):
        self.paths, self.size, self.fps, self.title = paths, tuple(size), fps, title
        self.frames: list = []
        self.dropped: set = set()

    def add(self, result) -> None:
        """One frame's :class:`~stylekit.pipeline.FrameResult`, its drawing reduced at
        once (the drawings themselves are not kept)."""
        items, dropped = result_items(result)
        self.frames.append(items)
        self.dropped |= dropped

    def texts(self) -> tuple:
        """``({Path: text}, warnings)`` of every one-file output."""
        from stylekit.animation.lottie import lottie_json
        from stylekit.animation.svganim import svg_animation
        tl = timeline(self.frames, self.size, self.fps, self.dropped)
        writers = {"lottie": lottie_json, "svg-anim": svg_animation}
        return {path: writers[fmt](tl, self.title) for fmt, path in self.paths.items()}, \
            tl.warnings

    def write(self) -> tuple:
        """Write every output atomically: ``({format: Path}, warnings)``."""
        from stylekit.io.output import OutputSet
        texts, warnings = self.texts()
        with OutputSet() as out:
            handles = {out.add(p): t for p, t in texts.items()}
            out.commit(handles)
        return dict(self.paths), warnings


def check_paths(paths: dict) -> None:
    """Check (before any work) that every one-file output can be written."""
    from stylekit.io.output import OutputSet
    with OutputSet() as probe:
        for p in paths.values():
            probe.add(p)
