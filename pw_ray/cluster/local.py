"""An in-process :class:`~pw_ray.search.interfaces.TaskWorld` over one Simulator (no Ray)."""

from __future__ import annotations

import time
from collections.abc import Sequence

from pw_ray.config import WorldConfig
from pw_ray.search.interfaces import Expansion, Pair, Probe
from pw_ray.tasks.records import TaskRecord
from pw_ray.world.simulator import Simulator


class LocalWorld:
    """Runs every call on one simulator in this process; for tests, debugging and notebooks."""

    def __init__(self, task: TaskRecord, config: WorldConfig | None = None) -> None:
        self.sim = Simulator.for_task(task, config)
        self._renders = 0

    @property
    def renders(self) -> int:
        return self._renders

    async def reset(self) -> Expansion:
        clock = time.perf_counter()
        root = self.sim.reset()
        self._renders += 1
        key = self.sim.world_key(root.state)
        return Expansion(None, root.state, key, root.observation, (), time.perf_counter() - clock)

    async def actions(self, states: Sequence[bytes]) -> list[list[str]]:
        return [[a.name for a in self.sim.actions(s)] for s in states]

    async def probe(self, pairs: Sequence[Pair]) -> list[Probe]:
        out = []
        for state, action in pairs:
            clock = time.perf_counter()
            child, _ = self.sim.advance(state, action)
            out.append(Probe(child, self.sim.world_key(child), time.perf_counter() - clock))
        return out

    async def expand(self, pairs: Sequence[Pair]) -> list[Expansion]:
        out = []
        for state, action in pairs:
            clock = time.perf_counter()
            t = self.sim.step(state, action)
            self._renders += 1
            key = self.sim.world_key(t.state)
            out.append(Expansion(action, t.state, key, t.observation, t.frames, time.perf_counter() - clock))
        return out

    def close(self) -> None:
        self.sim.close()
