"""Inclined Plane: which of two look-alike blocks slides down a ramp (only trying tells)."""

from __future__ import annotations

import numpy as np

from pw_ray.tasks.families.base import Draft, Family, Witness
from pw_ray.tasks.families.common import TABLE_OBJECT, answer_at, front_slots
from pw_ray.world.builtin import COLOURS, block, mjcf_document, ramp, table


def make(rng: np.random.Generator, index: int) -> Draft:
    """Two blocks that look alike but for colour; only one is slippery enough to slide down the ramp."""
    c1, c2 = (str(c) for c in rng.choice(list(COLOURS), size=2, replace=False))
    slippery = int(rng.integers(0, 2))
    angle = float(rng.uniform(20, 26))
    half = (0.025, 0.025, 0.02)
    (x1, y1), (x2, y2) = front_slots(rng, 2)
    frictions = [0.05, 1.0] if slippery == 0 else [1.0, 0.05]
    world = (
        table()
        + ramp(angle)
        + block("block_1", half, COLOURS[c1], x1, y1, frictions[0])
        + block("block_2", half, COLOURS[c2], x2, y2, frictions[1])
    )
    blocks = [f"{c1} block", f"{c2} block"]
    options = answer_at([blocks[1 - slippery]], blocks[slippery], index)
    return Draft(
        question=f"Placed on the ramp, which block slides down it: the {options[0]} or the {options[1]}?",
        answer=blocks[slippery],
        options=options,
        mjcf=mjcf_document(f"slope_{index}", "", world),
        objects=[
            {"name": "block_1", "category": "block", "display_name": blocks[0], "graspable": True},
            {"name": "block_2", "category": "block", "display_name": blocks[1], "graspable": True},
            {"name": "ramp", "category": "ramp", "slope": True},
            TABLE_OBJECT,
        ],
        targets=["block_1", "block_2", "ramp"],
        # friction shows only when tried: one block on the ramp decides between the two
        witness=Witness(
            deciding=("block_1", "block_2", "ramp"),
            route=("pick_up block_1", "put block_1 on slope"),
            in_view=("block_1", "block_2", "ramp"),
        ),
    )


FAMILY = Family(
    slug="slope",
    category="Physical Dynamics",
    subcategory="Inclined Plane",
    esi=True,
    runner_task="slope",
    answer_form="option",
    make=make,
    actions=("camera", "pick_up", "put_on_slope", "put_back"),
)
