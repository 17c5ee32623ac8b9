"""Process heap settings for big renders (glibc only; a no-op elsewhere).

glibc's malloc raises its mmap threshold every time a large block is freed (up to 32 MiB),
so after the first few big temporaries numpy's arrays come from the heap, and freed heap
memory is kept, fragmented, instead of returned: a render of a 1.2M-face mesh then peaks
at 1.06 GB resident where its live arrays never pass 0.8 GB.  A fixed threshold keeps
every array of 1 MiB or more in its own mapping, given back the moment it is freed.
"""
from __future__ import annotations

import ctypes
import ctypes.util
import sys

#: Blocks of at least this many bytes get their own mapping (mallopt's M_MMAP_THRESHOLD).
MMAP_THRESHOLD = 1 << 20
_M_MMAP_THRESHOLD = -3  # from glibc's malloc.h


def return_freed_arrays() -> bool:
    """Fix glibc's mmap threshold at :data:`MMAP_THRESHOLD` bytes for this process, so
    freed large arrays go back to the system at once (peak resident memory follows the
    live arrays).  Process-wide, so the command calls it, not the library.

    :returns: True when it was set (Linux with glibc), else False.
    """
    if not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
        return bool(libc.mallopt(_M_MMAP_THRESHOLD, MMAP_THRESHOLD))
    except (OSError, AttributeError):  # not glibc (musl has no mallopt)
        return False
