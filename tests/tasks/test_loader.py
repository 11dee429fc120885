"""load_tasks: ESI records, .jsonl, folders, errors naming file/line/record/field, skip_bad."""

from __future__ import annotations

import json
import re
import shutil
from pathlib import Path

import pytest

from pw_ray import Simulator
from pw_ray.config import WorldConfig
from pw_ray.errors import TaskError
from pw_ray.tasks import load_tasks, parse_answer, score

ROOT = Path(__file__).resolve().parents[2]
ESI_SAMPLES = ROOT.parent / "shared" / "esi-samples"

GOOD = {
    "id": "r1",
    "big_task": "Perceptual Grounding",
    "small_task": "Partial Occlusion",
    "question": "Which?",
    "answer": "pencil",
    "options_json": '["pencil", "straw"]',
}


@pytest.mark.skipif(not ESI_SAMPLES.is_dir(), reason="../shared/esi-samples is not here")
def test_real_esi_records_load_and_score(world_config: WorldConfig) -> None:
    tasks = load_tasks(ESI_SAMPLES)
    assert len(tasks) == 8 and len({t.big_task for t in tasks}) == 8
    for t in tasks:
        assert score(t, parse_answer(t, t.answer if isinstance(t.answer, str) else json.dumps(t.answer))), t.id
    stacking = tasks.by_id("1738")
    assert stacking.answer_type == "sequence" and isinstance(stacking.answer, list)
    with pytest.raises(TaskError, match="record 1145: scene 'Beechwood_0_garden' has no MuJoCo counterpart"):
        Simulator.for_task(tasks.by_id("1145"), world_config)


def _write_jsonl(path: Path, rows: list[object]) -> Path:
    path.write_text("\n".join(r if isinstance(r, str) else json.dumps(r) for r in rows) + "\n")
    return path


def test_errors_name_file_line_record_and_field(tmp_path: Path) -> None:
    f = _write_jsonl(tmp_path / "t.jsonl", [GOOD, {**GOOD, "id": "r2", "answer_type": "essay"}])
    with pytest.raises(TaskError, match=r"t\.jsonl:2: record r2: field 'answer_type': .*essay"):
        load_tasks(f)
    f = _write_jsonl(tmp_path / "t.jsonl", [{k: v for k, v in GOOD.items() if k != "question"}])
    with pytest.raises(TaskError, match=r"t\.jsonl:1: record r1: field 'question' is missing"):
        load_tasks(f)
    f = _write_jsonl(tmp_path / "t.jsonl", [{**GOOD, "colour": "red"}])
    with pytest.raises(TaskError, match="unknown field 'colour'"):
        load_tasks(f)
    f = _write_jsonl(tmp_path / "t.jsonl", [{**GOOD, "metadata_json": "{not json"}])
    with pytest.raises(TaskError, match="record r1: field 'metadata_json' is not valid JSON"):
        load_tasks(f)
    f = _write_jsonl(tmp_path / "t.jsonl", [{**GOOD, "metadata": {"mujoco": {"scene": "x.xml", "zoom": 2}}}])
    with pytest.raises(TaskError, match=r"record r1: unknown field 'metadata\.mujoco\.zoom'"):
        load_tasks(f)
    f = _write_jsonl(tmp_path / "t.jsonl", [GOOD, GOOD])
    with pytest.raises(TaskError, match=r"t\.jsonl:2: record r1: duplicate id \(first seen at .*t\.jsonl:1\)"):
        load_tasks(f)
    with pytest.raises(TaskError, match="no such task file"):
        load_tasks(tmp_path / "missing.jsonl")


def test_skip_bad_keeps_the_other_records(tmp_path: Path) -> None:
    f = _write_jsonl(
        tmp_path / "t.jsonl",
        [GOOD, "{broken json", {**GOOD, "id": "r3", "answer_type": "essay"}, {**GOOD, "id": "r4"}],
    )
    with pytest.raises(TaskError, match=r"t\.jsonl:2: invalid JSON"):
        load_tasks(f)
    tasks = load_tasks(f, skip_bad=True)
    assert [t.id for t in tasks] == ["r1", "r4"]
    assert len(tasks.errors) == 2 and "t.jsonl:2" in tasks.errors[0] and "r3" in tasks.errors[1]


def test_json_list_and_folder(tmp_path: Path) -> None:
    (tmp_path / "a.json").write_text(json.dumps([GOOD, {**GOOD, "id": "r2"}]))
    plain = {k: v for k, v in GOOD.items() if k != "options_json"}
    (tmp_path / "b.json").write_text(json.dumps({**plain, "id": 7, "options": ["pencil", "straw"]}))
    (tmp_path / "notes.txt").write_text("ignored")
    tasks = load_tasks(tmp_path)
    assert [t.id for t in tasks] == ["r1", "r2", "7"]
    assert tasks[2].options == ["pencil", "straw"]
    (tmp_path / "c.json").write_text(json.dumps({**GOOD, "id": "r9", "options": []}))
    with pytest.raises(TaskError, match=r"c\.json: record r9: give either 'options_json' or 'options'"):
        load_tasks(tmp_path)


def test_the_documented_example_loads_and_runs(tmp_path: Path, world_config: WorldConfig) -> None:
    """docs/tasks.md's example, taken from the doc itself, loads and runs through Simulator.for_task."""
    doc = (ROOT / "docs" / "tasks.md").read_text()
    xml = re.search(r"```xml\n(.*?)```", doc, re.S)
    record = re.search(r"```json\n(.*?)```", doc, re.S)
    assert xml and record
    (tmp_path / "shelf.xml").write_text(xml.group(1))
    (tmp_path / "my_tasks.jsonl").write_text(json.dumps(json.loads(record.group(1))) + "\n")
    task = load_tasks(tmp_path / "my_tasks.jsonl")[0]
    with Simulator.for_task(task, world_config) as sim:
        root = sim.reset()
        names = [a.name for a in sim.actions(root.state)]
        assert "turn_left" in names and "pick_up can" in names and not any(n.startswith("push") for n in names)
        visible = root.observation.visible_pixels()
        assert "mug" not in visible and "crate" in visible and "can" in visible
        # a little exploration reveals it
        frontier, seen_mug = [root.state], False
        for _ in range(3):
            frontier = [
                sim.step(s, a).state for s in frontier for a in ("move_left", "move_right", "turn_left", "turn_right")
            ]
            if any("mug" in sim.observe(s).visible_pixels() for s in frontier):
                seen_mug = True
                break
        assert seen_mug
    assert score(task, parse_answer(task, "It is the mug."))
    # a task file elsewhere still finds its MJCF relative to itself
    moved = tmp_path / "elsewhere"
    moved.mkdir()
    shutil.copy(tmp_path / "my_tasks.jsonl", moved / "my_tasks.jsonl")
    with pytest.raises(TaskError, match=r"metadata\.mujoco\.scene: MJCF file .*shelf\.xml.* does not exist"):
        Simulator.for_task(load_tasks(moved / "my_tasks.jsonl")[0], world_config)


def _reference_task(tmp_path: Path, *names: str) -> Path:
    record = {**GOOD, "metadata": {"mujoco": {"scene": "builtin:tabletop", "reference_images": list(names)}}}
    return _write_jsonl(tmp_path / "refs.jsonl", [record])


def test_reference_images_are_checked_at_load_and_read_as_stored(tmp_path: Path) -> None:
    from PIL import Image

    from pw_ray.tasks.references import load_reference_images

    (tmp_path / "img").mkdir()
    Image.new("RGB", (17, 11), (200, 30, 30)).save(tmp_path / "img" / "mug.png")
    Image.new("RGB", (9, 5), (30, 30, 200)).save(tmp_path / "img" / "shelf.jpg", quality=80)
    task = load_tasks(_reference_task(tmp_path, "img/mug.png", "img/shelf.jpg"))[0]
    refs = load_reference_images(task)
    assert [r.media_type for r in refs] == ["image/png", "image/jpeg"]  # from the bytes, not the name
    assert refs[0].data == (tmp_path / "img" / "mug.png").read_bytes()
    assert refs[1].data == (tmp_path / "img" / "shelf.jpg").read_bytes()
    assert load_reference_images(load_tasks("builtin:mini")[0]) == ()


def test_a_missing_or_unreadable_reference_image_names_record_entry_and_path(tmp_path: Path) -> None:
    f = _reference_task(tmp_path, "gone.png")
    with pytest.raises(TaskError, match=r"refs\.jsonl:1: record r1: metadata\.mujoco\.reference_images\[0\] "
                                         r"'gone\.png': no such file: .*gone\.png"):  # fmt: skip
        load_tasks(f)
    (tmp_path / "notes.png").write_text("not an image")
    f = _reference_task(tmp_path, "notes.png")
    with pytest.raises(
        TaskError, match=r"reference_images\[0\] 'notes\.png': .*notes\.png is neither a PNG nor a JPEG"
    ):
        load_tasks(f)
    tasks = load_tasks(f, skip_bad=True)
    assert len(tasks) == 0 and "notes.png" in tasks.errors[0]


def test_validating_a_record_reads_no_file(tmp_path: Path) -> None:
    """A record validates without its files (the loader checks them where it reads the task file)."""
    from pw_ray.tasks import TaskRecord

    record = {**GOOD, "metadata": {"mujoco": {"scene": "missing.xml", "reference_images": ["gone.png"]}}}
    task = TaskRecord.from_record(record, where="t", source=tmp_path / "t.jsonl")
    assert task.mujoco is not None and task.mujoco.reference_images == ("gone.png",)
