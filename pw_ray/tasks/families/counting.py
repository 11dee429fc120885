"""Counting w Occlusion: how many cubes of a colour, some of them behind a screen."""

from __future__ import annotations

import numpy as np

from pw_ray.tasks.families.base import Draft, Family
from pw_ray.tasks.families.common import count_draft
from pw_ray.tasks.families.routes import over_screen
from pw_ray.world.builtin import COLOURS, mjcf_document, screen, shape_body, table


def make(rng: np.random.Generator, index: int) -> Draft:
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
    parts = [table(), screen("screen", 0.18, 0.0, 0.17, 0.16)]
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
        parts.append(shape_body(name, "cube", 0.025, COLOURS[cube_colour], x, y))
        objects.append({"name": name, "category": f"{cube_colour} cube", "graspable": True})
        targets.append(name)
        if int(i) < total:
            counted.append(name)
            if int(i) < hidden:
                behind.append(name)
    return count_draft(
        f"How many {colour} cubes are on the table?",
        counted,
        behind,
        most=6,
        mjcf=mjcf_document(f"counting_{index}", "", "".join(parts)),
        objects=objects,
        targets=targets,
        route=over_screen((0.33, 0.0)),
    )


FAMILY = Family(
    slug="counting",
    category="Enumerative Perception",
    subcategory="Counting w Occlusion",
    esi=True,
    runner_task="counting",
    answer_form="integer",
    make=make,
)
