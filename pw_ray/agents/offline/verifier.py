"""The offline verifier: candidates ranked by information gain over the question's region.

A candidate's gain is the number of voxels of the region its image changes in its route's
occupancy map, and candidates rank by their route's accumulated gain (the receding-horizon
next-best-view planner's score), every one counted over the same region; a measurement's routes
that have seen every named object rank first, and for a question only an interaction answers,
candidates that try an option their route has not. Ties keep the candidates' order. The rules
and their reasons are in docs/agents.md ("Verifier").
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from pw_ray.agents.base import Candidate, Question, Selection, View
from pw_ray.agents.offline._thread import measure
from pw_ray.agents.offline.calibration import CALIBRATION, Calibration
from pw_ray.agents.offline.kinds import MEASURED_NAMES, classify, needs_interaction
from pw_ray.agents.offline.memory import memory_of
from pw_ray.agents.offline.occupancy import OccupancyMap, scan
from pw_ray.agents.offline.scene import Region, by_option, region, subjects
from pw_ray.agents.perception import merge, perceive
from pw_ray.world.actions import Kind
from pw_ray.world.observation import Observation

#: The share of the best candidate's score a candidate needs to be kept when the verifier
#: chooses how many to keep. The score counts voxels newly observed, a coverage function
#: (monotone and submodular), for which greedy selection -- the next-best-view planner this
#: verifier follows -- is guaranteed only 1 - 1/e of the optimum (Nemhauser, Wolsey and Fisher,
#: 1978): candidates within that factor of the best are ones the greedy score cannot rank
#: apart from it with any guarantee, so all of them are kept, and the rest are not.
GAIN_RATIO = 1 - 1 / math.e


def route_map(
    question: Question, route: Sequence[View], cal: Calibration = CALIBRATION, box: Region | None = None
) -> OccupancyMap | None:
    """The occupancy map of the question's region as ``route`` has seen it (``None``: no region
    yet). ``box``: count over this region instead of the one ``route`` shows."""
    if box is None:
        box = region(question, route, merge(perceive(v.observation) for v in route), cal)
        if box is None:
            return None
    return memory_of(question, cal).route_map(route, box)


def shared_region(
    question: Question, history: Sequence[View], candidates: Sequence[Candidate], cal: Calibration = CALIBRATION
) -> Region | None:
    """The question's region from every view on offer: the history, each candidate's route and
    each candidate's own view (each image once)."""
    views = {id(v.observation): v for v in [*history, *(v for c in candidates for v in (*c.route, c.view))]}
    everything = list(views.values())
    return region(question, everything, merge(perceive(v.observation) for v in everything), cal)


def _new_trial(question: Question, route: Sequence[View], view: View) -> bool:
    """Whether ``view`` is the outcome of putting an object the options name on the slope,
    which ``route`` has not tried yet."""
    put = view.last_action
    if put is None or put.kind is not Kind.PUT_ON_SLOPE or any(v.last_action == put for v in route):
        return False
    seen = merge(perceive(v.observation) for v in [*route, view])
    return any(p.name == put.obj for option in question.option_texts for p in by_option(seen, option))


def _changed(route: Sequence[View], after: Observation, occupancy: OccupancyMap, cal: Calibration) -> int:
    """Voxels of the region where the world itself changed into something the map does not hold.

    Seen from the very pose of images on the route, an image that differs from them shows
    things that moved (the rays are identical, so no quantisation differs). A voxel counts when
    the candidate's image shows it otherwise than the map does: an object taken away or put
    somewhere new, but not one put back where the map still has it. From a new pose nothing can
    be said beyond the map's gain."""
    same = [v.observation for v in route if v.observation.camera == after.camera]
    if not same:
        return 0
    now = scan(after, occupancy.grid, cal)
    moved = min(
        (np.setxor1d(scan(o, occupancy.grid, cal).occupied, now.occupied, assume_unique=True) for o in same),
        key=len,
    )
    moved = moved[occupancy.region[moved]]
    shown = np.isin(moved, now.occupied)
    seen_free = np.isin(moved, now.free)
    held = occupancy.observed[moved] & (occupancy.logodds[moved] > 0)
    return int(np.count_nonzero((shown & ~held) | (seen_free & held)))


class _Score(NamedTuple):
    """A candidate's place in the ranking (the fields in sort order, best first) and its gain."""

    trial: bool
    """Not a new trial on the slope (``False`` sorts first)."""
    lacking: bool
    """A measurement whose route has not seen every object it names."""
    negated: int
    """Minus the route's accumulated gain (coverage plus this candidate's gain)."""
    offered: int
    """Its place on offer: ties keep the offered order."""
    cid: str
    gain: int
    """The voxels of the region this candidate's image adds to its route's map."""


class OfflineVerifier:
    """Ranks candidates by the voxels of the question's region their image newly observes."""

    def __init__(self, calibration: Calibration = CALIBRATION) -> None:
        self.calibration = calibration

    async def rank(self, question: Question, history: Sequence[View], candidates: Sequence[Candidate]) -> list[str]:
        return await measure(self.rank_sync, question, history, candidates)

    async def select(
        self, question: Question, history: Sequence[View], candidates: Sequence[Candidate], *, keep: int | None
    ) -> Selection:
        return await measure(self.select_sync, question, history, candidates, keep)

    def rank_sync(self, question: Question, history: Sequence[View], candidates: Sequence[Candidate]) -> list[str]:
        return [s.cid for s in self._scored(question, history, candidates)]

    def select_sync(
        self, question: Question, history: Sequence[View], candidates: Sequence[Candidate], keep: int | None
    ) -> Selection:
        """Told ``keep``, the ranking's first ``keep``. Untold, in the ranking's order, every
        candidate of the best one's class (a new trial; every named object seen) whose own gain
        (the voxels it adds to its route's map) is at least :data:`GAIN_RATIO` of the largest
        gain in that class; the best alone when none adds anything (no view tells them apart)."""
        scored = self._scored(question, history, candidates)
        if keep is not None or not scored:
            return Selection(tuple(s.cid for s in scored[:keep]))
        best = scored[0]
        peers = [s for s in scored if (s.trial, s.lacking) == (best.trial, best.lacking)]
        most = max(s.gain for s in peers)
        if most <= 0:
            return Selection((best.cid,))
        return Selection(tuple(s.cid for s in peers if s.gain >= GAIN_RATIO * most))

    def _scored(self, question: Question, history: Sequence[View], candidates: Sequence[Candidate]) -> list[_Score]:
        """Every candidate's score, best first."""
        cal = self.calibration
        box = shared_region(question, history, candidates, cal)
        # where only what objects do answers the question, empty space seen is no evidence
        kind = classify(question)
        interaction, measurement = needs_interaction(kind), kind in MEASURED_NAMES
        scored = []
        for index, cand in enumerate(candidates):
            route = list(cand.route) or list(history)
            score = gain = 0
            if box is not None:  # nothing seen anywhere yet: no candidate shows more than another
                occupancy = memory_of(question, cal).route_map(route, box)
                now = scan(cand.view.observation, occupancy.grid, cal)
                gain = occupancy.gain(now, surfaces=interaction) + _changed(
                    route, cand.view.observation, occupancy, cal
                )
                score = occupancy.coverage(surfaces=interaction) + gain
            trial = interaction and _new_trial(question, route, cand.view)
            # a measurement is answered only once every object it names has been seen
            lacking = (
                measurement
                and subjects(question, merge(perceive(v.observation) for v in [*route, cand.view]), cal) is None
            )
            scored.append(_Score(not trial, lacking, -score, index, cand.id, gain))
        return sorted(scored)
