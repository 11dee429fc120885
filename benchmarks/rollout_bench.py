"""Rollouts against the machine's limit: a minimal MuJoCo loop, the Simulator and the pool, side by side.

On the tabletop scene at 320x240 (no shadows), the same candidates (every executable action from
the root and from a few of its children) are rolled out in one run:

- minimal: straight against MuJoCo in this process, what a child costs at least: restore the
  integration state, the camera move (mocap pose) or the action's settle steps, ``mj_forward``,
  one render pass, JPEG encode;
- simulator: the project's single-process ``Simulator.step`` with a VLM run's needs (rgb only,
  JPEG encoded where rendered, intermediate frames kept), and for comparison with the offline
  agents' needs (rgb, depth, segmentation, no frames), with a VLM run's needs but no frames, and
  with ``world.render.antialias`` off;
- pool N=1 and N=2: ``RayWorld.expand`` over the Ray simulator pool, with a VLM run's needs, at
  ``pool.batch_size`` 8 and 32; and at N=2 without intermediate frames, the same work per child
  as the minimal loop (one image: what Active and Passive VLM runs ship, which never show frames).

It also prints the bytes that cross from an actor to the driver per camera and per physical
child (the pickled transition) for VLM and for offline agents, the driver's CPU time per
candidate while the pool works, and, per replay mode, the world round trips (world calls in
sequence, each one a Ray round trip on the pool), renders and seconds per ParallelWorld search
step. ``--throughput`` adds a ``solve_many`` run over built-in questions on 2 actors, a subcategory
at a time: questions per hour and the driver's RSS (its own memory, the object-store pages it
has mapped) and peak RSS after 16, 32, 48 and 64 questions.

The goals it reports against (issue: rollouts near the machine's limit): pool N=2 at least 0.6 of
twice the minimal loop (judged on the same work per child; ParallelWorld's frames are shown
beside it), at most 64 KB per camera child for VLM agents, at most 0.5 ms of driver
CPU per candidate, at most two round trips per step, and a driver whose own memory does not grow
with the number of questions beyond the results it returns.

    python benchmarks/rollout_bench.py [--rounds 2] [--questions 4] [--throughput [--counts 16 64]]
    python benchmarks/rollout_bench.py --throughput-only   # the solve_many run in a fresh driver
    python benchmarks/rollout_bench.py --throughput-only --without-heap-release   # for comparison
"""

from __future__ import annotations

import argparse
import asyncio
import gc
import itertools
import os
import pickle
import resource
import time
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

# Every measured loop runs on one core, like each actor: Mesa's CPU renderer would otherwise
# rasterize on every core. Must be set before the first GL context.
os.environ["LP_NUM_THREADS"] = "1"

import mujoco
import numpy as np

# the same tabletop task as the pool benchmark (this script's folder is on sys.path)
from pool_bench import tabletop_task

import pw_ray
from pw_ray.agents import build_agents
from pw_ray.cluster.local import LocalWorld
from pw_ray.cluster.pool import SimulatorPool
from pw_ray.cluster.world import RayWorld
from pw_ray.config import PoolConfig, RenderConfig, SearchConfig, WorldConfig
from pw_ray.search.interfaces import Pair, TaskWorld, Transition
from pw_ray.search.parallel_world import ParallelWorldSearch
from pw_ray.tasks import TaskRecord
from pw_ray.world import Action, Simulator
from pw_ray.world.imaging import encode_jpeg
from pw_ray.world.observation import Needs
from pw_ray.world.state import SIGNATURE

WORLD = WorldConfig(render=RenderConfig(width=320, height=240, shadows=False))
KB = 1024
#: What a VLM run asks of each observation (the default provider settings: JPEG, quality 90).
VLM = Needs(channels=(), image="jpeg", quality=90, frames=True)
#: What the offline agents ask.
OFFLINE = build_agents("offline").needs


@dataclass(frozen=True)
class Case:
    """One candidate, with what the minimal loop needs precomputed (outside the timed region)."""

    parent: bytes
    action: Action
    parent_s: np.ndarray
    """The parent's integration state."""
    camera_pos: np.ndarray
    camera_quat: np.ndarray
    settle_steps: int

    @property
    def physical(self) -> bool:
        return not self.action.is_camera


def cases(task: TaskRecord, rounds: int) -> list[Case]:
    out: list[Case] = []
    with Simulator.for_task(task, WORLD) as sim:
        root = sim.reset()
        parents = [root.state]
        for name in ("turn_left", "move_up", "pick_up red_cube"):
            if any(a.name == name for a in root.actions):
                parents.append(sim.advance(root.state, name).state)
        for parent in parents:
            ws = sim.decode(parent)
            for action in sim.actions(parent):
                child = sim.advance(parent, action)
                pose = sim.decode(child.state).p
                out.append(
                    Case(
                        parent,
                        action,
                        ws.s.copy(),
                        np.asarray(pose.pos, dtype=float),
                        np.asarray(pose.quat(), dtype=float),
                        child.info.settle_steps,
                    )
                )
    return out * rounds


def minimal_rate(task: TaskRecord, work: list[Case]) -> float:
    """Candidates per second of the least a rollout has to do, in one process."""
    scene = task.load_scene(WORLD)
    model = scene.model
    data = mujoco.MjData(model)
    renderer = mujoco.Renderer(model, height=WORLD.render.height, width=WORLD.render.width)
    renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = False
    mid = scene.rig_mocap_id

    def one(case: Case) -> None:
        mujoco.mj_setState(model, data, case.parent_s, SIGNATURE)
        if case.physical:
            for _ in range(case.settle_steps):
                mujoco.mj_step(model, data)
        else:
            data.mocap_pos[mid] = case.camera_pos
            data.mocap_quat[mid] = case.camera_quat
        mujoco.mj_forward(model, data)
        renderer.update_scene(data, camera=scene.camera_id)
        encode_jpeg(renderer.render())

    try:
        one(work[0])  # warm: GL context, shaders
        start = time.perf_counter()
        for case in work:
            one(case)
        return len(work) / (time.perf_counter() - start)
    finally:
        renderer.close()


def simulator_run(
    task: TaskRecord, work: list[Case], needs: Needs, world: WorldConfig = WORLD
) -> tuple[float, dict[bool, list[int]]]:
    """(candidates per second, pickled bytes of each child by physical/camera)."""
    sizes: dict[bool, list[int]] = {True: [], False: []}
    with Simulator.for_task(task, world) as sim:
        sim.step(work[0].parent, work[0].action, needs)  # warm
        start = time.perf_counter()
        children = [sim.step(case.parent, case.action, needs) for case in work]
        rate = len(work) / (time.perf_counter() - start)
    for case, child in zip(work, children, strict=True):
        sizes[case.physical].append(len(pickle.dumps(child, protocol=5)))
    return rate, sizes


def pool_run(task: TaskRecord, work: list[Case], actors: int, needs: Needs, batch: int) -> tuple[float, float]:
    """(candidates per second, driver CPU ms per candidate)."""
    pool = SimulatorPool(PoolConfig(actors=actors, batch_size=batch, max_in_flight=2), WORLD)
    world = RayWorld(pool, task, needs)
    pairs: list[Pair] = [(c.parent, c.action) for c in work]

    async def run() -> tuple[float, float]:
        await world.expand(pairs[: 2 * actors])  # warm every actor
        wall, cpu = time.perf_counter(), time.process_time()
        await world.expand(pairs)
        wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
        return len(pairs) / wall, 1000 * cpu / len(pairs)

    try:
        return asyncio.run(run())
    finally:
        pool.shutdown()


class CountingWorld:
    """A TaskWorld that counts the world calls the search makes, in sequence (with speculation
    off each is one Ray round trip on the pool: its batches go out together)."""

    def __init__(self, inner: TaskWorld) -> None:
        self.inner = inner
        self.calls = 0

    @property
    def renders(self) -> int:
        return self.inner.renders

    async def reset(self) -> Transition:
        self.calls += 1
        return await self.inner.reset()

    async def probe(self, pairs: Sequence[Pair]) -> list[Transition]:
        self.calls += 1
        return await self.inner.probe(pairs)

    async def expand(self, pairs: Sequence[Pair]) -> list[Transition]:
        self.calls += 1
        return await self.inner.expand(pairs)

    async def close(self) -> None:
        await self.inner.close()


@dataclass
class ReplayCost:
    mode: str
    steps: int = 0
    trips: int = 0
    renders: int = 0
    seconds: float = 0.0
    decisions: list[Any] | None = None


def replay_costs(questions: int) -> list[ReplayCost]:
    """Per replay mode: world round trips, renders and seconds per search step, offline agents,
    speculation off, over the first ``questions`` mini questions (in process: the counts are
    what the pool would make; the seconds are one process's)."""
    tasks = list(pw_ray.load_tasks("builtin:mini"))[:questions]
    agents = build_agents("offline")
    out = []
    for mode in ("always", "verify", "trust"):
        cost = ReplayCost(mode, decisions=[])
        search = ParallelWorldSearch(SearchConfig(speculate=False, max_steps=4, replay=mode), agents)  # type: ignore[arg-type]
        for task in tasks:
            local = LocalWorld(task, WORLD, agents.needs)
            world = CountingWorld(local)
            try:
                start = time.perf_counter()
                result = asyncio.run(search.solve(task, world))  # type: ignore[arg-type]
                cost.seconds += time.perf_counter() - start
            finally:
                asyncio.run(local.close())
            cost.steps += result.stats.steps
            cost.trips += world.calls - 1  # the reset belongs to no step
            cost.renders += result.stats.renders - 1
            assert cost.decisions is not None
            cost.decisions.append(result.decisions())
        out.append(cost)
    return out


def memory() -> dict[str, float]:
    """The driver's resident set now (MiB): all, anonymous, shared memory (Ray's object store
    pages it has mapped), and the peak so far."""
    out = {"peak": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}  # KiB on Linux
    with open("/proc/self/status") as status:
        for line in status:
            key, _, value = line.partition(":")
            if key in ("VmRSS", "RssAnon", "RssShmem"):
                out[key] = int(value.split()[0]) / 1024
    return out


def stratified(tasks: Sequence[TaskRecord]) -> list[TaskRecord]:
    """The questions in turn from each subcategory (the suite lists them subcategory by
    subcategory), so that every slice of the throughput run is a like mix: over the suite's own
    order the readings rose while heavier subcategories arrived, whatever the count."""
    groups: dict[str, list[TaskRecord]] = {}
    for task in tasks:
        groups.setdefault(task.small_task, []).append(task)
    return [task for row in itertools.zip_longest(*groups.values()) for task in row if task is not None]


def throughput(counts: Sequence[int], release: bool = True) -> list[tuple[int, float, dict[str, float]]]:
    """(questions, questions per hour, driver memory after them) for growing slices of the
    built-in suite (:func:`stratified`), offline agents; the results of each slice are dropped
    before the reading, so the readings show what the driver keeps beyond the results it returns.
    ``release=False`` runs without the driver's heap release after each question."""
    tasks = stratified(pw_ray.load_tasks("builtin"))
    out = []
    if not release:
        from pw_ray import client

        client.release_freed_heap = lambda: False
    with pw_ray.ParallelWorld(world=WORLD.model_dump(), pool={"actors": 2}) as pw:
        done = 0
        for n in counts:
            start = time.perf_counter()
            results = pw.solve_many(tasks[done:n])
            took = time.perf_counter() - start
            rate = len(results) * 3600 / took
            del results
            gc.collect()
            out.append((n, rate, memory()))
            done = n
    return out


def verdict(ok: bool) -> str:
    return "PASS" if ok else "FAIL"


def mean_kb(values: list[int]) -> float:
    return float(np.mean(values)) / KB if values else 0.0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=2, help="repeat the candidate set this many times")
    parser.add_argument("--questions", type=int, default=4, help="mini questions for the replay-mode costs")
    parser.add_argument("--throughput", action="store_true", help="also run solve_many over built-in questions")
    parser.add_argument(
        "--counts", type=int, nargs="+", default=[16, 32, 48, 64], help="questions done at each RSS reading"
    )
    parser.add_argument("--throughput-only", action="store_true", help="only the solve_many run (a fresh driver)")
    parser.add_argument(
        "--without-heap-release", action="store_true", help="the throughput run without the heap release per question"
    )
    args = parser.parse_args()
    import ray

    if args.throughput_only:
        report_throughput(args.counts, release=not args.without_heap_release)
        return

    task = tabletop_task()
    work = cases(task, args.rounds)
    camera = sum(not c.physical for c in work)
    print(f"{len(work)} candidates ({camera} camera, {len(work) - camera} physical) at 320x240, no shadows")
    minimal = minimal_rate(task, work)
    single, vlm_sizes = simulator_run(task, work, VLM)
    offline, offline_sizes = simulator_run(task, work, OFFLINE)
    no_frames, _ = simulator_run(task, work, replace(VLM, frames=False))
    aliased = WORLD.model_copy(update={"render": WORLD.render.model_copy(update={"antialias": False})})
    no_aa, _ = simulator_run(task, work, VLM, aliased)
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    rows: list[tuple[str, float, float | None]] = [
        ("minimal loop", minimal, None),
        ("Simulator.step", single, None),
        ("  offline needs", offline, None),
        ("  no frames", no_frames, None),
        ("  no antialias", no_aa, None),
    ]
    pool_rates = {}
    batch = PoolConfig().batch_size
    setups = [(1, VLM, 8), (2, VLM, 8), (2, VLM, 32), (2, replace(VLM, frames=False), batch)]
    for n, needs, size in setups:
        label = f"pool N={n} b={size}" + ("" if needs.frames else " no frames")
        rate, cpu_ms = pool_run(task, work, n, needs, size)
        pool_rates[label] = (rate, cpu_ms)
        rows.append((label, rate, cpu_ms))
    ray.shutdown()
    costs = replay_costs(args.questions)

    print(f"{'setup':>24} | {'cand/s':>7} | {'ms/cand':>7} | {'x minimal':>9} | driver CPU ms/cand")
    for name, rate, cpu_ms in rows:
        cpu = f"{cpu_ms:.2f}" if cpu_ms is not None else ""
        print(f"{name:>24} | {rate:7.1f} | {1000 / rate:7.2f} | {rate / minimal:9.2f} | {cpu}")
    print("bytes to the driver per child (pickled transition):")
    for label, sizes in (("VLM agents (rgb JPEG)", vlm_sizes), ("offline agents (rgb, depth, seg)", offline_sizes)):
        print(f"  {label:>32}: {mean_kb(sizes[False]):6.1f} KB camera, {mean_kb(sizes[True]):6.1f} KB physical")
    print(f"replay modes over {args.questions} mini questions (offline agents, speculation off, max 4 steps):")
    print(f"  {'mode':>6} | {'steps':>5} | trips/step | renders/step | s/step | same decisions as always")
    for c in costs:
        steps = max(1, c.steps)
        same = c.decisions == costs[0].decisions
        print(
            f"  {c.mode:>6} | {c.steps:5d} | {c.trips / steps:10.2f} | {c.renders / steps:12.1f} | "
            f"{c.seconds / steps:6.2f} | {same}"
        )
    default = next(c for c in costs if c.mode == SearchConfig().replay)
    trips = default.trips / max(1, default.steps)
    camera_kb = mean_kb(vlm_sizes[False])
    rate2, cpu2 = pool_rates[f"pool N=2 b={batch} no frames"]
    framed, framed_cpu = pool_rates[f"pool N=2 b={batch}"] if batch in (8, 32) else (float("nan"), float("nan"))
    cpu2 = max(cpu2, framed_cpu)  # the driver's CPU judged on the heavier of the two
    print(f"goals (pool.batch_size {batch}, the default):")
    print(
        f"  pool N=2 >= 0.6 x 2 x minimal: {rate2 / (2 * minimal):.2f}  {verdict(rate2 >= 1.2 * minimal)}"
        f"  (same work per child; with ParallelWorld's frames {framed / (2 * minimal):.2f})"
    )
    print(f"  <= 64 KB per camera child:     {camera_kb:.0f} KB  {verdict(camera_kb <= 64)}")
    print(f"  <= 0.5 ms driver CPU per cand: {cpu2:.2f} ms  {verdict(cpu2 <= 0.5)}")
    print(f"  <= 2 round trips per step:     {trips:.1f} (replay {default.mode!r}, the default)  {verdict(trips <= 2)}")
    if args.throughput:
        report_throughput(args.counts, release=not args.without_heap_release)


#: How much the driver's own memory (its anonymous pages: heap, arrays, the results it would keep)
#: may differ between the first and the last reading and still count as not growing: a reading
#: falls wherever the last questions of a slice left glibc's free lists.
FLAT = 0.05


def report_throughput(counts: Sequence[int], release: bool = True) -> None:
    points = throughput(counts, release)
    print(
        "solve_many over the built-in suite, a subcategory at a time (every slice a like mix), 2 actors"
        + ("" if release else ", without the heap release after each question")
    )
    for n, per_hour, mem in points:
        print(
            f"  {n:>3} questions done, {per_hour:6.0f} questions/hour; driver RSS {mem['VmRSS']:.0f} MiB "
            f"(anonymous {mem['RssAnon']:.0f}, object store {mem['RssShmem']:.0f}), peak {mem['peak']:.0f} MiB"
        )
    first, last = points[0][2], points[-1][2]
    growth = last["RssAnon"] / first["RssAnon"] - 1
    print(
        f"  from {points[0][0]} to {points[-1][0]} questions: RSS {last['VmRSS'] - first['VmRSS']:+.0f} MiB "
        f"(anonymous {last['RssAnon'] - first['RssAnon']:+.0f}, object store {last['RssShmem'] - first['RssShmem']:+.0f}), "
        f"peak {last['peak'] - first['peak']:+.0f} MiB"
    )
    # the object store's pages are Ray's shared memory that the driver has read from, bounded by
    # the store, not by the questions; the driver's own memory is what must not grow
    print(
        f"  the driver's own memory does not grow with the questions (within {FLAT:.0%}): {growth:+.1%}  "
        f"{verdict(growth <= FLAT)}"
    )


if __name__ == "__main__":
    main()
