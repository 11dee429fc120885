"""``pw-ray report``: the paper's tables from ``results.jsonl`` alone, plots and an HTML report.

Modules: ``data`` (rows as flat dicts, CSV), ``stats`` (Wilson intervals, exact paired tests),
``tables`` (the summary), ``markdown`` (summary.md), ``plots`` (SVG), ``treesvg`` (the search
tree) and ``pages`` (HTML). The run folder is read through :class:`~pw_ray.bench.log.RunFolder`;
what this module writes (:class:`ReportPaths` and ``report/``) is output, never the log.
"""

from __future__ import annotations

import json
import posixpath
import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pw_ray.bench.log import RunFolder, Trace
from pw_ray.bench.report.data import COLUMNS, load_results, normalize, to_csv
from pw_ray.bench.report.markdown import to_markdown
from pw_ray.bench.report.pages import index_page, question_page, slug
from pw_ray.bench.report.plots import accuracy_vs_time
from pw_ray.bench.report.tables import summarize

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

    The report folder stands on its own: the images it shows are copied into it.
    """
    run_dir = Path(run_dir)
    folder = RunFolder(run_dir)
    rows = [normalize(r.data()) for r in folder.rows()]
    summary = summarize(rows)
    (run_dir / "summary.json").write_text(json.dumps(summary, indent=2), encoding="utf-8")
    (run_dir / "summary.md").write_text(to_markdown(summary), encoding="utf-8")
    (run_dir / "results.csv").write_text(to_csv(load_results(run_dir)), encoding="utf-8")
    report = run_dir / "report"
    if report.exists():
        shutil.rmtree(report)  # a page of a question no longer in the results must not linger
    (report / "q").mkdir(parents=True)
    (report / "plots").mkdir()
    plots = accuracy_vs_time(rows)
    for name, svg in plots.items():
        (report / "plots" / name).write_bytes(svg)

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
            prefix = f"{stem}_files/{slug(v)}/"
            if found is not None:
                _copy_images(found[0], found[1], report / "q" / prefix)
            entries.append((v, rows_by_key.get((v, task_id)), found[1] if found else None, prefix))
        (report / "q" / f"{stem}.html").write_text(question_page(task, entries), encoding="utf-8")
        questions.append((task_id, task["category"], task["subcategory"], f"q/{stem}.html"))
    index = index_page(summary, folder.meta().data(), sorted(plots), questions, rows_by_key, variants)
    (report / "index.html").write_text(index, encoding="utf-8")
    return ReportPaths(run_dir / "summary.md", run_dir / "summary.json", run_dir / "results.csv", report / "index.html")


def _copy_images(folder: Path, trace: Trace, dest: Path) -> None:
    names = [*trace.route_images, *trace.thumbnails.values()]
    if names:
        dest.mkdir(parents=True, exist_ok=True)
    for name in names:
        base = posixpath.basename(name)  # a bare file name: a trace never points outside its folder
        if (folder / base).is_file():
            shutil.copyfile(folder / base, dest / base)
