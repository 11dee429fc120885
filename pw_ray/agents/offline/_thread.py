"""The one thread the offline agents measure in.

The agents' work is CPU-bound NumPy (occupancy maps, depth back-projection); it runs off the
event loop so that the search's simulator calls overlap with it. ``asyncio.to_thread`` ran it on
the loop's default executor: up to ``min(32, cpus + 4)`` threads, new ones for every
``asyncio.run`` (every ``solve_many``). glibc gives each thread that allocates its own malloc
arena and keeps the pages freed in it, so the driver's resident set grew with every question
solved, even the same eight solved again (docs/search.md, "Throughput and the driver's
memory"). One long-lived thread reuses the memory it freed. The work holds the GIL most of the
time, so more threads bought the driver little.
"""

from __future__ import annotations

import asyncio
import contextvars
import functools
import threading
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from typing import ParamSpec, TypeVar

P = ParamSpec("P")
T = TypeVar("T")

_lock = threading.Lock()
_executor: ThreadPoolExecutor | None = None


def _shared() -> ThreadPoolExecutor:
    global _executor
    with _lock:
        if _executor is None:
            _executor = ThreadPoolExecutor(max_workers=1, thread_name_prefix="pw-ray-offline")
        return _executor


async def measure(fn: Callable[P, T], /, *args: P.args, **kwargs: P.kwargs) -> T:
    """``fn(*args, **kwargs)`` on the offline agents' thread, in the caller's context (as
    ``asyncio.to_thread`` does)."""
    call = functools.partial(contextvars.copy_context().run, fn, *args, **kwargs)
    return await asyncio.get_running_loop().run_in_executor(_shared(), call)
