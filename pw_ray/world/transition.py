"""What one transition hands the search, as plain data (no MuJoCo).

:meth:`Simulator.reset`, :meth:`Simulator.step` and :meth:`Simulator.advance` return a
:class:`Transition`: the child's state, its world key (computed from the state in hand), the
actions executable in it, and its observation when one was rendered. The search imports this
module without loading MuJoCo.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

from pw_ray.world.actions import Action
from pw_ray.world.observation import Observation


@dataclass(frozen=True)
class ObjectState:
    """Pose of a registry object after a transition."""

    pos: tuple[float, float, float]
    quat: tuple[float, float, float, float]
    held: bool = False


@dataclass(frozen=True)
class StepInfo:
    """What a transition did besides the images."""

    action: str | None
    objects: Mapping[str, ObjectState]
    settle_steps: int = 0
    at_rest: bool = True
    sim_time: float = 0.0


@dataclass(frozen=True, eq=False)
class Transition:
    """A world reached by :meth:`Simulator.reset`, ``step`` or ``advance``.

    ``key`` identifies the world regardless of simulated time (two states with the same key look
    and behave the same); ``actions`` are the actions executable in it, camera first;
    ``observation`` is ``None`` when nothing was rendered (``advance``).
    """

    state: bytes = field(repr=False)
    key: str
    actions: tuple[Action, ...] = field(repr=False)
    observation: Observation | None = None
    info: StepInfo = field(default_factory=lambda: StepInfo(None, {}), repr=False)
    frames: tuple[Observation, ...] = field(default=(), repr=False)
    """Intermediate frames of a physical action (the last is the post-action observation)."""
    action: Action | None = None
    """The action that led here (``None`` for the root)."""
    seconds: float = 0.0
    """Simulator seconds spent on it, measured where it was computed (0 when not measured)."""
