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


#: The tutorial's scene (docs/tasks.md): a 30 cm crate on a plane floor, a mug hidden behind it,
#: a can beside it, seen from a camera 0.5 m up; the floor is seen for metres beyond them.
FLOOR_SCENE = """
<mujoco model="floor">
  <worldbody>
    <light pos="0 0 3" dir="0 0 -1" directional="true"/>
    <geom name="floor" type="plane" size="3 3 .1" rgba=".8 .8 .8 1"/>
    <body name="crate" pos="0.5 0 0.15"><geom type="box" size=".04 .15 .15" rgba=".5 .35 .2 1"/></body>
    <body name="mug" pos="0.7 0.05 0.05"><freejoint/><geom type="cylinder" size=".04 .05" rgba=".9 .2 .2 1"/></body>
    <body name="can" pos="0.2 -0.3 0.06"><freejoint/><geom type="cylinder" size=".03 .06" rgba=".2 .4 .9 1"/></body>
  </worldbody>
</mujoco>
"""
FLOOR_REGISTRY = [
    {"name": "crate", "category": "crate"},
    {"name": "mug", "category": "mug", "graspable": True},
    {"name": "can", "category": "can", "graspable": True},
]


def test_a_floor_counts_only_where_something_can_stand_unseen() -> None:
    from pw_ray import Simulator
    from pw_ray.agents import View
    from pw_ray.agents.offline.scene import region, support_of, surface
    from pw_ray.agents.perception import merge, perceive
    from tests.agents.scenes import DEFAULT, question

    camera = CameraPose(pos=(-0.6, 0.0, 0.5), yaw=0.0, pitch=-15.0)
    with Simulator.for_scene(FLOOR_SCENE, FLOOR_REGISTRY, config=DEFAULT, start_camera=camera) as sim:
        route = [View((), sim.reset().observation)]
    q = question("What is hidden behind the crate: a mug or a can?", ["mug", "can"])
    seen = merge(perceive(v.observation) for v in route)
    assert set(seen) == {"crate", "can"}  # the mug is hidden
    box = region(q, route, seen)
    under = support_of(seen["can"], route, seen)
    assert box is not None and under is not None and under.name == ""  # it stands on the floor
    floor = surface(under.level, "", route, seen)  # the floor as far as it is seen
    # the floor is seen to beyond 2.5 m, but the crate's shadow from the camera ends where a line
    # of sight over its top edge (0.3 m, at most 0.55 m from the origin, one voxel around it)
    # reaches the floor
    far = -0.6 + (0.55 + 0.02 + 0.6) * 0.5 / (0.5 - 0.32)
    assert floor.hi[0] > 2.5 and box.hi[0] <= far
    assert Grid.of(box, 0.02).size < Grid.of(Region((*floor.lo, -0.02), (*floor.hi, 0.32)), 0.02).size / 3
    # and the hidden mug's place is in the region
    assert any(lo[0] <= 0.7 <= hi[0] and lo[1] <= 0.05 <= hi[1] and lo[2] <= 0.02 <= hi[2] for lo, hi in box.parts)
