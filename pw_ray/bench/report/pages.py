"""The HTML report: an index with the tables and plots, and one page per question.

Every text that comes from a task, a model or an error is escaped. Pages link to files inside the
run folder only: the report's own, and the trace images in ``traces/``. The index lists the
first questions itself; ``questions.html`` browses all of them (:mod:`.browse`). A question
page's trees and candidates are data that ``tree.js`` draws (:mod:`.tree`).
"""

from __future__ import annotations

import hashlib
import json
import re
from collections.abc import Callable, Sequence
from html import escape
from typing import Any

from pw_ray.bench.log import Trace
from pw_ray.bench.report.browse import FIRST_PAGE
from pw_ray.bench.report.markdown import (
    cost_text,
    exclusions_text,
    left_out_text,
    number_text,
    p_text,
    pct,
    seconds_text,
    table1_note,
    tokens_text,
)
from pw_ray.bench.report.tables import METHOD_COLUMNS
from pw_ray.bench.report.tree import route_ids, tree_block

STYLE = """
body{font-family:system-ui,sans-serif;margin:2em;color:#222;max-width:1400px}
table{border-collapse:collapse;margin:.6em 0 1.4em}td,th{border:1px solid #ccc;padding:3px 8px;text-align:left;vertical-align:top}
th{background:#f3f3f3}caption{text-align:left;font-weight:600;padding:4px 0;caption-side:top;width:max-content;max-width:70em}
td.num{text-align:right;font-variant-numeric:tabular-nums}
.ok{color:#1a7f37;font-weight:600}.bad{color:#c62828;font-weight:600}.na{color:#777}
.fail{color:#fff;background:#c62828;padding:0 4px;border-radius:3px}
.forced{color:#5a3e00;background:#ffe08a;padding:0 4px;border-radius:3px;font-size:90%}
.ci{color:#666;font-size:90%}.note{color:#555}
figure{margin:1em 0}figure img{max-width:100%;border:1px solid #ddd}
.treebox{overflow:auto;max-height:80vh;border:1px solid #ddd;margin:.5em 0}
svg.tree path.edge{fill:none;stroke:#bbb;stroke-width:1}
svg.tree path.edge.kept{stroke:#6aa5e8;stroke-width:1.5}
svg.tree path.edge.route{stroke:#d18f00;stroke-width:3}
svg.tree g.node circle{fill:#ccc;stroke:#999}svg.tree g.node text{font-size:11px;fill:#777}
svg.tree g.node.kept circle{fill:#6aa5e8;stroke:#0b3d91}svg.tree g.node.kept text{fill:#0b3d91}
svg.tree g.node.route circle{fill:#ffc93c;stroke:#d18f00;stroke-width:2}svg.tree g.node.route text{fill:#5a3e00;font-weight:600}
svg.tree g.node.pruned circle{fill:#fff;stroke-dasharray:2 2}svg.tree g.node.pruned text{text-decoration:line-through}
.gallery{display:flex;flex-wrap:wrap;gap:6px;margin:4px 0 12px}
.cand{border:1px solid #ccc;border-radius:4px;padding:3px;font-size:11px;width:110px;background:#fafafa}
.cand.kept{border-color:#6aa5e8;background:#eef6ff}.cand.route{border:2px solid #d18f00;background:#fff7e0}
div.cand img{display:block;max-width:104px;max-height:104px;margin:0 auto 2px}
.route img{max-width:240px;border:1px solid #ccc;margin:2px}
pre.reason{white-space:pre-wrap;margin:0;font-size:90%;max-width:60em}
table.steps td,table.checks td:nth-child(odd){text-align:right;font-variant-numeric:tabular-nums}
table.steps td:nth-child(6),table.checks td:nth-child(5){text-align:left}
table.checks td:nth-child(5){white-space:pre-wrap;font-family:monospace;font-size:90%;max-width:60em}
td.v-c{color:#1a7f37}td.v-w{color:#c62828}td.v-f{background:#fde0e0}td.v-n,td.v-na{color:#777}
"""


TREE_SCRIPT = "tree.js"
"""The report's file that draws every question page's trees and candidates (:data:`.tree.SCRIPT`)."""

NO_SCRIPT = "<noscript><p class='na'>The tree and the candidates are drawn by tree.js: allow scripts.</p></noscript>"

FAILED_SHOWN = 200
"""Failed rows the index lists (a run failing everywhere must not make the index huge)."""


def slug(text: str) -> str:
    """A file name for ``text`` that cannot collide with another's or leave its folder."""
    readable = re.sub(r"[^A-Za-z0-9_-]+", "_", text).strip("_")[:40]
    return f"{readable or 'x'}-{hashlib.sha256(text.encode()).hexdigest()[:8]}"


def esc(value: Any) -> str:
    return escape(str(value), quote=True)


def page(title: str, body: str, root: str = "", scripts: Sequence[str] = ()) -> str:
    """An HTML page; ``root`` leads from it to the report folder, where ``style.css`` (:data:`STYLE`)
    and the ``scripts`` it runs at its end lie (one file each rather than a copy in each of
    thousands of pages)."""
    run = "".join(f"<script src='{root}{name}'></script>" for name in scripts)
    return (
        f"<!doctype html><html lang='en'><head><meta charset='utf-8'><title>{esc(title)}</title>"
        f"<link rel='stylesheet' href='{root}style.css'></head><body>{body}{run}</body></html>"
    )


def verdict_html(row: dict[str, Any] | None) -> str:
    if row is None:
        return "<span class='na'>not run</span>"
    if row["status"] != "ok":
        return "<span class='fail'>failed</span>"
    text = {True: "<span class='ok'>correct</span>", False: "<span class='bad'>wrong</span>"}.get(
        row["correct"], "<span class='na'>no ground truth</span>"
    )
    return text + (
        " <span class='forced' title='forced final choice at the step budget'>forced</span>" if row["forced"] else ""
    )


def acc_html(cell: dict[str, Any] | None) -> str:
    if cell is None:
        return "<td class='na'>—</td>"
    if not cell["n"]:
        return f"<td class='num'>— <span class='ci'>n=0{esc(left_out_text(cell))}</span></td>"
    return (
        f"<td class='num'>{pct(cell['accuracy'])} <span class='ci'>[{cell['low']:.1%}–{cell['high']:.1%}]</span> "
        f"<span class='ci'>{cell['k']}/{cell['n']}{esc(left_out_text(cell))}</span></td>"
    )


def _table(table_id: str, caption: str, head: Sequence[str], body: Sequence[str], cls: str = "") -> str:
    attrs = f"id='{table_id}'" + (f" class='{cls}'" if cls else "")
    return (
        f"<table {attrs}><caption>{esc(caption)}</caption><thead><tr>"
        + "".join(f"<th>{esc(h)}</th>" for h in head)
        + "</tr></thead><tbody>"
        + "".join(body)
        + "</tbody></table>"
    )


def index_page(
    summary: dict[str, Any],
    run_meta: dict[str, Any],
    plots: Sequence[str],
    questions: Sequence[tuple[str, str, str, str]],
    rows_by_key: dict[tuple[str, str], dict[str, Any]],
    variants: Sequence[str],
) -> str:
    """``questions``: (task id, category, subcategory, page path) in order."""
    parts = ["<h1>pw_ray benchmark report</h1>"]
    meta = {k: v for k, v in run_meta.items() if k != "config" and not isinstance(v, dict | list)}
    if meta:
        parts.append("<p class='note'>" + " · ".join(f"{esc(k)}: {esc(v)}" for k, v in meta.items()) + "</p>")
    parts.append(f"<p id='exclusions'>{esc(exclusions_text(summary))}</p>")
    labels = [label for _, label in METHOD_COLUMNS]
    parts.append(
        _table(
            "table1",
            "Table 1: accuracy by method (ParallelWorld = the width schedule)",
            ["category", "subcategory", *labels],
            [
                f"<tr><td>{esc(e['category'])}</td><td>{esc(e['subcategory'])}</td>"
                + "".join(acc_html(e[label]) for label in labels)
                + "</tr>"
                for e in summary["table1"]
            ],
        )
    )
    if summary["table1_variants"]:
        parts.append(f"<p class='note'>{esc(table1_note(summary))}</p>")
    widths = summary["widths"]
    if widths:
        body = []
        for e in summary["table2"]:
            cells = []
            for w in widths:
                c = e[w]
                if c is None:
                    cells.append("<td class='na'>—</td>")
                    continue
                cells.append(
                    acc_html(c)[:-5]
                    + f"<br>{esc(seconds_text(c['time_s'], c['time_n']))} · {number_text(c['steps'])} steps</td>"
                )
            body.append(f"<tr><td>{esc(e['subcategory'])}</td>{''.join(cells)}</tr>")
        parts.append(
            _table(
                "table2",
                f"Table 2: ParallelWorld by width setting — accuracy, mean {summary['time']['label']} "
                f"({summary['time']['field']}: {summary['time']['note']}), mean steps",
                ["subcategory", *widths],
                body,
            )
        )
    if summary["paired"]:
        parts.append(
            _table(
                "paired",
                "Paired tests: ParallelWorld (schedule) against each variant on the questions both answered "
                "with ground truth — exact two-sided McNemar (sign test on the discordant questions)",
                ["comparison", "questions", "wins", "losses", "both right", "both wrong", "p"],
                [
                    f"<tr><td>{esc(t['a'])} vs {esc(t['b'])}</td><td class='num'>{t['n']}</td><td class='num'>{t['wins']}</td>"
                    f"<td class='num'>{t['losses']}</td><td class='num'>{t['both_right']}</td>"
                    f"<td class='num'>{t['both_wrong']}</td><td class='num'>{p_text(t['p_value'])}</td></tr>"
                    for t in summary["paired"]
                ],
            )
        )
    time_cols = sorted({k for c in summary["per_variant"].values() for k in c if k.startswith("mean_")})
    parts.append(
        _table(
            "variants",
            "Per variant: accuracy and means per question over ok rows",
            [
                "variant",
                "method",
                "width",
                "questions",
                "accuracy",
                "confidence",
                "forced",
                "failed",
                "no truth",
                "agent calls",
                "model calls",
                "tokens",
                "cost ($)",
                "steps",
                *(f"{k[5:]}" for k in time_cols),
            ],
            [
                f"<tr><td>{esc(name)}</td><td>{esc(c['method'])}</td><td>{esc(c['width'])}</td><td class='num'>{c['rows']}</td>"
                + acc_html(c)
                + f"<td class='num'>{number_text(c['confidence'], 2)}</td>"
                + "".join(f"<td class='num'>{v}</td>" for v in (c["forced"], c["failed"], c["no_truth"]))
                + "".join(f"<td class='num'>{number_text(c[k], 1)}</td>" for k in ("agent_calls", "model_calls"))
                + f"<td class='num'>{tokens_text(c['tokens'], c['models'])}</td>"
                + f"<td class='num'>{cost_text(c['cost'], c['models'])}</td><td class='num'>{number_text(c['steps'], 1)}</td>"
                + "".join(f"<td class='num'>{number_text(c.get(k), 3)}</td>" for k in time_cols)
                + "</tr>"
                for name, c in summary["per_variant"].items()
            ],
        )
    )
    for name in plots:
        what = "per subcategory" if "subcategory" in name else "all questions"
        parts.append(
            f"<figure><img class='plot' src='plots/{esc(name)}' alt='accuracy against time, {what}'>"
            f"<figcaption>Accuracy against mean {esc(summary['time']['label'])}, {what}; bars: 95% Wilson intervals.</figcaption></figure>"
        )
    if summary["failed"]:
        failed = summary["failed"]
        more = f"; the first {FAILED_SHOWN} here, every one in results.csv" if len(failed) > FAILED_SHOWN else ""
        parts.append(
            _table(
                "failed",
                f"Failed rows ({len(failed)}{more}), left out of accuracy",
                ["variant", "question", "error", "message", "step"],
                [
                    f"<tr><td>{esc(f['variant'])}</td><td>{esc(f['task_id'])}</td><td>{esc(f['type'])}</td>"
                    f"<td>{esc(f['message'])}</td><td>{esc('—' if f['step'] is None else f['step'])}</td></tr>"
                    for f in failed[:FAILED_SHOWN]
                ],
            )
        )
    if len(questions) > FIRST_PAGE:
        parts.append(
            f"<p id='browse'>The first {FIRST_PAGE} of {len(questions)} questions below; "
            "<a href='questions.html'>browse and filter all of them</a>.</p>"
        )
    parts.append(
        _table(
            "questions",
            "Questions: every method's verdict (open a question to compare the methods)",
            ["question", "category", "subcategory", *variants],
            [
                f"<tr><td><a href='{esc(href)}'>{esc(task_id)}</a></td><td>{esc(cat)}</td><td>{esc(sub)}</td>"
                + "".join(
                    f"<td><a href='{esc(href)}#v-{slug(v)}'>{verdict_html(rows_by_key.get((v, task_id)))}</a></td>"
                    if (v, task_id) in rows_by_key
                    else "<td class='na'>—</td>"
                    for v in variants
                )
                + "</tr>"
                for task_id, cat, sub, href in questions[:FIRST_PAGE]
            ],
        )
    )
    return page("pw_ray benchmark report", "".join(parts))


ImageLinks = Callable[[str], str | None]
"""A trace's image name -> the link to it from the page (``None``: missing, left out)."""


def question_page(
    task: dict[str, Any],
    entries: Sequence[tuple[str, dict[str, Any] | None, Trace | None, ImageLinks]],
) -> str:
    """``entries``: (variant, row, trace, its image links) for every variant in order."""
    parts = [
        "<p><a href='../index.html'>← all questions</a></p>",
        f"<h1>{esc(task['id'])}</h1><p>{esc(task.get('category', ''))} / {esc(task.get('subcategory', ''))}</p>",
    ]
    if "question" in task:
        parts.append(f"<p><b>Question:</b> {esc(task['question'])}</p>")
        parts.append(f"<p><b>Options:</b> {esc(json.dumps(task.get('options'), ensure_ascii=False))}</p>")
        parts.append(f"<p><b>Ground truth:</b> {esc(json.dumps(task.get('answer'), ensure_ascii=False))}</p>")
    head = [
        "variant",
        "method",
        "width",
        "verdict",
        "answer",
        "parsed",
        "confidence",
        "steps",
        "stop reason",
        "time",
        "agent calls",
        "error",
    ]
    body = []
    for variant, row, _, _ in entries:
        if row is None:
            body.append(f"<tr><td>{esc(variant)}</td><td colspan='{len(head) - 1}' class='na'>not run</td></tr>")
            continue
        error = (
            ""
            if row["status"] == "ok"
            else f"{row.get('error_type')}: {row.get('error_message')} (step {row.get('error_step')})"
        )
        time_s = row.get("busy_s") if isinstance(row.get("busy_s"), int | float) else row.get("wall_s")
        body.append(
            f"<tr><td><a href='#v-{slug(variant)}'>{esc(variant)}</a></td><td>{esc(row['method'])}</td><td>{esc(row['width'])}</td>"
            f"<td>{verdict_html(row)}</td><td>{esc(row['answer'] if row['answer'] is not None else '—')}</td>"
            f"<td>{esc(row['parsed'] if row['parsed'] is not None else '—')}</td>"
            f"<td class='num'>{number_text(row['confidence'], 2)}</td><td class='num'>{esc(row['steps'] if row['steps'] is not None else '—')}</td>"
            f"<td>{esc(row['stop_reason'] or '—')}</td><td class='num'>{esc(seconds_text(time_s))}</td>"
            f"<td class='num'>{esc(row['agent_calls'] if row['agent_calls'] is not None else '—')}</td><td>{esc(error)}</td></tr>"
        )
    parts.append(_table("compare", "Every method on this question", head, body))
    for variant, row, trace, src in entries:
        parts.append(_variant_section(variant, row, trace, src))
    trees = any(trace is not None and trace.result.get("nodes") for _, _, trace, _ in entries)
    return page(f"{task['id']}", "".join(parts), root="../", scripts=[TREE_SCRIPT] if trees else [])


def _variant_section(variant: str, row: dict[str, Any] | None, trace: Trace | None, src: ImageLinks) -> str:
    anchor = f"v-{slug(variant)}"
    parts = [f"<section id='{anchor}'><h2>{esc(variant)} {verdict_html(row)}</h2>"]
    if row is not None and row["status"] != "ok":
        parts.append(
            f"<p class='bad'>Failed at step {esc(row.get('error_step'))}: {esc(row.get('error_type'))}: {esc(row.get('error_message'))}</p>"
        )
    if trace is None:
        parts.append("<p class='na'>No trace.</p></section>")
        return "".join(parts)
    result = trace.result
    stats = result.get("stats") or {}
    parts.append(
        f"<p><b>Answer:</b> {esc(result.get('answer'))} (confidence {number_text(result.get('confidence'), 2)}) · "
        f"<b>stop reason:</b> {esc(stats.get('stop_reason') or '—')} · <b>steps:</b> {esc(stats.get('steps'))} · "
        f"<b>wall time:</b> {esc(seconds_text(stats.get('wall_s')))}</p>"
    )
    if result.get("reasoning"):
        parts.append(f"<p><b>Reasoning:</b></p><pre class='reason'>{esc(result['reasoning'])}</pre>")
    nodes = result.get("nodes") or []
    steps = result.get("steps") or []
    by_id = {n["id"]: n for n in nodes}
    final_leaf = steps[-1]["kept"][0] if steps and steps[-1].get("kept") else None
    final = route_ids(nodes, final_leaf)
    parts.append(f"<p><b>Final route:</b> {esc(' → '.join(result.get('route') or []) or '(start view)')}</p>")
    if nodes:
        kept_leaves = steps[-1]["kept"] if steps else []
        routes = [
            " → ".join(by_id[i]["action"] or "start" for i in route_ids(nodes, leaf)[1:]) or "(start view)"
            for leaf in kept_leaves
        ]
        parts.append(
            "<p><b>Kept routes at the last step</b> (verifier's order): "
            + "".join(f"<br>{i + 1}. {esc(r)}" for i, r in enumerate(routes))
            + "</p>"
        )
        parts.append(
            "<h3>Tree</h3><p class='note'>gray: a candidate not kept · blue: kept at its step · gold: the final top-1 route · "
            "hollow, struck: a duplicate world, neither rendered nor ranked · #n: the verifier's rank</p>"
        )
        parts.append(f"<div class='treebox' id='{anchor}-tree'>{NO_SCRIPT}</div>")
    if steps:
        keys = sorted({k for s in steps for k in s.get("seconds", {})}, key=lambda k: (k == "total", k))
        parts.append(
            _table(
                f"{anchor}-steps",
                "Per step: width, candidates and timings (s)",
                ["step", "K", "candidates", "rendered", "duplicates", "kept", *keys],
                [
                    f"<tr><td>{s['step']}</td><td>{s['width']}</td><td>{s['candidates']}</td>"
                    f"<td>{s['rendered']}</td><td>{s['duplicates']}</td>"
                    f"<td>{esc(', '.join(by_id[i]['action'] or 'start' if i in by_id else str(i) for i in s['kept']))}</td>"
                    + "".join(f"<td>{number_text(s.get('seconds', {}).get(k), 3)}</td>" for k in keys)
                    + "</tr>"
                    for s in steps
                ],
                cls="steps",
            )
        )
    if nodes:
        parts.append(f"<h3>Candidates in the verifier's order</h3><div id='{anchor}-cands'></div>")
        parts.append(tree_block(anchor, trace, final, src))
    checkpoints = result.get("checkpoints") or []
    if checkpoints:
        parts.append(
            _table(
                f"{anchor}-checkpoints",
                "Checkpoints: the answer agent at each step",
                ["step", "answer", "confidence", "valid", "reasoning"],
                [
                    f"<tr><td>{esc(c['step'])}</td><td>{esc(c['answer'])}</td><td>{number_text(c['confidence'], 2)}</td>"
                    f"<td>{'yes' if c['valid'] else 'no'}</td><td>{esc(c.get('reasoning', ''))}</td></tr>"
                    for c in checkpoints
                ],
                cls="checks",
            )
        )
    if trace.route_images:
        parts.append("<h3>Route images</h3><div class='route'>")
        links = [src(name) for name in trace.route_images]
        parts += [f"<img src='{esc(link)}' alt='route depth {i}'>" for i, link in enumerate(links) if link]
        parts.append("</div>")
    parts.append("</section>")
    return "".join(parts)
