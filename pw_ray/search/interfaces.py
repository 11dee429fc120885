"""The two small interfaces the search is written against: a world pool and the agents.

A :class:`TaskWorld` is one question's handle on a pool of simulators (in-process for tests,
Ray actors in :mod:`pw_ray.cluster`). The search never sees MuJoCo or Ray.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

from pw_ray.agents.base import Agents
from pw_ray.world.observation import Observation

__all__ = ["Agents", "Expansion", "Pair", "Probe", "TaskWorld"]

Pair = tuple[bytes, str]
"""(parent state, action name)."""


@dataclass(frozen=True, eq=False)
class Expansion:
    """A rendered child (or the root): state, world identity, post-action image and frames."""

    action: str | None
    state: bytes
    key: str
    observation: Observation
    frames: tuple[Observation, ...] = ()
    seconds: float = 0.0
    """Simulator seconds spent on it, measured where it was computed (0 when not measured)."""


@dataclass(frozen=True)
class Probe:
    """A child computed without rendering: enough to spot duplicate worlds."""

    state: bytes
    key: str
    seconds: float = 0.0
    """Simulator seconds spent on it, measured where it was computed (0 when not measured)."""


class TaskWorld(Protocol):
    """One question's access to simulators."""

    async def reset(self) -> Expansion: ...

    async def actions(self, states: Sequence[bytes]) -> list[list[str]]: ...

    async def probe(self, pairs: Sequence[Pair]) -> list[Probe]: ...

    async def expand(self, pairs: Sequence[Pair]) -> list[Expansion]: ...

    @property
    def renders(self) -> int:
        """Observations rendered so far for this question."""
        ...
