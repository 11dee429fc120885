"""The built-in suite: ESI-Bench-style questions on procedurally generated MuJoCo scenes.

Every instance is generated deterministically from its seed (same seed, same record and MJCF,
byte for byte) from MuJoCo primitives, with the ground truth known from the construction. Each
instance hides or blurs the deciding evidence in the start view, so it needs exploration.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from pw_ray.errors import TaskError
from pw_ray.tasks.records import TaskRecord
from pw_ray.world.builtin import mjcf_document, open_box, table

INSTANCES_PER_SUBCATEGORY = 20
MINI_PER_SUBCATEGORY = 2
TABLE_TOP = 0.75
START_CAMERA = {"pos": [-0.9, 0.0, 1.05], "yaw": 0.0, "pitch": -15.0}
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


def _body(name: str, shape: str, size: float, rgba: str, x: float, y: float, free: bool = True) -> str:
    geom, half_height = _shape_geom(shape, size, rgba)
    joint = "<freejoint/>" if free else ""
    return f'<body name="{name}" pos="{x:.4f} {y:.4f} {TABLE_TOP + half_height + 0.001:.4f}">{joint}{geom}</body>'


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


@dataclass(frozen=True)
class Generator:
    """One subcategory's generator."""

    slug: str
    big_task: str
    small_task: str
    runner_task: str
    make: Callable[[np.random.Generator, int], dict[str, object]]


def _record(gen: Generator, index: int, seed: int, body: dict[str, object]) -> TaskRecord:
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
        "metadata": {"generator": gen.slug, "seed": seed, "mujoco": mujoco},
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
    options = [str(target_shape), str(decoy_shape)]
    rng.shuffle(options)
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
    for i in rng.permutation(len(cubes)):
        cube_colour, (x, y) = cubes[int(i)]
        name = f"cube_{len(targets)}"
        parts.append(_body(name, "cube", 0.025, COLOURS[cube_colour], x, y))
        objects.append({"name": name, "category": f"{cube_colour} cube", "graspable": True})
        targets.append(name)
    return {
        "question": f"How many {colour} cubes are on the table?",
        "answer": str(total),
        "answer_type": "count",
        "options": [str(n) for n in range(1, 7)],
        "mujoco": {
            "mjcf": mjcf_document(f"counting_{index}", "", "".join(parts)),
            "objects": objects,
            "actions": ["camera"],
            "targets": targets,
        },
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
    a_name, b_name = f"{a_col} {a_shape}", f"{b_col} {b_shape}"
    return {
        "question": f"Are the {a_name} and the {b_name} touching each other?",
        "answer": "yes" if touching else "no",
        "answer_type": "choice",
        "options": ["yes", "no"],
        "mujoco": {
            "mjcf": mjcf_document(f"contact_{index}", "", world),
            "objects": [
                {"name": "object_a", "category": a_shape, "display_name": a_name, "graspable": True},
                {"name": "object_b", "category": b_shape, "display_name": b_name, "graspable": True},
                {"name": "table", "category": "table"},
            ],
            "actions": ["camera"],
            "targets": ["object_a", "object_b"],
        },
    }


#: Where a hidden object stands: behind the screen at x = 0.15, seen from the start camera.
HIDDEN_X = (0.28, 0.36)
SCREEN = _screen("screen", 0.15, 0.0, 0.2, 0.16)
SCREEN_OBJECT: dict[str, object] = {"name": "screen", "category": "screen"}
TABLE_OBJECT: dict[str, object] = {"name": "table", "category": "table"}


def _front_slots(rng: np.random.Generator, count: int) -> list[tuple[float, float]]:
    """``count`` distinct spots in plain view, in front of the screen, well apart."""
    slots = [(x, y) for x in (-0.32, -0.12) for y in (-0.3, -0.15, 0.15, 0.3)]
    return [slots[i] for i in rng.permutation(len(slots))[:count]]


def _rigid_containment(rng: np.random.Generator, index: int) -> dict[str, object]:
    """Three open boxes: one too small, two that fit; the object to store is behind a screen."""
    shape = str(rng.choice(["cube", "cylinder"]))
    colour, *box_colours = (str(c) for c in rng.choice(list(COLOURS), size=4, replace=False))
    s = float(rng.uniform(0.022, 0.03))
    inner = {
        "too_small": s * float(rng.uniform(0.7, 0.85)),
        "best": s * float(rng.uniform(1.25, 1.4)),
        "loose": s * float(rng.uniform(1.8, 2.1)),
    }
    roles = list(inner)
    rng.shuffle(roles)
    ys = (-0.3, 0.0, 0.3)
    parts = [table(), SCREEN, _body("item", shape, s, COLOURS[colour], float(rng.uniform(*HIDDEN_X)), 0.0)]
    objects: list[dict[str, object]] = [
        {"name": "item", "category": shape, "display_name": f"{colour} {shape}", "graspable": True},
        SCREEN_OBJECT,
        TABLE_OBJECT,
    ]
    names = {}
    for role, bc, y in zip(roles, box_colours, ys, strict=True):
        half = inner[role] + 0.016  # open_box walls are 2 x 0.008 thick, centred 0.008 inside
        name = f"{bc}_box"
        parts.append(open_box(name, (-0.2, y, TABLE_TOP), (half, half, 0.035), COLOURS[bc]))
        objects.append({"name": name, "category": "box", "display_name": f"{bc} box", "container": True})
        names[role] = f"{bc} box"
    options = [f"{bc} box" for bc in box_colours]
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
    }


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
    options = [f"{c1} block", f"{c2} block"]
    return {
        "question": f"Placed on the ramp, which block slides down it: the {options[0]} or the {options[1]}?",
        "answer": options[slippery],
        "answer_type": "choice",
        "options": options,
        "mujoco": {
            "mjcf": mjcf_document(f"slope_{index}", "", world),
            "objects": [
                {"name": "block_1", "category": "block", "display_name": options[0], "graspable": True},
                {"name": "block_2", "category": "block", "display_name": options[1], "graspable": True},
                {"name": "ramp", "category": "ramp", "slope": True},
                TABLE_OBJECT,
            ],
            "actions": ["camera", "pick_up", "put_on_slope", "put_back"],
            "targets": ["block_1", "block_2", "ramp"],
        },
    }


def _stacking(rng: np.random.Generator, index: int) -> dict[str, object]:
    """Three slabs of different footprints; one is behind the screen. Largest at the bottom is stablest."""
    colours = [str(c) for c in rng.choice(list(COLOURS), size=3, replace=False)]
    base = float(rng.uniform(0.026, 0.032))
    sizes = [base * f for f in (1.0, float(rng.uniform(1.45, 1.6)), float(rng.uniform(2.0, 2.3)))]
    order = rng.permutation(3)
    hidden = int(rng.integers(0, 3))
    slots = iter(_front_slots(rng, 2))
    parts = [table(), SCREEN]
    objects: list[dict[str, object]] = [SCREEN_OBJECT, TABLE_OBJECT]
    for i in range(3):
        size = sizes[int(order[i])]
        x, y = (float(rng.uniform(*HIDDEN_X)) + 0.02, 0.0) if i == hidden else next(slots)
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
    return {
        "question": f"Which object is closer to the {cr} cylinder: the {name_a} or the {name_b}?",
        "answer": name_a if da < db else name_b,
        "answer_type": "choice",
        "options": [name_a, name_b],
        "mujoco": {
            "mjcf": mjcf_document(f"distance_{index}", "", world),
            "objects": [
                {"name": "reference", "category": "cylinder", "display_name": f"{cr} cylinder"},
                {"name": "object_a", "category": shape_a, "display_name": name_a},
                {"name": "object_b", "category": shape_b, "display_name": name_b},
                SCREEN_OBJECT,
                TABLE_OBJECT,
            ],
            "actions": ["camera"],
            "targets": ["reference", "object_a", "object_b"],
        },
    }


def _dimensional_size(rng: np.random.Generator, index: int) -> dict[str, object]:
    """Which of two columns is taller, when one of them stands behind the screen."""
    ca, cb = (str(c) for c in rng.choice(list(COLOURS), size=2, replace=False))
    heights = [float(rng.uniform(0.035, 0.045)), 0.0]
    heights[1] = heights[0] * float(rng.uniform(1.35, 1.6))
    rng.shuffle(heights)
    hidden = int(rng.integers(0, 2))
    ((fx, fy),) = _front_slots(rng, 1)
    spots = [(float(rng.uniform(*HIDDEN_X)), 0.0), (fx, fy)]
    if hidden == 1:
        spots.reverse()
    parts = [table(), SCREEN]
    names = [f"{ca} column", f"{cb} column"]
    objects: list[dict[str, object]] = [SCREEN_OBJECT, TABLE_OBJECT]
    for i in range(2):
        x, y = spots[i]
        parts.append(
            f'<body name="column_{i}" pos="{x:.4f} {y:.4f} {TABLE_TOP + heights[i] + 0.001:.4f}"><freejoint/>'
            f'<geom type="cylinder" size=".02 {heights[i]:.4f}" rgba="{COLOURS[(ca, cb)[i]]}" mass=".1"/></body>'
        )
        objects.append({"name": f"column_{i}", "category": "column", "display_name": names[i], "graspable": True})
    return {
        "question": f"Which is taller: the {names[0]} or the {names[1]}?",
        "answer": names[int(np.argmax(heights))],
        "answer_type": "choice",
        "options": names,
        "mujoco": {
            "mjcf": mjcf_document(f"size_{index}", "", "".join(parts)),
            "objects": objects,
            "actions": ["camera"],
            "targets": ["column_0", "column_1"],
        },
    }


GENERATORS: tuple[Generator, ...] = (
    Generator("occlusion", "Perceptual Grounding", "Partial Occlusion", "occlusion", _partial_occlusion),
    Generator("counting", "Enumerative Perception", "Counting w Occlusion", "counting", _counting_with_occlusion),
    Generator("contact", "Spatial Relations", "Physical Contact", "touching", _physical_contact),
    Generator("containment", "Physical Structure", "Rigid Containment", "storage", _rigid_containment),
    Generator("slope", "Physical Dynamics", "Inclined Plane", "slope", _inclined_plane),
    Generator("stacking", "Physical Dynamics", "Stacking & Stability", "stacking", _stacking),
    Generator("distance", "Metric Comparison", "Spatial Distance", "distance", _spatial_distance),
    Generator("size", "Metric Comparison", "Dimensional Size", "size", _dimensional_size),
)


def generate(slug: str, index: int) -> TaskRecord:
    """Instance ``index`` of the subcategory ``slug``; its seed is derived from both."""
    gen = next((g for g in GENERATORS if g.slug == slug), None)
    if gen is None:
        raise TaskError(f"unknown built-in subcategory {slug!r} (available: {', '.join(g.slug for g in GENERATORS)})")
    seed = int.from_bytes(hashlib.sha256(json.dumps([slug, index]).encode()).digest()[:4], "little")
    return _record(gen, index, seed, gen.make(np.random.default_rng(seed), index))


def builtin_tasks(variant: str = "full") -> list[TaskRecord]:
    """The built-in suite: ``full`` (all instances) or ``mini`` (a couple per subcategory)."""
    if variant not in ("full", "mini"):
        raise TaskError(f"unknown built-in suite 'builtin:{variant}' (use 'builtin' or 'builtin:mini')")
    count = INSTANCES_PER_SUBCATEGORY if variant == "full" else MINI_PER_SUBCATEGORY
    return [generate(g.slug, i) for g in GENERATORS for i in range(count)]
