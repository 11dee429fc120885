"""Scene loading: errors name what and where, the rig is injected, fingerprints are stable."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import mujoco
import numpy as np
import pytest

from pw_ray import Simulator
from pw_ray.config import WorldConfig
from pw_ray.errors import MJCFError, SceneError, UnknownObjectError
from pw_ray.world import CameraPose, builtin_scene, load_scene
from pw_ray.world.scene import RIG_BODY, RIG_CAMERA, build_scene

BALL = """<mujoco><worldbody><light pos="0 0 3"/><geom type="plane" size="2 2 .1"/>
<body name="ball" pos="0 0 .1"><freejoint/><geom type="sphere" size=".05" rgba="1 0 0 1"/></body>
</worldbody></mujoco>"""


def test_invalid_mjcf_carries_the_parser_message() -> None:
    with pytest.raises(MJCFError, match=r"broken\.xml: invalid MJCF.*bogus"):
        load_scene("<mujoco><worldbody><geom type='bogus'/></worldbody></mujoco>", name="broken.xml")


def test_mjcf_file_and_missing_file(tmp_path: Path) -> None:
    path = tmp_path / "ball.xml"
    path.write_text(BALL)
    scene = load_scene(path, [{"name": "ball", "graspable": True}])
    assert scene.objects["ball"].movable
    with pytest.raises(MJCFError, match="nope.xml"):
        load_scene(tmp_path / "nope.xml")


def test_registry_errors_name_object_and_body() -> None:
    with pytest.raises(UnknownObjectError, match="'cup' names body 'mug'"):
        load_scene(BALL, [{"name": "cup", "body": "mug"}], name="s")
    with pytest.raises(SceneError, match="entry 0: name"):
        load_scene(BALL, [{"name": "has space"}], name="s")
    with pytest.raises(SceneError, match="unknown_flag"):
        load_scene(BALL, [{"name": "ball", "unknown_flag": True}], name="s")
    floor_only = BALL.replace("<freejoint/>", "")
    with pytest.raises(SceneError, match="no free joint"):
        load_scene(floor_only, [{"name": "ball", "graspable": True}], name="s")


def test_rig_is_injected_and_carries_the_start_pose() -> None:
    pose = CameraPose(pos=(-1.0, 0.0, 0.5), yaw=0.0, pitch=-10.0)
    scene = load_scene(BALL, [{"name": "ball"}], start_camera=pose)
    model = scene.model
    assert mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, RIG_BODY) >= 0
    assert model.cam_bodyid[scene.camera_id] == mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, RIG_BODY)
    assert np.allclose(model.body_pos[model.cam_bodyid[scene.camera_id]], pose.pos)


def test_existing_rig_is_reused() -> None:
    xml = BALL.replace(
        "</worldbody>",
        f'<body name="{RIG_BODY}" mocap="true"><camera name="{RIG_CAMERA}" fovy="45"/></body></worldbody>',
    )
    scene = load_scene(xml, [{"name": "ball"}], start_camera=CameraPose(pos=(-1.0, 0.0, 0.5)))
    assert scene.model.ncam == 1 and scene.model.cam_fovy[0] == 45
    bad = BALL.replace("</worldbody>", f'<body name="{RIG_BODY}"/></worldbody>')
    with pytest.raises(SceneError, match="must be a mocap body"):
        load_scene(bad, start_camera=CameraPose(pos=(-1.0, 0.0, 0.5)))


def test_fingerprint_is_stable_and_specific() -> None:
    a = build_scene(BALL, [{"name": "ball"}])
    b = build_scene(BALL, [{"name": "ball"}])
    assert a.fingerprint == b.fingerprint and a.model is not b.model
    c = build_scene(BALL.replace(".05", ".06"), [{"name": "ball"}])
    assert c.fingerprint != a.fingerprint
    code = (
        "import pw_ray, sys; from pw_ray.world.scene import build_scene; "
        f"print(build_scene({BALL!r}, [{{'name': 'ball'}}]).fingerprint)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=60)
    assert out.stdout.strip() == a.fingerprint


def test_compiled_scenes_are_cached() -> None:
    a = load_scene(BALL, [{"name": "ball"}], name="cached")
    b = load_scene(BALL, [{"name": "ball"}], name="cached")
    assert a is b
    from pw_ray.world.scene import SCENES

    found = SCENES.by_fingerprint(a.fingerprint)
    assert found is not None and found.fingerprint == a.fingerprint


def test_bare_scene_simulator(world_config: WorldConfig) -> None:
    with Simulator.for_scene(BALL, [{"name": "ball", "graspable": True}], config=world_config) as sim:
        root = sim.reset()
        names = [a.name for a in sim.actions(root.state)]
        assert "pick_up ball" in names and "put ball on slope" not in names
        assert root.observation.rgb.shape == (72, 96, 3)


def test_unknown_builtin_scene() -> None:
    with pytest.raises(SceneError, match="unknown built-in scene 'moon'.*tabletop"):
        builtin_scene("moon")
