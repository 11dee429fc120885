"""ξ = (s, z, p, ω) round-trips exactly; bad blobs get errors naming the field."""

from __future__ import annotations

import msgpack
import numpy as np
import pytest

from pw_ray import Simulator
from pw_ray.config import WorldConfig
from pw_ray.errors import StateFormatError, StateMismatchError, StateVersionError
from pw_ray.world.state import SIGNATURE_NAMES


@pytest.fixture(scope="module")
def sim(world_config: WorldConfig):
    with Simulator.for_scene("tabletop", config=world_config) as s:
        yield s


def _repack(blob: bytes, **changes: object) -> bytes:
    payload = msgpack.unpackb(blob, raw=False)
    payload.update(changes)
    return msgpack.packb(payload, use_bin_type=True)


def test_every_component_round_trips(sim: Simulator) -> None:
    root = sim.reset()
    moved = sim.step(root.state, "turn_left")
    held = sim.step(moved.state, "pick_up red_cube")
    ws = sim.decode(held.state)
    # z: the held object and its pick-up pose
    assert ws.z.held == "red_cube"
    assert ws.z.home is not None and len(ws.z.home) == 7
    # p: the camera pose after the turn
    assert ws.p.yaw == 15.0 and ws.p.pitch == sim.scene.start_camera.pitch
    # ω: every registry object, matching the step's info
    assert set(ws.omega) == set(sim.scene.objects)
    for name, obj in held.info.objects.items():
        assert ws.omega[name][:3] == obj.pos
    # s: restoring and re-encoding gives the same bytes
    again = sim.restore(held.state)
    assert np.array_equal(again.s, ws.s)
    assert again.encode(sim.scene.fingerprint) == held.state


def test_state_is_small_and_names_its_signature(sim: Simulator) -> None:
    blob = sim.reset().state
    payload = msgpack.unpackb(blob, raw=False)
    assert payload["signature"] == list(SIGNATURE_NAMES)
    assert "mjSTATE_WARMSTART" in payload["signature"]
    assert len(blob) < 8192  # a state vector, never a pickled MjData (~200 KB)


def test_truncated_blob(sim: Simulator) -> None:
    blob = sim.reset().state
    with pytest.raises(StateFormatError, match="truncated"):
        sim.restore(blob[: len(blob) // 2])


def test_not_a_state(sim: Simulator) -> None:
    with pytest.raises(StateFormatError, match="'format'"):
        sim.restore(msgpack.packb({"hello": 1}))
    with pytest.raises(StateFormatError, match="must be bytes"):
        sim.restore("not bytes")  # type: ignore[arg-type]


def test_unsupported_version(sim: Simulator) -> None:
    with pytest.raises(StateVersionError, match="version 99"):
        sim.restore(_repack(sim.reset().state, version=99))


def test_state_from_another_model(sim: Simulator, world_config: WorldConfig) -> None:
    other = Simulator.for_scene(
        '<mujoco><worldbody><body name="b" pos="0 0 .1"><freejoint/><geom size=".05"/></body></worldbody></mujoco>',
        [{"name": "b"}],
        config=world_config,
    )
    with other, pytest.raises(StateMismatchError, match="field 'model'"):
        sim.restore(other.reset().state)


def test_other_mujoco_build_and_signature(sim: Simulator) -> None:
    blob = sim.reset().state
    with pytest.raises(StateMismatchError, match="field 'mujoco'"):
        sim.restore(_repack(blob, mujoco="0.0.1"))
    with pytest.raises(StateMismatchError, match="field 'signature'"):
        sim.restore(_repack(blob, signature=["mjSTATE_QPOS"]))


def test_wrong_length_and_bad_fields(sim: Simulator) -> None:
    blob = sim.reset().state
    payload = msgpack.unpackb(blob, raw=False)
    with pytest.raises(StateFormatError, match="field 's'"):
        sim.restore(_repack(blob, s=payload["s"][:-8]))
    with pytest.raises(StateFormatError, match="field 'z.held'"):
        sim.restore(_repack(blob, z={**payload["z"], "held": "unicorn"}))
    with pytest.raises(StateFormatError, match="field 'p'"):
        sim.restore(_repack(blob, p={"pos": [1, 2]}))
    with pytest.raises(StateFormatError, match="field 'omega' is missing"):
        sim.restore(msgpack.packb({k: v for k, v in payload.items() if k != "omega"}))
