"""The one thread the offline agents measure in.

The agents' work is CPU-bound NumPy (occupancy maps, depth back-projection); it runs off the
event loop so that the search's simulator calls overlap with it. ``asyncio.to_thread`` ran it on
the loop's default executor: up to ``min(32, cpus + 4)`` threads, new ones for every
``asyncio.run`` (every ``solve_many``). glibc gives each thread that allocates its own malloc
arena and keeps the pages freed in it, so the driver's resident set grew with every question
solved, even the same eight solved again (docs/search.md, "Throughput and the driver's
memory"). One long-lived thread reuses the memory it freed. The work holds the GIL most of the
time, so more threads bought the driver little.

Questions solved concurrently queue for the thread; each call reports its time in the queue
(:func:`~pw_ray.agents.base.note_queued`), so that a question's agent seconds are its own work.
"""

from __future__ import annotations

import asyncio
import contextvars
import threading
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from typing import ParamSpec, TypeVar

from pw_ray.agents.base import note_queued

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
    ``asyncio.to_thread`` does); the wait before it starts is reported as queued time."""
    context = contextvars.copy_context()
    submitted = time.perf_counter()
    began: list[float] = []

    def call() -> T:
        began.append(time.perf_counter())
        return context.run(fn, *args, **kwargs)

    try:
        return await asyncio.get_running_loop().run_in_executor(_shared(), call)
    finally:
        # a call cancelled before it began waited until now
        note_queued((began[0] if began else time.perf_counter()) - submitted)
