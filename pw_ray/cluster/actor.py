"""The simulator actor: a single-threaded process holding MuJoCo models and one renderer each.

Ray runs every call of an actor on one thread (``max_concurrency=1``), which MuJoCo's renderer
requires. Worlds are kept per task key (least recently used dropped and closed); compiled
models are shared by fingerprint through the world layer's scene cache. Each call delegates to
the task's :class:`~pw_ray.cluster.service.WorldService`.
"""

from __future__ import annotations

import os
import time
from collections import OrderedDict
from collections.abc import Sequence

from pw_ray.cluster.service import WorldService
from pw_ray.config import WorldConfig
from pw_ray.errors import UnknownTaskKey
from pw_ray.search.interfaces import Pair
from pw_ray.tasks.records import TaskRecord
from pw_ray.world.observation import Needs
from pw_ray.world.transition import Transition

#: Simulators (and their renderers) one actor keeps open at a time.
MAX_OPEN = 16


class SimulatorActor:
    """Resets, probes and expands batches of (parent state, action) for the tasks it has opened."""

    def __init__(self, config: WorldConfig) -> None:
        self._config = config
        self._worlds: OrderedDict[str, WorldService] = OrderedDict()

    def info(self) -> dict[str, object]:
        import ray

        return {"pid": os.getpid(), "node": ray.get_runtime_context().get_node_id(), "open": len(self._worlds)}

    def _world(self, key: str, task: TaskRecord | None) -> WorldService:
        world = self._worlds.get(key)
        if world is None:
            if task is None:
                raise UnknownTaskKey(key)
            # imported here: the driver imports this module to declare the actor and needs no MuJoCo
            from pw_ray.world.simulator import Simulator

            world = WorldService(Simulator.for_task(task, self._config))
            self._worlds[key] = world
            while len(self._worlds) > MAX_OPEN:
                _, old = self._worlds.popitem(last=False)
                old.close()
        self._worlds.move_to_end(key)
        return world

    def reset(self, key: str, task: TaskRecord | None, needs: Needs) -> Transition:
        clock = time.perf_counter()  # the question's simulator seconds, opening its world included
        return self._world(key, task).reset(needs, since=clock)

    def probe(self, key: str, task: TaskRecord | None, pairs: Sequence[Pair]) -> list[Transition]:
        return self._world(key, task).probe(pairs)

    def expand(self, key: str, task: TaskRecord | None, pairs: Sequence[Pair], needs: Needs) -> list[Transition]:
        return self._world(key, task).expand(pairs, needs)

    def close(self, key: str) -> None:
        world = self._worlds.pop(key, None)
        if world is not None:
            world.close()
