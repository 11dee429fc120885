"""The zoo's instances, measured again in the settled world: the ground truth holds, hidden
things are out of the start view, and no record tells an agent what only its author knows."""

from __future__ import annotations

import itertools
import re
from collections.abc import Iterator
from contextlib import contextmanager

import mujoco
import numpy as np
import pytest

from pw_ray.config import WorldConfig
from pw_ray.tasks import TaskRecord, parse_answer, score
from pw_ray.world import Simulator
from pw_ray.world.builtin import COLOURS, SHAPES
from pw_ray.world.scene import geoms_aabb
from tests.agents.zoo import FORMS, RELATIONS, WORDINGS, draw, instance, room, table

SEED = 2026
#: four instances of every relation: each truth value and each place of the answer among the
#: options (they alternate with the instance)
DRAW = draw(4 * len(RELATIONS), SEED)
#: surfaces this close count as touching: MuJoCo's soft contacts rest within about a millimetre
#: of each other, and the zoo's apart pairs are at least 2 cm apart
TOUCH = 0.002
#: what the agents see first, at their resolution
WORLD = WorldConfig()


class Settled:
    """One instance's world after :meth:`Simulator.reset` (settled to rest) and its start view."""

    def __init__(self, sim: Simulator, task: TaskRecord) -> None:
        self.sim, self.task = sim, task
        start = sim.reset()
        self.at_rest = start.info.at_rest
        assert start.observation is not None
        self.seen = set(start.observation.seen)
        self.specs = {str(o["name"]): o for o in task.metadata["mujoco"]["objects"]}

    def aabb(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        return geoms_aabb(self.sim.model, self.sim.data, self.sim.scene.objects[name].geom_ids)

    def centre(self, name: str) -> np.ndarray:
        lo, hi = self.aabb(name)
        return np.asarray((lo + hi) / 2)

    def said(self, name: str) -> str:
        return str(self.specs[name]["display_name"])

    def named(self, said: str) -> str:
        (name,) = [n for n, o in self.specs.items() if o.get("display_name") == said]
        return name

    def gap(self, a: str, b: str) -> float:
        """The smallest distance between the surfaces of ``a`` and ``b`` (negative: they overlap)."""
        ga, gb = self.sim.scene.objects[a].geom_ids, self.sim.scene.objects[b].geom_ids
        return min(mujoco.mj_geomDistance(self.sim.model, self.sim.data, i, j, 1.0, None) for i in ga for j in gb)

    def touching(self, a: str, b: str) -> bool:
        """Surfaces within 2 mm: in contact as a camera could tell (the makers' gaps are 2 cm or more)."""
        return self.gap(a, b) < TOUCH

    def support_top(self) -> float:
        """Height of what the objects stand on: the table's top, measured, or the floor."""
        return float(self.aabb("table")[1][2]) if "table" in self.specs else 0.0

    def movables(self) -> list[str]:
        return [n for n, o in self.sim.scene.objects.items() if o.qpos_adr is not None]


@contextmanager
def settled(task: TaskRecord) -> Iterator[Settled]:
    with Simulator.for_task(task, WORLD) as sim:
        yield Settled(sim, task)


def wording(task: TaskRecord) -> str:
    """The wording ``task``'s question was drawn from (with its ``!`` or ``~`` mark)."""
    for text in WORDINGS[str(task.runner_task)]:
        pattern = re.escape(text.lstrip("!~"))
        pattern = re.sub(r"\\\{[A-Z]\\\}", ".+?", pattern)
        if re.fullmatch(pattern, task.question):
            return text
    raise AssertionError(f"{task.id}: no wording of {task.runner_task} reads {task.question!r}")


def inverted(task: TaskRecord) -> bool:
    return wording(task)[0] in "!~"


def yes(truth: bool, task: TaskRecord) -> str:
    return "yes" if truth != inverted(task) else "no"


# -- the truth, measured ------------------------------------------------------------------------


def measured(w: Settled) -> object:
    """The answer as the settled world has it, measured without the record's answer."""
    t = w.task
    relation = str(t.runner_task)
    names = list(t.metadata["mujoco"]["targets"])
    if relation == "count":
        colour = next(c for c in COLOURS if f" {c} " in f" {t.question} ")
        shape = next(s for s in SHAPES if f"{colour} {s}s" in t.question)
        rgba = np.array([float(v) for v in COLOURS[colour].split()])
        geom_type = {
            "cube": mujoco.mjtGeom.mjGEOM_BOX,
            "ball": mujoco.mjtGeom.mjGEOM_SPHERE,
            "cylinder": mujoco.mjtGeom.mjGEOM_CYLINDER,
            "pill": mujoco.mjtGeom.mjGEOM_CAPSULE,
        }[shape]
        model = w.sim.model
        top = w.support_top()
        found = 0
        for n in w.movables():
            g = w.sim.scene.objects[n].geom_ids[0]
            on_support = abs(float(w.aabb(n)[0][2]) - top) < 0.004
            if model.geom_type[g] == geom_type and np.allclose(model.geom_rgba[g], rgba) and on_support:
                found += 1
        return str(found)
    if relation == "contact":
        return yes(w.touching(*names), t)
    if relation == "on":
        a, b = names
        return yes(w.touching(a, b) and float(w.aabb(a)[0][2]) >= float(w.aabb(b)[1][2]) - 0.002, t)
    if relation == "inside":
        a, box = names
        lo, hi = w.aabb(box)
        c = w.centre(a)
        return yes(bool(np.all(c[:2] > lo[:2]) and np.all(c[:2] < hi[:2]) and c[2] < hi[2]), t)
    if relation == "nearer":
        r, a, b = names
        da, db = (float(np.linalg.norm(w.centre(n)[:2] - w.centre(r)[:2])) for n in (a, b))
        return w.said(a if (da < db) != inverted(t) else b)
    if relation == "taller":
        a, b = names
        ha, hb = (float(w.aabb(n)[1][2] - w.aabb(n)[0][2]) for n in (a, b))
        return w.said(a if (ha > hb) != inverted(t) else b)
    if relation == "higher":
        raised, low = names
        assert float(w.aabb(raised)[0][2]) > float(w.aabb(low)[1][2]), f"{t.id}: both readings of higher must agree"
        return w.said(low if inverted(t) else raised)
    if relation == "hidden":
        (hidden,) = names
        return str(w.specs[hidden]["category"])
    if relation == "under":
        under, beside, bench = names
        lo, _ = w.aabb(bench)
        below = [n for n in (under, beside) if float(w.aabb(n)[1][2]) < float(w.aabb(bench)[1][2]) - 0.01]
        inside = [
            n for n in below if np.all(np.abs(w.centre(n)[:2] - w.centre(bench)[:2]) < (w.aabb(bench)[1] - lo)[:2] / 2)
        ]
        (found,) = inside
        return w.said(found)
    assert relation == "stack"
    ordered = sorted(names, key=lambda n: float(w.centre(n)[2]))
    for lower, upper in itertools.pairwise(ordered):
        assert w.touching(lower, upper), f"{t.id}: the stack came apart"
    said = [w.said(n) for n in ordered]
    return [said[::-1] if inverted(t) else said]


@pytest.mark.parametrize("task", DRAW, ids=lambda t: t.id)
def test_the_settled_world_has_the_records_answer(task: TaskRecord) -> None:
    with settled(task) as w:
        assert w.at_rest, f"{task.id}: the scene does not come to rest"
        truth = measured(w)
        if task.answer_type == "sequence":
            assert truth == task.answer, task.id
        else:
            assert score(task, parse_answer(task, str(truth))), (
                f"{task.id}: measured {truth!r}, record says {task.answer!r}"
            )
        if task.runner_task == "hidden":
            (hidden,) = task.metadata["mujoco"]["targets"]
            assert hidden not in w.seen, f"{task.id}: the hidden object is in the start view"
        if task.runner_task == "count":
            # whatever the start view shows of the counted things never exceeds the truth
            counted = [
                n for n in w.seen if n in w.specs and task.question.find(str(w.specs[n].get("display_name"))) >= 0
            ]
            assert len(counted) <= int(str(task.answer)), task.id


def test_some_counts_are_not_decided_by_the_start_view() -> None:
    """In a share of the count questions some counted things stand out of the start view."""
    short = 0
    counts = [t for t in DRAW if t.runner_task == "count"]
    for task in counts:
        with settled(task) as w:
            said = next(f"{c} {s}" for c in COLOURS for s in SHAPES if f"{c} {s}s" in task.question)
            shown = sum(1 for n in w.seen if n in w.specs and w.specs[n].get("display_name") == said)
            short += shown < int(str(task.answer))
    assert short >= 1, "no count question hides anything from the start view"


def test_the_same_seed_draws_the_same_records_byte_for_byte() -> None:
    again = draw(len(DRAW), SEED)
    assert [t.model_dump_json() for t in again] == [t.model_dump_json() for t in DRAW]
    other = draw(len(DRAW), SEED + 1)
    assert [t.model_dump_json() for t in other] != [t.model_dump_json() for t in DRAW]


def test_a_fixed_layout_poses_the_question_on_that_support() -> None:
    """The benchmarks' fixed scene sizes: the same relation and seed, on the support given."""
    big = instance(SEED, 0, lambda rng: room(5.0, 5.0))
    small = instance(SEED, 0, lambda rng: table(0.5, 0.4, 0.75))
    assert big.room == "floor" and small.room == "table"
    assert big.runner_task == small.runner_task == RELATIONS[0]
    lo, hi = big.metadata["mujoco"]["camera_bounds"]
    assert hi[0] - lo[0] > 9 and hi[1] - lo[1] > 9  # the camera may roam the whole 10 m room
    with settled(big) as w:
        assert w.at_rest and score(big, parse_answer(big, str(measured(w))))


def test_every_relation_answer_form_and_support_is_drawn() -> None:
    big = draw(100, SEED)
    assert {t.runner_task for t in big} == set(RELATIONS)
    assert {t.room for t in big} == {"table", "floor"}
    for relation, form in FORMS.items():
        answer_types = {t.answer_type for t in big if t.runner_task == relation}
        assert answer_types == {{"integer": "count", "sequence": "sequence"}.get(form, "choice")}
        used = {wording(t) for t in big if t.runner_task == relation}
        assert len(used) >= 2, f"{relation}: one wording only"


def test_no_question_names_what_only_the_author_knows() -> None:
    """Registry names (``obj_<n>``) tell nothing and are never in a question or an option; the
    yes/no answers and the answer's place among the options are balanced."""
    for t in draw(100, SEED):
        registry = {str(o["name"]) for o in t.metadata["mujoco"]["objects"]}
        text = " ".join([t.question, *map(str, t.options)])
        assert not any(re.search(rf"\b{re.escape(n)}\b", text) for n in registry if n.startswith("obj_")), t.id
    yes_no = [t for t in draw(100, SEED) if t.options in (["yes", "no"], ["no", "yes"])]
    assert 0.3 < sum(t.answer == "yes" for t in yes_no) / len(yes_no) < 0.7
    firsts = [t for t in draw(100, SEED) if t.answer_type == "choice"]
    assert 0.3 < sum(t.options[0] == t.answer for t in firsts) / len(firsts) < 0.7
