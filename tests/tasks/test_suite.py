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
    assert "hidden_object" not in visible and "decoy" in visible


@pytest.mark.parametrize("task", [t for t in FULL if t.small_task == "Counting w Occlusion"], ids=lambda t: t.id)
def test_some_counted_objects_are_hidden_in_the_start_view(task) -> None:  # type: ignore[no-untyped-def]
    with Simulator.for_task(task, DEFAULT) as sim:
        visible = sim.reset().observation.visible_pixels()
    seen = sum(1 for name in task.targets if name in visible)
    assert 0 < seen < int(task.answer)


@pytest.mark.parametrize("task", [t for t in FULL if t.small_task == "Physical Contact"], ids=lambda t: t.id)
def test_contact_truth_matches_the_simulator(task, world_config: WorldConfig) -> None:  # type: ignore[no-untyped-def]
    with Simulator.for_task(task, world_config) as sim:
        sim.reset()
        a = sim.scene.objects["object_a"].geom_ids[0]
        b = sim.scene.objects["object_b"].geom_ids[0]
        distance = mujoco.mj_geomDistance(sim.model, sim.data, a, b, 0.1, np.zeros(6))
    assert (distance < 0.002) == (task.answer == "yes"), distance
