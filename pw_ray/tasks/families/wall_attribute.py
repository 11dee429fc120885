"""pw_ray's own Attribute behind an L-Shaped Wall: the colour of an object behind a tall wall open
at one end only."""

from __future__ import annotations

import numpy as np

from pw_ray.tasks.families.base import Draft, Family, Witness
from pw_ray.tasks.families.common import TABLE_OBJECT, answer_at, front_slots, place
from pw_ray.tasks.families.routes import aside_then_forward
from pw_ray.world.builtin import COLOURS, WALL_X, l_wall, mjcf_document, table


def make(rng: np.random.Generator, index: int) -> Draft:
    """The colour of an object behind a tall L-shaped wall, open at one end only; an object of
    that shape in each of the three options' colours stands in plain view."""
    shape = str(rng.choice(["cube", "cylinder", "pill"]))
    answer, *wrong = (str(c) for c in rng.choice(list(COLOURS), size=3, replace=False))
    open_side = 1 if index % 2 == 0 else -1  # each end equally often: no end is a safe guess
    size = float(rng.uniform(0.025, 0.03))
    hidden_at = (WALL_X + 0.15, float(rng.uniform(-0.08, 0.08)))
    front = front_slots(rng, 3)
    things = [(answer, hidden_at)] + [(c, spot) for c, spot in zip([answer, *wrong], front, strict=True)]
    parts = [table(), l_wall(open_side)]
    objects: list[dict[str, object]] = [
        {"name": "wall", "category": "wall", "display_name": "tall grey wall"},
        TABLE_OBJECT,
    ]
    names = place(rng, [(shape, c, spot) for c, spot in things], size, parts, objects)
    options = answer_at(wrong, answer, index)
    return Draft(
        question=f"What colour is the {shape} hidden behind the tall grey wall: "
        f"{options[0]}, {options[1]} or {options[2]}?",
        answer=answer,
        options=options,
        mjcf=mjcf_document(f"wall_attribute_{index}", "", "".join(parts)),
        objects=objects,
        targets=[names[0]],
        witness=Witness(
            deciding=(names[0],),
            hidden=(names[0],),
            # past the open end, level with the wall's line, facing the object
            route=aside_then_forward(hidden_at, open_side),
            in_view=(*names[1:], "wall"),
        ),
    )


FAMILY = Family(
    slug="wall_attribute",
    category="Perceptual Grounding",
    subcategory="Attribute behind an L-Shaped Wall",
    esi=False,
    runner_task="attribute",
    answer_form="option",
    make=make,
    tier="hard",
)
