"""One question's :class:`~pw_ray.search.interfaces.TaskWorld` on the simulator pool."""

from __future__ import annotations

import hashlib
from collections.abc import Sequence
from dataclasses import replace

import numpy as np

from pw_ray.cluster.pool import SimulatorPool
from pw_ray.search.interfaces import Pair
from pw_ray.tasks.records import TaskRecord
from pw_ray.world.observation import Needs, Observation
from pw_ray.world.transition import Transition


def _copy(a: np.ndarray | None) -> np.ndarray | None:
    return None if a is None else np.array(a)


def _own(obs: Observation) -> Observation:
    return replace(obs, pixels=_copy(obs.pixels), depth=_copy(obs.depth), segmentation=_copy(obs.segmentation))


def _owned(t: Transition) -> Transition:
    """``t`` with its arrays copied out of Ray's object store.

    Ray reads the arrays of a large result in place, in the shared-memory object store, so one
    kept child would pin its whole batch (8 children of an offline run: ~5 MB) for as long as
    the search keeps its images, and the driver's resident set would grow with the store's
    pages. A copy (cheap beside the render that made it) lets the store free the batch at once;
    a VLM run's observations hold only bytes and are left as they are.
    """
    obs = t.observation
    if obs is None or (obs.pixels is None and obs.depth is None and obs.segmentation is None):
        return t
    mine = _own(obs)
    frames = tuple(mine if f is obs else _own(f) for f in t.frames)  # the last frame is the observation
    return replace(t, observation=mine, frames=frames)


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
        return _owned(root)

    async def probe(self, pairs: Sequence[Pair]) -> list[Transition]:
        return await self.pool.probe(self.key, self.task, pairs)

    async def expand(self, pairs: Sequence[Pair]) -> list[Transition]:
        out = await self.pool.expand(self.key, self.task, pairs, self.needs)
        self._renders += len(out)
        return [_owned(t) for t in out]

    async def close(self) -> None:
        await self.pool.release(self.key)
