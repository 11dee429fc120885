"""Dimensional Size: which of two columns is taller, one of them inside a side-open cabinet.

Size, containment and stacking once hid one object behind a flat screen that the start view shows
whole, so a one-step explorer predicted rightly where to look and greedy exploration answered every
instance; here that object stands inside a lone side-open cabinet, whose closed side looks, from
the start, like its open one."""

from __future__ import annotations

import numpy as np

from pw_ray.tasks.families.base import Draft, Family, Witness
from pw_ray.tasks.families.common import TABLE_OBJECT, answer_at, cabinet_entry, cabinet_spot, front_slots
from pw_ray.tasks.families.routes import aside_then_forward
from pw_ray.world.builtin import COLOURS, cabinet, column, mjcf_document, table

#: A column inside a cabinet is seen whole only below the sight line over the opening's upper
#: edge: from the witness pose (0.75 m out, 0.3 m above the table) that line crosses the cabinet's
#: middle 12 cm above the table (the interior is 14.4 cm tall), so the columns here are 5-7 cm
#: and 1.35-1.6 times that (at most 11.2 cm).
CABINET_COLUMN_HALF = (0.025, 0.035)


def make(rng: np.random.Generator, index: int) -> Draft:
    """Which of two columns is taller, when one of them stands inside a cabinet open on one side
    only (the taller or the shorter, drawn); the other stands in plain view."""
    ca, cb, cab_colour = (str(c) for c in rng.choice(list(COLOURS), size=3, replace=False))
    open_side = 1 if index % 2 == 0 else -1  # each side equally often: no side is a safe guess
    heights = [float(rng.uniform(*CABINET_COLUMN_HALF)), 0.0]
    heights[1] = heights[0] * float(rng.uniform(1.35, 1.6))
    rng.shuffle(heights)
    hidden = int(rng.integers(0, 2))
    cab = cabinet_spot(rng)
    ((fx, fy),) = front_slots(rng, 1)
    inside = (cab[0] + float(rng.uniform(-0.01, 0.01)), cab[1] + float(rng.uniform(-0.01, 0.01)))
    spots = [inside, (fx, fy)] if hidden == 0 else [(fx, fy), inside]
    names = [f"{ca} column", f"{cb} column"]
    parts = [table(), cabinet("cabinet", *cab, open_side, COLOURS[cab_colour])]
    objects: list[dict[str, object]] = [cabinet_entry(cab_colour), TABLE_OBJECT]
    for i in range(2):
        parts.append(column(f"column_{i}", *spots[i], heights[i], COLOURS[(ca, cb)[i]]))
        objects.append({"name": f"column_{i}", "category": "column", "display_name": names[i], "graspable": True})
    taller = int(np.argmax(heights))
    # the answer's place by index // 2, so that it is independent of the open side (index % 2)
    options = answer_at([names[1 - taller]], names[taller], index // 2)
    return Draft(
        question=f"Which is taller: the {options[0]} or the {options[1]}?",
        answer=names[taller],
        options=options,
        mjcf=mjcf_document(f"size_{index}", "", "".join(parts)),
        objects=objects,
        targets=["column_0", "column_1"],
        witness=Witness(
            deciding=("column_0", "column_1"),
            hidden=(f"column_{hidden}",),
            route=aside_then_forward(cab, open_side),
            in_view=(f"column_{1 - hidden}", "cabinet"),
        ),
    )


FAMILY = Family(
    slug="size",
    category="Metric Comparison",
    subcategory="Dimensional Size",
    esi=True,
    runner_task="size",
    answer_form="option",
    make=make,
    tier="hard",
)
