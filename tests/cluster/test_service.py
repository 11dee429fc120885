"""The world service on real simulators: transitions, observations by need, replay modes."""

from __future__ import annotations

import asyncio
import pickle
from dataclasses import replace

import mujoco
import numpy as np
import pytest

from pw_ray import load_tasks
from pw_ray.agents import build_agents
from pw_ray.cluster.local import LocalWorld
from pw_ray.config import RenderConfig, SearchConfig, WorldConfig
from pw_ray.search.parallel_world import ParallelWorldSearch
from pw_ray.world import Simulator
from pw_ray.world.imaging import decode_image
from pw_ray.world.observation import Needs

WORLD = WorldConfig(render=RenderConfig(width=96, height=72))
TASK = load_tasks("builtin:mini").by_id("occlusion-000")


@pytest.fixture(scope="module")
def sim():  # type: ignore[no-untyped-def]
    with Simulator.for_task(TASK, WORLD) as s:
        yield s


def test_a_transition_carries_its_key_and_actions_as_a_fresh_decode_would(sim: Simulator) -> None:
    node = sim.reset()
    for i in range(4):
        assert node.key == sim.world_key(node.state)
        assert node.actions == tuple(sim.actions(node.state))
        child = sim.step(node.state, node.actions[(3 * i) % len(node.actions)])
        probe = sim.advance(node.state, child.action)  # type: ignore[arg-type]
        assert (probe.state, probe.key, probe.actions, probe.observation) == (
            child.state,
            child.key,
            child.actions,
            None,
        )
        node = child


def test_vlm_needs_ship_one_jpeg_and_no_arrays(sim: Simulator) -> None:
    root = sim.reset()
    vlm = sim.step(root.state, "turn_left", Needs(channels=(), image="jpeg", quality=80))
    full = sim.step(root.state, "turn_left")
    obs = vlm.observation
    assert obs is not None and full.observation is not None
    assert obs.pixels is None and obs.depth is None and obs.segmentation is None
    assert obs.image is not None and obs.image.media_type == "image/jpeg"
    assert decode_image(obs.image.data).shape == full.observation.rgb.shape
    assert len(pickle.dumps(vlm)) < len(pickle.dumps(full)) / 10


def test_render_passes_follow_the_channels_asked_for(sim: Simulator) -> None:
    """rgb alone is one pass; rgb and depth come from one pass, and segmentation (which also
    marks the sky for depth) is the only second pass."""
    root = sim.reset()
    for needs, passes in (
        (Needs(channels=(), image="jpeg"), 1),
        (Needs(channels=("rgb",)), 1),
        (Needs(channels=("rgb", "depth", "segmentation")), 2),
    ):
        before = sim.render_passes
        sim.step(root.state, "turn_left", replace(needs, frames=False))
        assert sim.render_passes - before == passes, needs


def test_one_pass_depth_is_the_depth_mode_of_mujocos_renderer(sim: Simulator) -> None:
    root = sim.reset()
    obs = root.observation
    assert obs is not None and obs.depth is not None
    sim.restore(root.state)
    renderer = mujoco.Renderer(sim.model, height=72, width=96)
    try:
        renderer.update_scene(sim.data, camera=sim.scene.camera_id)
        renderer.enable_depth_rendering()
        reference = renderer.render()
        renderer.enable_segmentation_rendering()
        ids = renderer.render()
    finally:
        renderer.close()
    assert np.array_equal(obs.depth, reference)
    geom = ids[..., 1] == int(mujoco.mjtObj.mjOBJ_GEOM)
    labels = np.zeros(ids.shape[:2], np.uint16)
    labels[geom] = sim.scene.geom_label[ids[..., 0][geom]]
    assert np.array_equal(obs.segmentation, labels)


def test_replay_modes_decide_alike_on_a_real_world() -> None:
    agents = build_agents("offline")
    decisions = {}
    for mode in ("always", "verify", "trust"):
        world = LocalWorld(TASK, WORLD, agents.needs)
        try:
            cfg = SearchConfig(max_steps=2, replay=mode)  # type: ignore[arg-type]
            result = asyncio.run(ParallelWorldSearch(cfg, agents).solve(TASK, world))
        finally:
            asyncio.run(world.close())
        assert result.replay_faults == []
        decisions[mode] = result.decisions()
    assert decisions["always"] == decisions["verify"] == decisions["trust"]


def test_the_driver_owns_the_arrays_it_keeps() -> None:
    from pw_ray.cluster.world import _owned

    with Simulator.for_scene("tabletop", config=WORLD) as sim:
        # a physical child, so it has frames, the last being its observation
        child = pickle.loads(pickle.dumps(sim.step(sim.reset().state, "pick_up red_cube"), protocol=5))
        vlm = sim.step(sim.reset().state, "turn_left", Needs(channels=(), image="jpeg"))
    owned = _owned(child)
    assert owned.observation is not None and child.observation is not None
    assert owned.frames[-1] is owned.observation  # the last frame is still the observation itself
    for a, b in (
        (owned.observation.depth, child.observation.depth),
        (owned.observation.pixels, child.observation.pixels),
    ):
        assert a is not None and b is not None
        assert np.array_equal(a, b) and not np.shares_memory(a, b)
    assert _owned(vlm) is vlm  # only bytes: nothing to copy
