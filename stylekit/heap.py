"""Process heap settings for big renders (glibc only; a no-op elsewhere).

glibc's malloc raises its mmap threshold every time a large block is freed (up to 32 MiB),
so after the first few big temporaries numpy's arrays come from the heap, and freed heap
memory is kept, fragmented, instead of returned: a default render of a 1.2M-face mesh
then peaks at 1.06 GB resident where its live arrays stay near 0.6 GB.  Fixed settings
keep every array of 8 MiB or more in its own mapping, given back the moment it is freed,
and let the heap keep up to 64 MiB free at its top for the many smaller arrays to reuse
(a 1 MiB threshold gave 0.58 GB but twice the page faults: face000 with every contour
kind spent 0.97 s in the kernel instead of 0.43 s).
"""
from __future__ import annotations

import ctypes
import ctypes.util
import sys

#: Blocks of at least this many bytes get their own mapping (mallopt's M_MMAP_THRESHOLD).
MMAP_THRESHOLD = 8 << 20
#: Free memory at the heap's top kept for reuse, bytes (mallopt's M_TRIM_THRESHOLD).
TRIM_THRESHOLD = 64 << 20
_M_TRIM_THRESHOLD, _M_MMAP_THRESHOLD = -1, -3  # from glibc's malloc.h


def return_freed_arrays() -> bool:
    """Fix glibc's mmap and trim thresholds (:data:`MMAP_THRESHOLD`,
    :data:`TRIM_THRESHOLD`, bytes) for this process, so freed large arrays go back to
    the system at once (peak resident memory follows the live arrays).  Process-wide,
    so the command calls it, not the library.

    :returns: True when they were set (Linux with glibc), else False.
    """
    if not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
        return bool(libc.mallopt(_M_MMAP_THRESHOLD, MMAP_THRESHOLD)) and \
            bool(libc.mallopt(_M_TRIM_THRESHOLD, TRIM_THRESHOLD))
    except (OSError, AttributeError):  # not glibc (musl has no mallopt)
        return False
