"""One question's :class:`~pw_ray.search.interfaces.TaskWorld` on the simulator pool."""

from __future__ import annotations

import hashlib
from collections.abc import Sequence

from pw_ray.cluster.pool import SimulatorPool
from pw_ray.search.interfaces import Pair
from pw_ray.tasks.records import TaskRecord
from pw_ray.world.observation import Needs
from pw_ray.world.transition import Transition


def task_key(task: TaskRecord) -> str:
    """Identity of a task's world for the actors' caches."""
    return hashlib.sha256(task.model_dump_json().encode()).hexdigest()[:24]


class RayWorld:
    """Expansions fan out over the pool's actors in batches; results come back in order.

    ``needs`` (what the agents use of each observation) is sent with every render, so one pool
    serves runs with different agents.
    """

    def __init__(self, pool: SimulatorPool, task: TaskRecord, needs: Needs | None = None) -> None:
        self.pool = pool
        self.task = task
        self.key = task_key(task)
        self.needs = needs or Needs(channels=pool.world.render.channels)
        self._renders = 0

    @property
    def renders(self) -> int:
        return self._renders

    async def reset(self) -> Transition:
        root = await self.pool.reset(self.key, self.task, self.needs)
        self._renders += 1
        return root

    async def probe(self, pairs: Sequence[Pair]) -> list[Transition]:
        return await self.pool.probe(self.key, self.task, pairs)

    async def expand(self, pairs: Sequence[Pair]) -> list[Transition]:
        out = await self.pool.expand(self.key, self.task, pairs, self.needs)
        self._renders += len(out)
        return out

    async def close(self) -> None:
        await self.pool.release(self.key)
