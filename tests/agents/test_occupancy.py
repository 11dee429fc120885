"""The occupancy map: carving from depth, information gain, predicted gain and frontiers."""

from __future__ import annotations

import numpy as np

from pw_ray.agents.offline.occupancy import Grid, OccupancyMap, scan
from pw_ray.agents.offline.policy import frontier_centre, predicted_pose
from pw_ray.agents.offline.scene import Region
from pw_ray.world import CameraPose
from pw_ray.world.actions import Action
from tests.agents.scenes import FRONT, TOP, screen, views

#: the table top behind and in front of a screen at x = 0.15, one object height deep
BEHIND = Region((0.18, -0.15, TOP), (0.4, 0.15, TOP + 0.04))
TABLE = Region((-0.4, -0.3, TOP - 0.02), (0.4, 0.3, TOP + 0.04))
REGISTRY = [{"name": "screen", "category": "screen"}, {"name": "table", "category": "table"}]


def test_a_view_observes_what_it_sees_and_not_what_is_hidden() -> None:
    (start,) = views(screen(0.15), REGISTRY, [FRONT])
    grid = Grid.of(TABLE, 0.02)
    occupancy = OccupancyMap(grid)
    s = scan(start.observation, grid)
    assert occupancy.gain(s) == len(np.unique(np.concatenate([s.free, s.occupied])))
    occupancy.integrate(s)
    assert occupancy.gain(s) == 0  # seeing the same image again tells nothing
    behind = OccupancyMap(Grid.of(BEHIND, 0.02), BEHIND)
    behind.integrate(scan(start.observation, behind.grid))
    assert behind.known()[:, :, :1].mean() < 0.5  # the table right behind the screen is hidden


def test_a_view_from_above_gains_what_the_screen_hid() -> None:
    above = CameraPose.looking_at((0.1, 0.0, 1.4), (0.3, 0.0, TOP))
    start, top = views(screen(0.15), REGISTRY, [FRONT, above])
    occupancy = OccupancyMap(Grid.of(BEHIND, 0.02), BEHIND)
    occupancy.integrate(scan(start.observation, occupancy.grid))
    side = CameraPose.looking_at((-0.7, 0.3, 1.1), (0.1, 0.0, TOP))
    (aside,) = views(screen(0.15), REGISTRY, [side])
    assert occupancy.gain(scan(top.observation, occupancy.grid)) > occupancy.gain(
        scan(aside.observation, occupancy.grid)
    )
    # predicted without rendering, the view from above also sees more of it than the start view
    obs = start.observation
    predicted_above = occupancy.predicted_gain(above.pos, above.yaw, above.pitch, obs.fovy, 4 / 3)
    predicted_start = occupancy.predicted_gain(FRONT.pos, FRONT.yaw, FRONT.pitch, obs.fovy, 4 / 3)
    assert predicted_above > predicted_start
    table = OccupancyMap(Grid.of(TABLE, 0.02), TABLE)
    table.integrate(scan(start.observation, table.grid))
    centre = frontier_centre(table)
    # unobserved space that borders observed free space, e.g. behind the screen and below the view
    assert centre is not None and all(TABLE.lo[i] <= centre[i] <= TABLE.hi[i] for i in range(3))


def test_predicted_poses_follow_the_documented_steps() -> None:
    pose = CameraPose(pos=(0.0, 0.0, 1.0), yaw=90.0, pitch=0.0)
    forward = predicted_pose(pose, Action.parse("move_forward"))
    assert forward is not None and np.allclose(forward.pos, (0.0, 0.25, 1.0))
    up = predicted_pose(pose, Action.parse("move_up"))
    assert up is not None and np.isclose(up.pos[2], 1.25)
    looked = predicted_pose(pose, Action.parse("turn_down"))
    assert looked is not None and looked.pitch == -15.0
    assert predicted_pose(pose, Action.parse("pick_up cube")) is None
