"""pw_ray's own Contact inside Side-Open Cabinets: are two cubes inside a cabinet touching."""

from __future__ import annotations

import numpy as np

from pw_ray.tasks.families.base import Draft, Family, Witness
from pw_ray.tasks.families.common import cabinet_entry, cabinet_spot, touching_draft
from pw_ray.tasks.families.routes import aside_then_forward
from pw_ray.world.builtin import COLOURS, cabinet, mjcf_document, shape_body, table


def make(rng: np.random.Generator, index: int) -> Draft:
    """Two cubes inside a cabinet open on one side only, touching or 1.5-4 cm apart, one behind
    the other along the line of sight from the start, so only the open side shows their gap
    across it."""
    c_a, c_b, cab_colour = (str(c) for c in rng.choice(list(COLOURS), size=3, replace=False))
    touching = bool((index // 2) % 2 == 0)  # both answers on both sides
    open_side = 1 if index % 2 == 0 else -1
    cab = cabinet_spot(rng)
    half = float(rng.uniform(0.022, 0.026))
    gap = 0.0 if touching else float(rng.uniform(0.015, 0.04))
    y = cab[1] + float(rng.uniform(-0.02, 0.02))
    x0 = cab[0] + float(rng.uniform(-0.01, 0.01)) - half - gap / 2
    spots = [(x0, y), (x0 + 2 * half + gap, y)]
    if rng.integers(0, 2):
        spots.reverse()
    parts = [
        table(),
        cabinet("cabinet", *cab, open_side, COLOURS[cab_colour]),
        shape_body("object_a", "cube", half, COLOURS[c_a], *spots[0]),
        shape_body("object_b", "cube", half, COLOURS[c_b], *spots[1]),
    ]
    # the question does not name the cabinet: where the pair is, is for the explorer to find
    return touching_draft(
        touching,
        mjcf_document(f"contact_cabinet_{index}", "", "".join(parts)),
        (f"{c_a} cube", "cube"),
        (f"{c_b} cube", "cube"),
        Witness(
            deciding=("object_a", "object_b"),
            hidden=("object_a", "object_b"),
            route=aside_then_forward(cab, open_side),
            in_view=("cabinet",),
        ),
        (cabinet_entry(cab_colour),),
    )


FAMILY = Family(
    slug="contact_cabinet",
    category="Spatial Relations",
    subcategory="Contact inside Side-Open Cabinets",
    esi=False,
    runner_task="touching",
    answer_form="yesno",
    make=make,
    tier="hard",
)
