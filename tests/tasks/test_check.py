"""``pw-ray tasks check``: every problem of a task file, each naming file, line, record and field."""

from __future__ import annotations

import copy
import json
import re
from pathlib import Path
from typing import Any

import pytest

from pw_ray.cli import main
from pw_ray.tasks.check import check_tasks

ROOT = Path(__file__).resolve().parents[2]


def _example(folder: Path) -> dict[str, Any]:
    """docs/tasks.md's scene (written to ``folder/shelf.xml``) and its record."""
    doc = (ROOT / "docs" / "tasks.md").read_text()
    xml = re.search(r"```xml\n(.*?)```", doc, re.S)
    record = re.search(r"```json\n(.*?)```", doc, re.S)
    assert xml and record
    (folder / "shelf.xml").write_text(xml.group(1))
    return dict(json.loads(record.group(1)))


def _bad_file(folder: Path) -> Path:
    good = _example(folder)
    records = [good]
    for rid, edit in (
        ("no-file", lambda m: m.update(scene="nope.xml", targets=["mug", "cup"])),  # two problems, one record
        ("no-body", lambda m: m["objects"][1].update(body="mug_bdy")),
        ("no-target", lambda m: m.update(targets=["cup"])),
    ):
        bad = copy.deepcopy(good)
        bad["id"] = rid
        edit(bad["metadata"]["mujoco"])
        records.append(bad)
    path = folder / "tasks.jsonl"
    path.write_text("".join(json.dumps(r) + "\n" for r in records) + "{not json\n")
    return path


def test_every_problem_is_reported_with_file_line_record_and_field(tmp_path: Path) -> None:
    path = _bad_file(tmp_path)
    tasks, problems = check_tasks(path)
    assert len(tasks) == 4  # the records that parse; their worlds are checked after
    expected = [
        (5, None, "invalid JSON"),
        (2, "no-file", "metadata.mujoco.targets: ['cup'] are not in the object registry"),
        (2, "no-file", "metadata.mujoco.scene: MJCF file"),
        (3, "no-body", "metadata.mujoco.objects: "),
        (4, "no-target", "metadata.mujoco.targets: ['cup']"),
    ]
    assert len(problems) == len(expected), problems
    for problem, (line, record, field) in zip(problems, expected, strict=True):
        assert problem.startswith(f"{path}:{line}: " + (f"record {record}: " if record else ""))
        assert field in problem
    assert "names body 'mug_bdy', which the MJCF lacks" in problems[3]


def test_the_command_exits_non_zero_on_a_problem_and_zero_on_a_good_file(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = _bad_file(tmp_path)
    assert main(["tasks", "check", str(path)]) == 1
    captured = capsys.readouterr()
    assert captured.out.count(str(path)) == 5 and "5 problems" in captured.err
    good = tmp_path / "good.jsonl"
    good.write_text(json.dumps(_example(tmp_path)) + "\n")
    assert main(["tasks", "check", str(good)]) == 0
    assert "1 records" in capsys.readouterr().out


def test_dry_run_treats_a_bad_world_as_a_run_does_a_failed_row_not_a_refusal(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    good = _example(tmp_path)
    bad = {**copy.deepcopy(good), "id": "no-file"}
    bad["metadata"]["mujoco"]["scene"] = "nope.xml"
    tasks = tmp_path / "tasks.jsonl"
    tasks.write_text(json.dumps(good) + "\n" + json.dumps(bad) + "\n")
    argv = ["bench", "--out", str(tmp_path / "run"), "--dry-run", "--set", f"bench.suites=[{tasks}]"]
    assert main([*argv, "--variants", "Passive,Active"]) == 0
    text = capsys.readouterr().out
    assert "1 tasks (2 rows) would be failed rows" in text
    assert f"no-file: TaskError: {tasks}:2: record no-file: metadata.mujoco.scene" in text
    rows = {line.split()[0]: line.split() for line in text.splitlines() if line.startswith(("Passive ", "Active "))}
    assert rows["Passive"][3] == rows["Active"][3] == "1"  # the good question is still estimated


def test_the_documented_example_is_not_answered_by_its_option_order(tmp_path: Path) -> None:
    record = _example(tmp_path)
    assert record["answer"] in record["options"] and record["options"][0] != record["answer"]
