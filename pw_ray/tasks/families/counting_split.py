"""pw_ray's own Counting behind Two Occluders: a count split between two screens on opposite sides,
which no single sideways move sees past."""

from __future__ import annotations

import numpy as np

from pw_ray.tasks.families.base import Draft, Family
from pw_ray.tasks.families.common import (
    SIDE_SCREEN_OBJECTS,
    TABLE_OBJECT,
    behind_slots,
    count_draft,
    in_slot_order,
    place,
    plain_view_slots,
)
from pw_ray.tasks.families.routes import route
from pw_ray.world.builtin import COLOURS, SIDE_SCREENS, TABLE_TOP, mjcf_document, table


def make(rng: np.random.Generator, index: int) -> Draft:
    """Cylinders of one colour, some behind each of two screens on opposite sides, some in view,
    among cubes of the same colour and cylinders of other colours."""
    colour = str(rng.choice(list(COLOURS)))
    others = [c for c in COLOURS if c != colour]
    total = 3 + index % 4  # each count from 3 to 6 equally often: no count is a safe guess
    left = int(rng.integers(1, min(3, total - 2) + 1))
    right = int(rng.integers(1, min(3, total - 1 - left) + 1))
    back = {sign: [behind_slots(sign)[i] for i in rng.permutation(4)] for sign in (1, -1)}
    front = [plain_view_slots()[i] for i in rng.permutation(10)]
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
    names = place(rng, things, 0.025, parts, objects)
    counted, behind = in_slot_order(names[:total]), in_slot_order(names[: left + right])
    return count_draft(
        f"How many {colour} cylinders are on the table?",
        counted,
        behind,
        most=8,
        mjcf=mjcf_document(f"counting_split_{index}", "", "".join(parts)),
        objects=objects,
        targets=[str(o["name"]) for o in objects if str(o["name"]).startswith("obj_")],
        # high above the front edge both screens' backs are in one view
        route=route((0.31, 0.0, TABLE_TOP + 0.03), forward=2, up=3),
    )


FAMILY = Family(
    slug="counting_split",
    category="Enumerative Perception",
    subcategory="Counting behind Two Occluders",
    esi=False,
    runner_task="counting",
    answer_form="integer",
    make=make,
    tier="hard",
)
