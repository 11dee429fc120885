"""``summary.md``: the tables as Markdown, the text ``pw-ray report`` prints."""

from __future__ import annotations

from typing import Any

from pw_ray.bench.report.tables import METHOD_COLUMNS


def pct(value: float | None) -> str:
    return "—" if value is None else f"{value:.1%}"


def accuracy_text(cell: dict[str, Any] | None) -> str:
    """``62.5% [30.6–86.3] 5/8``: accuracy, its 95% Wilson interval, correct/counted."""
    if cell is None:
        return "—"
    if not cell["n"]:
        return f"— 0/0{left_out_text(cell)}"
    return (
        f"{pct(cell['accuracy'])} [{cell['low']:.1%}–{cell['high']:.1%}] {cell['k']}/{cell['n']}{left_out_text(cell)}"
    )


def left_out_text(cell: dict[str, Any]) -> str:
    parts = [f"{cell['failed']} failed"] if cell["failed"] else []
    parts += [f"{cell['no_truth']} without truth"] if cell["no_truth"] else []
    return f" (+{', '.join(parts)})" if parts else ""


def seconds_text(value: float | None, n: int | None = None) -> str:
    if value is None:
        return "—"
    return f"{value:.2f} s" + (f" (n={n})" if n is not None else "")


def number_text(value: float | None, digits: int = 1) -> str:
    return "—" if value is None else f"{value:.{digits}f}"


NO_MODEL = "–"
"""A token or cost cell of agents that call no model: nothing was counted, so not 0."""


def cost_text(value: float | None, models: bool = True) -> str:
    """Dollars; "unknown" where a model has no price (never $0 for an unpriced run), "–" where
    no model was called."""
    if not models:
        return NO_MODEL
    return "unknown" if value is None else f"{value:.4f}"


def tokens_text(value: float | None, models: bool = True) -> str:
    """Mean model tokens, or "–" where no model was called."""
    return number_text(value, 0) if models else NO_MODEL


def p_text(p: float) -> str:
    return f"{p:.3g}" if p >= 0.001 else f"{p:.1e}"


def exclusions_text(summary: dict[str, Any]) -> str:
    return (
        f"{summary['rows']} results: {summary['counted']} counted in accuracy; left out: "
        f"{summary['failed_rows']} failed, {summary['no_truth_rows']} without ground truth. "
        f"{summary['forced_rows']} answers were forced at the step budget. "
        "Accuracy cells: accuracy [95% Wilson interval] correct/counted."
    )


def table1_note(summary: dict[str, Any]) -> str:
    """Which variant each Table 1 column is, for a run with several variants of one method."""
    named = ", ".join(f"{label}: {variant!r}" for label, variant in summary["table1_variants"].items() if variant)
    return f"Columns are one variant each ({named}); the per-variant table has every variant."


def to_markdown(summary: dict[str, Any]) -> str:
    lines = ["# Benchmark summary", "", exclusions_text(summary), "", "## Accuracy by method", ""]
    labels = [label for _, label in METHOD_COLUMNS]
    lines += ["| category | subcategory | " + " | ".join(labels) + " |", "|---|---|" + "---|" * len(labels)]
    for e in summary["table1"]:
        lines.append(
            f"| {e['category']} | {e['subcategory']} | "
            + " | ".join(accuracy_text(e[label]) for label in labels)
            + " |"
        )
    if summary["table1_variants"]:
        lines += ["", table1_note(summary)]
    widths = summary["widths"]
    if widths:
        time = summary["time"]
        lines += ["", f"## ParallelWorld by width setting: accuracy / mean {time['label']} / mean steps", ""]
        lines += [f"Time: `{time['field']}`, {time['label']} ({time['note']}).", ""]
        lines += ["| subcategory | " + " | ".join(widths) + " |", "|---|" + "---|" * len(widths)]
        for e in summary["table2"]:
            cells = [
                "—"
                if e[w] is None
                else f"{accuracy_text(e[w])} / {seconds_text(e[w]['time_s'], e[w]['time_n'])} / {number_text(e[w]['steps'])}"
                for w in widths
            ]
            lines.append(f"| {e['subcategory']} | " + " | ".join(cells) + " |")
    if summary["paired"]:
        lines += [
            "",
            "## Paired tests (exact two-sided McNemar / sign test on the discordant questions)",
            "",
            "| comparison | questions | wins | losses | both right | both wrong | p |",
            "|---|---|---|---|---|---|---|",
        ]
        for t in summary["paired"]:
            lines.append(
                f"| {t['a']} vs {t['b']} | {t['n']} | {t['wins']} | {t['losses']} | {t['both_right']} | "
                f"{t['both_wrong']} | {p_text(t['p_value'])} |"
            )
    lines += ["", "## Per question, by variant (means over ok rows)", ""]
    lines += [
        "Accuracy: correct/counted, an abstention counted wrong, failed rows left out. Coverage: "
        "questions with a result / attempted; strict: correct / attempted (a failed row is wrong). "
        "Conclusive: the share of counted answers that are valid, and the accuracy over those alone.",
        "",
        "| variant | questions | accuracy | coverage | strict | conclusive | conclusive accuracy | confidence | "
        "forced | failed | agent calls | model tokens | cost ($) | time (s) | steps |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for name, c in summary["per_variant"].items():
        lines.append(
            f"| {name} | {c['rows']} | {accuracy_text(c)} | {pct(c['coverage'])} | {pct(c['strict_accuracy'])} | "
            f"{pct(c['conclusive_share'])} | {pct(c['conclusive_accuracy'])} {c['conclusive_correct']}/"
            f"{c['conclusive']} | {number_text(c['confidence'], 2)} | {c['forced']} | {c['failed']} | "
            f"{number_text(c['agent_calls'])} | {tokens_text(c['tokens'], c['models'])} | "
            f"{cost_text(c['cost'], c['models'])} | "
            f"{number_text(c['time_s'], 2)} | {number_text(c['steps'])} |"
        )
    if summary["failed"]:
        lines += [
            "",
            "## Failed rows (left out of accuracy)",
            "",
            "| variant | question | error | step |",
            "|---|---|---|---|",
        ]
        for f in summary["failed"]:
            message = str(f["message"] or "").replace("|", "\\|").replace("\n", " ")
            lines.append(f"| {f['variant']} | {f['task_id']} | {f['type']}: {message} | {f['step']} |")
    return "\n".join(lines) + "\n"
