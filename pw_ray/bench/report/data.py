"""Results as data: the rows of ``results.jsonl`` as flat dicts, ready for pandas or a CSV file."""

from __future__ import annotations

import csv
import io
import json
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

from pw_ray.agents.backends import BACKENDS
from pw_ray.bench.log import DETAIL_FIELDS, RESULTS, Row, RowError, RunFolder
from pw_ray.errors import BenchError


def _columns() -> tuple[str, ...]:
    out: list[str] = []
    for name in Row.model_fields:
        if name == "error":
            out += [f"error_{key}" for key in RowError.model_fields]
        elif name not in DETAIL_FIELDS:
            out.append(name)
        if name == "correct":
            out.append("counted")  # derived: whether the row enters accuracy
    return tuple(out)


COLUMNS = _columns()
"""The leading columns of :func:`load_results`, in order: the fields of :class:`~pw_ray.bench.log.Row`
but its details, ``error`` flattened, ``counted`` after ``correct`` (any other fields a row has
follow, sorted).

``status`` is ``ok`` or ``failed`` (rows written before failures were recorded are ``ok``);
``forced`` is True when the answer came from the forced final choice at the step budget;
``correct`` is True/False, or None when the task has no ground truth or the row failed;
``counted`` is True when the row enters accuracy (``ok`` and ``correct`` not None);
``parsed`` is the normalized answer (a sequence answer as the JSON text of a list; None when invalid);
``wall_s`` is the question's wall time, ``busy_s`` the busy time the runner recorded (None when
it did not); ``error_*`` describe a failed row (``error_step``: the step it reached)."""


def normalize(row: dict[str, Any]) -> dict[str, Any]:
    """One row with every :data:`COLUMNS` key, nested fields flattened (``error.type`` -> ``error_type``)."""
    flat: dict[str, Any] = dict.fromkeys(COLUMNS)
    for key, value in row.items():
        if isinstance(value, dict):
            for sub, inner in value.items():
                flat[f"{key}_{sub}"] = _scalar(inner)
        else:
            flat[key] = _scalar(value)
    flat["status"] = flat["status"] or "ok"
    for key in ("category", "subcategory"):  # grouping keys: a row without one groups under ""
        flat[key] = flat[key] or ""
    flat["forced"] = bool(flat["forced"])
    if flat["status"] != "ok":
        flat["correct"] = None
    flat["counted"] = flat["status"] == "ok" and flat["correct"] is not None
    return flat


def uses_model(row: dict[str, Any]) -> bool:
    """Whether the row's agents call a model, so that its tokens and cost mean something; rows
    written before the backend was recorded call one when they made a model call."""
    agents = row.get("agents")
    if agents:
        return agents not in BACKENDS
    return bool(row.get("model_calls"))


def _scalar(value: Any) -> Any:
    return json.dumps(value) if isinstance(value, list | dict | tuple) else value


def columns_of(rows: Iterable[dict[str, Any]]) -> list[str]:
    extra = sorted({key for row in rows for key in row} - set(COLUMNS))
    return [*COLUMNS, *extra]


def load_results(run_dir: str | Path) -> list[dict[str, Any]]:
    """The rows of a run folder's ``results.jsonl`` as flat dicts with the same keys.

    ``pandas.DataFrame(load_results("runs/mini"))`` gives one row per (variant, question); see
    :data:`COLUMNS` for what the columns mean.
    """
    folder = RunFolder(run_dir)
    if not folder.has_results():
        raise BenchError(f"{run_dir} has no {RESULTS}: run `pw-ray bench --out {run_dir}` first")
    rows = [normalize(r.data()) for r in folder.rows()]
    columns = columns_of(rows)
    return [{key: row.get(key) for key in columns} for row in rows]


def to_csv(rows: Sequence[dict[str, Any]]) -> str:
    """Rows from :func:`load_results` as CSV text (header first; None as an empty field)."""
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=columns_of(rows), lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    return buf.getvalue()
