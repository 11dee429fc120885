"""Spatial Distance: which of two objects is nearer a reference hidden behind a screen."""

from __future__ import annotations

import numpy as np

from pw_ray.tasks.families.base import Draft, Family
from pw_ray.tasks.families.common import SCREEN_OBJECT, nearer_draft
from pw_ray.tasks.families.routes import over_screen
from pw_ray.world.builtin import COLOURS, SHAPES, mjcf_document, screen, shape_body, table

#: Where the reference stands: behind the screen at x = 0.15, seen from the start camera.
HIDDEN_X = (0.28, 0.36)
SCREEN = screen("screen", 0.15, 0.0, 0.2, 0.16)


def make(rng: np.random.Generator, index: int) -> Draft:
    """Which of two objects is nearer a reference object that stands hidden behind the screen."""
    shape_a, shape_b = (str(s) for s in rng.choice(SHAPES, size=2, replace=False))
    ca, cb, cr = (str(c) for c in rng.choice(list(COLOURS), size=3, replace=False))
    ref = (float(rng.uniform(*HIDDEN_X)), float(rng.uniform(-0.04, 0.04)))
    while True:
        pa = (float(rng.uniform(-0.35, 0.3)), float(rng.choice([-1, 1]) * rng.uniform(0.26, 0.36)))
        pb = (float(rng.uniform(-0.35, 0.3)), -np.sign(pa[1]) * float(rng.uniform(0.26, 0.36)))
        da, db = (float(np.hypot(p[0] - ref[0], p[1] - ref[1])) for p in (pa, pb))
        if 0.15 < abs(da - db) / max(da, db) < 0.4:
            break
    name_a, name_b = f"{ca} {shape_a}", f"{cb} {shape_b}"
    world = (
        table()
        + SCREEN
        + shape_body("reference", "cylinder", 0.03, COLOURS[cr], *ref)
        + shape_body("object_a", shape_a, 0.03, COLOURS[ca], *pa)
        + shape_body("object_b", shape_b, 0.03, COLOURS[cb], float(pb[0]), float(pb[1]))
    )
    return nearer_draft(
        index,
        mjcf_document(f"distance_{index}", "", world),
        f"{cr} cylinder",
        (name_a, shape_a),
        (name_b, shape_b),
        da < db,
        [SCREEN_OBJECT],
        over_screen(ref),
    )


FAMILY = Family(
    slug="distance",
    category="Metric Comparison",
    subcategory="Spatial Distance",
    esi=True,
    runner_task="distance",
    answer_form="option",
    make=make,
)
