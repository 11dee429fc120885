"""Partial Occlusion: which of two shapes stands hidden behind a screen."""

from __future__ import annotations

import numpy as np

from pw_ray.tasks.families.base import Draft, Family, Witness
from pw_ray.tasks.families.common import answer_at
from pw_ray.tasks.families.routes import over_screen
from pw_ray.world.builtin import COLOURS, SHAPES, mjcf_document, screen, shape_body, table


def make(rng: np.random.Generator, index: int) -> Draft:
    """An object hidden behind a screen; a decoy of the other option stands in plain view."""
    target_shape, decoy_shape = rng.choice(SHAPES, size=2, replace=False)
    colours = list(COLOURS)
    t_col, d_col = rng.choice(colours, size=2, replace=False)
    size = float(rng.uniform(0.025, 0.035))
    tx, ty = float(rng.uniform(0.28, 0.38)), float(rng.uniform(-0.05, 0.05))
    dx, dy = float(rng.uniform(-0.35, -0.15)), float(rng.choice([-1, 1]) * rng.uniform(0.15, 0.3))
    world = (
        table()
        + screen("screen", 0.15, 0.0, 0.15, 0.16)
        + shape_body("hidden_object", str(target_shape), size, COLOURS[t_col], tx, ty)
        + shape_body("other_object", str(decoy_shape), size, COLOURS[d_col], dx, dy)
    )
    options = answer_at([str(decoy_shape)], str(target_shape), index)
    return Draft(
        question=f"What is the object hidden behind the grey screen: a {options[0]} or a {options[1]}?",
        answer=str(target_shape),
        options=options,
        mjcf=mjcf_document(f"occlusion_{index}", "", world),
        objects=[
            {
                "name": "hidden_object",
                "category": str(target_shape),
                "display_name": "hidden object",
                "graspable": True,
            },
            {"name": "other_object", "category": str(decoy_shape), "graspable": True},
            {"name": "screen", "category": "screen"},
            {"name": "table", "category": "table"},
        ],
        targets=["hidden_object"],
        witness=Witness(
            deciding=("hidden_object",),
            hidden=("hidden_object",),
            route=over_screen((tx, ty)),
            in_view=("other_object",),
        ),
    )


FAMILY = Family(
    slug="occlusion",
    category="Perceptual Grounding",
    subcategory="Partial Occlusion",
    esi=True,
    runner_task="occlusion",
    answer_form="option",
    make=make,
    # parallelworld.py asks its occlusion questions as a forced choice at every checkpoint
    forced_every_checkpoint=True,
)
