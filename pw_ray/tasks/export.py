"""Write task records and their scenes to a folder that users can inspect, edit and reload."""

from __future__ import annotations

import json
from collections.abc import Iterable
from pathlib import Path

from pw_ray.errors import TaskError
from pw_ray.tasks.records import TaskRecord

SCENES_DIR = "scenes"
TASKS_FILE = "tasks.jsonl"


def export_tasks(tasks: Iterable[TaskRecord], out: str | Path) -> Path:
    """Write ``tasks.jsonl`` (ESI shape: ``*_json`` fields as JSON strings) and one MJCF file per
    inline scene under ``scenes/``; the written records point at those files, so
    ``load_tasks(out / "tasks.jsonl")`` builds the same worlds. Returns the tasks file."""
    root = Path(out)
    (root / SCENES_DIR).mkdir(parents=True, exist_ok=True)
    lines = []
    for task in tasks:
        metadata = dict(task.metadata)
        spec = dict(metadata.get("mujoco") or {})
        if spec.get("mjcf"):
            scene_file = f"{SCENES_DIR}/{task.id}.xml"
            (root / scene_file).write_text(spec.pop("mjcf"), encoding="utf-8")
            spec["scene"] = scene_file
        elif spec.get("scene") and not str(spec["scene"]).startswith("builtin:") and task.source:
            source = Path(task.source).parent / str(spec["scene"])
            if not source.is_file():
                raise TaskError(f"record {task.id}: its MJCF file {str(source)!r} does not exist")
            scene_file = f"{SCENES_DIR}/{task.id}.xml"
            (root / scene_file).write_bytes(source.read_bytes())
            spec["scene"] = scene_file
        if spec:
            metadata["mujoco"] = spec
        record = task.model_copy(update={"metadata": metadata}).to_esi()
        lines.append(json.dumps(record, sort_keys=False))
    path = root / TASKS_FILE
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path
