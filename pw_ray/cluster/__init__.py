"""Adapters of the world to the search: the world service (the one Simulator adapter), the
simulator actor, the pool of them, a TaskWorld on the pool, and the in-process TaskWorld (no
Ray) for tests, debugging and notebooks."""

from typing import TYPE_CHECKING

from pw_ray._lazy import lazy_exports

if TYPE_CHECKING:
    from pw_ray.cluster.actor import SimulatorActor
    from pw_ray.cluster.local import LocalWorld
    from pw_ray.cluster.pool import PoolError, SimulatorPool
    from pw_ray.cluster.service import WorldService
    from pw_ray.cluster.world import RayWorld, task_key

# Ray loads only with the pool, so the in-process world is usable where Ray is not installed
__getattr__, __dir__ = lazy_exports(
    __name__,
    {
        "LocalWorld": "pw_ray.cluster.local",
        "PoolError": "pw_ray.cluster.pool",
        "RayWorld": "pw_ray.cluster.world",
        "SimulatorActor": "pw_ray.cluster.actor",
        "SimulatorPool": "pw_ray.cluster.pool",
        "WorldService": "pw_ray.cluster.service",
        "task_key": "pw_ray.cluster.world",
    },
)

__all__ = ["LocalWorld", "PoolError", "RayWorld", "SimulatorActor", "SimulatorPool", "WorldService", "task_key"]
