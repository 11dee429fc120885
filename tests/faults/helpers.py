"""Small benchmark folders for fault tests: exported built-in tasks, some with a broken scene."""

from __future__ import annotations

import json
from collections import Counter
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from pw_ray import RunConfig, load_tasks
from pw_ray.tasks.export import export_tasks

#: MuJoCo's parser rejects this (there is no such geom type): compiling the scene fails.
BROKEN_MJCF = '<mujoco><worldbody><geom type="nonsense"/></worldbody></mujoco>\n'

#: Two variants cover both kinds of question: no search (Passive) and a search (K=2).
VARIANTS = ({"name": "Passive", "method": "passive"}, {"name": "K=2", "method": "parallelworld", "fixed_k": 2})


def export(folder: Path, ids: Sequence[str], broken: Sequence[str] = ()) -> Path:
    """Write the built-in tasks ``ids`` to ``folder/tasks.jsonl``; the scenes of ``broken`` do not compile."""
    mini = load_tasks("builtin:mini")
    path = export_tasks([mini.by_id(i) for i in ids], folder)
    for task_id in broken:
        break_scene(folder, task_id)
    return path


def break_scene(folder: Path, task_id: str) -> str:
    """Overwrite a task's scene with MJCF that does not compile; return the good text."""
    scene = folder / "scenes" / f"{task_id}.xml"
    good = scene.read_text()
    scene.write_text(BROKEN_MJCF)
    return good


def config(suites: Sequence[Path | str], *, variants: Sequence[dict[str, Any]] = VARIANTS, **extra: Any) -> RunConfig:
    """A tiny offline run: 96x72 renders, two search steps, no route images."""
    data: dict[str, Any] = {
        "agents": "offline",
        "concurrency": 2,
        "pool": {"backend": "local"},
        "world": {"render": {"width": 96, "height": 72}},
        "search": {"max_steps": 2, "route_images": False},
        "active": {"max_steps": 2},
        "bench": {"suites": [str(s) for s in suites], "variants": list(variants)},
    }
    for key, value in extra.items():
        data[key] = {**data[key], **value} if isinstance(data.get(key), dict) else value
    return RunConfig.from_dict(data)


def write_config(path: Path, cfg: RunConfig) -> Path:
    path.write_text(json.dumps(cfg.model_dump(mode="json")))  # JSON is YAML
    return path


def keys(rows: Sequence[dict[str, Any]]) -> Counter[tuple[str, str]]:
    return Counter((r["variant"], r["task_id"]) for r in rows)
