"""Per-question wall time of the search driver against a naive sequential implementation.

Agents with a fixed injected latency (default 200 ms per call) make the same decisions in every
variant: the verifier orders candidates by a hash of their action sequence, the answer agent
becomes confident at a fixed step. Variants, side by side on the same questions and pool:

- naive: one candidate per simulator call, one call at a time, one agent call at a time (no
  speculation); it prunes duplicates like the driver, so both make the same decisions;
- driver: batched expansion over the pool, duplicate pruning, speculation (the defaults);
- driver without speculation, and driver without duplicate pruning (what each contributes).

    python benchmarks/latency_bench.py [--delay 0.2] [--tasks 3] [--confident-at 6]
"""

from __future__ import annotations

import argparse
import asyncio
import hashlib
import os
import statistics
import time
from collections.abc import Sequence

os.environ.setdefault("LP_NUM_THREADS", "1")

import pw_ray
from pw_ray.agents.base import ActiveReply, Agents, AnswerReply, Candidate, Question, View
from pw_ray.cluster.pool import SimulatorPool
from pw_ray.cluster.world import RayWorld
from pw_ray.config import PoolConfig, SearchConfig, WorldConfig
from pw_ray.search.interfaces import Pair, TaskWorld, Transition
from pw_ray.search.parallel_world import ParallelWorldSearch
from pw_ray.search.result import SolveResult
from pw_ray.world.actions import Action


class FixedLatencyVerifier:
    def __init__(self, delay: float) -> None:
        self.delay = delay

    async def rank(self, question: Question, history: Sequence[View], candidates: Sequence[Candidate]) -> list[str]:
        await asyncio.sleep(self.delay)
        return [
            c.id
            for c in sorted(
                candidates, key=lambda c: hashlib.sha256("/".join(a.name for a in c.view.actions).encode()).digest()
            )
        ]


class FixedLatencyAnswerer:
    def __init__(self, delay: float, confident_at: int) -> None:
        self.delay, self.confident_at = delay, confident_at

    async def answer(self, question: Question, route: Sequence[View], *, force: bool = False) -> AnswerReply:
        await asyncio.sleep(self.delay)
        depth = len(route) - 1
        return AnswerReply(question.option_texts[0], 0.9 if depth >= self.confident_at else 0.3, "fixed")


class NoPolicy:
    async def act(self, question: Question, history: Sequence[View], actions: Sequence[Action]) -> ActiveReply:
        raise NotImplementedError("the latency benchmark runs ParallelWorld search only")


class OneAtATime:
    """The naive world: every candidate is its own simulator call, awaited before the next."""

    def __init__(self, inner: TaskWorld) -> None:
        self.inner = inner

    @property
    def renders(self) -> int:
        return self.inner.renders

    async def reset(self) -> Transition:
        return await self.inner.reset()

    async def probe(self, pairs: Sequence[Pair]) -> list[Transition]:
        return [(await self.inner.probe([p]))[0] for p in pairs]

    async def expand(self, pairs: Sequence[Pair]) -> list[Transition]:
        return [(await self.inner.expand([p]))[0] for p in pairs]

    async def close(self) -> None:
        await self.inner.close()


def run(variant: str, tasks: list[pw_ray.tasks.TaskRecord], pool: SimulatorPool, agents: Agents) -> list[SolveResult]:
    configs = {
        "naive": SearchConfig(speculate=False),
        "driver": SearchConfig(),
        "driver, no speculation": SearchConfig(speculate=False),
        "driver, no duplicate pruning": SearchConfig(dedupe=False),
    }
    search = ParallelWorldSearch(configs[variant], agents)

    async def solve_all() -> list[SolveResult]:
        out = []
        for task in tasks:
            world: TaskWorld = RayWorld(pool, task, agents.needs)
            if variant == "naive":
                world = OneAtATime(world)
            out.append(await search.solve(task, world))
        return out

    return asyncio.run(solve_all())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--delay", type=float, default=0.2, help="seconds per agent call")
    parser.add_argument("--tasks", type=int, default=3)
    parser.add_argument("--confident-at", type=int, default=6, help="depth at which the answer stops the search")
    parser.add_argument(
        "--repeats", type=int, default=2, help="interleaved repeats; the fastest counts (noisy machine)"
    )
    args = parser.parse_args()
    import ray

    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    tasks = [t for t in pw_ray.load_tasks("builtin:mini") if t.id.endswith("-000")][: args.tasks]
    agents = Agents(FixedLatencyVerifier(args.delay), FixedLatencyAnswerer(args.delay, args.confident_at), NoPolicy())
    pool = SimulatorPool(PoolConfig(actors=2), WorldConfig())
    run("driver", tasks[:1], pool, agents)  # warm the actors
    rows: dict[str, tuple[float, list[SolveResult]]] = {}
    for _ in range(args.repeats):
        for variant in ("naive", "driver", "driver, no speculation", "driver, no duplicate pruning"):
            start = time.perf_counter()
            results = run(variant, tasks, pool, agents)
            seconds = time.perf_counter() - start
            if variant not in rows or seconds < rows[variant][0]:
                rows[variant] = (seconds, results)
    pool.shutdown()
    ray.shutdown()
    naive_s, naive = rows["naive"]
    print(
        f"{len(tasks)} questions, {args.delay * 1000:.0f} ms per agent call, answer confident at depth {args.confident_at}"
    )
    print(f"{'variant':>30} | {'s/question':>10} | {'vs naive':>8} | {'rendered':>8} | {'pruned':>6} | same decisions")
    for variant, (seconds, results) in rows.items():
        same = [r.decisions() for r in results] == [r.decisions() for r in naive] if variant != "naive" else True
        rendered = statistics.mean(r.stats.renders for r in results)
        pruned = statistics.mean(r.stats.duplicates_pruned for r in results)
        print(
            f"{variant:>30} | {seconds / len(tasks):10.2f} | {seconds / naive_s:8.2f} | {rendered:8.0f} | {pruned:6.1f} | "
            f"{'yes' if same else 'no (pruning changes what is ranked)'}"
        )


if __name__ == "__main__":
    main()
