"""Restore + same action = identical child, bit for bit, in this process and in others."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from pw_ray import Simulator
from pw_ray.config import WorldConfig

# One camera move and a chain of physical actions that makes the physics work hard.
SEQUENCE = ["turn_left", "push red_cube left", "pick_up green_ball", "put green_ball on slope", "move_forward"]


def rollout(config: WorldConfig) -> list[tuple[bytes, bytes]]:
    with Simulator.for_scene("tabletop", config=config) as sim:
        state = sim.reset().state
        out = []
        for name in SEQUENCE:
            child = sim.step(state, name)
            out.append((child.state, child.observation.rgb.tobytes()))
            state = child.state
        return out


def test_same_parent_and_action_give_identical_children(world_config: WorldConfig) -> None:
    with Simulator.for_scene("tabletop", config=world_config) as sim:
        root = sim.reset()
        for action in sim.actions(root.state):
            a = sim.step(root.state, action)
            b = sim.step(root.state, action)
            assert a.state == b.state, action.name
            assert np.array_equal(a.observation.rgb, b.observation.rgb), action.name


def test_two_simulators_in_one_process_agree(world_config: WorldConfig) -> None:
    assert rollout(world_config) == rollout(world_config)


def test_restore_then_render_equals_original_render(world_config: WorldConfig) -> None:
    with Simulator.for_scene("tabletop", config=world_config) as sim:
        state = sim.reset().state
        for name in SEQUENCE:
            child = sim.step(state, name)
            # interleave unrelated work so the renderer and MjData hold something else
            sim.step(sim.reset().state, "turn_right")
            again = sim.observe(child.state)
            assert np.array_equal(again.rgb, child.observation.rgb), name
            assert again.depth is not None and child.observation.depth is not None
            assert np.array_equal(again.depth, child.observation.depth), name
            assert again.segmentation is not None and child.observation.segmentation is not None
            assert np.array_equal(again.segmentation, child.observation.segmentation), name
            state = child.state


SCRIPT = textwrap.dedent(
    """
    import hashlib, json, sys
    from pw_ray import Simulator
    from pw_ray.config import RenderConfig, WorldConfig
    cfg = WorldConfig(render=RenderConfig(width=96, height=72))
    seq = json.loads(sys.argv[1])
    with Simulator.for_scene("tabletop", config=cfg) as sim:
        state = sim.reset().state
        out = []
        for name in seq:
            child = sim.step(state, name)
            out.append([hashlib.sha256(child.state).hexdigest(), hashlib.sha256(child.observation.rgb.tobytes()).hexdigest()])
            state = child.state
    print(json.dumps(out))
    """
)


def _digests(pairs: list[tuple[bytes, bytes]]) -> list[list[str]]:
    import hashlib

    return [[hashlib.sha256(s).hexdigest(), hashlib.sha256(r).hexdigest()] for s, r in pairs]


def test_a_second_process_produces_identical_bytes(world_config: WorldConfig) -> None:
    done = subprocess.run(
        [sys.executable, "-c", SCRIPT, json.dumps(SEQUENCE)], capture_output=True, text=True, timeout=120, check=True
    )
    assert json.loads(done.stdout.strip().splitlines()[-1]) == _digests(rollout(world_config))


@pytest.mark.ray
def test_a_ray_worker_produces_identical_bytes(ray_cluster: object, world_config: WorldConfig) -> None:
    import ray

    @ray.remote(num_cpus=1)
    def remote_rollout(config: WorldConfig) -> list[tuple[bytes, bytes]]:
        return rollout(config)

    assert ray.get(remote_rollout.remote(world_config), timeout=120) == rollout(world_config)
