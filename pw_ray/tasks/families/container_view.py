"""pw_ray's own Occlusion in Containers: what stands inside a deep open box, which only a view from
above shows."""

from __future__ import annotations

import numpy as np

from pw_ray.tasks.families.base import Draft, Family, Witness
from pw_ray.tasks.families.common import TABLE_OBJECT, answer_at, front_slots
from pw_ray.tasks.families.routes import look_down_into
from pw_ray.world.builtin import BOX_FLOOR, COLOURS, SHAPES, TABLE_TOP, deep_box, mjcf_document, shape_body, table


def make(rng: np.random.Generator, index: int) -> Draft:
    """An object inside a deep open box; one object of each option's shape stands in plain view."""
    target, other = (str(s) for s in rng.choice(SHAPES, size=2, replace=False))
    box_colour, *colours = (str(c) for c in rng.choice(list(COLOURS), size=4, replace=False))
    size = float(rng.uniform(0.022, 0.026))
    box = (0.2, float(rng.uniform(-0.1, 0.1)))
    front = front_slots(rng, 2)
    # (shape, colour, spot, base): the one inside the box first, then the decoys
    things = [(target, colours[0], box, BOX_FLOOR), (target, colours[1], front[0], TABLE_TOP)]
    things.append((other, colours[2], front[1], TABLE_TOP))
    parts = [table(), deep_box("box", *box, COLOURS[box_colour])]
    objects: list[dict[str, object]] = [
        {"name": "box", "category": "box", "display_name": f"{box_colour} box", "container": True},
        TABLE_OBJECT,
    ]
    names = [""] * 3
    # neutral names in shuffled order: the name of the object inside says nothing
    for slot, i in enumerate(rng.permutation(3)):
        shape, colour, (x, y), base = things[int(i)]
        names[int(i)] = f"obj_{slot}"
        parts.append(shape_body(f"obj_{slot}", shape, size, COLOURS[colour], x, y, base=base))
        objects.append(
            {"name": f"obj_{slot}", "category": shape, "display_name": f"{colour} {shape}", "graspable": True}
        )
    options = answer_at([other], target, index)
    return Draft(
        question=f"What is inside the {box_colour} box: a {options[0]} or a {options[1]}?",
        answer=target,
        options=options,
        mjcf=mjcf_document(f"container_view_{index}", "", "".join(parts)),
        objects=objects,
        targets=[names[0], "box"],
        witness=Witness(
            deciding=(names[0],), hidden=(names[0],), route=look_down_into(box), in_view=(names[1], names[2], "box")
        ),
    )


FAMILY = Family(
    slug="container_view",
    category="Perceptual Grounding",
    subcategory="Occlusion in Containers",
    esi=False,
    runner_task="occlusion",
    answer_form="option",
    make=make,
    tier="hard",
)
