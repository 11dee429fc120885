"""pw_ray's own Contents of Side-Open Cabinets: which of three cabinets in a row holds a named object."""

from __future__ import annotations

import numpy as np

from pw_ray.tasks.families.base import Draft, Family
from pw_ray.tasks.families.common import TABLE_OBJECT, cabinet_entry, holder_draft, place
from pw_ray.tasks.families.routes import aside_then_forward, steps_to
from pw_ray.world.builtin import COLOURS, cabinet, mjcf_document, table

#: Three cabinets in a row along the line of sight, 10 cm apart: from the start the front one
#: hides most of the others' fronts, and no opening shows. Seen from well out to one side (0.75 m),
#: level with the row, every cabinet open to that side shows inside in one view; none open to the
#: other does.
CABINET_ROW_X = (-0.25, 0.05, 0.35)


def make(rng: np.random.Generator, index: int) -> Draft:
    """Which of three cabinets in a row, each open on one side only (drawn independently), holds a
    named object; the others hold look-alikes (same shape, other colours), and an object of the
    named colour but another shape stands in plain view."""
    shape, other_shape = (str(s) for s in rng.choice(["cube", "cylinder", "ball"], size=2, replace=False))
    cab_colours = [str(c) for c in rng.choice(list(COLOURS), size=3, replace=False)]
    colour, *decoy_colours = (str(c) for c in rng.choice(list(COLOURS), size=3, replace=False))
    holder = int(rng.integers(0, 3))
    sides = [1 if bit else -1 for bit in rng.integers(0, 2, size=3)]
    size = float(rng.uniform(0.022, 0.026))
    dx, dy = (float(v) for v in rng.uniform(-0.02, 0.02, size=2))
    spots = [(x + dx, dy) for x in CABINET_ROW_X]
    inside = [colour if k == holder else decoy_colours[k - (k > holder)] for k in range(3)]
    things = [(shape, inside[k], spots[k]) for k in range(3)]
    things.append((other_shape, colour, (-0.45, float(rng.choice([-1, 1]) * rng.uniform(0.15, 0.3)))))
    parts = [table()]
    objects: list[dict[str, object]] = [TABLE_OBJECT]
    for k, cc in enumerate(cab_colours):
        parts.append(cabinet(f"cabinet_{k}", *spots[k], sides[k], COLOURS[cc]))
        objects.append(cabinet_entry(cc, f"cabinet_{k}"))
    names = place(rng, things, size, parts, objects)
    at = spots[holder]
    # out to the holder's open side, then along the row to level with it
    route = aside_then_forward(at, sides[holder], forward=steps_to(at[0]))
    document = mjcf_document(f"cabinet_contents_{index}", "", "".join(parts))
    return holder_draft(index, "cabinet", cab_colours, holder, f"{colour} {shape}", document, objects, names, route)


FAMILY = Family(
    slug="cabinet_row",
    category="Physical Structure",
    subcategory="Contents of Side-Open Cabinets",
    esi=False,
    runner_task="storage",
    answer_form="option",
    make=make,
    tier="hard",
)
