"""pw_ray's own Container Contents: which of three deep open boxes holds a named object."""

from __future__ import annotations

import numpy as np

from pw_ray.tasks.families.base import Draft, Family
from pw_ray.tasks.families.common import TABLE_OBJECT, front_slots, holder_draft, place
from pw_ray.tasks.families.routes import look_down_into
from pw_ray.world.builtin import BOX_FLOOR, COLOURS, TABLE_TOP, deep_box, mjcf_document, table


def make(rng: np.random.Generator, index: int) -> Draft:
    """Which of three deep open boxes holds a named object; the others hold look-alikes (same
    shape, other colours), and an object of the named colour but another shape stands in view."""
    shape, other_shape = (str(s) for s in rng.choice(["cube", "cylinder", "ball"], size=2, replace=False))
    box_colours = [str(c) for c in rng.choice(list(COLOURS), size=3, replace=False)]
    colour, *decoy_colours = (str(c) for c in rng.choice(list(COLOURS), size=3, replace=False))
    holder = int(rng.integers(0, 3))
    size = float(rng.uniform(0.022, 0.026))
    boxes = [(0.2, y) for y in (0.25, 0.0, -0.25)]
    inside = [colour if k == holder else decoy_colours[k - (k > holder)] for k in range(3)]
    ((fx, fy),) = front_slots(rng, 1)
    things = [(shape, inside[k], boxes[k], BOX_FLOOR) for k in range(3)]
    things.append((other_shape, colour, (fx, fy), TABLE_TOP))
    parts = [table()]
    objects: list[dict[str, object]] = [TABLE_OBJECT]
    for k, bc in enumerate(box_colours):
        parts.append(deep_box(f"box_{k}", *boxes[k], COLOURS[bc]))
        objects.append({"name": f"box_{k}", "category": "box", "display_name": f"{bc} box", "container": True})
    names = place(rng, things, size, parts, objects)
    document = mjcf_document(f"container_contents_{index}", "", "".join(parts))
    return holder_draft(
        index, "box", box_colours, holder, f"{colour} {shape}", document, objects, names, look_down_into(boxes[holder])
    )


FAMILY = Family(
    slug="contents",
    category="Physical Structure",
    subcategory="Container Contents",
    esi=False,
    runner_task="storage",
    answer_form="option",
    make=make,
    tier="hard",
)
