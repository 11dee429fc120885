"""The paper's tables and the paired tests, from result rows alone.

Table 1: accuracy per category and subcategory for Passive, Active and ParallelWorld (schedule).
Table 2: per subcategory, accuracy, mean time and mean steps for each width setting.
Per variant: counts (counted, failed, without ground truth, forced), accuracy, coverage, strict
accuracy and accuracy over conclusive answers (:func:`cell`), calls, tokens, cost and times per
question. Paired: ParallelWorld (schedule) against every other variant.

What is counted: a row enters accuracy when its status is ``ok`` and it has ground truth. Failed
rows and rows without ground truth are left out of accuracy (never counted as wrong), and the
tables say how many. Times and steps are means over ``ok`` rows (a failed row stopped early).
"""

from __future__ import annotations

import statistics
from collections import defaultdict
from collections.abc import Sequence
from typing import Any

from pw_ray.bench.report.data import normalize, uses_model
from pw_ray.bench.report.stats import Proportion, paired
from pw_ray.methods import METHODS

METHOD_COLUMNS = tuple((m.name, m.label) for m in METHODS.values())
"""Table 1's columns: (method, label) in registry order."""

TIME_FIELDS = {
    "busy_s": ("busy time per question", "the simulator, agent and rate-limiter seconds the question itself used"),
    "wall_s": (
        "wall time per question",
        "questions run concurrently and share simulators, so this includes waiting for other questions",
    ),
}
"""Per-question time columns (label, what it measures), preferred first: Table 2 shows the first
one every row carries."""


def time_field(rows: Sequence[dict[str, Any]]) -> str:
    """``busy_s`` when every ok row records it, else ``wall_s``."""
    ok = [r for r in rows if r["status"] == "ok"]
    if ok and all(isinstance(r.get("busy_s"), int | float) for r in ok):
        return "busy_s"
    return "wall_s"


def _mean(values: Sequence[float]) -> float | None:
    return float(statistics.mean(values)) if values else None


def _numbers(rows: Sequence[dict[str, Any]], key: str) -> list[float]:
    return [float(r[key]) for r in rows if isinstance(r.get(key), int | float) and not isinstance(r.get(key), bool)]


def cell(rows: Sequence[dict[str, Any]], time_key: str = "wall_s") -> dict[str, Any]:
    """Accuracy with its interval and n, what was left out, and mean time and steps over ok rows.

    ``accuracy`` is correct/counted: an answer Valid() rejects (an abstention) counts as wrong,
    a failed row is left out (the released summaries' ``accuracy_percent``). Over the questions
    with ground truth that were attempted (counted or failed): ``coverage`` is the share with a
    result and ``strict_accuracy`` correct/attempted, a failed row counting as wrong (their
    ``coverage_percent`` and ``strict_total_accuracy_percent``). ``conclusive_share`` is the share
    of counted rows whose answer is valid and ``conclusive_accuracy`` the accuracy over those
    alone, abstentions left out. Each is ``None`` where its denominator is 0."""
    counted = [r for r in rows if r["counted"]]
    conclusive = [r for r in counted if r["parsed"] is not None]
    right = sum(bool(r["correct"]) for r in conclusive)
    attempted = len(counted) + sum(r["status"] != "ok" for r in rows)
    ok = [r for r in rows if r["status"] == "ok"]
    times = _numbers(ok, time_key)
    return {
        **Proportion(sum(bool(r["correct"]) for r in counted), len(counted)).to_dict(),
        "coverage": Proportion(len(counted), attempted).value,
        "strict_accuracy": Proportion(sum(bool(r["correct"]) for r in counted), attempted).value,
        "conclusive": len(conclusive),
        "conclusive_correct": right,
        "conclusive_share": Proportion(len(conclusive), len(counted)).value,
        "conclusive_accuracy": Proportion(right, len(conclusive)).value,
        "rows": len(rows),
        "failed": sum(r["status"] != "ok" for r in rows),
        "no_truth": sum(r["status"] == "ok" and r["correct"] is None for r in rows),
        "forced": sum(bool(r["forced"]) for r in ok),
        "time_s": _mean(times),
        "time_n": len(times),
        "steps": _mean(_numbers(ok, "steps")),
    }


def has_widths(row: dict[str, Any]) -> bool:
    """Whether the row's method keeps a width per step (its rows are compared in Table 2)."""
    method = METHODS.get(row["method"])
    return method is not None and method.widths


def is_schedule(row: dict[str, Any]) -> bool:
    return has_widths(row) and row["width"] == "schedule"


def summarize(rows: Sequence[dict[str, Any]], variant_order: Sequence[str] = ()) -> dict[str, Any]:
    """Both tables, the per-variant costs, the paired tests and the failed rows, as plain data.

    ``variant_order`` is the run's variants as its config lists them (``run.json``); a method's
    Table 1 column is its first variant there (its first row's otherwise), so that two profiles
    of one method (``configs/bench/official.yaml``) are never pooled in one cell."""
    rows = [normalize(r) for r in rows]
    tkey = time_field(rows)
    subs = sorted({(r["category"], r["subcategory"]) for r in rows})
    # Table 1: one variant per method; ParallelWorld's is a schedule variant (widths: table 2)
    order = {name: i for i, name in enumerate(dict.fromkeys([*variant_order, *(r["variant"] for r in rows)]))}
    eligible = sorted((r for r in rows if not has_widths(r) or is_schedule(r)), key=lambda r: order[r["variant"]])
    column: dict[str, str] = {}
    for r in eligible:
        column.setdefault(r["method"], r["variant"])
    by_method: dict[tuple[str, str, str], list[dict[str, Any]]] = defaultdict(list)
    for r in rows:
        if column.get(r["method"]) == r["variant"]:
            by_method[(r["method"], r["category"], r["subcategory"])].append(r)
    others = {column[r["method"]] for r in eligible if r["variant"] != column[r["method"]]}
    table1 = []
    for category, sub in subs:
        entry: dict[str, Any] = {"category": category, "subcategory": sub}
        for method, label in METHOD_COLUMNS:
            group = by_method.get((method, category, sub))
            entry[label] = cell(group, tkey) if group else None
        table1.append(entry)
    overall1: dict[str, Any] = {"category": "all", "subcategory": "all"}
    for method, label in METHOD_COLUMNS:
        group = [r for (m, _, _), rs in by_method.items() if m == method for r in rs]
        overall1[label] = cell(group, tkey) if group else None
    # Table 2: width settings of ParallelWorld
    widths = sorted({r["width"] for r in rows if has_widths(r)}, key=lambda w: (w != "schedule", w))
    cells: dict[tuple[str, str], list[dict[str, Any]]] = defaultdict(list)
    for r in rows:
        if has_widths(r):
            cells[(r["subcategory"], r["width"])].append(r)
    table2 = []
    for sub in sorted({s for _, s in subs}):
        row2: dict[str, Any] = {"subcategory": sub}
        for w in widths:
            group = cells.get((sub, w), [])
            row2[w] = cell(group, tkey) if group else None
        table2.append(row2)
    overall2: dict[str, Any] = {"subcategory": "all"}
    for w in widths:
        overall2[w] = cell([r for (_, w2), rs in cells.items() if w2 == w for r in rs], tkey)
    if widths:
        table2.append(overall2)
    # per variant
    variants: dict[str, list[dict[str, Any]]] = defaultdict(list)
    for r in rows:
        variants[r["variant"]].append(r)
    per_variant = {}
    for name, rs in variants.items():
        ok = [r for r in rs if r["status"] == "ok"]
        entry = {
            "method": rs[0]["method"],
            "width": rs[0]["width"],
            **cell(rs, tkey),
            "confidence": _mean(_numbers(ok, "confidence")),
            "agent_calls": _mean(_numbers(ok, "agent_calls")),
            "model_calls": _mean(_numbers(ok, "model_calls")),
            "tokens": _mean(_numbers([{"t": (r["input_tokens"] or 0) + (r["output_tokens"] or 0)} for r in ok], "t")),
            # unknown (None) when any row's cost is unknown (a model without a price): a mean over
            # the priced rows alone would read as cheaper than the run was
            "cost": None if any(r.get("cost") is None for r in ok) else _mean(_numbers(ok, "cost")),
            # False for agents that call no model (offline): their tokens and cost read "–", not 0
            "models": any(uses_model(r) for r in rs),
        }
        for key in sorted(k for k in {k for r in ok for k in r} if k.endswith("_s") and _numbers(ok, k)):
            entry[f"mean_{key}"] = _mean(_numbers(ok, key))
        per_variant[name] = entry
    # paired tests: ParallelWorld (schedule) against every baseline and fixed-K variant
    outcomes = {name: {r["task_id"]: bool(r["correct"]) for r in rs if r["counted"]} for name, rs in variants.items()}
    tests = [
        paired(a, b, outcomes[a], outcomes[b]).to_dict()
        for a, ars in variants.items()
        if all(is_schedule(r) for r in ars)
        for b in variants
        if b != a
    ]
    failed = [
        {
            "variant": r["variant"],
            "task_id": r["task_id"],
            "type": r.get("error_type"),
            "message": r.get("error_message"),
            "step": r.get("error_step"),
        }
        for r in rows
        if r["status"] != "ok"
    ]
    return {
        "rows": len(rows),
        "counted": sum(r["counted"] for r in rows),
        "failed_rows": len(failed),
        "no_truth_rows": sum(r["status"] == "ok" and r["correct"] is None for r in rows),
        "forced_rows": sum(bool(r["forced"]) for r in rows if r["status"] == "ok"),
        "time": {"field": tkey, "label": TIME_FIELDS[tkey][0], "note": TIME_FIELDS[tkey][1]},
        "table1": [*table1, overall1],
        # each column's variant, named where a method has others that Table 1 leaves out
        "table1_variants": {label: column.get(method) for method, label in METHOD_COLUMNS} if others else {},
        "widths": widths,
        "table2": table2,
        "per_variant": per_variant,
        "paired": tests,
        "failed": failed,
    }
