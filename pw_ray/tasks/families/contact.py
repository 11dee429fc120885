"""Physical Contact: are two objects, one behind the other on the line of sight, touching."""

from __future__ import annotations

import numpy as np

from pw_ray.tasks.families.base import Draft, Family, Witness
from pw_ray.tasks.families.common import touching_draft
from pw_ray.tasks.families.routes import side_on
from pw_ray.world.builtin import COLOURS, mjcf_document, shape_body, table


def make(rng: np.random.Generator, index: int) -> Draft:
    """Two objects on the camera's line of sight: touching, or with a small gap hard to judge."""
    a_shape, b_shape = "cube", str(rng.choice(["cube", "cylinder"]))
    a_col, b_col = rng.choice(list(COLOURS), size=2, replace=False)
    touching = bool(index % 2 == 0)
    size = 0.03
    ax, ay = float(rng.uniform(-0.05, 0.1)), float(rng.uniform(-0.1, 0.1))
    gap = 0.0 if touching else float(rng.uniform(0.03, 0.07))
    bx = ax + 2 * size + gap
    world = (
        table()
        + shape_body("object_a", a_shape, size, COLOURS[str(a_col)], ax, ay)
        + shape_body("object_b", b_shape, size, COLOURS[str(b_col)], bx, ay)
    )
    return touching_draft(
        touching,
        mjcf_document(f"contact_{index}", "", world),
        (f"{a_col} {a_shape}", a_shape),
        (f"{b_col} {b_shape}", b_shape),
        Witness(
            deciding=("object_a", "object_b"),
            route=side_on((ax, ay), (bx, ay)),
            in_view=("object_a",),
            side_on=("object_a", "object_b"),
        ),
    )


FAMILY = Family(
    slug="contact",
    category="Spatial Relations",
    subcategory="Physical Contact",
    esi=True,
    runner_task="touching",
    answer_form="yesno",
    make=make,
)
