"""pw_ray's own Attribute Recognition: the colour of an object behind one of two screens."""

from __future__ import annotations

import numpy as np

from pw_ray.tasks.families.base import Draft, Family, Witness
from pw_ray.tasks.families.common import (
    SIDE_SCREEN_OBJECTS,
    TABLE_OBJECT,
    answer_at,
    behind_slots,
    place,
    plain_view_slots,
)
from pw_ray.tasks.families.routes import from_side
from pw_ray.world.builtin import COLOURS, SIDE_SCREENS, mjcf_document, table


def make(rng: np.random.Generator, index: int) -> Draft:
    """The colour of an object behind one of two screens; an object of that shape in each option's
    colour stands in plain view, and the other screen hides something of the other colour."""
    shape, other_shape = (str(s) for s in rng.choice(["cube", "cylinder", "pill"], size=2, replace=False))
    answer, wrong = (str(c) for c in rng.choice(list(COLOURS), size=2, replace=False))
    sign = int(rng.choice([1, -1]))
    size = float(rng.uniform(0.025, 0.03))
    hidden_at = behind_slots(sign)[int(rng.integers(0, 4))]
    other_at = behind_slots(-sign)[int(rng.integers(0, 4))]
    front = [plain_view_slots()[i] for i in rng.permutation(10)[:2]]
    things = [(shape, answer, hidden_at), (other_shape, wrong, other_at)]
    things += [(shape, answer, front[0]), (shape, wrong, front[1])]
    parts = [table(), SIDE_SCREENS]
    objects: list[dict[str, object]] = [*SIDE_SCREEN_OBJECTS, TABLE_OBJECT]
    names = place(rng, things, size, parts, objects)
    options = answer_at([wrong], answer, index)
    return Draft(
        question=f"What colour is the {shape} hidden behind one of the screens: {options[0]} or {options[1]}?",
        answer=answer,
        options=options,
        mjcf=mjcf_document(f"attribute_{index}", "", "".join(parts)),
        objects=objects,
        targets=[names[0]],
        witness=Witness(
            deciding=(names[0],),
            hidden=(names[0], names[1]),
            route=from_side(sign, hidden_at),
            in_view=(names[2], names[3]),
        ),
    )


FAMILY = Family(
    slug="attribute",
    category="Perceptual Grounding",
    subcategory="Attribute Recognition",
    esi=False,
    runner_task="attribute",
    answer_form="option",
    make=make,
    tier="hard",
)
