"""``pw-ray report``: the paper's tables from ``results.jsonl`` alone, plots and an HTML report.

Modules: ``data`` (rows as flat dicts, CSV), ``stats`` (Wilson intervals, exact paired tests),
``tables`` (the summary), ``markdown`` (summary.md), ``plots`` (SVG), ``tree`` (the search
tree, drawn by a script from data in the page) and ``pages`` (HTML). The run folder is read through :class:`~pw_ray.bench.log.RunFolder`;
what it builds (:class:`ReportPaths` and ``report/``) is output, never the log, and is written
through :meth:`~pw_ray.bench.log.RunFolder.write_outputs` too.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pw_ray.bench.log import RunFolder
from pw_ray.bench.report.browse import browse_body, index_data
from pw_ray.bench.report.data import COLUMNS, load_results, normalize, to_csv
from pw_ray.bench.report.markdown import to_markdown
from pw_ray.bench.report.pages import STYLE, TREE_SCRIPT, index_page, page, question_page, slug
from pw_ray.bench.report.plots import accuracy_vs_time
from pw_ray.bench.report.tables import summarize
from pw_ray.bench.report.tree import SCRIPT

__all__ = ["COLUMNS", "ReportPaths", "load_results", "summarize", "to_csv", "to_markdown", "write_report"]


@dataclass(frozen=True)
class ReportPaths:
    """The files :func:`write_report` wrote."""

    summary_md: Path
    summary_json: Path
    csv: Path
    html: Path
    """report/index.html; the question pages, plots and images are beside it."""


def write_report(run_dir: str | Path) -> ReportPaths:
    """Write summary.md, summary.json, results.csv and report/ (index.html, plots/, a page per question).

    The pages show the trace images where they lie in ``traces/`` (relative links, nothing is
    copied): serve or copy the run folder with its report.
    """
    run_dir = Path(run_dir)
    folder = RunFolder(run_dir)
    rows = [normalize(r.data()) for r in folder.rows()]
    summary = summarize(rows, list(folder.meta().variants))
    files: dict[str, bytes] = {
        "summary.json": json.dumps(summary, indent=2).encode(),
        "summary.md": to_markdown(summary).encode(),
        "results.csv": to_csv(load_results(run_dir)).encode(),
    }
    report = run_dir / "report"
    plots = accuracy_vs_time(rows)
    for name, svg in plots.items():
        files[f"report/plots/{name}"] = svg

    variants = list(dict.fromkeys(r["variant"] for r in rows))
    rows_by_key = {(r["variant"], r["task_id"]): r for r in rows}
    traces = {(trace.variant, trace.task.id): (path, trace) for path, trace in folder.traces()}
    tasks: dict[str, dict[str, Any]] = {}
    for r in rows:
        tasks.setdefault(r["task_id"], {"id": r["task_id"], "category": r["category"], "subcategory": r["subcategory"]})
    for (_, task_id), (_, trace) in traces.items():
        if task_id in tasks:
            tasks[task_id] = {**tasks[task_id], **trace.task.model_dump(exclude_unset=True), "id": task_id}

    questions = []
    for task_id, task in tasks.items():
        stem = slug(task_id)
        entries = []
        for v in variants:
            found = traces.get((v, task_id))
            src = _image_links(folder, found[0], report / "q") if found is not None else _no_images
            entries.append((v, rows_by_key.get((v, task_id)), found[1] if found else None, src))
        files[f"report/q/{stem}.html"] = question_page(task, entries).encode()
        questions.append((task_id, task["category"], task["subcategory"], f"q/{stem}.html"))
    index = index_page(summary, folder.meta().data(), sorted(plots), questions, rows_by_key, variants)
    files["report/index.html"] = index.encode()
    files["report/style.css"] = STYLE.encode()
    files[f"report/{TREE_SCRIPT}"] = SCRIPT.encode()
    files["report/questions.js"] = index_data(questions, rows_by_key, variants, [f"v-{slug(v)}" for v in variants])
    files["report/questions.html"] = page("pw_ray benchmark report: questions", browse_body(len(questions))).encode()
    folder.write_outputs(files)
    return ReportPaths(run_dir / "summary.md", run_dir / "summary.json", run_dir / "results.csv", report / "index.html")


def _image_links(folder: RunFolder, trace_folder: Path, page_folder: Path) -> Callable[[str], str | None]:
    """Links from a page in ``page_folder`` to a trace's images where they lie in ``traces/``
    (never copied; ``None`` for a missing one, which the page leaves out)."""

    def src(name: str) -> str | None:
        path = folder.trace_file(trace_folder, name)
        return None if path is None else Path(os.path.relpath(path, page_folder.resolve())).as_posix()

    return src


def _no_images(name: str) -> str | None:
    return None
