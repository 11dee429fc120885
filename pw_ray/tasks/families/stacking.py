"""Stacking & Stability: the most stable order of three slabs, one of them inside a side-open
cabinet (see :mod:`.size` for why the cabinet)."""

from __future__ import annotations

import numpy as np

from pw_ray.tasks.families.base import Draft, Family, Witness
from pw_ray.tasks.families.common import TABLE_OBJECT, cabinet_entry, cabinet_spot, front_slots
from pw_ray.tasks.families.routes import aside_then_forward
from pw_ray.world.builtin import COLOURS, block, cabinet, mjcf_document, table


def make(rng: np.random.Generator, index: int) -> Draft:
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
    cab = cabinet_spot(rng)
    slots = iter(front_slots(rng, 2))
    parts = [table(), cabinet("cabinet", *cab, open_side, COLOURS[cab_colour])]
    objects: list[dict[str, object]] = [cabinet_entry(cab_colour), TABLE_OBJECT]
    for i in range(3):
        size = sizes[int(order[i])]
        x, y = cab if i == hidden else next(slots)
        parts.append(block(f"slab_{i}", (size, size, 0.015), COLOURS[colours[i]], x, y))
        objects.append(
            {"name": f"slab_{i}", "category": "slab", "display_name": f"{colours[i]} slab", "graspable": True}
        )
    names = [f"{c} slab" for c in colours]
    bottom_to_top = [names[i] for i in sorted(range(3), key=lambda i: -sizes[int(order[i])])]
    return Draft(
        question=f"How should you stack the {names[0]}, the {names[1]} and the {names[2]} to make the most "
        "stable stack? List them from bottom to top.",
        answer=[bottom_to_top],
        options=names,
        mjcf=mjcf_document(f"stacking_{index}", "", "".join(parts)),
        objects=objects,
        targets=[f"slab_{i}" for i in range(3)],
        witness=Witness(
            deciding=tuple(f"slab_{i}" for i in range(3)),
            hidden=(f"slab_{hidden}",),
            route=aside_then_forward(cab, open_side),
            in_view=(*(f"slab_{i}" for i in range(3) if i != hidden), "cabinet"),
        ),
    )


FAMILY = Family(
    slug="stacking",
    category="Physical Dynamics",
    subcategory="Stacking & Stability",
    esi=True,
    runner_task="stacking",
    answer_form="sequence",
    make=make,
    actions=("camera", "pick_up", "place", "put_back"),
    tier="hard",
)
