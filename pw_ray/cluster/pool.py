"""A pool of simulator actors with bounded in-flight work, scene affinity and failover.

Like Ray's ``ActorPool``, dead actors leave the pool; here they are also replaced, and the
batch they held is resubmitted to a healthy actor, so nothing is lost or done twice in the
results. Every wait has a timeout: a call that exceeds ``call_timeout_s`` counts as its actor's
failure. The retry prefers another actor but may take the replacement (with one actor it must).

An exception raised inside an actor (a :class:`~pw_ray.errors.PwRayError` such as an MJCF that
does not compile) is not a failure of the actor: it reaches the caller as its own class with its
own message, without Ray's remote traceback.
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
import sys
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import ray
from ray.exceptions import GetTimeoutError, RayActorError, RayTaskError

from pw_ray.cluster.actor import SimulatorActor
from pw_ray.config import PoolConfig, WorldConfig
from pw_ray.errors import PoolError, PwRayError, UnknownTaskKey, one_line
from pw_ray.search.interfaces import Pair
from pw_ray.tasks.records import TaskRecord
from pw_ray.world.observation import Needs
from pw_ray.world.transition import Transition

log = logging.getLogger(__name__)

try:  # newer Ray versions raise these for an unreachable or lost actor
    from ray.exceptions import ActorUnavailableError, ObjectLostError

    _ACTOR_FAILURES: tuple[type[BaseException], ...] = (
        RayActorError,
        ActorUnavailableError,
        ObjectLostError,
        GetTimeoutError,
        asyncio.TimeoutError,
    )
except ImportError:  # pragma: no cover - older Ray
    _ACTOR_FAILURES = (RayActorError, GetTimeoutError, asyncio.TimeoutError)


__all__ = ["PoolError", "SimulatorPool", "remote_cause"]


def remote_cause(exc: BaseException) -> BaseException:
    """The exception a Ray task raised, without Ray's wrapper and its remote traceback text.

    ``RayTaskError.as_instanceof_cause()`` keeps the cause's class but its message is the whole
    remote traceback (with terminal colour codes); the cause itself carries only its own message.
    """
    while isinstance(exc, RayTaskError) and isinstance(exc.cause, BaseException):
        exc = exc.cause
    return exc


async def _wait(condition: asyncio.Condition, timeout: float) -> None:
    """``condition.wait()`` with a timeout, in the calling task.

    ``asyncio.wait_for`` runs the wait in a second task; a cancellation (Ctrl-C) that lands while
    that task is being cancelled returns before it has taken the lock back, and leaving
    ``async with condition`` then fails with "RuntimeError: Lock is not acquired".
    """
    if sys.version_info >= (3, 11):
        async with asyncio.timeout(timeout):
            await condition.wait()
    else:  # pragma: no cover - Python 3.10 has no asyncio.timeout
        await asyncio.wait_for(condition.wait(), timeout)


@dataclass(eq=False)
class _Slot:
    index: int
    handle: Any
    keys: set[str] = field(default_factory=set)
    in_flight: int = 0
    generation: int = 0


class SimulatorPool:
    """N simulator actors shared by every question of a run."""

    def __init__(self, config: PoolConfig, world: WorldConfig) -> None:
        if not ray.is_initialized():
            raise PoolError("Ray is not initialized: call ray.init() (or use pw_ray.ParallelWorld, which does)")
        self.config = config
        self.world = world
        self._remote: Any = ray.remote(SimulatorActor)
        self._slots = [_Slot(i, self._spawn()) for i in range(config.actors)]
        self._loop: asyncio.AbstractEventLoop | None = None
        self._capacity: asyncio.Condition | None = None
        self.calls_started = 0
        self.replaced = 0

    def _spawn(self) -> Any:
        # one CPU and one thread per actor: MuJoCo's renderer is bound to its thread
        env = {"LP_NUM_THREADS": str(self.config.render_threads)} if self.config.render_threads else {}
        return self._remote.options(
            num_cpus=1, max_concurrency=1, max_restarts=0, runtime_env={"env_vars": env} if env else None
        ).remote(self.world)

    @property
    def handles(self) -> list[Any]:
        return [s.handle for s in self._slots]

    def _condition(self) -> asyncio.Condition:
        loop = asyncio.get_running_loop()
        if self._capacity is None or self._loop is not loop:  # asyncio primitives belong to one loop
            self._loop, self._capacity = loop, asyncio.Condition()
            for slot in self._slots:
                slot.in_flight = 0
        return self._capacity

    def _pick(self, key: str, avoid: _Slot | None) -> _Slot | None:
        free = [s for s in self._slots if s.in_flight < self.config.max_in_flight]
        if not free:
            return None
        # after a failure another actor first (the replacement still has to start), but the
        # replacement when it is the only one free; then scene affinity (no re-compiling, warm
        # renderer), then the least loaded
        return min(free, key=lambda s: (s is avoid, key not in s.keys, s.in_flight, s.index))

    # -- the world interface, typed ----------------------------------------------------------

    async def reset(self, key: str, task: TaskRecord, needs: Needs) -> Transition:
        """The root of ``task``'s world, rendered with ``needs``."""
        root: Transition = await self._call("reset", key, task, needs)
        return root

    async def probe(self, key: str, task: TaskRecord, pairs: Sequence[Pair]) -> list[Transition]:
        """The children of ``pairs`` without rendering (state, key, executable actions), in order."""
        return await self._map("probe", key, task, pairs)

    async def expand(self, key: str, task: TaskRecord, pairs: Sequence[Pair], needs: Needs) -> list[Transition]:
        """The children of ``pairs`` rendered with ``needs``, in order."""
        return await self._map("expand", key, task, pairs, needs)

    # -- calls with failover -------------------------------------------------------------------

    async def _call(self, method: str, key: str, task: TaskRecord, *args: Any) -> Any:
        """Run ``method`` on one actor, retrying on another when its actor fails."""
        capacity = self._condition()
        failed: _Slot | None = None
        last_error: BaseException | None = None
        for _attempt in range(self.config.max_retries + 1):
            async with capacity:
                slot = self._pick(key, failed)
                while slot is None:
                    try:
                        await _wait(capacity, self.config.call_timeout_s)
                    except asyncio.TimeoutError:
                        raise PoolError(
                            f"no simulator actor became free within {self.config.call_timeout_s} s "
                            f"({len(self._slots)} actors, {self.config.max_in_flight} calls each)"
                        ) from None
                    slot = self._pick(key, failed)
                slot.in_flight += 1
            generation = slot.generation
            self.calls_started += 1
            try:
                ref = getattr(slot.handle, method).remote(key, None if key in slot.keys else task, *args)
                result = await asyncio.wait_for(asyncio.wrap_future(ref.future()), timeout=self.config.call_timeout_s)
                slot.keys.add(key)
                return result
            except RayTaskError as exc:
                cause = remote_cause(exc)
                if isinstance(cause, UnknownTaskKey):
                    slot.keys.discard(key)  # a replacement that never saw the task: open it there
                    last_error, failed = cause, None
                    continue
                if not isinstance(cause, PwRayError):  # a bug, not bad input: keep where it happened
                    log.error("%s raised on simulator actor %d:\n%s", method, slot.index, exc.traceback_str)
                raise cause.with_traceback(None) from None
            except _ACTOR_FAILURES as exc:
                last_error, failed = exc, slot
                self._replace(slot, generation, exc)
            finally:
                async with capacity:
                    slot.in_flight = max(0, slot.in_flight - 1)
                    capacity.notify_all()
        why = f"{type(last_error).__name__}: {one_line(last_error, 300)}" if last_error else "no attempt"
        raise PoolError(f"{method} failed after {self.config.max_retries + 1} attempts: {why}") from last_error

    def _replace(self, slot: _Slot, generation: int, exc: BaseException) -> None:
        if slot.generation != generation:  # another call already replaced this actor
            return
        log.warning("simulator actor %d failed (%s); replacing it", slot.index, type(exc).__name__)
        with contextlib.suppress(Exception):  # it may be gone already
            ray.kill(slot.handle, no_restart=True)
        slot.handle, slot.keys, slot.generation = self._spawn(), set(), slot.generation + 1
        self.replaced += 1

    async def _map(self, method: str, key: str, task: TaskRecord, items: Sequence[Any], *args: Any) -> list[Any]:
        """Split ``items`` into batches over the actors and return the results in order."""
        size = self.config.batch_size
        # spread small batches over every actor rather than filling one
        size = max(1, min(size, -(-len(items) // max(1, len(self._slots)))))
        batches = [list(items[i : i + size]) for i in range(0, len(items), size)]
        parts = await asyncio.gather(*(self._call(method, key, task, batch, *args) for batch in batches))
        return [r for part in parts for r in part]

    async def release(self, key: str) -> None:
        """Let every actor drop the simulator of ``key`` (best effort)."""
        for slot in self._slots:
            if key in slot.keys:
                slot.keys.discard(key)
                slot.handle.close.remote(key)

    def shutdown(self) -> None:
        for slot in self._slots:
            with contextlib.suppress(Exception):
                ray.kill(slot.handle, no_restart=True)
        self._slots = []
