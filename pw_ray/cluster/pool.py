"""A pool of simulator actors with bounded in-flight work, scene affinity and failover.

Like Ray's ``ActorPool``, dead actors leave the pool; here they are also replaced (by the
supervisor in :mod:`pw_ray._actors`, shared with the VLM worker pool), and the batch they held
is resubmitted to a healthy actor, so nothing is lost or done twice in the results. Every wait
has a timeout: a call that exceeds ``call_timeout_s`` counts as its actor's failure. The retry
prefers another actor but may take the replacement (with one actor it must).

An exception raised inside an actor (a :class:`~pw_ray.errors.PwRayError` such as an MJCF that
does not compile) is not a failure of the actor: it reaches the caller as its own class with its
own message, without Ray's remote traceback.
"""

from __future__ import annotations

import asyncio
import logging
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, Concatenate, ParamSpec, TypeVar

import ray
from ray.exceptions import RayTaskError

from pw_ray._actors import Slot, Supervisor, actor_failures, remote, remote_cause, result
from pw_ray.cluster.actor import SimulatorActor
from pw_ray.config import PoolConfig, WorldConfig
from pw_ray.errors import PoolError, PwRayError, UnknownTaskKey, one_line
from pw_ray.search.interfaces import Pair
from pw_ray.tasks.records import TaskRecord
from pw_ray.world.observation import Needs
from pw_ray.world.transition import Transition

log = logging.getLogger(__name__)

P = ParamSpec("P")
R = TypeVar("R")


__all__ = ["PoolError", "SimulatorPool"]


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
class _Slot(Slot):
    keys: set[str] = field(default_factory=set)  # the tasks its actor has open
    in_flight: int = 0


def _forget_tasks(slot: _Slot) -> None:
    slot.keys = set()  # its replacement has opened none


#: A :class:`SimulatorActor` method: the task's key, and the task unless the actor has it open.
_Method = Callable[Concatenate[SimulatorActor, str, TaskRecord | None, P], R]


class SimulatorPool:
    """N simulator actors shared by every question of a run."""

    def __init__(self, config: PoolConfig, world: WorldConfig) -> None:
        if not ray.is_initialized():
            raise PoolError("Ray is not initialized: call ray.init() (or use pw_ray.ParallelWorld, which does)")
        self.config = config
        self.world = world
        self._remote: Any = ray.remote(SimulatorActor)
        self._actors = Supervisor("simulator actor", map(_Slot, range(config.actors)), self._spawn, _forget_tasks)
        self._loop: asyncio.AbstractEventLoop | None = None
        self._capacity: asyncio.Condition | None = None
        self.calls_started = 0

    def _spawn(self, _slot: _Slot) -> Any:
        # one CPU and one thread per actor: MuJoCo's renderer is bound to its thread
        env = {"LP_NUM_THREADS": str(self.config.render_threads)} if self.config.render_threads else {}
        return self._remote.options(
            num_cpus=1, max_concurrency=1, max_restarts=0, runtime_env={"env_vars": env} if env else None
        ).remote(self.world)

    @property
    def handles(self) -> list[Any]:
        return self._actors.handles

    @property
    def replaced(self) -> int:
        """Actors replaced since the pool started."""
        return self._actors.replaced

    def _condition(self) -> asyncio.Condition:
        loop = asyncio.get_running_loop()
        if self._capacity is None or self._loop is not loop:  # asyncio primitives belong to one loop
            self._loop, self._capacity = loop, asyncio.Condition()
            for slot in self._actors.slots:
                slot.in_flight = 0
        return self._capacity

    def _pick(self, key: str, avoid: _Slot | None) -> _Slot | None:
        free = [s for s in self._actors.slots if s.in_flight < self.config.max_in_flight]
        if not free:
            return None
        # after a failure another actor first (the replacement still has to start), but the
        # replacement when it is the only one free; then scene affinity (no re-compiling, warm
        # renderer), then the least loaded
        return min(free, key=lambda s: (s is avoid, key not in s.keys, s.in_flight, s.index))

    # -- the world interface, typed ----------------------------------------------------------

    async def reset(self, key: str, task: TaskRecord, needs: Needs) -> Transition:
        """The root of ``task``'s world, rendered with ``needs``."""
        return await self._call(SimulatorActor.reset, key, task, needs)

    async def probe(self, key: str, task: TaskRecord, pairs: Sequence[Pair]) -> list[Transition]:
        """The children of ``pairs`` without rendering (state, key, executable actions), in order."""
        return await self._map(SimulatorActor.probe, key, task, pairs)

    async def expand(self, key: str, task: TaskRecord, pairs: Sequence[Pair], needs: Needs) -> list[Transition]:
        """The children of ``pairs`` rendered with ``needs``, in order."""
        return await self._map(SimulatorActor.expand, key, task, pairs, needs)

    # -- calls with failover -------------------------------------------------------------------

    async def _call(self, method: _Method[P, R], key: str, task: TaskRecord, *args: P.args, **kw: P.kwargs) -> R:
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
                            f"({len(self._actors.slots)} actors, {self.config.max_in_flight} calls each)"
                        ) from None
                    slot = self._pick(key, failed)
                slot.in_flight += 1
            generation = slot.generation
            self.calls_started += 1
            try:
                ref = remote(slot.handle, method)(key, None if key in slot.keys else task, *args, **kw)
                value = await result(ref, self.config.call_timeout_s)
                slot.keys.add(key)
                return value
            except RayTaskError as exc:
                cause = remote_cause(exc)
                if isinstance(cause, UnknownTaskKey):
                    slot.keys.discard(key)  # a replacement that never saw the task: open it there
                    last_error, failed = cause, None
                    continue
                if not isinstance(cause, PwRayError):  # a bug, not bad input: keep where it happened
                    log.error("%s raised on simulator actor %d:\n%s", method.__name__, slot.index, exc.traceback_str)
                raise cause.with_traceback(None) from None
            except actor_failures() as exc:
                last_error, failed = exc, slot
                self._actors.replace(slot, generation, exc)
            finally:
                async with capacity:
                    slot.in_flight = max(0, slot.in_flight - 1)
                    capacity.notify_all()
        why = f"{type(last_error).__name__}: {one_line(last_error, 300)}" if last_error else "no attempt"
        raise PoolError(f"{method.__name__} failed after {self.config.max_retries + 1} attempts: {why}") from last_error

    async def _map(
        self,
        method: _Method[Concatenate[Sequence[Pair], P], list[R]],
        key: str,
        task: TaskRecord,
        items: Sequence[Pair],
        *args: P.args,
        **kw: P.kwargs,
    ) -> list[R]:
        """Split ``items`` into batches over the actors and return the results in order."""
        size = self.config.batch_size
        # spread small batches over every actor rather than filling one
        size = max(1, min(size, -(-len(items) // max(1, len(self._actors.slots)))))
        batches = [list(items[i : i + size]) for i in range(0, len(items), size)]
        parts = await asyncio.gather(*(self._call(method, key, task, batch, *args, **kw) for batch in batches))
        return [r for part in parts for r in part]

    async def release(self, key: str) -> None:
        """Let every actor drop the simulator of ``key`` (best effort)."""
        for slot in self._actors.slots:
            if key in slot.keys:
                slot.keys.discard(key)
                remote(slot.handle, SimulatorActor.close)(key)

    def shutdown(self) -> None:
        self._actors.close()
