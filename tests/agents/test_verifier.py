"""The offline verifier's ranking on small hand-built scenes."""

from __future__ import annotations

from pw_ray.agents import Candidate, OfflineVerifier
from pw_ray.agents.offline.occupancy import scan
from pw_ray.agents.offline.scene import subjects
from pw_ray.agents.offline.verifier import route_map, shared_region
from pw_ray.agents.perception import merge, perceive
from pw_ray.world import CameraPose
from tests.agents.scenes import ABOVE, BLUE, COLUMNS, FRONT, RED, TALLER, TOP, body, screen, views

REGISTRY = [*COLUMNS, {"name": "screen", "category": "screen"}]


def test_a_measurement_route_that_has_seen_every_named_object_ranks_first() -> None:
    """A branch that looked all round the big blue column has observed more of the region than
    one that looked over the screen once, but only the second has seen the red column, without
    which the height question has no answer."""
    world = screen(0.15, height=0.14) + body("short", (0.02, 0.02, 0.03), RED, 0.3, 0.0)
    world += body("tall", (0.05, 0.05, 0.1), BLUE, -0.1, 0.3)
    around = [CameraPose.looking_at(pos, (-0.1, 0.3, TOP + 0.1)) for pos in ((-0.5, 0.6, 1.0), (0.3, 0.7, 1.0))]
    last = CameraPose.looking_at((-0.6, 0.1, 1.1), (-0.1, 0.3, TOP + 0.1))
    start, first, second, third, over = views(world, REGISTRY, [FRONT, *around, last, ABOVE])
    circling = Candidate("circling", third, (start, first, second))
    looking_over = Candidate("looking over", over, (start,))
    candidates = [circling, looking_over]
    box = shared_region(TALLER, [start], candidates)
    scores, complete = {}, {}
    for cand in candidates:
        occupancy = route_map(TALLER, list(cand.route), box=box)
        assert occupancy is not None
        scores[cand.id] = occupancy.coverage() + occupancy.gain(scan(cand.view.observation, occupancy.grid))
        seen = merge(perceive(v.observation) for v in [*cand.route, cand.view])
        complete[cand.id] = subjects(TALLER, seen) is not None
    assert scores["circling"] > scores["looking over"]  # by accumulated gain alone it would lead
    assert complete == {"circling": False, "looking over": True}
    assert OfflineVerifier().rank_sync(TALLER, [start], candidates)[0] == "looking over"
