"""pw_ray's own Counting in Side-Open Cabinets: a count with one or two of the counted inside a cabinet."""

from __future__ import annotations

import numpy as np

from pw_ray.tasks.families.base import Draft, Family
from pw_ray.tasks.families.common import (
    TABLE_OBJECT,
    cabinet_entry,
    cabinet_spot,
    count_draft,
    front_slots,
    in_slot_order,
    place,
)
from pw_ray.tasks.families.routes import aside_then_forward
from pw_ray.world.builtin import COLOURS, cabinet, mjcf_document, table

#: Where two objects stand inside a lone cabinet: side by side along x (across the line of sight
#: from the open side), their centres 4.5 cm either side of the cabinet's, so a 5 cm cube clears
#: the 18.4 cm interior by 2 cm at each end.
CABINET_PAIR_DX = 0.045


def make(rng: np.random.Generator, index: int) -> Draft:
    """Cubes of one colour, one or two of them inside a cabinet open on one side only, the rest in
    plain view among cubes of other colours; the cabinet always holds two cubes, so how full it
    looks says nothing about the count."""
    colour = str(rng.choice(list(COLOURS)))
    others = [c for c in COLOURS if c != colour]
    open_side = 1 if index % 2 == 0 else -1  # each side equally often: no side is a safe guess
    total = 2 + (index // 2) % 4  # each count from 2 to 5 on both sides: no count is a safe guess
    inside = min(int(rng.integers(1, 3)), total - 1)
    cab = cabinet_spot(rng)
    dy = float(rng.uniform(-0.03, 0.03))
    cells = [(cab[0] - CABINET_PAIR_DX, cab[1] + dy), (cab[0] + CABINET_PAIR_DX, cab[1] + dy)]
    cells = [cells[int(i)] for i in rng.permutation(2)]
    front = front_slots(rng, total - inside + int(rng.integers(1, 3)))
    things = [(colour, cells[k]) for k in range(inside)] + [(colour, spot) for spot in front[: total - inside]]
    things += [(str(rng.choice(others)), spot) for spot in cells[inside:] + front[total - inside :]]
    cab_colour = str(rng.choice(others))
    parts = [table(), cabinet("cabinet", *cab, open_side, COLOURS[cab_colour])]
    objects: list[dict[str, object]] = [
        cabinet_entry(cab_colour),
        TABLE_OBJECT,
    ]
    names = place(rng, [("cube", c, spot) for c, spot in things], 0.025, parts, objects)
    counted, hidden = in_slot_order(names[:total]), in_slot_order(names[:inside])
    return count_draft(
        f"How many {colour} cubes are there on the table, inside the {cab_colour} cabinet and out?",
        counted,
        hidden,
        most=6,
        mjcf=mjcf_document(f"counting_cabinet_{index}", "", "".join(parts)),
        objects=objects,
        targets=list(counted),
        route=aside_then_forward(cab, open_side),
        also_in_view=("cabinet",),
    )


FAMILY = Family(
    slug="counting_cabinet",
    category="Enumerative Perception",
    subcategory="Counting in Side-Open Cabinets",
    esi=False,
    runner_task="counting",
    answer_form="integer",
    make=make,
    tier="hard",
)
