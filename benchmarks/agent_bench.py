"""The offline verifier's CPU per candidate, per scene size and search step, and a question's time.

The offline agents keep one grid and the routes' maps per question (pw_ray/agents/offline/memory.py),
so a candidate costs one projection of its image into a grid of bounded size, whatever the
scene's size and however long the route. This prints what that costs: ParallelWorld on the
zoo's counting question (which searches to the step budget) on a 1 m table and in walled rooms up
to 10 m x 10 m, the verifier's CPU seconds per candidate at each step (thread CPU time of its
ranking calls, divided by the candidates ranked), the spread over steps and scenes, and each
question's wall time.

    python benchmarks/agent_bench.py [--seed 7] [--rooms 3 10] [--questions 1]

The goals (issue on the offline agents' generalisation): at most 25 ms per candidate at 320x240,
flat within 20% from the table to the 10 m room and from step 1 to step 15, and a ParallelWorld
question in the 10 m room within 60 s on 2 cores.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from collections import defaultdict
from collections.abc import Callable
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # the zoo lives with the tests

import pw_ray
from pw_ray.agents.offline.verifier import OfflineVerifier
from pw_ray.config import RunConfig
from tests.agents.zoo import RELATIONS, instance, room, table

#: (step, candidates, CPU seconds) of every ranking call since the last reset
CALLS: list[tuple[int, int, float]] = []


def _timed(scored: Callable[..., Any]) -> Callable[..., Any]:
    def wrapper(self: OfflineVerifier, question: Any, history: Any, candidates: Any) -> Any:
        began = time.thread_time()
        try:
            return scored(self, question, history, candidates)
        finally:
            step = max((len(c.route) for c in candidates), default=len(history))
            CALLS.append((step, len(candidates), time.thread_time() - began))

    return wrapper


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--seed", type=int, default=7, help="the zoo draw's seed (the scenes' objects)")
    parser.add_argument(
        "--rooms", type=float, nargs="*", default=[3.0, 10.0], help="room sides (m), besides the 1 m table"
    )
    parser.add_argument("--questions", type=int, default=1, help="counting questions per scene")
    args = parser.parse_args()
    OfflineVerifier._scored = _timed(OfflineVerifier._scored)  # type: ignore[method-assign]
    scenes: list[tuple[str, Any]] = [("1 m table", lambda rng: table(0.5, 0.4, 0.75))]
    scenes += [(f"{side:g} m room", lambda rng, h=side / 2: room(h, h)) for side in args.rooms]
    count = RELATIONS.index("count")
    per_step: dict[str, dict[int, list[float]]] = {}
    walls: dict[str, list[float]] = defaultdict(list)
    with pw_ray.ParallelWorld(RunConfig(concurrency=1)) as pw:
        for name, layout in scenes:
            per_step[name] = defaultdict(list)
            for q in range(args.questions):
                task = instance(args.seed, count + q * len(RELATIONS), layout)
                CALLS.clear()
                began = time.perf_counter()
                result = pw.solve(task, method="parallelworld")
                walls[name].append(time.perf_counter() - began)
                for step, n, cpu in CALLS:
                    if n:
                        per_step[name][step].append(cpu / n)
                print(
                    f"{name}: {task.id} {walls[name][-1]:.1f} s, {result.stats.steps} steps, "
                    f"{result.stats.candidates} candidates, agent {result.stats.agent_s or 0:.1f} s, "
                    f"simulators {result.stats.sim_s or 0:.1f} s, correct={result.correct}",
                    flush=True,
                )
    steps = sorted({s for table_ in per_step.values() for s in table_})
    print("\nverifier CPU per candidate (ms), by step (the route's length)")
    print(f"{'scene':>12} " + " ".join(f"{s:>5}" for s in steps) + "   mean  max/min")
    means: dict[str, float] = {}
    for name, by in per_step.items():
        cells = [statistics.mean(by[s]) * 1000 if by.get(s) else None for s in steps]
        values = [c for c in cells if c is not None]
        means[name] = statistics.mean(values)
        spread = max(values) / min(values)
        row = " ".join(f"{c:5.1f}" if c is not None else "    -" for c in cells)
        print(f"{name:>12} {row} {means[name]:6.1f} {spread:7.2f}")
    print("(step spread: the mean of the last three steps over the mean of the first three)")
    for name, by in per_step.items():
        ordered = [statistics.mean(by[s]) for s in sorted(by)]
        if len(ordered) >= 6:
            first, last = statistics.mean(ordered[:3]), statistics.mean(ordered[-3:])
            print(
                f"{name:>12}: steps {min(by)}-{min(by) + 2} {first * 1000:.1f} ms, last three {last * 1000:.1f} ms "
                f"(ratio {last / first:.2f})"
            )
    low, high = min(means.values()), max(means.values())
    print(f"\nacross scenes: mean per candidate {low:.1f} to {high:.1f} ms (max/min {high / low:.2f})")
    for name, times in walls.items():
        print(f"{name}: ParallelWorld question wall time {statistics.mean(times):.1f} s (n={len(times)})")


if __name__ == "__main__":
    main()
