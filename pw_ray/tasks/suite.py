"""The built-in suite: ESI-Bench-style questions on procedurally generated MuJoCo scenes.

Every instance is generated deterministically from its seed (same seed, same record and MJCF,
byte for byte) from MuJoCo primitives, with the ground truth known from the construction. Each
instance hides or blurs the deciding evidence in the start view, so it needs exploration.

Besides the record, each generator states what its construction knows about the instance, as a
:class:`Witness` (which objects decide the answer, which of them the start view hides, and a
short camera route on which they are seen). The tests check every instance against it; it is
never part of the record, so no agent can read it.
"""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from pw_ray.errors import TaskError
from pw_ray.tasks.records import TaskRecord
from pw_ray.world.builtin import mjcf_document, open_box, table

INSTANCES_PER_SUBCATEGORY = 20
MINI_PER_SUBCATEGORY = 2
TABLE_TOP = 0.75
START_POS, START_PITCH = (-0.9, 0.0, 1.05), -15.0
START_CAMERA = {"pos": list(START_POS), "yaw": 0.0, "pitch": START_PITCH}
CAMERA_BOUNDS = [[-1.6, -1.2, 0.8], [1.6, 1.2, 2.0]]

COLOURS = {
    "red": ".85 .15 .12 1",
    "blue": ".15 .3 .85 1",
    "green": ".2 .7 .25 1",
    "yellow": ".95 .8 .1 1",
    "purple": ".55 .25 .7 1",
    "orange": ".95 .5 .1 1",
}
SHAPES = ("cube", "ball", "cylinder", "pill")


def _shape_geom(shape: str, s: float, rgba: str) -> tuple[str, float]:
    common = f'rgba="{rgba}" mass=".1"'
    if shape == "cube":
        return f'<geom type="box" size="{s:.3f} {s:.3f} {s:.3f}" {common}/>', s
    if shape == "ball":
        return f'<geom type="sphere" size="{s:.3f}" {common}/>', s
    if shape == "cylinder":
        return f'<geom type="cylinder" size="{s:.3f} {1.4 * s:.3f}" {common}/>', 1.4 * s
    return f'<geom type="capsule" size="{0.7 * s:.3f} {0.8 * s:.3f}" {common}/>', 1.5 * s


def _body(
    name: str, shape: str, size: float, rgba: str, x: float, y: float, free: bool = True, base: float = TABLE_TOP
) -> str:
    """A free object standing on the surface at height ``base`` (the table top unless told)."""
    geom, half_height = _shape_geom(shape, size, rgba)
    joint = "<freejoint/>" if free else ""
    return f'<body name="{name}" pos="{x:.4f} {y:.4f} {base + half_height + 0.001:.4f}">{joint}{geom}</body>'


#: An object to place: its shape, its colour, where on the table (x, y), and optionally the
#: height of the surface it stands on (the table top unless given).
Thing = tuple[str, str, tuple[float, float]] | tuple[str, str, tuple[float, float], float]


def _place(
    rng: np.random.Generator, things: Sequence[Thing], size: float, parts: list[str], objects: list[dict[str, object]]
) -> list[str]:
    """Add each of ``things`` to the scene and the registry as ``obj_<slot>``, the slots drawn in
    a shuffled order so that names tell nothing; returns each thing's name, in their order."""
    names = [""] * len(things)
    for slot, i in enumerate(rng.permutation(len(things))):
        shape, colour, (x, y), *base = things[int(i)]
        names[int(i)] = f"obj_{slot}"
        parts.append(_body(f"obj_{slot}", shape, size, COLOURS[colour], x, y, base=base[0] if base else TABLE_TOP))
        objects.append(
            {"name": f"obj_{slot}", "category": shape, "display_name": f"{colour} {shape}", "graspable": True}
        )
    return names


def _in_slot_order(names: Sequence[str]) -> list[str]:
    """``obj_<slot>`` names in the order their objects were added."""
    return sorted(names, key=lambda n: int(n.removeprefix("obj_")))


def _box(
    name: str, half: tuple[float, float, float], rgba: str, x: float, y: float, friction: float | None = None
) -> str:
    """A free box resting on the table; ``friction`` overrides the sliding friction."""
    hx, hy, hz = half
    fr = f' friction="{friction:.2f} .02 .002"' if friction is not None else ""
    return (
        f'<body name="{name}" pos="{x:.4f} {y:.4f} {TABLE_TOP + hz + 0.001:.4f}"><freejoint/>'
        f'<geom type="box" size="{hx:.3f} {hy:.3f} {hz:.3f}" rgba="{rgba}" mass=".1"{fr}/></body>'
    )


def _screen(name: str, x: float, y: float, half_width: float, height: float) -> str:
    return (
        f'<body name="{name}"><geom type="box" size=".01 {half_width:.3f} {height / 2:.3f}" '
        f'pos="{x:.3f} {y:.3f} {TABLE_TOP + height / 2:.3f}" rgba=".6 .6 .65 1"/></body>'
    )


def _answer_at(others: Sequence[str], answer: str, index: int) -> list[str]:
    """The options: ``others`` in their order with ``answer`` at place ``index`` modulo their
    number. The answer's place cycles with the instance, so a guess by place (a forced choice
    without evidence takes the first option) is right as often as chance, never more."""
    place = index % (len(others) + 1)
    return [*others[:place], answer, *others[place:]]


@dataclass(frozen=True)
class Witness:
    """What an instance's construction knows about its evidence; for checks, never for agents."""

    deciding: tuple[str, ...]
    """Registry objects the answer depends on: an explorer must see each of them."""
    hidden: tuple[str, ...] = ()
    """Those of ``deciding`` that the start view does not show."""
    route: tuple[str, ...] = ()
    """Action names from the start state on whose views every ``deciding`` object is seen."""
    in_view: tuple[str, ...] = ()
    """Objects the start view does show (decoys of the options in plain view, the options' objects)."""
    side_on: tuple[str, str] | None = None
    """A pair whose gap decides the answer: seen end-on at the start, side-on on the route."""


#: The camera steps the witness routes assume: CameraConfig's defaults (0.25 m moves, 15 degree
#: turns, pitch within +-60 degrees).
MOVE_STEP, TURN_STEP, PITCH_LIMIT = 0.25, 15.0, 60.0


def _route(look_at: tuple[float, float, float], *, forward: int = 0, left: int = 0, up: int = 0) -> tuple[str, ...]:
    """Camera actions from the start pose: move (forward, then sideways, then up), then turn to
    face ``look_at`` as nearly as 15 degree turns allow."""
    x0, y0, z0 = START_POS
    x, y, z = x0 + forward * MOVE_STEP, y0 + left * MOVE_STEP, z0 + up * MOVE_STEP
    yaw = math.degrees(math.atan2(look_at[1] - y, look_at[0] - x))
    pitch = math.degrees(math.atan2(look_at[2] - z, math.hypot(look_at[0] - x, look_at[1] - y)))
    pitch = max(-PITCH_LIMIT, min(PITCH_LIMIT, pitch))
    turns = round(yaw / TURN_STEP)
    tilts = round((pitch - START_PITCH) / TURN_STEP)
    return (
        ("move_forward",) * forward
        + ("move_left" if left > 0 else "move_right",) * abs(left)
        + ("move_up",) * up
        + ("turn_left" if turns > 0 else "turn_right",) * abs(turns)
        + ("turn_up" if tilts > 0 else "turn_down",) * abs(tilts)
    )


def _over_screen(point: tuple[float, float]) -> tuple[str, ...]:
    """Two steps in, three up, and look down over the screen at ``point`` on the table (steeply
    enough to see past what stands in front of it behind the screen)."""
    return _route((point[0], point[1], TABLE_TOP + 0.03), forward=2, up=3)


def _side_on(near: tuple[float, float], far: tuple[float, float]) -> tuple[str, ...]:
    """Step aside (0.75 m to the left) and forward level with the pair, then face it: its gap
    is then seen across the line of sight instead of along it."""
    mid = ((near[0] + far[0]) / 2, (near[1] + far[1]) / 2)
    forward = round((mid[0] - START_POS[0]) / MOVE_STEP)
    # sideways first: going forward first would pass right above the pair
    return _sideways_first(_route((mid[0], mid[1], TABLE_TOP + 0.03), forward=forward, left=3))


@dataclass(frozen=True)
class Generator:
    """One subcategory's generator."""

    slug: str
    big_task: str
    small_task: str
    runner_task: str
    make: Callable[[np.random.Generator, int], dict[str, object]]
    """Builds the record's body from the seeded generator; its ``witness`` key holds the :class:`Witness`."""
    tier: str = "standard"
    """``standard`` or ``hard`` (two occluders, containers seen only from above, decoys)."""


def _record(gen: Generator, index: int, seed: int, body: dict[str, object]) -> TaskRecord:
    body = {k: v for k, v in body.items() if k != "witness"}
    mujoco = dict(body.pop("mujoco"))  # type: ignore[call-overload]
    mujoco.setdefault("camera", START_CAMERA)
    mujoco.setdefault("camera_bounds", CAMERA_BOUNDS)
    raw = {
        "id": f"{gen.slug}-{index:03d}",
        "big_task": gen.big_task,
        "small_task": gen.small_task,
        "runner_task": gen.runner_task,
        "scene": "pw_ray_builtin",
        "room": "tabletop",
        **body,
        "metadata": {"generator": gen.slug, "tier": gen.tier, "seed": seed, "mujoco": mujoco},
    }
    return TaskRecord.from_record(raw, where=f"builtin:{gen.slug}")


def _partial_occlusion(rng: np.random.Generator, index: int) -> dict[str, object]:
    """An object hidden behind a screen; a decoy of the other option stands in plain view."""
    target_shape, decoy_shape = rng.choice(SHAPES, size=2, replace=False)
    colours = list(COLOURS)
    t_col, d_col = rng.choice(colours, size=2, replace=False)
    size = float(rng.uniform(0.025, 0.035))
    tx, ty = float(rng.uniform(0.28, 0.38)), float(rng.uniform(-0.05, 0.05))
    dx, dy = float(rng.uniform(-0.35, -0.15)), float(rng.choice([-1, 1]) * rng.uniform(0.15, 0.3))
    world = (
        table()
        + _screen("screen", 0.15, 0.0, 0.15, 0.16)
        + _body("hidden_object", str(target_shape), size, COLOURS[t_col], tx, ty)
        + _body("other_object", str(decoy_shape), size, COLOURS[d_col], dx, dy)
    )
    options = _answer_at([str(decoy_shape)], str(target_shape), index)
    return {
        "question": f"What is the object hidden behind the grey screen: a {options[0]} or a {options[1]}?",
        "answer": str(target_shape),
        "answer_type": "choice",
        "options": options,
        "mujoco": {
            "mjcf": mjcf_document(f"occlusion_{index}", "", world),
            "objects": [
                {
                    "name": "hidden_object",
                    "category": str(target_shape),
                    "display_name": "hidden object",
                    "graspable": True,
                },
                {"name": "other_object", "category": str(decoy_shape), "graspable": True},
                {"name": "screen", "category": "screen"},
                {"name": "table", "category": "table"},
            ],
            "actions": ["camera"],
            "targets": ["hidden_object"],
        },
        "witness": Witness(
            deciding=("hidden_object",),
            hidden=("hidden_object",),
            route=_over_screen((tx, ty)),
            in_view=("other_object",),
        ),
    }


def _count_record(
    question: str,
    counted: Sequence[str],
    hidden: Sequence[str],
    *,
    most: int,
    mjcf: str,
    objects: list[dict[str, object]],
    targets: list[str],
    route: tuple[str, ...],
    also_in_view: tuple[str, ...] = (),
) -> dict[str, object]:
    """The record of a count whose answer is ``len(counted)``, options 1 to ``most``; the start
    view shows the counted objects not ``hidden`` (and ``also_in_view``)."""
    return {
        "question": question,
        "answer": str(len(counted)),
        "answer_type": "count",
        "options": [str(n) for n in range(1, most + 1)],
        "mujoco": {"mjcf": mjcf, "objects": objects, "actions": ["camera"], "targets": targets},
        "witness": Witness(
            deciding=tuple(counted),
            hidden=tuple(hidden),
            route=route,
            in_view=(*(n for n in counted if n not in hidden), *also_in_view),
        ),
    }


def _counting_with_occlusion(rng: np.random.Generator, index: int) -> dict[str, object]:
    """Cubes of one colour, some of them behind a screen, among cubes of other colours."""
    colour = str(rng.choice(list(COLOURS)))
    others = [c for c in COLOURS if c != colour]
    total = int(rng.integers(2, 6))
    hidden = int(rng.integers(1, min(total, 3) + 0))
    hidden = max(1, min(hidden, total - 1)) if total > 1 else 1
    front_slots = [(x, y) for x in (-0.3, -0.15) for y in (-0.3, -0.18, -0.06, 0.06, 0.18, 0.3)]
    back_slots = [(x, y) for x in (0.28, 0.38) for y in (-0.08, 0.0, 0.08)]
    front = [front_slots[i] for i in rng.permutation(len(front_slots))]
    back = [back_slots[i] for i in rng.permutation(len(back_slots))]
    parts = [table(), _screen("screen", 0.18, 0.0, 0.17, 0.16)]
    objects: list[dict[str, object]] = [
        {"name": "screen", "category": "screen"},
        {"name": "table", "category": "table"},
    ]
    cubes = [(colour, back.pop() if i < hidden else front.pop()) for i in range(total)]
    cubes += [(str(rng.choice(others)), front.pop()) for _ in range(int(rng.integers(1, 4)))]
    # neutral names in shuffled order: neither the names nor the number of targets give the count away
    targets: list[str] = []
    counted: list[str] = []
    behind: list[str] = []
    for i in rng.permutation(len(cubes)):
        cube_colour, (x, y) = cubes[int(i)]
        name = f"cube_{len(targets)}"
        parts.append(_body(name, "cube", 0.025, COLOURS[cube_colour], x, y))
        objects.append({"name": name, "category": f"{cube_colour} cube", "graspable": True})
        targets.append(name)
        if int(i) < total:
            counted.append(name)
            if int(i) < hidden:
                behind.append(name)
    return _count_record(
        f"How many {colour} cubes are on the table?",
        counted,
        behind,
        most=6,
        mjcf=mjcf_document(f"counting_{index}", "", "".join(parts)),
        objects=objects,
        targets=targets,
        route=_over_screen((0.33, 0.0)),
    )


def _touching_record(
    touching: bool,
    mjcf: str,
    a: tuple[str, str],
    b: tuple[str, str],
    witness: Witness,
    setting: tuple[dict[str, object], ...] = (),
) -> dict[str, object]:
    """The record of "are ``a`` and ``b`` (``object_a``, ``object_b``: each a display name and a
    category) touching each other"; ``setting`` is what else the registry holds besides the table."""
    (a_name, a_shape), (b_name, b_shape) = a, b
    return {
        "question": f"Are the {a_name} and the {b_name} touching each other?",
        "answer": "yes" if touching else "no",
        "answer_type": "choice",
        "options": ["yes", "no"],
        "mujoco": {
            "mjcf": mjcf,
            "objects": [
                {"name": "object_a", "category": a_shape, "display_name": a_name, "graspable": True},
                {"name": "object_b", "category": b_shape, "display_name": b_name, "graspable": True},
                *setting,
                TABLE_OBJECT,
            ],
            "actions": ["camera"],
            "targets": ["object_a", "object_b"],
        },
        "witness": witness,
    }


def _physical_contact(rng: np.random.Generator, index: int) -> dict[str, object]:
    """Two objects on the camera's line of sight: touching, or with a small gap hard to judge."""
    a_shape, b_shape = "cube", str(rng.choice(["cube", "cylinder"]))
    a_col, b_col = rng.choice(list(COLOURS), size=2, replace=False)
    touching = bool(index % 2 == 0)
    size = 0.03
    ax, ay = float(rng.uniform(-0.05, 0.1)), float(rng.uniform(-0.1, 0.1))
    gap = 0.0 if touching else float(rng.uniform(0.03, 0.07))
    bx = ax + 2 * size + gap
    world = (
        table()
        + _body("object_a", a_shape, size, COLOURS[str(a_col)], ax, ay)
        + _body("object_b", b_shape, size, COLOURS[str(b_col)], bx, ay)
    )
    return _touching_record(
        touching,
        mjcf_document(f"contact_{index}", "", world),
        (f"{a_col} {a_shape}", a_shape),
        (f"{b_col} {b_shape}", b_shape),
        Witness(
            deciding=("object_a", "object_b"),
            route=_side_on((ax, ay), (bx, ay)),
            in_view=("object_a",),
            side_on=("object_a", "object_b"),
        ),
    )


#: Where a hidden object stands: behind the screen at x = 0.15, seen from the start camera.
HIDDEN_X = (0.28, 0.36)
SCREEN = _screen("screen", 0.15, 0.0, 0.2, 0.16)
SCREEN_OBJECT: dict[str, object] = {"name": "screen", "category": "screen"}
TABLE_OBJECT: dict[str, object] = {"name": "table", "category": "table"}


def _front_slots(rng: np.random.Generator, count: int) -> list[tuple[float, float]]:
    """``count`` distinct spots in plain view, in front of the screen, well apart."""
    slots = [(x, y) for x in (-0.32, -0.12) for y in (-0.3, -0.15, 0.15, 0.3)]
    return [slots[i] for i in rng.permutation(len(slots))[:count]]


def _inclined_plane(rng: np.random.Generator, index: int) -> dict[str, object]:
    """Two blocks that look alike but for colour; only one is slippery enough to slide down the ramp."""
    c1, c2 = (str(c) for c in rng.choice(list(COLOURS), size=2, replace=False))
    slippery = int(rng.integers(0, 2))
    angle = float(rng.uniform(20, 26))
    half = (0.025, 0.025, 0.02)
    (x1, y1), (x2, y2) = _front_slots(rng, 2)
    frictions = [0.05, 1.0] if slippery == 0 else [1.0, 0.05]
    ramp = (
        f'<body name="ramp"><geom type="box" size=".2 .1 .01" pos="0.25 0 {TABLE_TOP + 0.085:.3f}" '
        f'euler="0 {-angle:.2f} 0" rgba=".5 .45 .4 1" friction=".05 .02 .002"/></body>'
    )
    world = (
        table()
        + ramp
        + _box("block_1", half, COLOURS[c1], x1, y1, frictions[0])
        + _box("block_2", half, COLOURS[c2], x2, y2, frictions[1])
    )
    blocks = [f"{c1} block", f"{c2} block"]
    options = _answer_at([blocks[1 - slippery]], blocks[slippery], index)
    return {
        "question": f"Placed on the ramp, which block slides down it: the {options[0]} or the {options[1]}?",
        "answer": blocks[slippery],
        "answer_type": "choice",
        "options": options,
        "mujoco": {
            "mjcf": mjcf_document(f"slope_{index}", "", world),
            "objects": [
                {"name": "block_1", "category": "block", "display_name": blocks[0], "graspable": True},
                {"name": "block_2", "category": "block", "display_name": blocks[1], "graspable": True},
                {"name": "ramp", "category": "ramp", "slope": True},
                TABLE_OBJECT,
            ],
            "actions": ["camera", "pick_up", "put_on_slope", "put_back"],
            "targets": ["block_1", "block_2", "ramp"],
        },
        # friction shows only when tried: one block on the ramp decides between the two
        "witness": Witness(
            deciding=("block_1", "block_2", "ramp"),
            route=("pick_up block_1", "put block_1 on slope"),
            in_view=("block_1", "block_2", "ramp"),
        ),
    }


def _nearer_record(
    place: int,
    mjcf: str,
    reference: str,
    a: tuple[str, str],
    b: tuple[str, str],
    a_nearer: bool,
    setting: list[dict[str, object]],
    route: tuple[str, ...],
    also_in_view: tuple[str, ...] = (),
) -> dict[str, object]:
    """The record of "which is closer to the ``reference`` (a cylinder, hidden at the start):
    object ``a`` or ``b``" (each a display name and a category), the nearer one at ``place``
    among the options; ``setting`` is what else the registry holds besides the table."""
    (name_a, shape_a), (name_b, shape_b) = a, b
    nearer, farther = (name_a, name_b) if a_nearer else (name_b, name_a)
    options = _answer_at([farther], nearer, place)
    return {
        "question": f"Which object is closer to the {reference}: the {options[0]} or the {options[1]}?",
        "answer": nearer,
        "answer_type": "choice",
        "options": options,
        "mujoco": {
            "mjcf": mjcf,
            "objects": [
                {"name": "reference", "category": "cylinder", "display_name": reference},
                {"name": "object_a", "category": shape_a, "display_name": name_a},
                {"name": "object_b", "category": shape_b, "display_name": name_b},
                *setting,
                TABLE_OBJECT,
            ],
            "actions": ["camera"],
            "targets": ["reference", "object_a", "object_b"],
        },
        "witness": Witness(
            deciding=("reference", "object_a", "object_b"),
            hidden=("reference",),
            route=route,
            in_view=("object_a", "object_b", *also_in_view),
        ),
    }


def _spatial_distance(rng: np.random.Generator, index: int) -> dict[str, object]:
    """Which of two objects is nearer a reference object that stands hidden behind the screen."""
    shape_a, shape_b = (str(s) for s in rng.choice(SHAPES, size=2, replace=False))
    ca, cb, cr = (str(c) for c in rng.choice(list(COLOURS), size=3, replace=False))
    ref = (float(rng.uniform(*HIDDEN_X)), float(rng.uniform(-0.04, 0.04)))
    while True:
        pa = (float(rng.uniform(-0.35, 0.3)), float(rng.choice([-1, 1]) * rng.uniform(0.26, 0.36)))
        pb = (float(rng.uniform(-0.35, 0.3)), -np.sign(pa[1]) * float(rng.uniform(0.26, 0.36)))
        da, db = (float(np.hypot(p[0] - ref[0], p[1] - ref[1])) for p in (pa, pb))
        if 0.15 < abs(da - db) / max(da, db) < 0.4:
            break
    name_a, name_b = f"{ca} {shape_a}", f"{cb} {shape_b}"
    world = (
        table()
        + SCREEN
        + _body("reference", "cylinder", 0.03, COLOURS[cr], *ref)
        + _body("object_a", shape_a, 0.03, COLOURS[ca], *pa)
        + _body("object_b", shape_b, 0.03, COLOURS[cb], float(pb[0]), float(pb[1]))
    )
    return _nearer_record(
        index,
        mjcf_document(f"distance_{index}", "", world),
        f"{cr} cylinder",
        (name_a, shape_a),
        (name_b, shape_b),
        da < db,
        [SCREEN_OBJECT],
        _over_screen(ref),
    )


# -- the hard tier ---------------------------------------------------------------------------
#
# Harder than the standard tier in the ways a greedy explorer fails: evidence inside open boxes
# that only a view from above shows, evidence split between two screens on opposite sides (no
# single sideways move shows both), decoys of every option in plain view (what is visible does
# not tell the hidden answer by elimination), and touching pairs of different heights.

#: Two screens on opposite sides of the table's centre line, 18 cm tall: from the start pose
#: each hides what stands 0.26-0.36 m in x behind it (the sight line over its top edge meets the
#: table top 0.3 m beyond it), and only a move to its own side (or up) sees past it.
SIDE_SCREEN_X, SIDE_SCREEN_Y, SIDE_SCREEN_HALF, SIDE_SCREEN_HEIGHT = 0.12, 0.22, 0.13, 0.18
SIDE_SCREENS = "".join(
    _screen(f"screen_{side}", SIDE_SCREEN_X, sign * SIDE_SCREEN_Y, SIDE_SCREEN_HALF, SIDE_SCREEN_HEIGHT)
    for side, sign in (("left", 1), ("right", -1))
)
SIDE_SCREEN_OBJECTS: list[dict[str, object]] = [
    {"name": "screen_left", "category": "screen"},
    {"name": "screen_right", "category": "screen"},
]


def _behind_slots(sign: int) -> list[tuple[float, float]]:
    """Spots hidden behind the screen on side ``sign`` (+1 left, -1 right) from the start pose."""
    return [(x, sign * y) for x in (0.26, 0.36) for y in (0.17, 0.27)]


def _plain_view_slots() -> list[tuple[float, float]]:
    """Spots in front of the screens, in plain view from the start pose."""
    return [(x, y) for x in (-0.32, -0.16) for y in (-0.3, -0.15, 0.0, 0.15, 0.3)]


#: The open boxes of the hard tier: 16 cm square outside, walls 12 cm tall. From the start pose
#: (0.3 m above the wall tops, about 1 m away) the sight line over the near wall drops 1.7 cm per
#: 10 cm and stays above anything under 8.5 cm tall inside; a view from about 0.5 m higher and
#: nearer looks down inside.
BOX_HALF, BOX_WALL_HEIGHT, BOX_WALL = 0.08, 0.12, 0.008
BOX_FLOOR = TABLE_TOP + 2 * BOX_WALL


def _deep_box(name: str, x: float, y: float, rgba: str) -> str:
    return open_box(name, (round(x, 4), round(y, 4), TABLE_TOP), (BOX_HALF, BOX_HALF, BOX_WALL_HEIGHT / 2), rgba)


def _look_down_into(point: tuple[float, float]) -> tuple[str, ...]:
    """Three steps in, two up, and look down as steeply as allowed into the box at ``point``."""
    return _route((point[0], point[1], BOX_FLOOR), forward=3, up=2)


def _from_side(sign: int, point: tuple[float, float]) -> tuple[str, ...]:
    """Three steps in and a metre to side ``sign`` (the sight line then passes the screen's outer
    edge by 10 cm or more), then face ``point``."""
    return _route((point[0], point[1], TABLE_TOP + 0.03), forward=3, left=4 * sign)


def _container_occlusion(rng: np.random.Generator, index: int) -> dict[str, object]:
    """An object inside a deep open box; one object of each option's shape stands in plain view."""
    target, other = (str(s) for s in rng.choice(SHAPES, size=2, replace=False))
    box_colour, *colours = (str(c) for c in rng.choice(list(COLOURS), size=4, replace=False))
    size = float(rng.uniform(0.022, 0.026))
    box = (0.2, float(rng.uniform(-0.1, 0.1)))
    front = _front_slots(rng, 2)
    # (shape, colour, spot, base): the one inside the box first, then the decoys
    things = [(target, colours[0], box, BOX_FLOOR), (target, colours[1], front[0], TABLE_TOP)]
    things.append((other, colours[2], front[1], TABLE_TOP))
    parts = [table(), _deep_box("box", *box, COLOURS[box_colour])]
    objects: list[dict[str, object]] = [
        {"name": "box", "category": "box", "display_name": f"{box_colour} box", "container": True},
        TABLE_OBJECT,
    ]
    names = [""] * 3
    # neutral names in shuffled order: the name of the object inside says nothing
    for slot, i in enumerate(rng.permutation(3)):
        shape, colour, (x, y), base = things[int(i)]
        names[int(i)] = f"obj_{slot}"
        parts.append(_body(f"obj_{slot}", shape, size, COLOURS[colour], x, y, base=base))
        objects.append(
            {"name": f"obj_{slot}", "category": shape, "display_name": f"{colour} {shape}", "graspable": True}
        )
    options = _answer_at([other], target, index)
    return {
        "question": f"What is inside the {box_colour} box: a {options[0]} or a {options[1]}?",
        "answer": target,
        "answer_type": "choice",
        "options": options,
        "mujoco": {
            "mjcf": mjcf_document(f"container_view_{index}", "", "".join(parts)),
            "objects": objects,
            "actions": ["camera"],
            "targets": [names[0], "box"],
        },
        "witness": Witness(
            deciding=(names[0],), hidden=(names[0],), route=_look_down_into(box), in_view=(names[1], names[2], "box")
        ),
    }


def _counting_two_screens(rng: np.random.Generator, index: int) -> dict[str, object]:
    """Cylinders of one colour, some behind each of two screens on opposite sides, some in view,
    among cubes of the same colour and cylinders of other colours."""
    colour = str(rng.choice(list(COLOURS)))
    others = [c for c in COLOURS if c != colour]
    total = 3 + index % 4  # each count from 3 to 6 equally often: no count is a safe guess
    left = int(rng.integers(1, min(3, total - 2) + 1))
    right = int(rng.integers(1, min(3, total - 1 - left) + 1))
    back = {sign: [_behind_slots(sign)[i] for i in rng.permutation(4)] for sign in (1, -1)}
    front = [_plain_view_slots()[i] for i in rng.permutation(10)]
    spots = [back[1].pop() for _ in range(left)] + [back[-1].pop() for _ in range(right)]
    spots += [front.pop() for _ in range(total - left - right)]
    things = [("cylinder", colour, spot) for spot in spots]
    free_spots = back[1] + back[-1] + front
    picks = rng.permutation(len(free_spots))
    decoys = [("cube", colour)] * int(rng.integers(1, 3))
    decoys += [("cylinder", str(rng.choice(others))) for _ in range(int(rng.integers(1, 3)))]
    things += [(shape, c, free_spots[int(picks[k])]) for k, (shape, c) in enumerate(decoys)]
    parts = [table(), SIDE_SCREENS]
    objects: list[dict[str, object]] = [*SIDE_SCREEN_OBJECTS, TABLE_OBJECT]
    names = _place(rng, things, 0.025, parts, objects)
    counted, behind = _in_slot_order(names[:total]), _in_slot_order(names[: left + right])
    return _count_record(
        f"How many {colour} cylinders are on the table?",
        counted,
        behind,
        most=8,
        mjcf=mjcf_document(f"counting_split_{index}", "", "".join(parts)),
        objects=objects,
        targets=[str(o["name"]) for o in objects if str(o["name"]).startswith("obj_")],
        # high above the front edge both screens' backs are in one view
        route=_route((0.31, 0.0, TABLE_TOP + 0.03), forward=2, up=3),
    )


def _contact_unequal_heights(rng: np.random.Generator, index: int) -> dict[str, object]:
    """A short cube and a tall column one behind the other on the line of sight, touching or a
    few centimetres apart: end-on, the taller one's top shows above the other's whatever the gap."""
    c_cube, c_col = (str(c) for c in rng.choice(list(COLOURS), size=2, replace=False))
    touching = bool(index % 2 == 0)
    half = float(rng.uniform(0.025, 0.03))
    radius = float(rng.uniform(0.022, 0.028))
    column_half = float(rng.uniform(0.06, 0.08))
    column_first = bool(rng.integers(0, 2))
    gap = 0.0 if touching else float(rng.uniform(0.02, 0.05))
    x0, y = float(rng.uniform(-0.05, 0.08)), float(rng.uniform(-0.1, 0.1))
    near_half, far_half = (radius, half) if column_first else (half, radius)
    near, far = (x0, y), (x0 + near_half + gap + far_half, y)
    column_at, cube_at = (near, far) if column_first else (far, near)
    world = (
        table()
        + _body("object_a", "cube", half, COLOURS[c_cube], *cube_at)
        + f'<body name="object_b" pos="{column_at[0]:.4f} {column_at[1]:.4f} {TABLE_TOP + column_half + 0.001:.4f}">'
        f'<freejoint/><geom type="cylinder" size="{radius:.4f} {column_half:.4f}" rgba="{COLOURS[c_col]}" mass=".1"/>'
        "</body>"
    )
    return _touching_record(
        touching,
        mjcf_document(f"contact_heights_{index}", "", world),
        (f"{c_cube} cube", "cube"),
        (f"{c_col} column", "column"),
        Witness(
            deciding=("object_a", "object_b"),
            route=_side_on(near, far),
            in_view=("object_b" if column_first else "object_a",),
            side_on=("object_a", "object_b"),
        ),
    )


def _attribute_recognition(rng: np.random.Generator, index: int) -> dict[str, object]:
    """The colour of an object behind one of two screens; an object of that shape in each option's
    colour stands in plain view, and the other screen hides something of the other colour."""
    shape, other_shape = (str(s) for s in rng.choice(["cube", "cylinder", "pill"], size=2, replace=False))
    answer, wrong = (str(c) for c in rng.choice(list(COLOURS), size=2, replace=False))
    sign = int(rng.choice([1, -1]))
    size = float(rng.uniform(0.025, 0.03))
    hidden_at = _behind_slots(sign)[int(rng.integers(0, 4))]
    other_at = _behind_slots(-sign)[int(rng.integers(0, 4))]
    front = [_plain_view_slots()[i] for i in rng.permutation(10)[:2]]
    things = [(shape, answer, hidden_at), (other_shape, wrong, other_at)]
    things += [(shape, answer, front[0]), (shape, wrong, front[1])]
    parts = [table(), SIDE_SCREENS]
    objects: list[dict[str, object]] = [*SIDE_SCREEN_OBJECTS, TABLE_OBJECT]
    names = _place(rng, things, size, parts, objects)
    options = _answer_at([wrong], answer, index)
    return {
        "question": f"What colour is the {shape} hidden behind one of the screens: {options[0]} or {options[1]}?",
        "answer": answer,
        "answer_type": "choice",
        "options": options,
        "mujoco": {
            "mjcf": mjcf_document(f"attribute_{index}", "", "".join(parts)),
            "objects": objects,
            "actions": ["camera"],
            "targets": [names[0]],
        },
        "witness": Witness(
            deciding=(names[0],),
            hidden=(names[0], names[1]),
            route=_from_side(sign, hidden_at),
            in_view=(names[2], names[3]),
        ),
    }


def _container_contents(rng: np.random.Generator, index: int) -> dict[str, object]:
    """Which of three deep open boxes holds a named object; the others hold look-alikes (same
    shape, other colours), and an object of the named colour but another shape stands in view."""
    shape, other_shape = (str(s) for s in rng.choice(["cube", "cylinder", "ball"], size=2, replace=False))
    box_colours = [str(c) for c in rng.choice(list(COLOURS), size=3, replace=False)]
    colour, *decoy_colours = (str(c) for c in rng.choice(list(COLOURS), size=3, replace=False))
    holder = int(rng.integers(0, 3))
    size = float(rng.uniform(0.022, 0.026))
    boxes = [(0.2, y) for y in (0.25, 0.0, -0.25)]
    inside = [colour if k == holder else decoy_colours[k - (k > holder)] for k in range(3)]
    ((fx, fy),) = _front_slots(rng, 1)
    things = [(shape, inside[k], boxes[k], BOX_FLOOR) for k in range(3)]
    things.append((other_shape, colour, (fx, fy), TABLE_TOP))
    parts = [table()]
    objects: list[dict[str, object]] = [TABLE_OBJECT]
    for k, bc in enumerate(box_colours):
        parts.append(_deep_box(f"box_{k}", *boxes[k], COLOURS[bc]))
        objects.append({"name": f"box_{k}", "category": "box", "display_name": f"{bc} box", "container": True})
    names = _place(rng, things, size, parts, objects)
    document = mjcf_document(f"container_contents_{index}", "", "".join(parts))
    return _which_holder(
        index, "box", box_colours, holder, f"{colour} {shape}", document, objects, names, _look_down_into(boxes[holder])
    )


def _which_holder(
    index: int,
    kind: str,
    colours: Sequence[str],
    holder: int,
    item: str,
    document: str,
    objects: list[dict[str, object]],
    names: Sequence[str],
    route: tuple[str, ...],
) -> dict[str, object]:
    """The record of "which of three ``kind``s (``kind_0..2``, by colour) holds ``item``":
    ``names[:3]`` are the three hidden candidates, ``names[3]`` the decoy in view."""
    labels = [f"{c} {kind}" for c in colours]
    options = _answer_at([o for k, o in enumerate(labels) if k != holder], labels[holder], index)
    return {
        "question": f"Which {kind} holds the {item}: the {options[0]}, the {options[1]} or the {options[2]}?",
        "answer": labels[holder],
        "answer_type": "choice",
        "options": options,
        "mujoco": {
            "mjcf": document,
            "objects": objects,
            "actions": ["camera"],
            "targets": [names[holder], f"{kind}_{holder}"],
        },
        "witness": Witness(
            deciding=(names[holder],),
            hidden=tuple(names[:3]),
            route=route,
            in_view=(names[3], f"{kind}_0", f"{kind}_1", f"{kind}_2"),
        ),
    }


# -- the lookahead tier: where the one-step-best action is the wrong one -----------------------
#
# A one-step explorer has to judge an action before taking it, from the map it has: space it has
# not seen is unknown, and an unseen wall cannot be told from an opening. A search that renders
# the candidate steps in simulation sees what each step really shows before it commits.

#: A cabinet: a static box with a top, open on one side only (+y or -y), 20 cm square and 16 cm
#: tall outside. From the start pose (x = -0.9, y = 0, 14 cm above its top) the camera sees the
#: closed front (-x) and the top; both side planes lie on either side of the camera's y, so no
#: straight sight line from there enters the side opening. What is inside shows only through
#: the opening, from a pose out past the open side's plane and level with the cabinet (the
#: witness goes 0.75 m sideways and faces it), and from the start the unseen closed side and
#: the unseen open one look the same.
CABINET_HALF, CABINET_HEIGHT, CABINET_WALL = 0.1, 0.16, 0.008


def _sideways_first(route: tuple[str, ...]) -> tuple[str, ...]:
    """``route`` with its sideways moves first: out to the side before going forward, so the
    camera does not pass just above (or into) what stands in front of it."""
    sideways = ("move_left", "move_right")
    return tuple(a for a in route if a in sideways) + tuple(a for a in route if a not in sideways)


def _cabinet(name: str, x: float, y: float, open_side: int, rgba: str) -> str:
    """A static cabinet standing on the table at (x, y), open towards ``open_side`` * y."""
    h, w, z = CABINET_HALF, CABINET_WALL, CABINET_HEIGHT / 2
    walls = [
        f'<geom type="box" size="{h} {h} {w}" pos="0 0 {2 * z - w}" rgba="{rgba}"/>',  # top
        f'<geom type="box" size="{w} {h} {z - w}" pos="{h - w} 0 {z - w}" rgba="{rgba}"/>',  # back
        f'<geom type="box" size="{w} {h} {z - w}" pos="{-h + w} 0 {z - w}" rgba="{rgba}"/>',  # front
        # the closed side: the one away from the opening
        f'<geom type="box" size="{h - 2 * w} {w} {z - w}" pos="0 {-open_side * (h - w)} {z - w}" rgba="{rgba}"/>',
    ]
    return f'<body name="{name}" pos="{x:.4f} {y:.4f} {TABLE_TOP}">{"".join(walls)}</body>'


def _cabinet_entry(colour: str, name: str = "cabinet") -> dict[str, object]:
    """A cabinet's registry entry."""
    return {"name": name, "category": "cabinet", "display_name": f"{colour} cabinet", "container": True}


def _cabinet_spot(rng: np.random.Generator) -> tuple[float, float]:
    """Where a lone cabinet stands: behind the plain-view slots, near the table's centre line."""
    return float(rng.uniform(0.12, 0.2)), float(rng.uniform(-0.04, 0.04))


def _into_cabinet(cab: tuple[float, float], open_side: int) -> tuple[str, ...]:
    """Out to the cabinet's open side (0.75 m), forward level with it, and turn to face it."""
    # sideways first: going forward first would pass just above the cabinet
    return _sideways_first(_route((cab[0], cab[1], TABLE_TOP + 0.03), forward=4, left=3 * open_side))


def _cabinet_occlusion(rng: np.random.Generator, index: int) -> dict[str, object]:
    """An object inside a cabinet open on one side only; one object of each of the three
    options' shapes stands in plain view (a forced guess is right a third of the time)."""
    target, *others = (str(s) for s in rng.choice(SHAPES, size=3, replace=False))
    cab_colour, *colours = (str(c) for c in rng.choice(list(COLOURS), size=5, replace=False))
    open_side = 1 if index % 2 == 0 else -1  # each side equally often: no side is a safe guess
    size = float(rng.uniform(0.022, 0.026))
    cab = _cabinet_spot(rng)
    front = _front_slots(rng, 3)
    things = [(target, colours[0], cab), (target, colours[1], front[0])]
    things += [(shape, colour, spot) for shape, colour, spot in zip(others, colours[2:], front[1:], strict=True)]
    parts = [table(), _cabinet("cabinet", *cab, open_side, COLOURS[cab_colour])]
    objects: list[dict[str, object]] = [
        _cabinet_entry(cab_colour),
        TABLE_OBJECT,
    ]
    names = _place(rng, things, size, parts, objects)
    options = _answer_at(others, target, index)
    return {
        "question": f"What is inside the {cab_colour} cabinet: a {options[0]}, a {options[1]} or a {options[2]}?",
        "answer": target,
        "answer_type": "choice",
        "options": options,
        "mujoco": {
            "mjcf": mjcf_document(f"cabinet_{index}", "", "".join(parts)),
            "objects": objects,
            "actions": ["camera"],
            "targets": [names[0], "cabinet"],
        },
        "witness": Witness(
            deciding=(names[0],),
            hidden=(names[0],),
            route=_into_cabinet(cab, open_side),
            in_view=(*names[1:], "cabinet"),
        ),
    }


#: Three cabinets in a row along the line of sight, 10 cm apart: from the start the front one
#: hides most of the others' fronts, and no opening shows. Seen from well out to one side (0.75 m), level with the row,
#: every cabinet open to that side shows inside in one view; none open to the other does.
CABINET_ROW_X = (-0.25, 0.05, 0.35)


def _cabinet_contents(rng: np.random.Generator, index: int) -> dict[str, object]:
    """Which of three cabinets in a row, each open on one side only (drawn independently), holds a
    named object; the others hold look-alikes (same shape, other colours), and an object of the
    named colour but another shape stands in plain view."""
    shape, other_shape = (str(s) for s in rng.choice(["cube", "cylinder", "ball"], size=2, replace=False))
    cab_colours = [str(c) for c in rng.choice(list(COLOURS), size=3, replace=False)]
    colour, *decoy_colours = (str(c) for c in rng.choice(list(COLOURS), size=3, replace=False))
    holder = int(rng.integers(0, 3))
    sides = [1 if bit else -1 for bit in rng.integers(0, 2, size=3)]
    size = float(rng.uniform(0.022, 0.026))
    dx, dy = (float(v) for v in rng.uniform(-0.02, 0.02, size=2))
    spots = [(x + dx, dy) for x in CABINET_ROW_X]
    inside = [colour if k == holder else decoy_colours[k - (k > holder)] for k in range(3)]
    things = [(shape, inside[k], spots[k]) for k in range(3)]
    things.append((other_shape, colour, (-0.45, float(rng.choice([-1, 1]) * rng.uniform(0.15, 0.3)))))
    parts = [table()]
    objects: list[dict[str, object]] = [TABLE_OBJECT]
    for k, cc in enumerate(cab_colours):
        parts.append(_cabinet(f"cabinet_{k}", *spots[k], sides[k], COLOURS[cc]))
        objects.append(_cabinet_entry(cc, f"cabinet_{k}"))
    names = _place(rng, things, size, parts, objects)
    at = spots[holder]
    forward = round((at[0] - START_POS[0]) / MOVE_STEP)
    route = _route((at[0], at[1], TABLE_TOP + 0.03), forward=forward, left=3 * sides[holder])
    document = mjcf_document(f"cabinet_contents_{index}", "", "".join(parts))
    # sideways first: going forward first would pass just above the cabinets
    return _which_holder(
        index, "cabinet", cab_colours, holder, f"{colour} {shape}", document, objects, names, _sideways_first(route)
    )


#: A wall taller than the camera's start height (50 cm, its top 20 cm above the camera) across
#: the middle of the table, with a return wall of the same height running back from one of its
#: ends (an L). From the start nothing behind the wall shows, the return wall included, so both
#: ends look alike; past the open end a view level with the table sees behind the wall, past the
#: other end the return wall blocks every level view. The other way is over the top of a wall
#: (the front one or the return), from nearly above it: the sight line over its top edge reaches the
#: object 15 cm behind it only from within 0.115 m of the wall's face even at 1.8 m (the highest
#: pose), so the camera has to rise at least 0.3 m above its start and pass above the wall itself
#: before a steep look down (about 9 actions) shows the object.
WALL_X, WALL_HALF, WALL_HEIGHT, WALL_RETURN = 0.1, 0.3, 0.5, 0.4


def _l_wall(open_side: int) -> str:
    """The wall across the table and its return, which closes the end on the side ``-open_side``."""
    rgba = ".6 .6 .65 1"
    z = TABLE_TOP + WALL_HEIGHT / 2
    ry = -open_side * WALL_HALF
    return (
        f'<body name="wall"><geom type="box" size=".01 {WALL_HALF} {WALL_HEIGHT / 2}" pos="{WALL_X} 0 {z:.3f}" '
        f'rgba="{rgba}"/><geom type="box" size="{WALL_RETURN / 2} .01 {WALL_HEIGHT / 2}" '
        f'pos="{WALL_X + WALL_RETURN / 2:.3f} {ry} {z:.3f}" rgba="{rgba}"/></body>'
    )


def _wall_attribute(rng: np.random.Generator, index: int) -> dict[str, object]:
    """The colour of an object behind a tall L-shaped wall, open at one end only; an object of
    that shape in each of the three options' colours stands in plain view."""
    shape = str(rng.choice(["cube", "cylinder", "pill"]))
    answer, *wrong = (str(c) for c in rng.choice(list(COLOURS), size=3, replace=False))
    open_side = 1 if index % 2 == 0 else -1  # each end equally often: no end is a safe guess
    size = float(rng.uniform(0.025, 0.03))
    hidden_at = (WALL_X + 0.15, float(rng.uniform(-0.08, 0.08)))
    front = _front_slots(rng, 3)
    things = [(answer, hidden_at)] + [(c, spot) for c, spot in zip([answer, *wrong], front, strict=True)]
    parts = [table(), _l_wall(open_side)]
    objects: list[dict[str, object]] = [
        {"name": "wall", "category": "wall", "display_name": "tall grey wall"},
        TABLE_OBJECT,
    ]
    names = _place(rng, [(shape, c, spot) for c, spot in things], size, parts, objects)
    options = _answer_at(wrong, answer, index)
    # past the open end, level with the wall's line, facing the object
    route = _route((hidden_at[0], hidden_at[1], TABLE_TOP + 0.03), forward=4, left=3 * open_side)
    return {
        "question": f"What colour is the {shape} hidden behind the tall grey wall: "
        f"{options[0]}, {options[1]} or {options[2]}?",
        "answer": answer,
        "answer_type": "choice",
        "options": options,
        "mujoco": {
            "mjcf": mjcf_document(f"wall_attribute_{index}", "", "".join(parts)),
            "objects": objects,
            "actions": ["camera"],
            "targets": [names[0]],
        },
        "witness": Witness(
            deciding=(names[0],),
            hidden=(names[0],),
            # sideways first: going forward first would run into the wall
            route=_sideways_first(route),
            in_view=(*names[1:], "wall"),
        ),
    }


#: Where two objects stand inside a lone cabinet: side by side along x (across the line of sight
#: from the open side), their centres 4.5 cm either side of the cabinet's, so a 5 cm cube clears
#: the 18.4 cm interior by 2 cm at each end.
CABINET_PAIR_DX = 0.045


def _counting_in_cabinet(rng: np.random.Generator, index: int) -> dict[str, object]:
    """Cubes of one colour, one or two of them inside a cabinet open on one side only, the rest in
    plain view among cubes of other colours; the cabinet always holds two cubes, so how full it
    looks says nothing about the count."""
    colour = str(rng.choice(list(COLOURS)))
    others = [c for c in COLOURS if c != colour]
    open_side = 1 if index % 2 == 0 else -1  # each side equally often: no side is a safe guess
    total = 2 + (index // 2) % 4  # each count from 2 to 5 on both sides: no count is a safe guess
    inside = min(int(rng.integers(1, 3)), total - 1)
    cab = _cabinet_spot(rng)
    dy = float(rng.uniform(-0.03, 0.03))
    cells = [(cab[0] - CABINET_PAIR_DX, cab[1] + dy), (cab[0] + CABINET_PAIR_DX, cab[1] + dy)]
    cells = [cells[int(i)] for i in rng.permutation(2)]
    front = _front_slots(rng, total - inside + int(rng.integers(1, 3)))
    things = [(colour, cells[k]) for k in range(inside)] + [(colour, spot) for spot in front[: total - inside]]
    things += [(str(rng.choice(others)), spot) for spot in cells[inside:] + front[total - inside :]]
    cab_colour = str(rng.choice(others))
    parts = [table(), _cabinet("cabinet", *cab, open_side, COLOURS[cab_colour])]
    objects: list[dict[str, object]] = [
        _cabinet_entry(cab_colour),
        TABLE_OBJECT,
    ]
    names = _place(rng, [("cube", c, spot) for c, spot in things], 0.025, parts, objects)
    counted, hidden = _in_slot_order(names[:total]), _in_slot_order(names[:inside])
    return _count_record(
        f"How many {colour} cubes are there on the table, inside the {cab_colour} cabinet and out?",
        counted,
        hidden,
        most=6,
        mjcf=mjcf_document(f"counting_cabinet_{index}", "", "".join(parts)),
        objects=objects,
        targets=list(counted),
        route=_into_cabinet(cab, open_side),
        also_in_view=("cabinet",),
    )


def _distance_in_cabinet(rng: np.random.Generator, index: int) -> dict[str, object]:
    """Which of two objects is nearer a reference standing inside a cabinet open on one side
    only. The two stand in plain view in front of the cabinet, mirror images about its centre
    line, so the cabinet's place says nothing: where inside it the reference stands decides."""
    shape_a, shape_b = (str(s) for s in rng.choice(SHAPES, size=2, replace=False))
    ca, cb, cr, cab_colour = (str(c) for c in rng.choice(list(COLOURS), size=4, replace=False))
    open_side = 1 if index % 2 == 0 else -1
    first_nearer = (index // 2) % 2 == 0  # each option is the answer equally often, on both sides
    cab = _cabinet_spot(rng)
    # 3.5-5.5 cm off the cabinet's centre line, a 2.5 cm cylinder clears the inner wall by 1 cm
    towards = int(rng.choice([-1, 1]))
    ref = (cab[0] + float(rng.uniform(-0.03, 0.03)), cab[1] + towards * float(rng.uniform(0.035, 0.055)))
    back, across = float(rng.uniform(0.28, 0.36)), float(rng.uniform(0.18, 0.26))
    near, far = (cab[0] - back, cab[1] + towards * across), (cab[0] - back, cab[1] - towards * across)
    pa, pb = (near, far) if first_nearer else (far, near)
    da, db = (float(np.hypot(p[0] - ref[0], p[1] - ref[1])) for p in (pa, pb))
    name_a, name_b = f"{ca} {shape_a}", f"{cb} {shape_b}"
    world = (
        table()
        + _cabinet("cabinet", *cab, open_side, COLOURS[cab_colour])
        + _body("reference", "cylinder", 0.025, COLOURS[cr], *ref)
        + _body("object_a", shape_a, 0.03, COLOURS[ca], *pa)
        + _body("object_b", shape_b, 0.03, COLOURS[cb], *pb)
    )
    # the question does not name the cabinet: where the reference is, is for the explorer to find
    return _nearer_record(
        index // 2,  # the nearer is the first option at even index // 2 (first_nearer above)
        mjcf_document(f"distance_cabinet_{index}", "", world),
        f"{cr} cylinder",
        (name_a, shape_a),
        (name_b, shape_b),
        da < db,
        [_cabinet_entry(cab_colour)],
        _into_cabinet(cab, open_side),
        also_in_view=("cabinet",),
    )


def _contact_in_cabinet(rng: np.random.Generator, index: int) -> dict[str, object]:
    """Two cubes inside a cabinet open on one side only, touching or 1.5-4 cm apart, one behind
    the other along the line of sight from the start, so only the open side shows their gap
    across it."""
    c_a, c_b, cab_colour = (str(c) for c in rng.choice(list(COLOURS), size=3, replace=False))
    touching = bool((index // 2) % 2 == 0)  # both answers on both sides
    open_side = 1 if index % 2 == 0 else -1
    cab = _cabinet_spot(rng)
    half = float(rng.uniform(0.022, 0.026))
    gap = 0.0 if touching else float(rng.uniform(0.015, 0.04))
    y = cab[1] + float(rng.uniform(-0.02, 0.02))
    x0 = cab[0] + float(rng.uniform(-0.01, 0.01)) - half - gap / 2
    spots = [(x0, y), (x0 + 2 * half + gap, y)]
    if rng.integers(0, 2):
        spots.reverse()
    parts = [
        table(),
        _cabinet("cabinet", *cab, open_side, COLOURS[cab_colour]),
        _body("object_a", "cube", half, COLOURS[c_a], *spots[0]),
        _body("object_b", "cube", half, COLOURS[c_b], *spots[1]),
    ]
    # the question does not name the cabinet: where the pair is, is for the explorer to find
    return _touching_record(
        touching,
        mjcf_document(f"contact_cabinet_{index}", "", "".join(parts)),
        (f"{c_a} cube", "cube"),
        (f"{c_b} cube", "cube"),
        Witness(
            deciding=("object_a", "object_b"),
            hidden=("object_a", "object_b"),
            route=_into_cabinet(cab, open_side),
            in_view=("cabinet",),
        ),
        (_cabinet_entry(cab_colour),),
    )


# Three measurements of the standard tier (size, containment, stacking) once hid one object behind
# a flat screen that the start view shows whole, so a one-step explorer predicts rightly where to
# look, and greedy exploration answered every instance. Here that object stands inside a lone
# side-open cabinet instead: the same question, with the cabinet's unseen closed side.

#: A column inside a cabinet is seen whole only below the sight line over the opening's upper
#: edge: from the witness pose (0.75 m out, 0.3 m above the table) that line crosses the cabinet's
#: middle 12 cm above the table (the interior is 14.4 cm tall), so the columns here are 5-7 cm
#: and 1.35-1.6 times that (at most 11.2 cm).
CABINET_COLUMN_HALF = (0.025, 0.035)


def _column(name: str, x: float, y: float, half_height: float, rgba: str) -> str:
    return (
        f'<body name="{name}" pos="{x:.4f} {y:.4f} {TABLE_TOP + half_height + 0.001:.4f}"><freejoint/>'
        f'<geom type="cylinder" size=".02 {half_height:.4f}" rgba="{rgba}" mass=".1"/></body>'
    )


def _dimensional_size(rng: np.random.Generator, index: int) -> dict[str, object]:
    """Which of two columns is taller, when one of them stands inside a cabinet open on one side
    only (the taller or the shorter, drawn); the other stands in plain view."""
    ca, cb, cab_colour = (str(c) for c in rng.choice(list(COLOURS), size=3, replace=False))
    open_side = 1 if index % 2 == 0 else -1  # each side equally often: no side is a safe guess
    heights = [float(rng.uniform(*CABINET_COLUMN_HALF)), 0.0]
    heights[1] = heights[0] * float(rng.uniform(1.35, 1.6))
    rng.shuffle(heights)
    hidden = int(rng.integers(0, 2))
    cab = _cabinet_spot(rng)
    ((fx, fy),) = _front_slots(rng, 1)
    inside = (cab[0] + float(rng.uniform(-0.01, 0.01)), cab[1] + float(rng.uniform(-0.01, 0.01)))
    spots = [inside, (fx, fy)] if hidden == 0 else [(fx, fy), inside]
    names = [f"{ca} column", f"{cb} column"]
    parts = [table(), _cabinet("cabinet", *cab, open_side, COLOURS[cab_colour])]
    objects: list[dict[str, object]] = [_cabinet_entry(cab_colour), TABLE_OBJECT]
    for i in range(2):
        parts.append(_column(f"column_{i}", *spots[i], heights[i], COLOURS[(ca, cb)[i]]))
        objects.append({"name": f"column_{i}", "category": "column", "display_name": names[i], "graspable": True})
    taller = int(np.argmax(heights))
    # the answer's place by index // 2, so that it is independent of the open side (index % 2)
    options = _answer_at([names[1 - taller]], names[taller], index // 2)
    return {
        "question": f"Which is taller: the {options[0]} or the {options[1]}?",
        "answer": names[taller],
        "answer_type": "choice",
        "options": options,
        "mujoco": {
            "mjcf": mjcf_document(f"size_{index}", "", "".join(parts)),
            "objects": objects,
            "actions": ["camera"],
            "targets": ["column_0", "column_1"],
        },
        "witness": Witness(
            deciding=("column_0", "column_1"),
            hidden=(f"column_{hidden}",),
            route=_into_cabinet(cab, open_side),
            in_view=(f"column_{1 - hidden}", "cabinet"),
        ),
    }


def _rigid_containment(rng: np.random.Generator, index: int) -> dict[str, object]:
    """Three open boxes in plain view: one too small, two that fit; the object to store stands
    inside a cabinet open on one side only (the question does not name the cabinet)."""
    shape = str(rng.choice(["cube", "cylinder"]))
    colour, cab_colour, *box_colours = (str(c) for c in rng.choice(list(COLOURS), size=5, replace=False))
    open_side = 1 if index % 2 == 0 else -1
    s = float(rng.uniform(0.022, 0.03))
    inner = {
        "too_small": s * float(rng.uniform(0.7, 0.85)),
        "best": s * float(rng.uniform(1.25, 1.4)),
        "loose": s * float(rng.uniform(1.8, 2.1)),
    }
    roles = list(inner)
    rng.shuffle(roles)
    cab = _cabinet_spot(rng)
    item_at = (cab[0] + float(rng.uniform(-0.02, 0.02)), cab[1] + float(rng.uniform(-0.02, 0.02)))
    parts = [
        table(),
        _cabinet("cabinet", *cab, open_side, COLOURS[cab_colour]),
        _body("item", shape, s, COLOURS[colour], *item_at),
    ]
    objects: list[dict[str, object]] = [
        {"name": "item", "category": shape, "display_name": f"{colour} {shape}", "graspable": True},
        _cabinet_entry(cab_colour),
        TABLE_OBJECT,
    ]
    names = {}
    for role, bc, y in zip(roles, box_colours, (-0.3, 0.0, 0.3), strict=True):
        half = inner[role] + 0.016  # open_box walls are 2 x 0.008 thick, centred 0.008 inside
        name = f"{bc}_box"
        parts.append(open_box(name, (-0.2, y, TABLE_TOP), (half, half, 0.035), COLOURS[bc]))
        objects.append({"name": name, "category": "box", "display_name": f"{bc} box", "container": True})
        names[role] = f"{bc} box"
    # three places and two sides: every pairing once in six instances
    options = _answer_at([names[r] for r in roles if r != "best"], names["best"], index)
    return {
        "question": f"Which box does the {colour} {shape} fit inside best: the {options[0]}, the {options[1]} or the {options[2]}?",
        "answer": names["best"],
        "answer_type": "choice",
        "options": options,
        "mujoco": {
            "mjcf": mjcf_document(f"containment_{index}", "", "".join(parts)),
            "objects": objects,
            "actions": ["camera", "pick_up", "put_inside", "put_back"],
            "targets": ["item", *(f"{bc}_box" for bc in box_colours)],
        },
        "witness": Witness(
            deciding=("item", *(f"{bc}_box" for bc in box_colours)),
            hidden=("item",),
            route=_into_cabinet(cab, open_side),
            in_view=(*(f"{bc}_box" for bc in box_colours), "cabinet"),
        ),
    }


def _stacking(rng: np.random.Generator, index: int) -> dict[str, object]:
    """Three slabs of different footprints; one (which, drawn) stands inside a cabinet open on one
    side only, the others in plain view. Largest at the bottom is stablest."""
    colours = [str(c) for c in rng.choice(list(COLOURS), size=4, replace=False)]
    cab_colour = colours.pop()
    open_side = 1 if index % 2 == 0 else -1
    base = float(rng.uniform(0.026, 0.032))
    # the largest is at most 7.4 cm across half: centred, it clears the 8.4 cm half interior
    sizes = [base * f for f in (1.0, float(rng.uniform(1.45, 1.6)), float(rng.uniform(2.0, 2.3)))]
    order = rng.permutation(3)
    hidden = int(rng.integers(0, 3))
    cab = _cabinet_spot(rng)
    slots = iter(_front_slots(rng, 2))
    parts = [table(), _cabinet("cabinet", *cab, open_side, COLOURS[cab_colour])]
    objects: list[dict[str, object]] = [_cabinet_entry(cab_colour), TABLE_OBJECT]
    for i in range(3):
        size = sizes[int(order[i])]
        x, y = cab if i == hidden else next(slots)
        parts.append(_box(f"slab_{i}", (size, size, 0.015), COLOURS[colours[i]], x, y))
        objects.append(
            {"name": f"slab_{i}", "category": "slab", "display_name": f"{colours[i]} slab", "graspable": True}
        )
    names = [f"{c} slab" for c in colours]
    bottom_to_top = [names[i] for i in sorted(range(3), key=lambda i: -sizes[int(order[i])])]
    return {
        "question": f"How should you stack the {names[0]}, the {names[1]} and the {names[2]} to make the most "
        "stable stack? List them from bottom to top.",
        "answer": [bottom_to_top],
        "answer_type": "sequence",
        "options": names,
        "mujoco": {
            "mjcf": mjcf_document(f"stacking_{index}", "", "".join(parts)),
            "objects": objects,
            "actions": ["camera", "pick_up", "place", "put_back"],
            "targets": [f"slab_{i}" for i in range(3)],
        },
        "witness": Witness(
            deciding=tuple(f"slab_{i}" for i in range(3)),
            hidden=(f"slab_{hidden}",),
            route=_into_cabinet(cab, open_side),
            in_view=(*(f"slab_{i}" for i in range(3) if i != hidden), "cabinet"),
        ),
    }


GENERATORS: tuple[Generator, ...] = (
    Generator("occlusion", "Perceptual Grounding", "Partial Occlusion", "occlusion", _partial_occlusion),
    Generator("counting", "Enumerative Perception", "Counting w Occlusion", "counting", _counting_with_occlusion),
    Generator("contact", "Spatial Relations", "Physical Contact", "touching", _physical_contact),
    Generator("slope", "Physical Dynamics", "Inclined Plane", "slope", _inclined_plane),
    Generator("distance", "Metric Comparison", "Spatial Distance", "distance", _spatial_distance),
    Generator(
        "container_view", "Perceptual Grounding", "Occlusion in Containers", "occlusion", _container_occlusion, "hard"
    ),
    Generator(
        "counting_split",
        "Enumerative Perception",
        "Counting behind Two Occluders",
        "counting",
        _counting_two_screens,
        "hard",
    ),
    Generator(
        "contact_heights",
        "Spatial Relations",
        "Contact of Unequal Heights",
        "touching",
        _contact_unequal_heights,
        "hard",
    ),
    Generator(
        "attribute", "Perceptual Grounding", "Attribute Recognition", "attribute", _attribute_recognition, "hard"
    ),
    Generator("contents", "Physical Structure", "Container Contents", "storage", _container_contents, "hard"),
    Generator(
        "cabinet", "Perceptual Grounding", "Occlusion in Side-Open Cabinets", "occlusion", _cabinet_occlusion, "hard"
    ),
    Generator(
        "cabinet_row",
        "Physical Structure",
        "Contents of Side-Open Cabinets",
        "storage",
        _cabinet_contents,
        "hard",
    ),
    Generator(
        "wall_attribute",
        "Perceptual Grounding",
        "Attribute behind an L-Shaped Wall",
        "attribute",
        _wall_attribute,
        "hard",
    ),
    Generator(
        "counting_cabinet",
        "Enumerative Perception",
        "Counting in Side-Open Cabinets",
        "counting",
        _counting_in_cabinet,
        "hard",
    ),
    Generator(
        "distance_cabinet",
        "Metric Comparison",
        "Distance to a Cabinet's Contents",
        "distance",
        _distance_in_cabinet,
        "hard",
    ),
    Generator(
        "contact_cabinet",
        "Spatial Relations",
        "Contact inside Side-Open Cabinets",
        "touching",
        _contact_in_cabinet,
        "hard",
    ),
    Generator("size", "Metric Comparison", "Dimensional Size", "size", _dimensional_size, "hard"),
    Generator("containment", "Physical Structure", "Rigid Containment", "storage", _rigid_containment, "hard"),
    Generator("stacking", "Physical Dynamics", "Stacking & Stability", "stacking", _stacking, "hard"),
)


def _build(slug: str, index: int) -> tuple[Generator, int, dict[str, object]]:
    gen = next((g for g in GENERATORS if g.slug == slug), None)
    if gen is None:
        raise TaskError(f"unknown built-in subcategory {slug!r} (available: {', '.join(g.slug for g in GENERATORS)})")
    seed = int.from_bytes(hashlib.sha256(json.dumps([slug, index]).encode()).digest()[:4], "little")
    return gen, seed, gen.make(np.random.default_rng(seed), index)


def generate(slug: str, index: int) -> TaskRecord:
    """Instance ``index`` of the subcategory ``slug``; its seed is derived from both."""
    gen, seed, body = _build(slug, index)
    return _record(gen, index, seed, body)


def witness(task: TaskRecord) -> Witness:
    """What the construction of built-in ``task`` knows about its evidence (for checks only)."""
    meta = task.metadata
    slug = meta.get("generator") if isinstance(meta, dict) else None
    if not isinstance(slug, str) or not task.id.startswith(f"{slug}-"):
        raise TaskError(f"task {task.id!r} is not a built-in suite instance (no metadata.generator)")
    _, _, body = _build(slug, int(task.id[len(slug) + 1 :]))
    found = body["witness"]
    assert isinstance(found, Witness)
    return found


#: ``builtin:<variant>``: which generators, and how many instances of each
VARIANTS = {
    "full": ("all", INSTANCES_PER_SUBCATEGORY),
    "mini": ("all", MINI_PER_SUBCATEGORY),
    "standard": ("standard", INSTANCES_PER_SUBCATEGORY),
    "hard": ("hard", INSTANCES_PER_SUBCATEGORY),
}


def builtin_tasks(variant: str = "full") -> list[TaskRecord]:
    """The built-in suite: ``full`` (all instances), ``mini`` (two per subcategory), or one tier
    (``standard`` or ``hard``)."""
    if variant not in VARIANTS:
        names = ", ".join(["builtin"] + [f"builtin:{v}" for v in VARIANTS if v != "full"])
        raise TaskError(f"unknown built-in suite 'builtin:{variant}' (use {names})")
    tier, count = VARIANTS[variant]
    return [generate(g.slug, i) for g in GENERATORS if tier in ("all", g.tier) for i in range(count)]
