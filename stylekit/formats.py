"""Output formats: the SVG a render makes, or that drawing as PNG or PDF (``--format``).

PNG and PDF are made by `CairoSVG <https://cairosvg.org>`_, an optional extra
(``pip install 'stylekit[formats]'``; it needs the cairo C library, ``libcairo2`` on
Debian): SVG output needs nothing beyond stylekit, so the extra stays optional, and a
PNG or PDF asked for without it is a one-line error naming the extra.

``scale`` multiplies the canvas: a 1024x768 px render at ``--scale 2`` is a 2048x1536 px
PNG, or a PDF page of 2048x1536 CSS px, that is 1536x1152 pt (CairoSVG maps 96 px to the
inch, one px to 0.75 pt). A PNG keeps the drawing's transparent background (a style's
background fill, if any, is part of the drawing). The SVG itself is never rescaled: it
is resolution-free, and its bytes stay those of the render (``--scale`` with SVG is
refused rather than ignored).

:func:`write_output` writes text or bytes atomically (a temporary file in the target's
folder, then a rename), as :func:`stylekit.io.output.write_atomic` does for text.
"""
from __future__ import annotations

import math
import os
import re

from stylekit.errors import BackendUnavailable, UsageError
from stylekit.io.output import OutputSet

#: Formats ``--format`` takes, the first the default.
FORMATS = ("svg", "png", "pdf")
#: Largest scale factor: a 1024 px canvas becomes at most 16384 px wide.
MAX_SCALE = 16.0


def check(fmt: str | None, scale: float | None) -> tuple:
    """``(format, scale)`` checked, with the defaults (``svg``, 1.0).

    :param fmt: ``svg``, ``png`` or ``pdf`` (any case), or None.
    :param scale: canvas factor, > 0 and <= :data:`MAX_SCALE`, or None.
    :raises UsageError: an unknown format, a bad scale, or a scale other than 1 for SVG.
    """
    fmt = "svg" if fmt is None else str(fmt).lower().lstrip(".")
    if fmt not in FORMATS:
        raise UsageError(f"unknown format '{fmt}' (supported: {', '.join(FORMATS)})")
    scale = 1.0 if scale is None else float(scale)
    if not (math.isfinite(scale) and 0 < scale <= MAX_SCALE):
        raise UsageError(f"scale must be a number in (0, {MAX_SCALE:g}], got {scale:g}")
    if fmt == "svg" and scale != 1.0:
        raise UsageError("--scale applies to png and pdf; an SVG has no pixel size to "
                         "scale (use --size)")
    return fmt, scale


def format_of(path, fmt: str | None) -> str | None:
    """The format for output ``path``: ``fmt`` when given, else the path's extension when
    it is one of :data:`FORMATS` (``a.png`` -> png), else None (the default, svg)."""
    if fmt is not None:
        return fmt
    ext = os.path.splitext(os.fspath(path))[1].lower().lstrip(".")
    return ext if ext in FORMATS else None


def available(fmt: str) -> None:
    """Check now that ``fmt`` can be written, before any render.

    :raises BackendUnavailable: PNG or PDF without CairoSVG (or without libcairo).
    """
    if fmt != "svg":
        _cairosvg(fmt)


def _cairosvg(fmt: str):
    try:
        import cairosvg
    except Exception as exc:  # noqa: BLE001 -- OSError when libcairo is missing
        why = "" if isinstance(exc, ImportError) else f" ({' '.join(str(exc).split())})"
        raise BackendUnavailable(f"--format {fmt} needs CairoSVG{why}: pip install "
                                 f"'stylekit[formats]' (and the cairo library, "
                                 f"libcairo2 on Debian)") from None
    return cairosvg


#: the SVG filter primitives CairoSVG draws (defs.py: feOffset, feBlend, feFlood); it
#: leaves out every other one, and so the effect of the filter using it
CAIRO_FILTERS = frozenset({"feOffset", "feBlend", "feFlood"})
_PRIMITIVE = re.compile(r"<(fe[A-Za-z]+)\b")


def dropped_filters(svg: str, fmt: str) -> str | None:
    """The warning for what ``fmt`` output leaves out of ``svg``: the SVG filter
    primitives CairoSVG cannot draw (a blur fill's feGaussianBlur, turbulence's
    feTurbulence and feDisplacementMap), or None (SVG, or nothing left out)."""
    if fmt == "svg":
        return None
    undrawn = sorted(set(_PRIMITIVE.findall(svg)) - CAIRO_FILTERS)
    if not undrawn:
        return None
    return (f"warning: --format {fmt} leaves out the SVG filters it cannot draw "
            f"({', '.join(undrawn)}): those fills are drawn without them; write SVG, or "
            f"draw a blur as feathered outlines (pattern blur(feather = 8))")


def convert(svg: str, fmt: str, scale: float = 1.0):
    """The drawing ``svg`` in ``fmt``: the same str for ``svg``, bytes for ``png``/``pdf``.

    :param scale: canvas factor (see the module docstring).  The PNG is the canvas size
        times ``scale``, rounded, px; the PDF page that many CSS px (0.75 pt each).
    :raises UsageError: see :func:`check`.
    :raises BackendUnavailable: see :func:`available`.
    """
    fmt, scale = check(fmt, scale)
    if fmt == "svg":
        return svg
    cairosvg = _cairosvg(fmt)
    data = svg.encode("utf-8")
    if fmt == "png":
        return cairosvg.svg2png(bytestring=data, scale=scale)
    return cairosvg.svg2pdf(bytestring=data, scale=scale)


def write_output(path, data) -> None:
    """Write ``data`` (str: UTF-8 text, bytes: as is) to ``path`` atomically: a temporary
    file ``.NAME.<random>.tmp`` in the target's folder, then a rename; a symlink's target
    is replaced, a character device or FIFO (``/dev/stdout``) written in place (one
    :class:`~stylekit.io.output.OutputSet`).

    :raises OutputError: no such folder, a directory, or the file cannot be written.
    """
    with OutputSet() as out:
        handle = out.add(path)
        out.commit({handle: data})
