"""pw_ray's own Contact of Unequal Heights: a touching question whose pair differs in height."""

from __future__ import annotations

import numpy as np

from pw_ray.tasks.families.base import Draft, Family, Witness
from pw_ray.tasks.families.common import touching_draft
from pw_ray.tasks.families.routes import side_on
from pw_ray.world.builtin import COLOURS, mjcf_document, post, shape_body, table


def make(rng: np.random.Generator, index: int) -> Draft:
    """A short cube and a tall column one behind the other on the line of sight, touching or a
    few centimetres apart: end-on, the taller one's top shows above the other's whatever the gap."""
    c_cube, c_col = (str(c) for c in rng.choice(list(COLOURS), size=2, replace=False))
    touching = bool(index % 2 == 0)
    half = float(rng.uniform(0.025, 0.03))
    radius = float(rng.uniform(0.022, 0.028))
    column_half = float(rng.uniform(0.06, 0.08))
    column_first = bool(rng.integers(0, 2))
    gap = 0.0 if touching else float(rng.uniform(0.02, 0.05))
    x0, y = float(rng.uniform(-0.05, 0.08)), float(rng.uniform(-0.1, 0.1))
    near_half, far_half = (radius, half) if column_first else (half, radius)
    near, far = (x0, y), (x0 + near_half + gap + far_half, y)
    column_at, cube_at = (near, far) if column_first else (far, near)
    world = (
        table()
        + shape_body("object_a", "cube", half, COLOURS[c_cube], *cube_at)
        + post("object_b", *column_at, radius, column_half, COLOURS[c_col])
    )
    return touching_draft(
        touching,
        mjcf_document(f"contact_heights_{index}", "", world),
        (f"{c_cube} cube", "cube"),
        (f"{c_col} column", "column"),
        Witness(
            deciding=("object_a", "object_b"),
            route=side_on(near, far),
            in_view=("object_b" if column_first else "object_a",),
            side_on=("object_a", "object_b"),
        ),
    )


FAMILY = Family(
    slug="contact_heights",
    category="Spatial Relations",
    subcategory="Contact of Unequal Heights",
    esi=False,
    runner_task="touching",
    answer_form="yesno",
    make=make,
    tier="hard",
)
