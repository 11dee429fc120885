"""What several families share: registry entries, where things stand on the table, and the
shapes of a count, a contact, a nearer and a which-holds-it question."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from pw_ray.tasks.families.base import Draft, Witness
from pw_ray.world.builtin import COLOURS, TABLE_TOP, shape_body

TABLE_OBJECT: dict[str, object] = {"name": "table", "category": "table"}
SCREEN_OBJECT: dict[str, object] = {"name": "screen", "category": "screen"}
SIDE_SCREEN_OBJECTS: list[dict[str, object]] = [
    {"name": "screen_left", "category": "screen"},
    {"name": "screen_right", "category": "screen"},
]

#: An object to place: its shape, its colour, where on the table (x, y), and optionally the
#: height of the surface it stands on (the table top unless given).
Thing = tuple[str, str, tuple[float, float]] | tuple[str, str, tuple[float, float], float]


def place(
    rng: np.random.Generator, things: Sequence[Thing], size: float, parts: list[str], objects: list[dict[str, object]]
) -> list[str]:
    """Add each of ``things`` to the scene and the registry as ``obj_<slot>``, the slots drawn in
    a shuffled order so that names tell nothing; returns each thing's name, in their order."""
    names = [""] * len(things)
    for slot, i in enumerate(rng.permutation(len(things))):
        shape, colour, (x, y), *base = things[int(i)]
        names[int(i)] = f"obj_{slot}"
        parts.append(shape_body(f"obj_{slot}", shape, size, COLOURS[colour], x, y, base=base[0] if base else TABLE_TOP))
        objects.append(
            {"name": f"obj_{slot}", "category": shape, "display_name": f"{colour} {shape}", "graspable": True}
        )
    return names


def in_slot_order(names: Sequence[str]) -> list[str]:
    """``obj_<slot>`` names in the order their objects were added."""
    return sorted(names, key=lambda n: int(n.removeprefix("obj_")))


def answer_at(others: Sequence[str], answer: str, index: int) -> list[str]:
    """The options: ``others`` in their order with ``answer`` at place ``index`` modulo their
    number. The answer's place cycles with the instance, so a guess by place (a forced choice
    without evidence takes the first option) is right as often as chance, never more."""
    at = index % (len(others) + 1)
    return [*others[:at], answer, *others[at:]]


def front_slots(rng: np.random.Generator, count: int) -> list[tuple[float, float]]:
    """``count`` distinct spots in plain view, in front of the screen, well apart."""
    slots = [(x, y) for x in (-0.32, -0.12) for y in (-0.3, -0.15, 0.15, 0.3)]
    return [slots[i] for i in rng.permutation(len(slots))[:count]]


def behind_slots(sign: int) -> list[tuple[float, float]]:
    """Spots hidden behind the side screen on side ``sign`` (+1 left, -1 right) from the start pose."""
    return [(x, sign * y) for x in (0.26, 0.36) for y in (0.17, 0.27)]


def plain_view_slots() -> list[tuple[float, float]]:
    """Spots in front of the side screens, in plain view from the start pose."""
    return [(x, y) for x in (-0.32, -0.16) for y in (-0.3, -0.15, 0.0, 0.15, 0.3)]


def cabinet_entry(colour: str, name: str = "cabinet") -> dict[str, object]:
    """A cabinet's registry entry."""
    return {"name": name, "category": "cabinet", "display_name": f"{colour} cabinet", "container": True}


def cabinet_spot(rng: np.random.Generator) -> tuple[float, float]:
    """Where a lone cabinet stands: behind the plain-view slots, near the table's centre line."""
    return float(rng.uniform(0.12, 0.2)), float(rng.uniform(-0.04, 0.04))


def count_draft(
    question: str,
    counted: Sequence[str],
    hidden: Sequence[str],
    *,
    most: int,
    mjcf: str,
    objects: list[dict[str, object]],
    targets: list[str],
    route: tuple[str, ...],
    also_in_view: tuple[str, ...] = (),
) -> Draft:
    """A count whose answer is ``len(counted)``, options 1 to ``most``; the start view shows the
    counted objects not ``hidden`` (and ``also_in_view``)."""
    return Draft(
        question=question,
        answer=str(len(counted)),
        options=[str(n) for n in range(1, most + 1)],
        mjcf=mjcf,
        objects=objects,
        targets=targets,
        witness=Witness(
            deciding=tuple(counted),
            hidden=tuple(hidden),
            route=route,
            in_view=(*(n for n in counted if n not in hidden), *also_in_view),
        ),
    )


def touching_draft(
    touching: bool,
    mjcf: str,
    a: tuple[str, str],
    b: tuple[str, str],
    witness: Witness,
    setting: tuple[dict[str, object], ...] = (),
) -> Draft:
    """ "Are ``a`` and ``b`` (``object_a``, ``object_b``: each a display name and a category)
    touching each other"; ``setting`` is what else the registry holds besides the table."""
    (a_name, a_shape), (b_name, b_shape) = a, b
    return Draft(
        question=f"Are the {a_name} and the {b_name} touching each other?",
        answer="yes" if touching else "no",
        options=["yes", "no"],
        mjcf=mjcf,
        objects=[
            {"name": "object_a", "category": a_shape, "display_name": a_name, "graspable": True},
            {"name": "object_b", "category": b_shape, "display_name": b_name, "graspable": True},
            *setting,
            TABLE_OBJECT,
        ],
        targets=["object_a", "object_b"],
        witness=witness,
    )


def nearer_draft(
    at: int,
    mjcf: str,
    reference: str,
    a: tuple[str, str],
    b: tuple[str, str],
    a_nearer: bool,
    setting: list[dict[str, object]],
    route: tuple[str, ...],
    also_in_view: tuple[str, ...] = (),
) -> Draft:
    """ "Which is closer to the ``reference`` (a cylinder, hidden at the start): object ``a`` or
    ``b``" (each a display name and a category), the nearer one at place ``at`` among the
    options; ``setting`` is what else the registry holds besides the table."""
    (name_a, shape_a), (name_b, shape_b) = a, b
    nearer, farther = (name_a, name_b) if a_nearer else (name_b, name_a)
    options = answer_at([farther], nearer, at)
    return Draft(
        question=f"Which object is closer to the {reference}: the {options[0]} or the {options[1]}?",
        answer=nearer,
        options=options,
        mjcf=mjcf,
        objects=[
            {"name": "reference", "category": "cylinder", "display_name": reference},
            {"name": "object_a", "category": shape_a, "display_name": name_a},
            {"name": "object_b", "category": shape_b, "display_name": name_b},
            *setting,
            TABLE_OBJECT,
        ],
        targets=["reference", "object_a", "object_b"],
        witness=Witness(
            deciding=("reference", "object_a", "object_b"),
            hidden=("reference",),
            route=route,
            in_view=("object_a", "object_b", *also_in_view),
        ),
    )


def holder_draft(
    index: int,
    kind: str,
    colours: Sequence[str],
    holder: int,
    item: str,
    mjcf: str,
    objects: list[dict[str, object]],
    names: Sequence[str],
    route: tuple[str, ...],
) -> Draft:
    """ "Which of three ``kind``s (``kind_0..2``, by colour) holds ``item``": ``names[:3]`` are
    the three hidden candidates, ``names[3]`` the decoy in view."""
    labels = [f"{c} {kind}" for c in colours]
    options = answer_at([o for k, o in enumerate(labels) if k != holder], labels[holder], index)
    return Draft(
        question=f"Which {kind} holds the {item}: the {options[0]}, the {options[1]} or the {options[2]}?",
        answer=labels[holder],
        options=options,
        mjcf=mjcf,
        objects=objects,
        targets=[names[holder], f"{kind}_{holder}"],
        witness=Witness(
            deciding=(names[holder],),
            hidden=tuple(names[:3]),
            route=route,
            in_view=(names[3], f"{kind}_0", f"{kind}_1", f"{kind}_2"),
        ),
    )
