"""Rigid Containment: which of three open boxes the object to store (inside a side-open cabinet)
fits best (see :mod:`.size` for why the cabinet)."""

from __future__ import annotations

import numpy as np

from pw_ray.tasks.families.base import Draft, Family, Witness
from pw_ray.tasks.families.common import TABLE_OBJECT, answer_at, cabinet_entry, cabinet_spot
from pw_ray.tasks.families.routes import aside_then_forward
from pw_ray.world.builtin import COLOURS, TABLE_TOP, cabinet, mjcf_document, open_box, shape_body, table


def make(rng: np.random.Generator, index: int) -> Draft:
    """Three open boxes in plain view: one too small, two that fit; the object to store stands
    inside a cabinet open on one side only (the question does not name the cabinet)."""
    shape = str(rng.choice(["cube", "cylinder"]))
    colour, cab_colour, *box_colours = (str(c) for c in rng.choice(list(COLOURS), size=5, replace=False))
    open_side = 1 if index % 2 == 0 else -1
    s = float(rng.uniform(0.022, 0.03))
    inner = {
        "too_small": s * float(rng.uniform(0.7, 0.85)),
        "best": s * float(rng.uniform(1.25, 1.4)),
        "loose": s * float(rng.uniform(1.8, 2.1)),
    }
    roles = list(inner)
    rng.shuffle(roles)
    cab = cabinet_spot(rng)
    item_at = (cab[0] + float(rng.uniform(-0.02, 0.02)), cab[1] + float(rng.uniform(-0.02, 0.02)))
    parts = [
        table(),
        cabinet("cabinet", *cab, open_side, COLOURS[cab_colour]),
        shape_body("item", shape, s, COLOURS[colour], *item_at),
    ]
    objects: list[dict[str, object]] = [
        {"name": "item", "category": shape, "display_name": f"{colour} {shape}", "graspable": True},
        cabinet_entry(cab_colour),
        TABLE_OBJECT,
    ]
    names = {}
    for role, bc, y in zip(roles, box_colours, (-0.3, 0.0, 0.3), strict=True):
        half = inner[role] + 0.016  # open_box walls are 2 x 0.008 thick, centred 0.008 inside
        name = f"{bc}_box"
        parts.append(open_box(name, (-0.2, y, TABLE_TOP), (half, half, 0.035), COLOURS[bc]))
        objects.append({"name": name, "category": "box", "display_name": f"{bc} box", "container": True})
        names[role] = f"{bc} box"
    # three places and two sides: every pairing once in six instances
    options = answer_at([names[r] for r in roles if r != "best"], names["best"], index)
    return Draft(
        question=f"Which box does the {colour} {shape} fit inside best: the {options[0]}, the {options[1]} or the {options[2]}?",
        answer=names["best"],
        options=options,
        mjcf=mjcf_document(f"containment_{index}", "", "".join(parts)),
        objects=objects,
        targets=["item", *(f"{bc}_box" for bc in box_colours)],
        witness=Witness(
            deciding=("item", *(f"{bc}_box" for bc in box_colours)),
            hidden=("item",),
            route=aside_then_forward(cab, open_side),
            in_view=(*(f"{bc}_box" for bc in box_colours), "cabinet"),
        ),
    )


FAMILY = Family(
    slug="containment",
    category="Physical Structure",
    subcategory="Rigid Containment",
    esi=True,
    runner_task="storage",
    answer_form="option",
    make=make,
    actions=("camera", "pick_up", "put_inside", "put_back"),
    tier="hard",
)
