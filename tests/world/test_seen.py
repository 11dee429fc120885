"""The seen set: part of z, grown by every transition from its camera pose, gating physical actions."""

from __future__ import annotations

import msgpack
import numpy as np
import pytest

from pw_ray import Simulator
from pw_ray.config import WorldConfig
from pw_ray.errors import ActionNotExecutable, StateFormatError, StateVersionError
from pw_ray.world.sight import ray_grid

from .test_actions import SEE_YELLOW_BLOCK
from .test_state import _repack


@pytest.fixture(scope="module")
def sim(world_config: WorldConfig):
    with Simulator.for_scene("tabletop", config=world_config) as s:
        yield s


def test_root_sees_what_its_camera_shows_and_no_more() -> None:
    # at the default resolution every ray falls on a pixel of the object it hits
    with Simulator.for_scene("tabletop") as sim:
        root = sim.reset()
        seen = set(sim.decode(root.state).z.seen)
        pixels = root.observation.visible_pixels()
    assert seen <= set(pixels)
    assert "yellow_block" not in seen and "yellow_block" not in pixels  # behind the screen
    # an object covering several grid cells in the image cannot be missed
    cell = (240 / 37) ** 2
    assert {name for name, n in pixels.items() if n >= 4 * cell} <= seen


def test_ray_grid_spacing_is_at_most_the_minimum_apparent_size() -> None:
    dirs = ray_grid(60.0, 4 / 3, 1.8)
    assert len(dirs) == 37 * 50
    rows = dirs.reshape(37, 50, 3)
    centre_gap = np.degrees(np.arccos(np.clip(np.sum(rows[18, 24] * rows[18, 25]), -1, 1)))
    assert centre_gap <= 1.8
    assert np.allclose(np.linalg.norm(dirs, axis=1), 1.0) and np.all(dirs[:, 2] < 0)  # all look ahead


def test_physical_actions_on_unseen_objects_are_not_offered_and_refused(sim: Simulator) -> None:
    root = sim.reset()
    offered = {a.name for a in sim.actions(root.state)}
    assert "pick_up red_cube" in offered and "pick_up yellow_block" not in offered
    assert not any("yellow_block" in name for name in offered)
    with pytest.raises(ActionNotExecutable, match="'yellow_block' has not been seen on this route"):
        sim.step(root.state, "pick_up yellow_block")
    with pytest.raises(ActionNotExecutable, match="'yellow_block' has not been seen"):
        sim.advance(root.state, "push yellow_block left")
    held = sim.step(root.state, "pick_up red_cube")
    with pytest.raises(ActionNotExecutable, match="'yellow_block' has not been seen"):
        sim.step(held.state, "place red_cube on yellow_block")


def test_seen_grows_along_the_route_and_unlocks_actions(sim: Simulator) -> None:
    state = sim.reset().state
    before = set(sim.decode(state).z.seen)
    for name in SEE_YELLOW_BLOCK:
        state = sim.step(state, name).state
        now = set(sim.decode(state).z.seen)
        assert before <= now  # nothing is forgotten when it leaves the view
        before = now
    assert "yellow_block" in before
    assert "pick_up yellow_block" in {a.name for a in sim.actions(state)}


def test_the_slope_must_be_seen_before_putting_something_on_it(world_config: WorldConfig) -> None:
    mjcf = (
        '<mujoco><worldbody><geom type="plane" size="3 3 .1"/>'
        '<body name="ball" pos="0 0 .05"><freejoint/><geom size=".05"/></body>'
        '<body name="ramp"><geom type="box" size=".2 .2 .01" pos="0 0 1" euler="0 -20 0"/></body>'
        "</worldbody></mujoco>"
    )
    registry = [{"name": "ball", "graspable": True}, {"name": "ramp", "slope": True}]
    # looking straight down the x axis at floor level: the ball is in view, the ramp a metre up is not
    from pw_ray.world.camera import CameraPose

    with Simulator.for_scene(
        mjcf, registry, config=world_config, start_camera=CameraPose((-1.0, 0.0, 0.2), 0.0, -10.0)
    ) as sim:
        held = sim.step(sim.reset().state, "pick_up ball")
        assert "ramp" not in sim.decode(held.state).z.seen
        assert "put ball on slope" not in {a.name for a in sim.actions(held.state)}
        with pytest.raises(ActionNotExecutable, match="'ramp' has not been seen"):
            sim.step(held.state, "put ball on slope")


def test_advance_and_step_write_the_same_seen_set(sim: Simulator) -> None:
    state = sim.reset().state
    for name in (*SEE_YELLOW_BLOCK, "pick_up yellow_block", "put back yellow_block"):
        stepped = sim.step(state, name).state
        advanced = sim.advance(state, name).state
        assert stepped == advanced, name
        state = stepped


def test_seen_round_trips_and_is_validated(sim: Simulator) -> None:
    blob = sim.reset().state
    payload = msgpack.unpackb(blob, raw=False)
    ws = sim.decode(blob)
    assert payload["z"]["seen"] == list(ws.z.seen) and ws.encode(sim.scene.fingerprint) == blob
    with pytest.raises(StateFormatError, match="field 'z.seen'.*unicorn"):
        sim.restore(_repack(blob, z={**payload["z"], "seen": ["unicorn"]}))
    with pytest.raises(StateFormatError, match="field 'z.seen': names must be sorted"):
        sim.restore(_repack(blob, z={**payload["z"], "seen": ["tray", "red_cube"]}))
    with pytest.raises(StateFormatError, match="field 'z.seen': expected a list of object names"):
        sim.restore(_repack(blob, z={**payload["z"], "seen": [1]}))
    with pytest.raises(StateFormatError, match="field 'z.seen' is missing"):
        sim.restore(_repack(blob, z={k: v for k, v in payload["z"].items() if k != "seen"}))


def test_version_1_states_without_a_seen_set_are_refused(sim: Simulator) -> None:
    blob = sim.reset().state
    payload = msgpack.unpackb(blob, raw=False)
    old = _repack(blob, version=1, z={k: v for k, v in payload["z"].items() if k != "seen"})
    with pytest.raises(StateVersionError, match="version 1 is not supported"):
        sim.restore(old)


def test_seen_is_part_of_the_world_key(sim: Simulator) -> None:
    # same physics and pose, different knowledge: different worlds (they offer different actions)
    state = sim.reset().state
    payload = msgpack.unpackb(state, raw=False)
    knows_more = _repack(state, z={**payload["z"], "seen": sorted({*payload["z"]["seen"], "yellow_block"})})
    assert sim.world_key(state) != sim.world_key(knows_more)
