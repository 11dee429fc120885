"""The search layer: ParallelWorld, the Passive and Active baselines, and what they return.

Written against two small interfaces (:class:`TaskWorld` and the agents' roles) and free of Ray
and MuJoCo at import time, so it runs with fakes in unit tests and anywhere the agents run.
"""

from pw_ray.search.baselines import active, passive
from pw_ray.search.interfaces import Pair, TaskWorld, Transition
from pw_ray.search.parallel_world import ParallelWorldSearch
from pw_ray.search.result import (
    Checkpoint,
    Fault,
    FaultKind,
    PruneReason,
    SolveResult,
    Stats,
    StepTrace,
    StopReason,
)
from pw_ray.search.schedule import width
from pw_ray.search.timing import Clock, TimedWorld, timed_agents
from pw_ray.search.tree import Node, route_views

__all__ = [
    "Checkpoint",
    "Clock",
    "Fault",
    "FaultKind",
    "Node",
    "Pair",
    "ParallelWorldSearch",
    "PruneReason",
    "SolveResult",
    "Stats",
    "StepTrace",
    "StopReason",
    "TaskWorld",
    "TimedWorld",
    "Transition",
    "active",
    "passive",
    "route_views",
    "timed_agents",
    "width",
]
