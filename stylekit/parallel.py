"""How many threads stylekit may use: the CPU count, or ``STYLEKIT_THREADS``.

Threads help where the work runs in native code that releases the GIL (Embree's ray
traversal, pymeshlab's filters, large numpy operations).  ``STYLEKIT_THREADS=1`` turns
all of it off; results are the same either way.
"""
from __future__ import annotations

import os


def workers() -> int:
    """Threads to use, >= 1 (``STYLEKIT_THREADS`` if set to a positive integer)."""
    env = os.environ.get("STYLEKIT_THREADS", "").strip()
    if env.isdigit() and int(env) > 0:
        return min(int(env), 64)
    return max(1, min(8, os.cpu_count() or 1))
