"""The built-in suite: reproducible, well-formed, and every instance checked against the simulator.

Every instance gets the cheap checks, without GL: its answer measured in the settled MuJoCo
world, its start view (ray-cast segmentation, one ray per pixel of a 64x48 image) hiding the
deciding evidence, and its construction's witness route (camera moves that keep clear of all
geometry) seeing every deciding object. The mini subset, two per subcategory, gets the same
start-view and route checks through the real simulator at the agents' resolution, which also
validates the ray-cast views and applies the simulator's own action rules.
"""

from __future__ import annotations

import json
import math
import re
import subprocess
import sys
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass

import mujoco
import numpy as np
import pytest

from pw_ray import Simulator
from pw_ray.config import RenderConfig, WorldConfig
from pw_ray.errors import TaskError
from pw_ray.tasks import TaskRecord, load_tasks, parse_answer, score
from pw_ray.tasks.families import FAMILIES, Witness
from pw_ray.tasks.suite import INSTANCES_PER_SUBCATEGORY, generate, witness
from pw_ray.world.actions import Action, Kind
from pw_ray.world.builtin import COLOURS
from pw_ray.world.camera import CameraPose
from pw_ray.world.scene import Scene, geoms_aabb

FULL = load_tasks("builtin")
MINI = load_tasks("builtin:mini")
#: the start view at the default resolution: what an agent would see first
DEFAULT = WorldConfig()
#: the same views without the depth pass, which the visibility checks do not read
SEGMENTED = WorldConfig(render=RenderConfig(channels=("rgb", "segmentation")))
#: the camera body's clearance the world rules ask for (world.camera.clearance, about 0.1 m)
CLEARANCE = 0.1
#: the ray-cast images, in the agents' 4:3 aspect: the start view at half the agents' 320x240
#: (one ray per 2 x 2 pixels, so a hidden object cannot hide in the gaps between rays), the
#: route's views at 64x48 (enough to see an object well, at a 25th of the rays)
START_RAYS, ROUTE_RAYS = (160, 120), (64, 48)
#: mjvOption's default geomgroup: the groups the renderer draws (the rig's probe sphere is in none)
DRAWN_GROUPS = np.array([1, 1, 1, 0, 0, 0], dtype=np.uint8)
#: an object counts as judgeable in a route view with at least this many rays on it (a 2 x 2
#: patch at 64x48 is a 10 x 10 patch at the agents' 320x240)
MIN_RAYS = 4


def test_sizes_and_mini_subset() -> None:
    per_sub = Counter((t.big_task, t.small_task) for t in FULL)
    assert len(per_sub) >= 12 and len({big for big, _ in per_sub}) >= 6
    assert all(n == INSTANCES_PER_SUBCATEGORY for n in per_sub.values())
    assert Counter((t.big_task, t.small_task) for t in MINI) == dict.fromkeys(per_sub, 2)
    assert {t.id for t in MINI} <= {t.id for t in FULL}
    assert {t.metadata["tier"] for t in FULL} == {"standard", "hard"}
    tiers = [load_tasks(f"builtin:{tier}") for tier in ("standard", "hard")]
    assert [t.id for t in tiers[0]] + [t.id for t in tiers[1]] == [t.id for t in FULL]
    assert {t.metadata["tier"] for t in tiers[1]} == {"hard"} and len(tiers[1]) == len(
        [g for g in FAMILIES if g.tier == "hard"]
    ) * INSTANCES_PER_SUBCATEGORY
    with pytest.raises(TaskError, match="builtin:huge"):
        load_tasks("builtin:huge")


def test_the_sample_is_one_question_of_every_category_from_mini() -> None:
    sample, mini = load_tasks("builtin:sample"), MINI
    assert len(sample) == len({t.big_task for t in mini}) == len({t.big_task for t in sample})
    assert all(t in mini for t in sample)
    for task in sample:  # each category's first subcategory, its first question
        first = next(t for t in mini if t.big_task == task.big_task)
        assert task.id == first.id


def test_generation_is_reproducible_byte_for_byte() -> None:
    again = load_tasks("builtin")
    assert [t.model_dump_json() for t in again] == [t.model_dump_json() for t in FULL]
    assert generate("occlusion", 3).metadata["mujoco"]["mjcf"] == FULL.by_id("occlusion-003").metadata["mujoco"]["mjcf"]
    assert len({t.metadata["mujoco"]["mjcf"] for t in FULL}) == len(FULL)  # every instance differs


_DUMP = """
import json, sys
from pw_ray.tasks.families import FAMILIES
from pw_ray.tasks.suite import generate
print(json.dumps([generate(f.slug, i).model_dump_json() for f in FAMILIES for i in (0, 7, 19)]))
"""


def test_generation_is_the_same_in_two_processes() -> None:
    """Nothing process-dependent (hash seeds, dict order, float printing) reaches the records."""
    runs = [
        subprocess.run(
            [sys.executable, "-c", _DUMP],
            capture_output=True,
            text=True,
            check=True,
            timeout=120,
            env={"PYTHONHASHSEED": seed, "PATH": "", **_pythonpath()},
        ).stdout
        for seed in ("1", "2")
    ]
    assert runs[0] == runs[1] and len(json.loads(runs[0])) == 3 * len(FAMILIES)


def _pythonpath() -> dict[str, str]:
    import os

    return {"PYTHONPATH": os.pathsep.join(sys.path)}


def test_ground_truth_is_a_valid_option() -> None:
    for t in FULL:
        assert score(t, parse_answer(t, str(t.answer))), t.id
        assert set(t.targets) <= {o["name"] for o in t.metadata["mujoco"]["objects"]}


def test_no_place_among_the_options_is_a_safe_guess() -> None:
    """Over a subcategory, the answer is at each place of its options equally often (to one), and
    the question lists them in that order: a guess by place is right as often as chance."""
    by_sub: dict[str, list[TaskRecord]] = {}
    for t in FULL:
        by_sub.setdefault(t.small_task, []).append(t)
    for sub, tasks in by_sub.items():
        if tasks[0].answer_type != "choice":
            continue
        places = Counter(t.options.index(t.answer) for t in tasks)
        n = len(tasks[0].options)
        assert set(places) == set(range(n)) and max(places.values()) - min(places.values()) <= 1, (sub, places)
        for t in tasks:  # where the question lists them (a yes/no question does not)
            at = [t.question.find(o) for o in t.options]
            assert min(at) < 0 or at == sorted(at), (t.id, t.question, t.options)


def test_witness_is_never_part_of_the_record() -> None:
    for t in MINI:
        w = witness(t)
        text = t.model_dump_json()
        assert "witness" not in text and "route" not in text, t.id
        registry = {o["name"] for o in t.metadata["mujoco"]["objects"]}
        assert set(w.deciding) | set(w.hidden) | set(w.in_view) <= registry, t.id
    with pytest.raises(TaskError, match="not a built-in"):
        witness(TaskRecord.from_record({"id": "x", "big_task": "a", "small_task": "b", "question": "q"}, where="t"))


def test_hidden_objects_have_names_that_tell_nothing() -> None:
    """A hidden object's registry name (in actions once seen, and in segmentation labels) never
    carries the answer: none of the words that set the options apart is in it."""
    for t in FULL:
        if t.answer_type != "choice":
            continue
        options = [set(str(o).lower().split()) for o in t.options]
        words = set.union(*options) - set.intersection(*options)
        for name in witness(t).hidden:
            assert not set(name.lower().split("_")) & words, (t.id, name)


# -- the settled world, without GL -------------------------------------------------------------


@dataclass
class World:
    """A task's scene settled to rest as :meth:`Simulator.reset` settles it, without a renderer."""

    task: TaskRecord
    scene: Scene
    data: mujoco.MjData

    @classmethod
    def settled(cls, task: TaskRecord) -> World:
        scene = task.load_scene(DEFAULT)
        data = mujoco.MjData(scene.model)
        mujoco.mj_resetData(scene.model, data)
        cfg = DEFAULT.settle
        calm = 0
        for step in range(1, cfg.max_steps + 1):
            mujoco.mj_step(scene.model, data)
            calm = calm + 1 if float(np.max(np.abs(data.qvel))) < cfg.rest_velocity else 0
            if step >= cfg.min_steps and calm >= cfg.rest_steps:
                break
        else:
            raise AssertionError(f"{task.id}: the scene does not come to rest")
        mujoco.mj_forward(scene.model, data)
        return cls(task, scene, data)

    def aabb(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        return geoms_aabb(self.scene.model, self.data, self.scene.objects[name].geom_ids)

    def centre(self, name: str) -> np.ndarray:
        return np.array(self.data.xpos[self.scene.objects[name].body_id])

    def colour(self, name: str) -> str:
        rgba = self.scene.model.geom_rgba[self.scene.objects[name].geom_ids[0]]
        return next(c for c, v in COLOURS.items() if np.allclose([float(x) for x in v.split()], rgba, atol=1e-6))

    def spec(self, name: str) -> dict[str, object]:
        return next(o for o in self.task.metadata["mujoco"]["objects"] if o["name"] == name)

    def display(self, name: str) -> str:
        return str(self.spec(name).get("display_name") or name.replace("_", " "))

    def category(self, name: str) -> str:
        return str(self.spec(name)["category"])

    def movables(self) -> list[str]:
        return [n for n, o in self.scene.objects.items() if o.qpos_adr is not None]

    def inside(self, name: str, box: str) -> bool:
        """Whether ``name``'s centre lies within ``box``'s walls and below their tops."""
        lo, hi = self.aabb(box)
        c = self.centre(name)
        return bool(np.all(c[:2] > lo[:2]) and np.all(c[:2] < hi[:2]) and c[2] < hi[2])

    # -- views

    def labels(self, pose: CameraPose, size: tuple[int, int] = ROUTE_RAYS) -> Counter[str]:
        """Rays per registry object in a ``size`` (width, height) pinhole view from ``pose``:
        the segmentation image, cast with mj_multiRay instead of rendered."""
        model = self.scene.model
        width, height = size
        tan = math.tan(math.radians(float(model.cam_fovy[self.scene.camera_id])) / 2)
        xs = (2 * (np.arange(width) + 0.5) / width - 1) * tan * width / height
        ys = (1 - 2 * (np.arange(height) + 0.5) / height) * tan
        yaw, pitch = math.radians(pose.yaw), math.radians(pose.pitch)
        forward = np.array([math.cos(yaw) * math.cos(pitch), math.sin(yaw) * math.cos(pitch), math.sin(pitch)])
        right = np.array([math.sin(yaw), -math.cos(yaw), 0.0])
        up = np.cross(right, forward)
        dirs = forward + xs[None, :, None] * right + ys[:, None, None] * up
        dirs = (dirs / np.linalg.norm(dirs, axis=2, keepdims=True)).reshape(-1, 3)
        n = len(dirs)
        geom = np.zeros(n, dtype=np.int32)
        dist = np.zeros(n)
        pos = np.array(pose.pos, float)
        rig = self.scene.rig_body_id
        mujoco.mj_multiRay(model, self.data, pos, dirs.ravel(), DRAWN_GROUPS, 1, rig, geom, dist, None, n, 50.0)
        hit = self.scene.geom_label[geom[geom >= 0]]
        return Counter({self.scene.labels[i]: int(c) for i, c in enumerate(np.bincount(hit)) if i and c})

    def blocked(self, a: np.ndarray, b: np.ndarray) -> bool:
        """Whether the straight segment from ``a`` to ``b`` meets any geom."""
        if np.allclose(a, b):
            return False  # a turn: no segment (mj_ray rejects a zero vector)
        geom = np.zeros(1, dtype=np.int32)
        d = mujoco.mj_ray(self.scene.model, self.data, a, b - a, None, 1, self.scene.rig_body_id, geom)
        return 0 <= d <= 1

    def clearance(self, p: np.ndarray) -> float:
        """Distance from ``p`` to the nearest geom's bounding box (a lower bound of the true one),
        the camera rig's own geoms left out."""
        model = self.scene.model
        best = math.inf
        for g in range(model.ngeom):
            if int(model.geom_bodyid[g]) == self.scene.rig_body_id:
                continue
            if model.geom_type[g] == mujoco.mjtGeom.mjGEOM_PLANE:
                best = min(best, float(p[2]))  # the floor
                continue
            lo, hi = geoms_aabb(model, self.data, [g])
            best = min(best, float(np.linalg.norm(np.maximum(0, np.maximum(lo - p, p - hi)))))
        return best


def _next_pose(p: CameraPose, kind: Kind, scene: Scene) -> CameraPose:
    """The camera actions' kinematics (CameraConfig's defaults), as the simulator applies them."""
    cam = DEFAULT.camera
    moves = {
        Kind.MOVE_FORWARD: p.forward(),
        Kind.MOVE_BACKWARD: -p.forward(),
        Kind.MOVE_LEFT: p.left(),
        Kind.MOVE_RIGHT: -p.left(),
        Kind.MOVE_UP: np.array([0.0, 0.0, 1.0]),
        Kind.MOVE_DOWN: np.array([0.0, 0.0, -1.0]),
    }
    if kind in moves:
        moved = p.moved(moves[kind] * cam.move_step)
        assert scene.in_bounds(moved.pos), f"{kind.value} leaves the camera bounds at {moved.pos}"
        return moved
    turns = {Kind.TURN_LEFT: (cam.turn_step_deg, 0.0), Kind.TURN_RIGHT: (-cam.turn_step_deg, 0.0)}
    turns |= {Kind.TURN_UP: (0.0, cam.turn_step_deg), Kind.TURN_DOWN: (0.0, -cam.turn_step_deg)}
    turned = p.turned(*turns[kind])
    assert abs(turned.pitch) <= cam.pitch_limit_deg, f"{kind.value} passes the pitch limit"
    return turned


def _pair_angle(world: World, pose: CameraPose, pair: tuple[str, str]) -> float:
    """Horizontal angle (degrees, 0-90) between the line of sight to a pair and the pair's axis."""
    a, b = (world.centre(n)[:2] for n in pair)
    sight = (a + b) / 2 - np.array(pose.pos[:2])
    axis = b - a
    cos = abs(float(sight @ axis)) / (np.linalg.norm(sight) * np.linalg.norm(axis))
    return math.degrees(math.acos(min(1.0, cos)))


# -- the answer, measured in the settled world ----------------------------------------------------


def _colour_and_shape(question: str) -> tuple[str, str]:
    match = re.search(rf"\b({'|'.join(COLOURS)}) (\w+?)s?\b(?: are|:|\?)", question)
    assert match, question
    return match.group(1), match.group(2)


def _behind(world: World, screens: list[str]) -> list[str]:
    """Movable objects standing behind one of ``screens`` (further in x, within its width)."""
    out = []
    for name in world.movables():
        c = world.centre(name)
        for s in screens:
            lo, hi = world.aabb(s)
            if c[0] > hi[0] and lo[1] < c[1] < hi[1]:
                out.append(name)
    return out


def _on_table(world: World, name: str) -> bool:
    return abs(float(world.aabb(name)[0][2]) - 0.75) < 0.003


def _truth_occlusion(w: World) -> object:
    (hidden,) = _behind(w, ["screen"])
    return w.category(hidden)


def _truth_count(w: World) -> object:
    colour, shape = _colour_and_shape(w.task.question)
    geom_type = {"cube": mujoco.mjtGeom.mjGEOM_BOX, "cylinder": mujoco.mjtGeom.mjGEOM_CYLINDER}[shape]
    return str(
        sum(
            1
            for n in w.movables()
            if w.colour(n) == colour
            and w.scene.model.geom_type[w.scene.objects[n].geom_ids[0]] == geom_type
            and _on_table(w, n)
        )
    )


def _truth_contact(w: World) -> object:
    a, b = (w.scene.objects[n].geom_ids[0] for n in ("object_a", "object_b"))
    distance = mujoco.mj_geomDistance(w.scene.model, w.data, a, b, 0.1, np.zeros(6))
    return "yes" if distance < 0.002 else "no"


def _truth_fit(w: World) -> object:
    """The smallest box whose inner opening is wider than the item's footprint."""
    lo, hi = w.aabb("item")
    need = float(max(hi[:2] - lo[:2]))
    inner = {}
    for name, info in w.scene.objects.items():
        if info.spec.container:
            blo, bhi = w.aabb(name)
            inner[w.display(name)] = float(min(bhi[:2] - blo[:2])) - 2 * 0.016
    fitting = {n: s for n, s in inner.items() if s > need}
    return min(fitting, key=fitting.__getitem__)


def _truth_stacking(w: World) -> object:
    """Bottom to top by decreasing footprint: the stack whose every slab rests fully on a larger one."""
    slabs = [n for n in w.movables() if n.startswith("slab_")]

    def area(n: str) -> float:
        lo, hi = w.aabb(n)
        return float(np.prod(hi[:2] - lo[:2]))

    return [[w.display(n) for n in sorted(slabs, key=area, reverse=True)]]


def _truth_distance(w: World) -> object:
    ref = w.centre("reference")[:2]
    return min(("object_a", "object_b"), key=lambda n: float(np.linalg.norm(w.centre(n)[:2] - ref)))


def _truth_taller(w: World) -> object:
    return w.display(max(("column_0", "column_1"), key=lambda n: float(w.aabb(n)[1][2])))


def _truth_in(container: str) -> Callable[[World], object]:
    def truth(w: World) -> object:
        (inside,) = [n for n in w.movables() if w.inside(n, container)]
        return w.category(inside)

    return truth


def _truth_colour_behind(w: World) -> object:
    match = re.match(r"What colour is the (\w+) hidden", w.task.question)
    assert match, w.task.question
    shape = match.group(1)
    (hidden,) = [n for n in _behind(w, ["screen_left", "screen_right"]) if w.category(n) == shape]
    return w.colour(hidden)


def _truth_colour_behind_wall(w: World) -> object:
    """The colour of the object past the wall's plane, within its width (its return wall runs
    back from one end, so its bounding box is no help)."""
    (plate,) = [g for g in w.scene.objects["wall"].geom_ids if w.scene.model.geom_size[g][0] < 0.02]
    x, half = float(w.data.geom_xpos[plate][0]), float(w.scene.model.geom_size[plate][1])
    (hidden,) = [n for n in w.movables() if w.centre(n)[0] > x and abs(float(w.centre(n)[1])) < half]
    return w.colour(hidden)


def _truth_holder(w: World) -> object:
    colour, shape = _colour_and_shape(w.task.question)
    (item,) = [n for n in w.movables() if w.colour(n) == colour and w.category(n) == shape]
    (box,) = [n for n, o in w.scene.objects.items() if o.spec.container and w.inside(item, n)]
    return w.display(box)


TRUTH: dict[str, Callable[[World], object]] = {
    "occlusion": _truth_occlusion,
    "counting": _truth_count,
    "contact": _truth_contact,
    "containment": _truth_fit,
    "stacking": _truth_stacking,
    "distance": lambda w: w.display(str(_truth_distance(w))),
    "size": _truth_taller,
    "container_view": _truth_in("box"),
    "counting_split": _truth_count,
    "contact_heights": _truth_contact,
    "attribute": _truth_colour_behind,
    "contents": _truth_holder,
    "cabinet": _truth_in("cabinet"),
    "cabinet_row": _truth_holder,
    "wall_attribute": _truth_colour_behind_wall,
    "counting_cabinet": _truth_count,
    "distance_cabinet": lambda w: w.display(str(_truth_distance(w))),
    "contact_cabinet": _truth_contact,
}
"""How each subcategory's answer is measured in the settled world. Inclined Plane's answer is
dynamics: :func:`test_only_the_answer_block_slides_down_the_ramp` tries it in the simulator."""


def test_every_subcategory_has_a_truth_check() -> None:
    assert set(TRUTH) | {"slope"} == {g.slug for g in FAMILIES}


# -- the per-instance check -------------------------------------------------------------------


def _route_views(world: World, w: Witness) -> list[tuple[CameraPose, Counter[str], frozenset[str]]]:
    """The pose, the ray-cast view and the seen set at the start and after each witness action,
    checking on the way that every move keeps clear of the geometry and every physical action
    names only objects already seen."""
    pose = world.scene.start_camera
    assert world.clearance(np.array(pose.pos)) >= CLEARANCE, "the start pose is too close to a geom"
    view = world.labels(pose)
    seen = frozenset(view)
    views = [(pose, view, seen)]
    for name in w.route:
        action = Action.parse(name)
        if action.is_camera:
            new = _next_pose(pose, action.kind, world.scene)
            a, b = np.array(pose.pos), np.array(new.pos)
            assert not world.blocked(a, b), f"{name} from {pose.pos} passes through geometry"
            assert world.clearance(b) >= CLEARANCE, f"{name} ends {world.clearance(b):.3f} m from a geom"
            pose = new
            view = world.labels(pose)
        else:
            named = {n for n in (action.obj, action.target) if n}
            assert named <= seen, f"{name} names {sorted(named - seen)} before they were seen"
        seen |= frozenset(view)
        views.append((pose, view, seen))
    return views


@pytest.mark.parametrize("task", list(FULL), ids=lambda t: t.id)
def test_instance(task: TaskRecord) -> None:
    """The construction's answer is the settled world's; the start view hides the deciding
    evidence; a witness route of at most 15 actions, clear of the geometry, shows it."""
    world = World.settled(task)
    slug = task.metadata["generator"]
    if slug in TRUTH:
        assert score(task, parse_answer(task, json.dumps(TRUTH[slug](world)))), TRUTH[slug](world)
    w = witness(task)
    assert len(w.route) <= 15
    views = _route_views(world, w)
    start = world.labels(views[0][0], START_RAYS)
    assert not set(w.hidden) & set(start), f"the start view shows {sorted(set(w.hidden) & set(start))}"
    assert all(start[n] > 0 for n in w.in_view), f"not in plain view: {start}"
    assert w.hidden or w.side_on or any(not Action.parse(a).is_camera for a in w.route)
    best = {n: max(view[n] for _, view, _ in views) for n in w.deciding}
    assert min(best.values()) >= MIN_RAYS, f"not seen well on the route (rays at most): {best}"
    if w.side_on:
        # end-on at the start: the line of sight runs along the pair's axis, the gap is depth only
        assert _pair_angle(world, views[0][0], w.side_on) < 20
        assert any(
            _pair_angle(world, pose, w.side_on) > 60 and all(view[n] >= MIN_RAYS for n in w.side_on)
            for pose, view, _ in views
        ), "the pair is never seen side-on"


# -- the expensive check, on the mini subset: the real simulator at the agents' resolution ------------


@pytest.mark.parametrize("task", list(MINI), ids=lambda t: t.id)
def test_start_view_and_route_in_the_simulator(task: TaskRecord) -> None:
    """The witness routes end where the deciding objects show, so the start view and the
    route's last view are rendered; the steps between are taken without images."""
    w = witness(task)
    with Simulator.for_task(task, SEGMENTED) as sim:
        root = sim.reset()
        start = root.observation.visible_pixels()
        state = root.state
        for name in w.route:
            state = sim.advance(state, name).state
        last = sim.observe(state).visible_pixels()
        seen = set(sim.decode(state).z.seen)  # the world's own seen set, which gates physical actions
    assert not set(w.hidden) & set(start)
    assert set(w.in_view) <= set(start)
    assert set(w.deciding) <= set(start) | set(last)
    assert set(w.deciding) <= seen
    if task.small_task == "Physical Contact":
        # equal heights end-on: the far one is mostly behind the near one (unequal heights show
        # the taller one's top whatever the gap; the sight-line angle check covers both)
        assert start.get("object_b", 0) < 0.7 * start["object_a"]


@pytest.mark.parametrize("task", [t for t in FULL if t.small_task == "Inclined Plane"], ids=lambda t: t.id)
def test_only_the_answer_block_slides_down_the_ramp(task, world_config: WorldConfig) -> None:  # type: ignore[no-untyped-def]
    slid = []
    with Simulator.for_task(task, world_config) as sim:
        root = sim.reset()
        for block in ("block_1", "block_2"):
            held = sim.advance(root.state, f"pick_up {block}").state
            on_ramp = sim.advance(held, f"put {block} on slope").info
            assert on_ramp.at_rest
            if on_ramp.objects[block].pos[2] < 0.8:  # back on the table top (0.75)
                slid.append(sim.scene.objects[block].spec.display_name)
    assert slid == [task.answer]
