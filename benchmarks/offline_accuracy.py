"""Accuracy of every method on the built-in suite with the offline agents, per subcategory.

Methods: Passive Single-View, Active Exploration, ParallelWorld with the alternating schedule and
with fixed K = 2, 3, 4. Prints accuracy, mean steps and mean seconds per question per
subcategory, and writes the same as JSON with --json.

    python benchmarks/offline_accuracy.py [--source builtin] [--json results.json]
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from collections import defaultdict

import pw_ray
from pw_ray.config import RunConfig, ScheduleConfig

VARIANTS: dict[str, tuple[str, ScheduleConfig | None]] = {
    "Passive": ("passive", None),
    "Active": ("active", None),
    "PW schedule": ("parallelworld", ScheduleConfig()),
    "PW K=2": ("parallelworld", ScheduleConfig(kind="fixed", fixed_k=2)),
    "PW K=3": ("parallelworld", ScheduleConfig(kind="fixed", fixed_k=3)),
    "PW K=4": ("parallelworld", ScheduleConfig(kind="fixed", fixed_k=4)),
}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--source", default="builtin")
    parser.add_argument("--variants", nargs="*", default=list(VARIANTS), choices=list(VARIANTS))
    parser.add_argument("--json", help="also write the table as JSON here")
    args = parser.parse_args()
    tasks = pw_ray.load_tasks(args.source)
    subs = sorted({(t.big_task, t.small_task) for t in tasks})
    table: dict[str, dict[str, dict[str, float]]] = defaultdict(dict)
    with pw_ray.ParallelWorld(RunConfig(concurrency=4)) as pw:
        for name in args.variants:
            method, schedule = VARIANTS[name]
            if schedule is not None:
                pw.config = pw.config.model_copy(
                    update={"search": pw.config.search.model_copy(update={"schedule": schedule})}
                )
            started = time.perf_counter()
            results = pw.solve_many(tasks, method=method)
            by_sub = defaultdict(list)
            for task, result in zip(tasks, results, strict=True):
                by_sub[task.small_task].append(result)
            for _category, small in subs:
                rs = by_sub[small]
                table[name][small] = {
                    "accuracy": sum(bool(r.correct) for r in rs) / len(rs),
                    "steps": statistics.mean(r.stats.steps for r in rs),
                    "seconds": statistics.mean(r.stats.wall_s for r in rs),
                }
            overall = sum(bool(r.correct) for r in results) / len(results)
            table[name]["_overall"] = {"accuracy": overall, "seconds": time.perf_counter() - started}
            print(f"{name}: {overall:.1%} overall ({time.perf_counter() - started:.0f} s)", flush=True)
    print()
    header = f"{'subcategory':28s}" + "".join(f" | {n:>11s}" for n in args.variants)
    print(header)
    print("-" * len(header))
    for _category, small in subs:
        cells = "".join(f" | {table[n][small]['accuracy']:5.0%} {table[n][small]['steps']:5.1f}" for n in args.variants)
        print(f"{small:28s}{cells}")
    print(f"{'overall':28s}" + "".join(f" | {table[n]['_overall']['accuracy']:11.1%}" for n in args.variants))
    print("(cells: accuracy, mean steps)")
    if args.json:
        with open(args.json, "w", encoding="utf-8") as f:
            json.dump(table, f, indent=2)


if __name__ == "__main__":
    main()
