"""pw_ray's own Occlusion in Side-Open Cabinets: what stands inside a cabinet open on one side only."""

from __future__ import annotations

import numpy as np

from pw_ray.tasks.families.base import Draft, Family, Witness
from pw_ray.tasks.families.common import TABLE_OBJECT, answer_at, cabinet_entry, cabinet_spot, front_slots, place
from pw_ray.tasks.families.routes import aside_then_forward
from pw_ray.world.builtin import COLOURS, SHAPES, cabinet, mjcf_document, table


def make(rng: np.random.Generator, index: int) -> Draft:
    """An object inside a cabinet open on one side only; one object of each of the three
    options' shapes stands in plain view (a forced guess is right a third of the time)."""
    target, *others = (str(s) for s in rng.choice(SHAPES, size=3, replace=False))
    cab_colour, *colours = (str(c) for c in rng.choice(list(COLOURS), size=5, replace=False))
    open_side = 1 if index % 2 == 0 else -1  # each side equally often: no side is a safe guess
    size = float(rng.uniform(0.022, 0.026))
    cab = cabinet_spot(rng)
    front = front_slots(rng, 3)
    things = [(target, colours[0], cab), (target, colours[1], front[0])]
    things += [(shape, colour, spot) for shape, colour, spot in zip(others, colours[2:], front[1:], strict=True)]
    parts = [table(), cabinet("cabinet", *cab, open_side, COLOURS[cab_colour])]
    objects: list[dict[str, object]] = [
        cabinet_entry(cab_colour),
        TABLE_OBJECT,
    ]
    names = place(rng, things, size, parts, objects)
    options = answer_at(others, target, index)
    return Draft(
        question=f"What is inside the {cab_colour} cabinet: a {options[0]}, a {options[1]} or a {options[2]}?",
        answer=target,
        options=options,
        mjcf=mjcf_document(f"cabinet_{index}", "", "".join(parts)),
        objects=objects,
        targets=[names[0], "cabinet"],
        witness=Witness(
            deciding=(names[0],),
            hidden=(names[0],),
            route=aside_then_forward(cab, open_side),
            in_view=(*names[1:], "cabinet"),
        ),
    )


FAMILY = Family(
    slug="cabinet",
    category="Perceptual Grounding",
    subcategory="Occlusion in Side-Open Cabinets",
    esi=False,
    runner_task="occlusion",
    answer_form="option",
    make=make,
    tier="hard",
)
