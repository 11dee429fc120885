"""``load_tasks``: the built-in suite, ``.jsonl`` files, ESI-style ``.json`` files and folders."""

from __future__ import annotations

import json
from collections.abc import Iterable, Iterator
from pathlib import Path

from pw_ray.errors import TaskError
from pw_ray.tasks.records import TaskRecord
from pw_ray.tasks.references import check_reference_images


class TaskList(list[TaskRecord]):
    """Loaded records, plus the problems of records skipped with ``skip_bad=True``."""

    def __init__(self, records: Iterable[TaskRecord] = (), errors: Iterable[str] = ()) -> None:
        super().__init__(records)
        self.errors: list[str] = list(errors)

    def by_id(self, task_id: str) -> TaskRecord:
        for record in self:
            if record.id == task_id:
                return record
        raise TaskError(f"no task with id {task_id!r} among {len(self)} loaded tasks")


def load_tasks(source: str | Path, *, skip_bad: bool = False) -> TaskList:
    """Load task records.

    ``source`` is ``"builtin"`` (the whole built-in suite), ``"builtin:mini"`` (about two tasks
    per subcategory), ``"builtin:sample"`` (one per category), a ``.jsonl`` file (one record per line), an ESI-style ``.json`` file (one
    record or a list of them) or a folder of such files. Errors name the file, the line or
    record id and the field; with ``skip_bad=True`` bad records are left out and their errors
    are listed in ``TaskList.errors`` while the rest load.
    """
    if not isinstance(source, (str, Path)):
        raise TaskError(f"task source must be 'builtin', 'builtin:<tier>' or a path, got {type(source).__name__}")
    if isinstance(source, str) and (source == "builtin" or source.startswith("builtin:")):
        from pw_ray.tasks.suite import builtin_tasks

        return TaskList(builtin_tasks(source.partition(":")[2] or "full"))
    path = Path(source)
    if not path.exists():
        raise TaskError(f"{path}: no such task file or folder (or use 'builtin' / 'builtin:mini')")
    files = sorted(p for p in path.iterdir() if p.suffix in (".json", ".jsonl")) if path.is_dir() else [path]
    if path.is_dir() and not files:
        raise TaskError(f"{path}: the folder holds no .json or .jsonl task files")
    records: list[TaskRecord] = []
    errors: list[str] = []
    seen: dict[str, str] = {}
    for file in files:
        for where, raw in _raw_records(file):
            try:
                if isinstance(raw, TaskError):
                    raise raw
                record = TaskRecord.from_record(raw, where, source=file)
                try:
                    check_reference_images(record)
                except TaskError as exc:
                    raise TaskError(f"{where}: {exc}") from exc
                if record.id in seen:
                    raise TaskError(f"{where}: record {record.id}: duplicate id (first seen at {seen[record.id]})")
            except TaskError as exc:
                if not skip_bad:
                    raise
                errors.append(str(exc))
                continue
            seen[record.id] = where
            records.append(record)
    return TaskList(records, errors)


def _raw_records(file: Path) -> Iterator[tuple[str, object]]:
    """(where, raw record) pairs; a line that is not JSON comes as a TaskError to raise or skip."""
    try:
        text = file.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise TaskError(f"{file}: cannot read task file: {exc}") from exc
    if file.suffix == ".jsonl":
        for lineno, line in enumerate(text.splitlines(), start=1):
            if not line.strip():
                continue
            where = f"{file}:{lineno}"
            try:
                yield where, json.loads(line)
            except json.JSONDecodeError as exc:
                yield where, TaskError(f"{where}: invalid JSON: {exc.msg} (column {exc.colno})")
        return
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise TaskError(f"{file}:{exc.lineno}: invalid JSON: {exc.msg} (column {exc.colno})") from exc
    if isinstance(data, list):
        for i, raw in enumerate(data):
            yield f"{file}[{i}]", raw
    else:
        yield str(file), data
