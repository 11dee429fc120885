"""Where the search turns the world's action names into :class:`Action` objects, and back.

A :class:`TaskWorld` still lists executable actions by name and takes a name in each pair;
the search and its agents hold :class:`Action` objects. Once the world hands the search
transitions that carry their actions typed (issue #11, one transition type from world to
search), these two functions go.
"""

from __future__ import annotations

from collections.abc import Sequence

from pw_ray.search.interfaces import Pair, TaskWorld
from pw_ray.world.actions import Action


async def executable(world: TaskWorld, states: Sequence[bytes]) -> list[list[Action]]:
    """The actions executable in each state, parsed once here."""
    return [[Action.parse(name) for name in names] for names in await world.actions(states)]


def pair(state: bytes, action: Action) -> Pair:
    """The (parent state, action) pair as the world takes it."""
    return (state, action.name)
