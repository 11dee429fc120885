"""What the offline agents keep between the calls of one question: one grid and the routes' maps.

Every call of a question (each verifier ranking, answer and policy step) used to build its own
grid around the region it saw and ray-carve every image of every route into it again, so a
question's cost grew with its route's length at every step and with the size of the scene
(docs/agents.md, "One grid per question"). Here a question has one world-aligned grid that only grows to cover
the regions its calls ask about, with a voxel that coarsens as the grid grows so that it never
holds more than :data:`VOXEL_BUDGET` voxels; an image is carved into a grid once (the scans are
cached per image); and a route's map is its parent route's map plus one image, kept for the
routes used most recently (:data:`MAPS_KEPT`), so a candidate's gain is counted against its
parent's map without rebuilding it. The memory lives as long as the question object, which
the search holds for one solve.
"""

from __future__ import annotations

import weakref
from collections import OrderedDict
from collections.abc import Sequence

import numpy as np

from pw_ray.agents.base import Question, View
from pw_ray.agents.offline.calibration import CALIBRATION, Calibration
from pw_ray.agents.offline.occupancy import Grid, OccupancyMap, scan
from pw_ray.agents.offline.scene import Region
from pw_ray.world.observation import Observation

#: Voxels a question's grid may hold: 2^18 (a 64-voxel cube). Projecting that many voxels
#: into a 320x240 image takes about 5 ms on one core, which keeps a candidate's whole
#: ranking inside the 25 ms the offline verifier is allowed; a built-in tabletop's region at
#: the 2 cm voxel (1.2 m x 0.8 m x 0.3 m, about 36,000 voxels) is well inside it, so only
#: regions of a room's size coarsen their voxel.
VOXEL_BUDGET = 2**18

#: Route maps kept per question: at the budget a map is 2^18 log-odds and flags (about 2.4 MB),
#: so 32 of them bound a question's maps at about 75 MB; a search step offers candidates of at
#: most a few kept routes (the width schedule's K, or the verifier's choice), each reused by the
#: next step's children.
MAPS_KEPT = 32

#: Grid bounds snap outward to this many voxels, so a region that grows a little (a surface's
#: extent seen from one more view) stays inside the grid it had.
BRICK = 8


def budgeted(lo: np.ndarray, hi: np.ndarray, cal: Calibration = CALIBRATION) -> Grid:
    """The world-aligned grid covering ``lo``..``hi`` (snapped to :data:`BRICK` voxels) at the
    finest voxel -- ``cal.voxel`` times a power of two, so grids nest -- within the budget."""
    voxel = cal.voxel
    while True:
        step = voxel * BRICK
        a, b = np.floor(lo / step) * step, np.ceil(hi / step) * step
        grid = Grid.of(Region(_triple(a), _triple(b)), voxel)
        if grid.size <= VOXEL_BUDGET:
            return grid
        voxel *= 2


def _triple(a: np.ndarray) -> tuple[float, float, float]:
    return (float(a[0]), float(a[1]), float(a[2]))


class QuestionMemory:
    """One question's grid, masks and route maps."""

    def __init__(self, cal: Calibration) -> None:
        self.cal = cal
        self.grid: Grid | None = None
        self._maps: OrderedDict[tuple[Observation, ...], OccupancyMap] = OrderedDict()
        self._masks: OrderedDict[Region, np.ndarray] = OrderedDict()

    def grid_for(self, box: Region) -> Grid:
        """The question's grid, grown (and its maps dropped) when ``box`` is not inside it."""
        lo, hi = np.asarray(box.lo, dtype=float), np.asarray(box.hi, dtype=float)
        g = self.grid
        if g is not None and np.all(lo >= g.world_lo - 1e-9) and np.all(hi <= g.world_hi + 1e-9):
            return g
        if g is not None:
            lo, hi = np.minimum(lo, g.world_lo), np.maximum(hi, g.world_hi)
        self.grid = budgeted(lo, hi, self.cal)
        self._maps.clear()
        self._masks.clear()
        return self.grid

    def mask(self, grid: Grid, box: Region) -> np.ndarray:
        cached = self._masks.get(box)
        if cached is None:
            cached = self._masks[box] = grid.mask(box)
            if len(self._masks) > MAPS_KEPT:
                self._masks.popitem(last=False)
        return cached

    def route_map(self, route: Sequence[View], box: Region) -> OccupancyMap:
        """The map of everything ``route`` saw, counting gains over ``box``."""
        grid = self.grid_for(box)
        key = tuple(v.observation for v in route)
        occupancy = self._maps.get(key)
        if occupancy is None:
            start = len(key) - 1
            while start > 0 and key[:start] not in self._maps:
                start -= 1
            occupancy = self._maps[key[:start]].copy() if start > 0 else OccupancyMap(grid)
            for obs in key[start:]:
                occupancy.integrate(scan(obs, grid, self.cal))
            self._maps[key] = occupancy
            while len(self._maps) > MAPS_KEPT:
                self._maps.popitem(last=False)
        self._maps.move_to_end(key)
        return occupancy.over(self.mask(grid, box))


_MEMORY: dict[int, QuestionMemory] = {}


def memory_of(question: Question, cal: Calibration = CALIBRATION) -> QuestionMemory:
    """``question``'s memory, made on first use and dropped with the question object."""
    key = id(question)
    found = _MEMORY.get(key)
    if found is None or found.cal != cal:
        found = _MEMORY[key] = QuestionMemory(cal)
        weakref.finalize(question, _MEMORY.pop, key, None)
    return found
