"""Candidate throughput of the Ray simulator pool against the raw single-process loop.

The same candidates (every action from the tabletop root and from a few of its children,
repeated) are expanded (restore + action + settle + render) three ways, side by side:

- raw: one Simulator in this process, one candidate after another;
- pool N=1 and N=2: the SimulatorPool over N actors, batches dispatched concurrently.

efficiency = pool rate / (N x raw rate); overhead = pool time per candidate x N - raw time per
candidate. With --two-node it also starts a two-node local cluster (ray.cluster_utils.Cluster)
and shows on which nodes the actors expanded candidates.

    python benchmarks/pool_bench.py [--rounds 3] [--two-node]
"""

from __future__ import annotations

import argparse
import asyncio
import os
import time
from collections import Counter

# The raw reference is one process on one core, like each actor: Mesa's CPU renderer would
# otherwise rasterize on every core. Must be set before the first GL context.
os.environ["LP_NUM_THREADS"] = "1"

import pw_ray
from pw_ray.cluster.pool import SimulatorPool
from pw_ray.cluster.world import RayWorld
from pw_ray.config import PoolConfig, RenderConfig, WorldConfig
from pw_ray.search.interfaces import Pair
from pw_ray.tasks import TaskRecord
from pw_ray.world import Simulator, builtin_scene

WORLD = WorldConfig(render=RenderConfig(width=320, height=240, shadows=False))


def tabletop_task() -> TaskRecord:
    scene = builtin_scene("tabletop")
    return TaskRecord(
        id="bench-tabletop",
        big_task="Benchmark",
        small_task="Throughput",
        question="-",
        metadata={"mujoco": {"scene": "builtin:tabletop", "actions": ["all"], "camera": scene.start_camera.to_dict()}},
    )


def candidates(task: TaskRecord, rounds: int) -> list[Pair]:
    with Simulator.for_task(task, WORLD) as sim:
        root = sim.reset().state
        parents = [root] + [sim.step(root, a).state for a in ("turn_left", "move_up", "pick_up red_cube")]
        pairs = [(p, a) for p in parents for a in sim.actions(p)]
    return pairs * rounds


def raw_rate(task: TaskRecord, pairs: list[Pair]) -> float:
    with Simulator.for_task(task, WORLD) as sim:
        sim.step(*pairs[0])  # warm: compile, renderer
        start = time.perf_counter()
        for state, action in pairs:
            sim.step(state, action)
        return len(pairs) / (time.perf_counter() - start)


def pool_rate(task: TaskRecord, pairs: list[Pair], actors: int) -> tuple[float, Counter[str]]:
    pool = SimulatorPool(PoolConfig(actors=actors, batch_size=8, max_in_flight=2), WORLD)
    world = RayWorld(pool, task)

    async def run() -> tuple[float, Counter[str]]:
        await world.expand(pairs[: 2 * actors])  # warm every actor
        start = time.perf_counter()
        await world.expand(pairs)
        took = time.perf_counter() - start
        import ray

        nodes = Counter(str(ray.get(h.info.remote())["node"])[:8] for h in pool.handles)
        return len(pairs) / took, nodes

    try:
        return asyncio.run(run())
    finally:
        pool.shutdown()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--two-node", action="store_true", help="also run on a two-node local cluster")
    args = parser.parse_args()
    import ray

    task = tabletop_task()
    pairs = candidates(task, args.rounds)
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    raw = raw_rate(task, pairs)
    print(f"{len(pairs)} candidates at 320x240, no shadows (rgb + depth + segmentation)")
    print(f"{'setup':>14} | {'cand/s':>7} | {'ms/cand':>7} | {'efficiency':>10} | overhead ms/cand")
    print(f"{'raw 1 process':>14} | {raw:7.1f} | {1000 / raw:7.2f} | {'1.00':>10} |")
    for n in (1, 2):
        rate, _ = pool_rate(task, pairs, n)
        eff = rate / (n * raw)
        overhead = 1000 * n / rate - 1000 / raw
        print(f"{f'pool N={n}':>14} | {rate:7.1f} | {1000 / rate:7.2f} | {eff:10.2f} | {overhead:6.2f}")
    ray.shutdown()
    if args.two_node:
        from ray.cluster_utils import Cluster

        cluster = Cluster(initialize_head=True, head_node_args={"num_cpus": 1})
        cluster.add_node(num_cpus=1)
        ray.init(address=cluster.address, include_dashboard=False, log_to_driver=False)
        rate, nodes = pool_rate(task, pairs[: len(pairs) // 2], 2)
        print(f"two-node local cluster: {rate:.1f} cand/s; actors per node: {dict(nodes)}")
        ray.shutdown()
        cluster.shutdown()


if __name__ == "__main__":
    _ = pw_ray
    main()
