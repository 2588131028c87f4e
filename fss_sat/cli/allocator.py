"""The `fss-sat` process keeps the heap memory it frees, for reuse (glibc only).

The BFS behind the co-occurrence rule, and the other numpy stages, allocate and free arrays of
megabytes every layer. glibc hands each one fresh pages from the kernel (mmap past a
threshold, heap trimming below it), and a fresh process pays a zero-filled page fault per
4 KiB each time: optical-telegraphs' BFS takes 0.45 s cold in a new process against 0.31 s
once the pages are reused. Raising the mmap threshold to its maximum (32 MiB) and the trim
threshold to 1 GiB lets freed blocks be reused in place, so the cold run costs what a warm
one does (0.32 s). Only the command line does this, for its own short-lived process; importing
fss_sat never changes the allocator. Elsewhere (no glibc) it does nothing.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import sys

_M_TRIM_THRESHOLD = -1
_M_MMAP_THRESHOLD = -3


def keep_freed_memory() -> bool:
    """Tune glibc's malloc for this process (see the module docstring); whether it applied."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
        mallopt = libc.mallopt
    except (OSError, AttributeError):  # musl or another libc without mallopt
        return False
    return bool(mallopt(_M_MMAP_THRESHOLD, 32 << 20)) and bool(mallopt(_M_TRIM_THRESHOLD, 1 << 30))
