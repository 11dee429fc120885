"""The one adapter from a :class:`~pw_ray.world.Simulator` to the search's world interface.

Both the Ray simulator actor and the in-process world delegate to a :class:`WorldService`, so
what a reset, a probe and an expansion return (and what they time) is written once.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import replace
from typing import TYPE_CHECKING

from pw_ray.search.interfaces import Pair
from pw_ray.world.observation import Needs
from pw_ray.world.transition import Transition

if TYPE_CHECKING:  # the driver imports this module through the pool; MuJoCo loads in the actors
    from pw_ray.world.simulator import Simulator


class WorldService:
    """Resets, probes and expands on one simulator; every transition carries its own seconds."""

    def __init__(self, sim: Simulator) -> None:
        self.sim = sim

    def reset(self, needs: Needs, *, since: float | None = None) -> Transition:
        """The root, rendered with ``needs``; its seconds count from ``since`` (e.g. when opening
        the world began) or from now."""
        clock = time.perf_counter() if since is None else since
        root = self.sim.reset(needs)
        return replace(root, seconds=time.perf_counter() - clock)

    def probe(self, pairs: Sequence[Pair]) -> list[Transition]:
        """The children of ``pairs`` without rendering: state and key only. The search probes to
        find duplicate worlds; a child it keeps is expanded, which lists its actions."""
        out = []
        for state, action in pairs:
            clock = time.perf_counter()
            child = self.sim.advance(state, action, with_actions=False)
            out.append(replace(child, seconds=time.perf_counter() - clock))
        return out

    def expand(self, pairs: Sequence[Pair], needs: Needs) -> list[Transition]:
        """The children of ``pairs``, rendered with ``needs``."""
        out = []
        for state, action in pairs:
            clock = time.perf_counter()
            child = self.sim.step(state, action, needs)
            out.append(replace(child, seconds=time.perf_counter() - clock))
        return out

    def close(self) -> None:
        self.sim.close()
