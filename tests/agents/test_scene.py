"""The question's region: where its evidence can be, from what the images show."""

from __future__ import annotations

import numpy as np

from pw_ray.agents.offline.scene import Region, region, subjects
from pw_ray.agents.perception import Percept, merge, perceive
from tests.agents.scenes import BLUE, COLUMNS, FRONT, RED, TALLER, TOP, body, screen, views


def _region_of(world: str, registry: list[dict[str, object]]) -> tuple[dict[str, Percept], Region | None]:
    route = views(world, registry, [FRONT])
    seen = merge(perceive(v.observation) for v in route)
    return seen, region(TALLER, route, seen)


def test_a_measurement_with_every_named_object_seen_counts_only_where_they_can_be() -> None:
    world = body("short", (0.02, 0.02, 0.04), RED, 0.0, -0.15) + body("tall", (0.02, 0.02, 0.065), BLUE, 0.0, 0.15)
    seen, box = _region_of(world, COLUMNS)
    measured = subjects(TALLER, seen)
    assert measured is not None and [p.name for p in measured] == ["short", "tall"]
    assert box is not None and len(box.parts) == 2  # the two columns, not the table's top
    for (lo, hi), p in zip(box.parts, measured, strict=True):
        assert np.all(np.asarray(lo) <= p.lo) and np.all(np.asarray(hi) >= p.hi)
        assert lo[2] <= TOP and hi[2] - lo[2] < 2 * (p.hi[2] - TOP)  # from the table's level up


def test_a_measurement_with_an_option_unseen_searches_the_surfaces() -> None:
    # the red column stands behind a screen: it may be anywhere on the table, so the table's
    # layer is part of the region
    world = screen(0.15, height=0.14) + body("short", (0.02, 0.02, 0.04), RED, 0.3, 0.0)
    world += body("tall", (0.02, 0.02, 0.065), BLUE, 0.0, 0.25)
    seen, box = _region_of(world, [*COLUMNS, {"name": "screen", "category": "screen"}])
    assert "short" not in seen and subjects(TALLER, seen) is None
    assert box is not None and box.hi[0] - box.lo[0] > 0.5  # the table, not just the blue column


def test_a_top_cut_off_by_a_shelf_leaves_the_space_up_to_the_shelf_in_the_region() -> None:
    # a 10 cm column under a shelf 11 cm up, seen from the front and above: the shelf's top face
    # hides the column's top, which may reach as high as the shelf
    shelf = (
        f'<body name="shelf"><geom type="box" size=".08 .15 .005" pos="-.1 0 {TOP + 0.11}" rgba=".5 .5 .5 1"/></body>'
    )
    world = shelf + body("tall", (0.025, 0.025, 0.05), BLUE, -0.1, 0.0)
    world += body("short", (0.02, 0.02, 0.045), RED, -0.1, 0.25)
    seen, box = _region_of(world, [*COLUMNS, {"name": "shelf", "category": "shelf"}])
    tall = seen["tall"]
    assert not tall.top_seen and tall.hi[2] < TOP + 0.09  # only part of it was seen
    assert tall.cover is not None and TOP + 0.1 <= tall.cover <= TOP + 0.12  # the shelf's height
    assert seen["short"].cover is None  # in plain view
    assert box is not None
    part = next(b for b in box.parts if b[0][1] < 0.0 < b[1][1])  # the blue column's
    assert part[1][2] >= TOP + 0.10  # its true top is inside
