"""pw_ray's own Distance to a Cabinet's Contents: which of two objects is nearer a reference inside a
cabinet."""

from __future__ import annotations

import numpy as np

from pw_ray.tasks.families.base import Draft, Family
from pw_ray.tasks.families.common import cabinet_entry, cabinet_spot, nearer_draft
from pw_ray.tasks.families.routes import aside_then_forward
from pw_ray.world.builtin import COLOURS, SHAPES, cabinet, mjcf_document, shape_body, table


def make(rng: np.random.Generator, index: int) -> Draft:
    """Which of two objects is nearer a reference standing inside a cabinet open on one side
    only. The two stand in plain view in front of the cabinet, mirror images about its centre
    line, so the cabinet's place says nothing: where inside it the reference stands decides."""
    shape_a, shape_b = (str(s) for s in rng.choice(SHAPES, size=2, replace=False))
    ca, cb, cr, cab_colour = (str(c) for c in rng.choice(list(COLOURS), size=4, replace=False))
    open_side = 1 if index % 2 == 0 else -1
    first_nearer = (index // 2) % 2 == 0  # each option is the answer equally often, on both sides
    cab = cabinet_spot(rng)
    # 3.5-5.5 cm off the cabinet's centre line, a 2.5 cm cylinder clears the inner wall by 1 cm
    towards = int(rng.choice([-1, 1]))
    ref = (cab[0] + float(rng.uniform(-0.03, 0.03)), cab[1] + towards * float(rng.uniform(0.035, 0.055)))
    back, across = float(rng.uniform(0.28, 0.36)), float(rng.uniform(0.18, 0.26))
    near, far = (cab[0] - back, cab[1] + towards * across), (cab[0] - back, cab[1] - towards * across)
    pa, pb = (near, far) if first_nearer else (far, near)
    da, db = (float(np.hypot(p[0] - ref[0], p[1] - ref[1])) for p in (pa, pb))
    name_a, name_b = f"{ca} {shape_a}", f"{cb} {shape_b}"
    world = (
        table()
        + cabinet("cabinet", *cab, open_side, COLOURS[cab_colour])
        + shape_body("reference", "cylinder", 0.025, COLOURS[cr], *ref)
        + shape_body("object_a", shape_a, 0.03, COLOURS[ca], *pa)
        + shape_body("object_b", shape_b, 0.03, COLOURS[cb], *pb)
    )
    # the question does not name the cabinet: where the reference is, is for the explorer to find
    return nearer_draft(
        index // 2,  # the nearer is the first option at even index // 2 (first_nearer above)
        mjcf_document(f"distance_cabinet_{index}", "", world),
        f"{cr} cylinder",
        (name_a, shape_a),
        (name_b, shape_b),
        da < db,
        [cabinet_entry(cab_colour)],
        aside_then_forward(cab, open_side),
        also_in_view=("cabinet",),
    )


FAMILY = Family(
    slug="distance_cabinet",
    category="Metric Comparison",
    subcategory="Distance to a Cabinet's Contents",
    esi=False,
    runner_task="distance",
    answer_form="option",
    make=make,
    tier="hard",
)
