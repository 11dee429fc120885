"""Giving the driver's freed heap back to the operating system.

glibc's malloc keeps pages that Python and NumPy have freed inside its arenas and returns only a
free top of a heap; a search's transient arrays (depth images, occupancy maps, decoded
observations) free memory in the middle, so the driver's resident set stays at the high-water
mark of the heaviest question so far, about 125 MiB above what it holds between questions on the
built-in suite (docs/search.md, "Throughput and the driver's memory"). ``malloc_trim(0)`` hands
every arena's free pages back (glibc >= 2.8: from the middle of a heap too, by ``madvise``).
Elsewhere (macOS, musl without it) there is nothing to call and nothing is done.
"""

from __future__ import annotations

import ctypes
from collections.abc import Callable


def _find_malloc_trim() -> Callable[[int], int] | None:
    try:
        process = ctypes.CDLL(None)  # the C library this process already runs on
    except OSError:
        return None
    trim = getattr(process, "malloc_trim", None)
    if trim is None:
        return None
    trim.argtypes = [ctypes.c_size_t]
    trim.restype = ctypes.c_int
    return trim


_malloc_trim = _find_malloc_trim()


def release_freed_heap() -> bool:
    """Return the heap pages already freed to the operating system; True where that is possible
    here (glibc), whether or not there was anything to return."""
    if _malloc_trim is None:
        return False
    _malloc_trim(0)
    return True
