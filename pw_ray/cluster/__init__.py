"""Ray adapters: the simulator actor, the pool of them, and a TaskWorld on the pool."""

from pw_ray.cluster.actor import SimulatorActor
from pw_ray.cluster.pool import PoolError, SimulatorPool
from pw_ray.cluster.world import RayWorld, task_key

__all__ = ["PoolError", "RayWorld", "SimulatorActor", "SimulatorPool", "task_key"]
