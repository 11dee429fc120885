"""One question's :class:`~pw_ray.search.interfaces.TaskWorld` on the simulator pool."""

from __future__ import annotations

import hashlib
from collections.abc import Sequence

from pw_ray.cluster.pool import SimulatorPool
from pw_ray.search.interfaces import Expansion, Pair, Probe
from pw_ray.tasks.records import TaskRecord


def task_key(task: TaskRecord) -> str:
    """Identity of a task's world for the actors' caches."""
    return hashlib.sha256(task.model_dump_json().encode()).hexdigest()[:24]


class RayWorld:
    """Expansions fan out over the pool's actors in batches; results come back in order."""

    def __init__(self, pool: SimulatorPool, task: TaskRecord) -> None:
        self.pool = pool
        self.task = task
        self.key = task_key(task)
        self._renders = 0

    @property
    def renders(self) -> int:
        return self._renders

    async def reset(self) -> Expansion:
        root: Expansion = await self.pool.call("reset", self.key, self.task)
        self._renders += 1
        return root

    async def actions(self, states: Sequence[bytes]) -> list[list[str]]:
        return await self.pool.map("actions", self.key, self.task, states)

    async def probe(self, pairs: Sequence[Pair]) -> list[Probe]:
        return await self.pool.map("probe", self.key, self.task, pairs)

    async def expand(self, pairs: Sequence[Pair]) -> list[Expansion]:
        out = await self.pool.map("expand", self.key, self.task, pairs)
        self._renders += len(out)
        return out

    async def close(self) -> None:
        await self.pool.release(self.key)
