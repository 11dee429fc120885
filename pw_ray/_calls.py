"""What the client's public calls share: argument checks with clear errors, and running a
coroutine from synchronous code whether or not an event loop is already running (Jupyter)."""

from __future__ import annotations

import asyncio
import contextlib
import threading
from collections.abc import Coroutine, Iterable
from typing import Any, TypeVar, get_args

from pw_ray.config import MethodName, SearchConfig
from pw_ray.errors import ConfigError, TaskError
from pw_ray.tasks.records import TaskRecord

T = TypeVar("T")


def run_sync(coro: Coroutine[Any, Any, T]) -> T:
    """Run ``coro`` to completion and return its result.

    Without a running event loop this is ``asyncio.run``. Inside one (a Jupyter cell, an async
    application) that loop cannot be blocked into running it, so the coroutine runs on a private
    loop in a helper thread while the caller waits. An interrupt of the wait (Jupyter's
    "interrupt kernel" raises KeyboardInterrupt in the caller's thread) cancels the coroutine and
    waits for its cleanup, as ``asyncio.run`` does, so no work goes on behind the caller's back;
    a second interrupt stops waiting for the cleanup, never the cancellation itself.
    """
    try:
        asyncio.get_running_loop()
    except RuntimeError:
        return asyncio.run(coro)
    box: dict[str, Any] = {}
    finished, cancelled = threading.Event(), threading.Event()

    async def tracked() -> T:
        box["running"] = (asyncio.get_running_loop(), asyncio.current_task())
        if cancelled.is_set():  # interrupted before the caller could see this loop
            coro.close()
            raise asyncio.CancelledError
        return await coro

    def main() -> None:
        try:
            box["result"] = asyncio.run(tracked())
        except BaseException as exc:  # handed to the caller's thread below
            box["error"] = exc
        finally:
            finished.set()

    def cancel() -> None:
        # the flag first: either the helper sees it when it starts, or its loop is in the box now
        cancelled.set()
        running = box.get("running")
        if running is not None:
            loop, task = running
            with contextlib.suppress(RuntimeError):  # the loop closed meanwhile: nothing to cancel
                loop.call_soon_threadsafe(task.cancel)

    # Events, not Thread.join: Python 3.11's join, interrupted, marks a running thread stopped
    # (bpo-45274's fix), so a second join would not wait for the cleanup
    thread = threading.Thread(target=main, name="pw-ray-solve", daemon=True)
    try:
        thread.start()
        finished.wait()
    except BaseException:
        cancel()
        if thread.ident is None:  # it never started (cannot start a thread, or interrupted first)
            coro.close()
        else:
            finished.wait()
        raise
    if "error" in box:
        raise box["error"]
    result: T = box["result"]
    return result


def check_task(task: object, where: str) -> TaskRecord:
    if isinstance(task, TaskRecord):
        return task
    hint = (
        "; a raw record becomes one with pw_ray.tasks.TaskRecord.from_record(record, where), a file with "
        "pw_ray.load_tasks(path)"
        if isinstance(task, dict)
        else ""
    )
    raise TaskError(
        f"{where} takes a TaskRecord (e.g. pw_ray.load_tasks('builtin')[0]), got {type(task).__name__} "
        f"{task!r:.60}{hint}"
    )


def check_tasks(tasks: object, where: str) -> list[TaskRecord]:
    if isinstance(tasks, TaskRecord):
        raise TaskError(f"{where} takes a list of TaskRecords, got one TaskRecord (use solve() for one)")
    if isinstance(tasks, (str, bytes, dict)) or not isinstance(tasks, Iterable):
        raise TaskError(f"{where} takes a list of TaskRecords, got {type(tasks).__name__}")
    return [check_task(t, f"{where} item {i}") for i, t in enumerate(tasks)]


def check_options(method: object, search: object, agents: object, where: str) -> None:
    if method is not None and not isinstance(method, str):
        names = ", ".join(get_args(MethodName))
        raise ConfigError(f"{where}: method must be a string ({names}), got {method!r}")
    if search is not None and not isinstance(search, SearchConfig):
        raise ConfigError(f"{where}: search must be a pw_ray.config.SearchConfig, got {type(search).__name__}")
    if agents is not None and not isinstance(agents, str):
        raise ConfigError(f"{where}: agents must be a backend name (offline, vlm or a preset), got {agents!r}")
