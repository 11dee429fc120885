"""Accuracy of every method on a task suite with the offline agents, paired, per subcategory.

Methods: Passive Single-View, Active Exploration (15 steps, at least 1, and at the released
budget, 30 and 3: "Active 30/3"), ParallelWorld with the alternating schedule and
with fixed K = 2, 3, 4, and the three as the authors' released code runs them (configs/search/
*official.yaml: "... released"), all on the same questions. Prints accuracy per method and
subcategory with n (an abstention counted wrong: every row completes, so this is also the strict
accuracy); the conclusive share and the accuracy over conclusive answers; the paired wins and
losses of ParallelWorld (schedule) against every other variant with an exact two-sided sign-test
(McNemar) p-value; mean renders, verifier images, agent calls and seconds per question; and the
goals of issue 10 as PASS / FAIL lines. --json writes every row;
--from-json reports over rows written before (several files are merged, one row per variant and
question: e.g. a whole-suite run and a later run of new subcategories, whose seconds were then
measured in separate runs).

    python benchmarks/offline_accuracy.py [--suite builtin] [--subcategories cabinet ...] [--limit N]
        [--variants Active "PW schedule" ...] [--json results.json]
    python benchmarks/offline_accuracy.py --from-json run1.json run2.json [--variants ...]
    python benchmarks/offline_accuracy.py --zoo N [--zoo-seed S] [--variants ...]

--zoo N runs N questions of the zoo (tests/agents/zoo.py: scenes and wordings the agents were
not written for, every relation in turn) instead of a suite, drawn with a fresh seed unless
--zoo-seed gives one; the seed is printed, so a draw can be rerun.
"""

from __future__ import annotations

import argparse
import json
import math
import secrets
import statistics
import sys
import time
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pw_ray
from pw_ray.config import ActiveConfig, RunConfig, ScheduleConfig
from pw_ray.search.result import SolveResult

PROFILES = Path(__file__).resolve().parents[1] / "configs" / "search"

VARIANTS: dict[str, tuple[str, ScheduleConfig | ActiveConfig | Path | None]] = {
    "Passive": ("passive", None),
    "Active": ("active", None),
    # the paper's Active rules at the released budget: the budget's effect apart from the rules'
    "Active 30/3": ("active", ActiveConfig(max_steps=30, min_steps=3)),
    "PW schedule": ("parallelworld", ScheduleConfig()),
    "PW K=2": ("parallelworld", ScheduleConfig(kind="fixed", fixed_k=2)),
    "PW K=3": ("parallelworld", ScheduleConfig(kind="fixed", fixed_k=3)),
    "PW K=4": ("parallelworld", ScheduleConfig(kind="fixed", fixed_k=4)),
    "Passive released": ("passive", PROFILES / "passive_official.yaml"),
    "Active released": ("active", PROFILES / "active_official.yaml"),
    "PW released": ("parallelworld", PROFILES / "official.yaml"),
}
"""Name -> (method, its width schedule, its Active settings, or the profile whose search and
active sections it runs)."""
FIXED = ("PW K=2", "PW K=3", "PW K=4")


def sign_test(wins: int, losses: int) -> float:
    """Exact two-sided binomial p-value of ``wins`` against ``losses`` under p = 1/2 (ties dropped)."""
    n = wins + losses
    if n == 0:
        return 1.0
    k = min(wins, losses)
    tail = sum(math.comb(n, i) for i in range(k + 1)) / 2**n
    return min(1.0, 2 * tail)


@dataclass(frozen=True)
class Row:
    """What the report reads of one method's answer to one question."""

    task: str
    subcategory: str
    correct: bool
    """A failed row (``status: failed``) or an unscored one counts as wrong."""
    renders: int
    agent_calls: int
    seconds: float
    steps: int
    conclusive: bool = True
    """Its final answer is valid (rows written before this field read as conclusive)."""
    verifier_images: int = 0

    @classmethod
    def of(cls, task: Any, r: SolveResult) -> Row:
        s = r.stats
        return cls(
            task.id,
            task.small_task,
            getattr(r, "status", "ok") == "ok" and bool(r.correct),
            s.renders,
            s.verifier_calls + s.answer_calls + s.policy_calls,
            s.wall_s,
            s.steps,
            r.parsed is not None,
            s.verifier_images,
        )

    @classmethod
    def from_json(cls, row: dict[str, Any]) -> Row:
        """A row as ``--json`` wrote it."""
        s = row["stats"]
        return cls(
            row["task"],
            row["subcategory"],
            row.get("status", "ok") == "ok" and bool(row["correct"]),
            s["renders"],
            s["verifier_calls"] + s["answer_calls"] + s["policy_calls"],
            s["wall_s"],
            s["steps"],
            row.get("parsed", "") is not None,
            s.get("verifier_images", 0),
        )


def load_rows(paths: list[str], variants: list[str] | None) -> tuple[list[tuple[str, str]], dict[str, list[Row]]]:
    """Rows written by ``--json`` runs, merged: the questions (id, subcategory) in the order they
    first appear, and each variant's rows in that order. Every variant must have answered every
    question exactly once (a :class:`SystemExit` names what is missing or doubled, and where)."""
    by_variant: dict[str, dict[str, tuple[Row, str]]] = defaultdict(dict)
    questions: dict[str, str] = {}
    for path in paths:
        try:
            rows = json.loads(Path(path).read_text(encoding="utf-8"))
        except (OSError, json.JSONDecodeError) as e:
            raise SystemExit(f"--from-json {path}: {e}") from None
        for i, raw in enumerate(rows):
            try:
                variant, row = raw["variant"], Row.from_json(raw)
            except (KeyError, TypeError) as e:
                raise SystemExit(f"--from-json {path}: row {i} is not a row this benchmark wrote ({e!r})") from None
            if variants is not None and variant not in variants:
                continue
            if row.task in by_variant[variant]:
                raise SystemExit(
                    f"--from-json: {variant} answered {row.task} in both {by_variant[variant][row.task][1]} and {path}"
                )
            by_variant[variant][row.task] = (row, path)
            questions.setdefault(row.task, row.subcategory)
    if not by_variant:
        raise SystemExit(f"--from-json: no rows of the variants {variants} in {paths}")
    for variant, answered in by_variant.items():
        missing = [q for q in questions if q not in answered]
        if missing:
            raise SystemExit(f"--from-json: {variant} has no row for {len(missing)} questions, e.g. {missing[:3]}")
    order = [n for n in VARIANTS if n in by_variant]
    results = {n: [by_variant[n][q][0] for q in questions] for n in order}
    return list(questions.items()), results


def _subcategory_selected(task: Any, names: list[str]) -> bool:
    meta = task.metadata if isinstance(task.metadata, dict) else {}
    return task.small_task in names or meta.get("generator") in names


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--suite", default="builtin", help="a task source for pw_ray.load_tasks (default: builtin)")
    parser.add_argument(
        "--subcategories",
        nargs="*",
        default=None,
        help="only these subcategories: a record's small_task, or a built-in generator's slug (e.g. cabinet)",
    )
    parser.add_argument("--limit", type=int, default=None, help="only the first N questions of every subcategory")
    parser.add_argument("--zoo", type=int, metavar="N", help="N zoo questions instead of --suite (tests/agents/zoo.py)")
    parser.add_argument("--zoo-seed", type=int, help="the zoo draw's seed (default: a fresh one, printed)")
    parser.add_argument("--variants", nargs="*", default=list(VARIANTS), choices=list(VARIANTS))
    parser.add_argument("--concurrency", type=int, default=4)
    parser.add_argument("--json", help="also write every row as JSON here")
    parser.add_argument("--from-json", nargs="+", metavar="FILE", help="report over rows --json wrote, run nothing")
    args = parser.parse_args()
    if args.from_json:
        given = None if args.variants == list(VARIANTS) else args.variants
        questions, merged = load_rows(args.from_json, given)
        print(f"rows of {len(args.from_json)} file(s): {', '.join(args.from_json)}")
        report(questions, merged)
        return
    if args.zoo is not None:
        sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # the zoo lives with the tests
        from tests.agents.zoo import draw

        seed = args.zoo_seed if args.zoo_seed is not None else secrets.randbelow(2**31)
        print(f"zoo: {args.zoo} questions drawn with --zoo-seed {seed}", flush=True)
        tasks = draw(args.zoo, seed)
    else:
        tasks = list(pw_ray.load_tasks(args.suite))
    if args.subcategories is not None:
        tasks = [t for t in tasks if _subcategory_selected(t, args.subcategories)]
        if not tasks:
            parser.error(f"no question of {args.suite} is in the subcategories {args.subcategories}")
    if args.limit is not None:
        per: dict[str, int] = defaultdict(int)
        kept = []
        for t in tasks:
            if per[t.small_task] < args.limit:
                per[t.small_task] += 1
                kept.append(t)
        tasks = kept
    # one variant's results at a time: each becomes its rows (and its JSON) before the next runs,
    # so a run's memory is one variant's trees, not every variant's
    rows: dict[str, list[Row]] = {}
    dumped: list[dict[str, Any]] = []
    with pw_ray.ParallelWorld(RunConfig(concurrency=args.concurrency)) as pw:
        base = pw.config
        for name in args.variants:
            method, setting = VARIANTS[name]
            if isinstance(setting, Path):
                profile = RunConfig.from_yaml(setting)
                pw.config = base.model_copy(update={"search": profile.search, "active": profile.active})
            elif isinstance(setting, ActiveConfig):
                pw.config = base.model_copy(update={"active": setting})
            elif setting is not None:
                pw.config = base.model_copy(update={"search": base.search.model_copy(update={"schedule": setting})})
            else:
                pw.config = base
            started = time.perf_counter()
            results = pw.solve_many(tasks, method=method)
            rows[name] = [Row.of(t, r) for t, r in zip(tasks, results, strict=True)]
            if args.json:
                dumped += [
                    {"variant": name, "task": t.id, "subcategory": t.small_task, **r.to_dict()}
                    for t, r in zip(tasks, results, strict=True)
                ]
            del results
            acc = sum(r.correct for r in rows[name]) / len(tasks)
            print(f"{name}: {acc:.1%} of {len(tasks)} ({time.perf_counter() - started:.0f} s)", flush=True)
    report([(t.id, t.small_task) for t in tasks], rows)
    if args.json:
        with open(args.json, "w", encoding="utf-8") as f:
            json.dump(dumped, f, indent=1, default=str)


def report(tasks: list[tuple[str, str]], results: dict[str, list[Row]]) -> None:
    """Print the tables, the paired tests and the goals; ``tasks`` are (id, subcategory), and
    every variant's rows are in their order."""
    names = list(results)
    subs = sorted({sub for _, sub in tasks})
    by_sub: dict[str, list[int]] = defaultdict(list)
    for i, (_, sub) in enumerate(tasks):
        by_sub[sub].append(i)

    def acc(name: str, idx: list[int]) -> float:
        return sum(results[name][i].correct for i in idx) / len(idx)

    print()
    header = f"{'subcategory':28s} {'n':>3s}" + "".join(f" | {n:>11s}" for n in names)
    print(header)
    print("-" * len(header))
    for sub in subs:
        idx = by_sub[sub]
        print(f"{sub:28s} {len(idx):3d}" + "".join(f" | {acc(n, idx):11.0%}" for n in names))
    everything = list(range(len(tasks)))
    print(f"{'all':28s} {len(tasks):3d}" + "".join(f" | {acc(n, everything):11.1%}" for n in names))

    def conclusive(name: str) -> list[Row]:
        return [r for r in results[name] if r.conclusive]

    print(f"{'conclusive share':28s}    " + "".join(f" | {len(conclusive(n)) / len(tasks):11.1%}" for n in names))
    print(
        f"{'accuracy over conclusive':28s}    "
        + "".join(
            f" | {sum(r.correct for r in conclusive(n)) / len(conclusive(n)):11.1%}"
            if conclusive(n)
            else f" | {'-':>11s}"
            for n in names
        )
    )

    print()
    print(f"{'per question (mean)':28s}    " + "".join(f" | {n:>11s}" for n in names))
    for label, value in (
        ("renders", lambda r: r.renders),
        ("verifier images", lambda r: r.verifier_images),
        ("agent calls", lambda r: r.agent_calls),
        ("seconds", lambda r: r.seconds),
        ("steps", lambda r: r.steps),
    ):
        print(f"{label:28s}    " + "".join(f" | {statistics.mean(value(r) for r in results[n]):11.2f}" for n in names))

    goals: list[tuple[str, bool]] = []
    if "PW schedule" in results:
        print()
        print("paired: PW schedule against ...   wins  losses  ties  p (exact two-sided sign test)")
        for other in names:
            if other == "PW schedule":
                continue
            pairs = list(zip(results["PW schedule"], results[other], strict=True))
            wins = sum(a.correct and not b.correct for a, b in pairs)
            losses = sum(b.correct and not a.correct for a, b in pairs)
            ties = len(pairs) - wins - losses
            p = sign_test(wins, losses)
            print(f"  {other:30s} {wins:5d} {losses:7d} {ties:5d}  {p:.4f}")
            if other == "Active":
                for sub in subs:
                    sub_pairs = [pairs[i] for i in by_sub[sub]]
                    w = sum(a.correct and not b.correct for a, b in sub_pairs)
                    lo = sum(b.correct and not a.correct for a, b in sub_pairs)
                    print(f"    {sub:28s} {w:5d} {lo:7d} {len(sub_pairs) - w - lo:5d}  {sign_test(w, lo):.4f}")
                goals.append(
                    (f"PW schedule above Active overall with p < 0.05 (p = {p:.4f})", wins > losses and p < 0.05)
                )
    if {"PW schedule", "Active", "Passive"} <= set(results):
        ordered = [
            s for s in subs if acc("PW schedule", by_sub[s]) > acc("Active", by_sub[s]) > acc("Passive", by_sub[s])
        ]
        share = len(ordered) / len(subs)
        goals.append(
            (f"PW schedule > Active > Passive on {len(ordered)}/{len(subs)} subcategories (need 80%)", share >= 0.8)
        )
    if "Active" in results:
        a = acc("Active", everything)
        goals.append((f"Active no longer above 90% overall ({a:.1%})", a <= 0.9))
    fixed = [k for k in FIXED if k in results]
    if "PW schedule" in results and fixed:

        def per_second(name: str) -> float:
            return acc(name, everything) / max(statistics.mean(r.seconds for r in results[name]), 1e-9)

        best = max(fixed, key=per_second)
        goals.append(
            (
                f"PW schedule accuracy per second {per_second('PW schedule'):.4f} at or above the best fixed K "
                f"({best}: {per_second(best):.4f})",
                per_second("PW schedule") >= per_second(best),
            )
        )
    if goals:
        print()
        for text, ok in goals:
            print(f"{'PASS' if ok else 'FAIL'}: {text}")


if __name__ == "__main__":
    main()
