"""The two small interfaces the search is written against: a world pool and the agents.

A :class:`TaskWorld` is one question's handle on a pool of simulators (in-process for tests,
Ray actors in :mod:`pw_ray.cluster`). It hands back :class:`~pw_ray.world.transition.Transition`
objects: state, world key, executable actions and (when rendered) the observation, so the next
step needs no call of its own to list actions. The search never sees MuJoCo or Ray.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol

from pw_ray.agents.base import Agents
from pw_ray.world.actions import Action
from pw_ray.world.transition import Transition

__all__ = ["Agents", "Pair", "TaskWorld", "Transition"]

Pair = tuple[bytes, Action]
"""(parent state, action)."""


class TaskWorld(Protocol):
    """One question's access to simulators."""

    async def reset(self) -> Transition:
        """The root, rendered."""
        ...

    async def probe(self, pairs: Sequence[Pair]) -> list[Transition]:
        """The children of ``pairs`` without rendering (``observation`` is ``None``), in order: their
        states and keys (``actions`` may be empty: a probed child that is kept is expanded)."""
        ...

    async def expand(self, pairs: Sequence[Pair]) -> list[Transition]:
        """The children of ``pairs``, rendered, in order."""
        ...

    @property
    def renders(self) -> int:
        """Observations rendered so far for this question."""
        ...

    async def close(self) -> None:
        """Release what the world holds for this question (its owner calls it once, at the end)."""
        ...
