"""Exported tasks reload into the same worlds; the CLI lists and exports them."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from pw_ray.cli import main
from pw_ray.config import WorldConfig
from pw_ray.tasks import load_tasks
from pw_ray.tasks.export import export_tasks


def test_export_round_trip_builds_the_same_worlds(tmp_path: Path, world_config: WorldConfig) -> None:
    tasks = load_tasks("builtin:mini")
    path = export_tasks(tasks, tmp_path / "out")
    first = json.loads(path.read_text().splitlines()[0])
    assert isinstance(first["options_json"], str) and isinstance(first["metadata_json"], str)  # ESI's shape
    assert "mjcf" not in json.loads(first["metadata_json"])["mujoco"]
    again = load_tasks(path)
    assert [t.id for t in again] == [t.id for t in tasks]
    for a, b in zip(tasks, again, strict=True):
        assert (a.question, a.answer, a.options, a.targets) == (b.question, b.answer, b.options, b.targets)
        assert a.load_scene(world_config).fingerprint == b.load_scene(world_config).fingerprint
    # a re-export of the exported (file-based) records copies the MJCF files along
    second = export_tasks(again, tmp_path / "second")
    assert (second.parent / "scenes" / f"{tasks[0].id}.xml").read_text() == (
        path.parent / "scenes" / f"{tasks[0].id}.xml"
    ).read_text()


def test_cli_lists_and_exports(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["tasks", "list", "--summary"]) == 0
    out = capsys.readouterr().out
    assert "380  tasks in 19 subcategories of 6 categories" in out
    assert main(["tasks", "export", "--source", "builtin:mini", "--out", str(tmp_path)]) == 0
    assert len((tmp_path / "tasks.jsonl").read_text().splitlines()) == 38
    assert main(["tasks", "list", "--source", str(tmp_path / "missing.jsonl")]) == 2
    assert "no such task file" in capsys.readouterr().err
