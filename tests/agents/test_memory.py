"""A question's memory: one grid that only grows within the voxel budget, and route maps built
incrementally that hold exactly what a map rebuilt from every image holds."""

from __future__ import annotations

import gc
import math

import numpy as np

from pw_ray.agents.offline import memory as memory_module
from pw_ray.agents.offline.calibration import CALIBRATION
from pw_ray.agents.offline.memory import MAPS_KEPT, VOXEL_BUDGET, budgeted, memory_of
from pw_ray.agents.offline.occupancy import OccupancyMap, scan
from pw_ray.agents.offline.scene import Region
from tests.agents.scenes import ABOVE, FRONT, SIDE, TOP, question, screen, views

REGISTRY = [{"name": "screen", "category": "screen"}, {"name": "table", "category": "table"}]
TABLE = Region((-0.4, -0.3, TOP - 0.02), (0.4, 0.3, TOP + 0.04))
BEHIND = Region((0.18, -0.15, TOP), (0.4, 0.15, TOP + 0.04))


def _question() -> object:
    return question("What is behind the screen: a cube or a ball?", ["cube", "ball"])


def test_an_incremental_route_map_holds_what_a_rebuilt_one_holds() -> None:
    start, side, above = views(screen(0.15), REGISTRY, [FRONT, SIDE, ABOVE])
    mem = memory_of(_question())  # type: ignore[arg-type]
    # the parent's map first, then the child's: the child's is the parent's plus one image
    mem.route_map([start, side], TABLE)
    child = mem.route_map([start, side, above], TABLE)
    rebuilt = OccupancyMap(child.grid)
    for v in (start, side, above):
        rebuilt.integrate(scan(v.observation, child.grid))
    assert np.array_equal(child.logodds, rebuilt.logodds)
    assert np.array_equal(child.observed, rebuilt.observed)
    # the parent's map was not changed by building the child's from it
    parent = mem.route_map([start, side], TABLE)
    assert parent.coverage() < child.coverage()
    # a map counts over the region it is asked for, on the same evidence
    behind = mem.route_map([start, side, above], BEHIND)
    assert behind.grid == child.grid and behind.coverage() < child.coverage()


def test_the_grid_only_grows_and_keeps_its_voxel_within_the_budget() -> None:
    mem = memory_of(_question())  # type: ignore[arg-type]
    first = mem.grid_for(BEHIND)
    assert first.voxel == CALIBRATION.voxel
    assert mem.grid_for(BEHIND) is first  # a region inside the grid keeps it
    table = mem.grid_for(TABLE)
    assert np.all(table.world_lo <= np.asarray(BEHIND.lo)) and np.all(table.world_hi >= np.asarray(TABLE.hi))
    room = mem.grid_for(Region((-5.0, -5.0, 0.0), (5.0, 5.0, 0.3)))
    assert room.size <= VOXEL_BUDGET
    steps = math.log2(room.voxel / CALIBRATION.voxel)
    assert steps >= 1 and steps == round(steps)  # coarser by a power of two: grids nest
    assert np.all(room.world_lo <= table.world_lo) and np.all(room.world_hi >= table.world_hi)


def test_a_budgeted_grid_is_the_finest_that_fits() -> None:
    lo, hi = np.array([-5.0, -5.0, 0.0]), np.array([5.0, 5.0, 0.3])
    grid = budgeted(lo, hi)
    assert grid.size <= VOXEL_BUDGET
    finer = budgeted(lo, hi, CALIBRATION.__class__(voxel=grid.voxel / 2))
    assert finer.voxel == grid.voxel  # half the voxel would not fit: it coarsens back


def test_maps_are_kept_for_the_routes_used_last_and_dropped_with_the_question() -> None:
    start, side, above = views(screen(0.15), REGISTRY, [FRONT, SIDE, ABOVE])
    q = _question()
    mem = memory_of(q)  # type: ignore[arg-type]
    routes = [[start, *[side, above][: i % 2 + 1]] * (1 + i // 2) for i in range(MAPS_KEPT + 4)]
    for r in routes:
        mem.route_map(r, TABLE)
    assert len(mem._maps) == MAPS_KEPT
    assert memory_of(q) is mem  # type: ignore[arg-type]
    key = id(q)
    del q, mem
    gc.collect()
    assert key not in memory_module._MEMORY
