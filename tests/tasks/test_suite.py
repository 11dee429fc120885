"""The built-in suite: reproducible, well-formed, and the deciding evidence hidden at the start."""

from __future__ import annotations

from collections import Counter

import mujoco
import numpy as np
import pytest

from pw_ray import Simulator
from pw_ray.config import WorldConfig
from pw_ray.errors import TaskError
from pw_ray.tasks import load_tasks, parse_answer, score
from pw_ray.tasks.suite import INSTANCES_PER_SUBCATEGORY, generate

FULL = load_tasks("builtin")
#: the start view at the default resolution: what an agent would see first
DEFAULT = WorldConfig()


def test_sizes_and_mini_subset() -> None:
    per_sub = Counter((t.big_task, t.small_task) for t in FULL)
    assert len(per_sub) >= 8 and len({big for big, _ in per_sub}) >= 5
    assert all(n >= INSTANCES_PER_SUBCATEGORY for n in per_sub.values())
    mini = load_tasks("builtin:mini")
    assert Counter((t.big_task, t.small_task) for t in mini) == dict.fromkeys(per_sub, 2)
    assert {t.id for t in mini} <= {t.id for t in FULL}
    with pytest.raises(TaskError, match="builtin:huge"):
        load_tasks("builtin:huge")


def test_generation_is_reproducible_byte_for_byte() -> None:
    again = load_tasks("builtin")
    assert [t.model_dump_json() for t in again] == [t.model_dump_json() for t in FULL]
    assert generate("occlusion", 3).metadata["mujoco"]["mjcf"] == FULL.by_id("occlusion-003").metadata["mujoco"]["mjcf"]
    assert len({t.metadata["mujoco"]["mjcf"] for t in FULL}) == len(FULL)  # every instance differs


def test_ground_truth_is_a_valid_option() -> None:
    for t in FULL:
        assert score(t, parse_answer(t, str(t.answer))), t.id
        assert set(t.targets) <= {o["name"] for o in t.metadata["mujoco"]["objects"]}


@pytest.mark.parametrize("task", [t for t in FULL if t.small_task == "Partial Occlusion"], ids=lambda t: t.id)
def test_occluded_object_is_hidden_in_the_start_view(task) -> None:  # type: ignore[no-untyped-def]
    with Simulator.for_task(task, DEFAULT) as sim:
        visible = sim.reset().observation.visible_pixels()
    assert "hidden_object" not in visible and "other_object" in visible


def _hidden_targets(task) -> set[str]:  # type: ignore[no-untyped-def]
    with Simulator.for_task(task, DEFAULT) as sim:
        visible = sim.reset().observation.visible_pixels()
    return {name for name in task.targets if name not in visible}


#: subcategory -> which targets must be hidden in the start view (None: at least one of them)
MUST_HIDE = {
    "Rigid Containment": {"item"},
    "Stacking & Stability": None,
    "Spatial Distance": {"reference"},
    "Dimensional Size": None,
}


@pytest.mark.parametrize("task", [t for t in FULL if t.small_task in MUST_HIDE], ids=lambda t: t.id)
def test_deciding_object_is_hidden_in_the_start_view(task) -> None:  # type: ignore[no-untyped-def]
    hidden = _hidden_targets(task)
    required = MUST_HIDE[task.small_task]
    assert hidden and (required is None or required <= hidden)
    assert len(hidden) < len(task.targets)  # the others are in view


@pytest.mark.parametrize("task", [t for t in FULL if t.small_task == "Counting w Occlusion"], ids=lambda t: t.id)
def test_some_counted_objects_are_hidden_in_the_start_view(task) -> None:  # type: ignore[no-untyped-def]
    with Simulator.for_task(task, DEFAULT) as sim:
        visible = sim.reset().observation.visible_pixels()
        colour = task.question.split()[2]
        counted = [n for n, o in sim.scene.objects.items() if o.spec.category == f"{colour} cube"]
    assert len(counted) == int(task.answer)
    seen = sum(1 for name in counted if name in visible)
    assert 0 < seen < int(task.answer)


@pytest.mark.parametrize("task", [t for t in FULL if t.small_task == "Physical Contact"], ids=lambda t: t.id)
def test_contact_truth_matches_the_simulator(task, world_config: WorldConfig) -> None:  # type: ignore[no-untyped-def]
    with Simulator.for_task(task, world_config) as sim:
        sim.reset()
        a = sim.scene.objects["object_a"].geom_ids[0]
        b = sim.scene.objects["object_b"].geom_ids[0]
        distance = mujoco.mj_geomDistance(sim.model, sim.data, a, b, 0.1, np.zeros(6))
    assert (distance < 0.002) == (task.answer == "yes"), distance


@pytest.mark.parametrize("task", [t for t in FULL if t.small_task == "Inclined Plane"], ids=lambda t: t.id)
def test_only_the_answer_block_slides_down_the_ramp(task, world_config: WorldConfig) -> None:  # type: ignore[no-untyped-def]
    slid = []
    with Simulator.for_task(task, world_config) as sim:
        root = sim.reset()
        for block in ("block_1", "block_2"):
            held = sim.step(root.state, f"pick_up {block}")
            on_ramp = sim.step(held.state, f"put {block} on slope")
            assert on_ramp.info.at_rest
            if on_ramp.info.objects[block].pos[2] < 0.8:  # back on the table top (0.75)
                slid.append(sim.scene.objects[block].spec.display_name)
    assert slid == [task.answer]


@pytest.mark.parametrize("task", [t for t in FULL if t.small_task == "Rigid Containment"], ids=lambda t: t.id)
def test_answer_box_is_the_smallest_that_fits(task, world_config: WorldConfig) -> None:  # type: ignore[no-untyped-def]
    from pw_ray.world.scene import geoms_aabb

    with Simulator.for_task(task, world_config) as sim:
        sim.reset()
        item_lo, item_hi = geoms_aabb(sim.model, sim.data, sim.scene.objects["item"].geom_ids)
        need = float(max(item_hi[:2] - item_lo[:2]))
        inner = {}
        for info in sim.scene.objects.values():
            if info.spec.container:
                lo, hi = geoms_aabb(sim.model, sim.data, info.geom_ids)
                inner[info.spec.display_name] = float(min(hi[:2] - lo[:2])) - 2 * 0.016
    fitting = {name: size for name, size in inner.items() if size > need}
    assert len(fitting) == 2 and min(fitting, key=fitting.__getitem__) == task.answer


@pytest.mark.parametrize("task", [t for t in FULL if t.small_task == "Spatial Distance"], ids=lambda t: t.id)
def test_distance_truth_matches_the_simulator(task, world_config: WorldConfig) -> None:  # type: ignore[no-untyped-def]
    with Simulator.for_task(task, world_config) as sim:
        objects = sim.reset().info.objects
    ref = np.array(objects["reference"].pos[:2])
    da, db = (float(np.linalg.norm(np.array(objects[n].pos[:2]) - ref)) for n in ("object_a", "object_b"))
    names = {o["name"]: o.get("display_name") for o in task.metadata["mujoco"]["objects"]}
    assert task.answer == (names["object_a"] if da < db else names["object_b"])


@pytest.mark.parametrize("task", [t for t in FULL if t.small_task == "Physical Contact"], ids=lambda t: t.id)
def test_contact_pair_is_seen_end_on_in_the_start_view(task) -> None:  # type: ignore[no-untyped-def]
    """The far object hides mostly behind the near one, so the gap cannot be judged at first."""
    with Simulator.for_task(task, DEFAULT) as sim:
        visible = sim.reset().observation.visible_pixels()
    assert 0 < visible.get("object_b", 0) < 0.7 * visible["object_a"]
