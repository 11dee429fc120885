"""An in-process :class:`~pw_ray.search.interfaces.TaskWorld` over one Simulator (no Ray)."""

from __future__ import annotations

from collections.abc import Sequence

from pw_ray.cluster.service import WorldService
from pw_ray.config import WorldConfig
from pw_ray.search.interfaces import Pair
from pw_ray.tasks.records import TaskRecord
from pw_ray.world.observation import Needs
from pw_ray.world.simulator import Simulator
from pw_ray.world.transition import Transition


class LocalWorld:
    """Runs every call on one simulator in this process; for tests, debugging and notebooks."""

    def __init__(self, task: TaskRecord, config: WorldConfig | None = None, needs: Needs | None = None) -> None:
        self.service = WorldService(Simulator.for_task(task, config))
        self.sim = self.service.sim
        self.needs = needs or self.sim.needs
        self._renders = 0
        self.calls = 0
        """World calls made (each would be one Ray round trip on the pool)."""

    @property
    def renders(self) -> int:
        return self._renders

    async def reset(self) -> Transition:
        self.calls += 1
        self._renders += 1
        return self.service.reset(self.needs)

    async def probe(self, pairs: Sequence[Pair]) -> list[Transition]:
        self.calls += 1
        return self.service.probe(pairs)

    async def expand(self, pairs: Sequence[Pair]) -> list[Transition]:
        self.calls += 1
        self._renders += len(pairs)
        return self.service.expand(pairs, self.needs)

    async def close(self) -> None:
        self.service.close()
