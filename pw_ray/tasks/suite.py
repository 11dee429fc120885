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
from pw_ray.world.builtin import mjcf_document, table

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
#: category -> (MJCF geom attributes for a given size, half height above its centre)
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
        + _body("decoy", str(decoy_shape), size, COLOURS[d_col], dx, dy)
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
                {"name": "decoy", "category": str(decoy_shape), "graspable": True},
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
    targets = []
    for i in range(total):
        x, y = back.pop() if i < hidden else front.pop()
        name = f"{colour}_cube_{i}"
        parts.append(_body(name, "cube", 0.025, COLOURS[colour], x, y))
        objects.append({"name": name, "category": f"{colour} cube", "graspable": True})
        targets.append(name)
    for j in range(int(rng.integers(1, 4))):
        x, y = front.pop()
        name = f"other_cube_{j}"
        parts.append(_body(name, "cube", 0.025, COLOURS[str(rng.choice(others))], x, y))
        objects.append({"name": name, "category": "cube", "graspable": True})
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


GENERATORS: tuple[Generator, ...] = (
    Generator("occlusion", "Perceptual Grounding", "Partial Occlusion", "occlusion", _partial_occlusion),
    Generator("counting", "Enumerative Perception", "Counting w Occlusion", "counting", _counting_with_occlusion),
    Generator("contact", "Spatial Relations", "Physical Contact", "touching", _physical_contact),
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
