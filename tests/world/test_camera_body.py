"""The camera is a body: no camera walk on any built-in scene crosses or ends inside solid geometry.

The walks are checked with code of their own: MuJoCo's scene-wide ``mj_ray`` along every move,
and signed distances written out here for each primitive geom type.
"""

from __future__ import annotations

import hashlib

import mujoco
import numpy as np
import pytest

from pw_ray import Simulator
from pw_ray.config import CameraConfig, WorldConfig
from pw_ray.errors import ActionNotExecutable, SceneError
from pw_ray.tasks.families import FAMILIES
from pw_ray.tasks.suite import generate
from pw_ray.world.actions import Kind
from pw_ray.world.builtin import BUILTIN_SCENES, builtin_scene
from pw_ray.world.camera import CameraPose, move_delta

G = mujoco.mjtGeom
MOVES = [k for k in Kind if k.value.startswith("move_")]
STEPS = 60
EPS = 1e-6

#: every built-in scene: the scenes by id and one instance of every task family
SCENES = [f"scene:{sid}" for sid in BUILTIN_SCENES] + [f"suite:{f.slug}" for f in FAMILIES]


def _simulator(which: str, config: WorldConfig) -> Simulator:
    kind, name = which.split(":")
    if kind == "scene":
        return Simulator.for_task(builtin_scene(name), config)
    return Simulator.for_task(generate(name, 0), config)


def _signed_distance(model: mujoco.MjModel, data: mujoco.MjData, g: int, point: np.ndarray) -> float:
    """Distance from ``point`` to geom ``g`` (negative inside), for the primitive types."""
    local = data.geom_xmat[g].reshape(3, 3).T @ (point - data.geom_xpos[g])
    size = model.geom_size[g]
    kind = model.geom_type[g]
    if kind == G.mjGEOM_PLANE:
        return float(local[2])
    if kind == G.mjGEOM_SPHERE:
        return float(np.linalg.norm(local) - size[0])
    if kind == G.mjGEOM_CAPSULE:
        axis = np.array([0.0, 0.0, np.clip(local[2], -size[1], size[1])])
        return float(np.linalg.norm(local - axis) - size[0])
    if kind == G.mjGEOM_BOX:
        q = np.abs(local) - size
    elif kind == G.mjGEOM_CYLINDER:
        q = np.array([np.hypot(local[0], local[1]) - size[0], abs(local[2]) - size[1]])
    else:
        return _distance_by_collision(model, data, g, point)
    return float(np.linalg.norm(np.maximum(q, 0.0)) + min(float(np.max(q)), 0.0))


def _distance_by_collision(model: mujoco.MjModel, data: mujoco.MjData, g: int, point: np.ndarray) -> float:
    """Other geom types (meshes, ellipsoids): MuJoCo's distance from the rig's probe, with the rig
    really moved there (a copy of the data, full kinematics)."""
    moved = mujoco.MjData(model)
    moved.qpos[:], moved.mocap_quat[:] = data.qpos, data.mocap_quat
    moved.mocap_pos[:] = data.mocap_pos
    rig = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "pw_camera_rig")
    moved.mocap_pos[model.body_mocapid[rig]] = point
    mujoco.mj_kinematics(model, moved)
    probe = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "pw_camera_probe")
    return float(mujoco.mj_geomDistance(model, moved, probe, g, 10.0, None) + model.geom_size[probe][0])


def _solid(sim: Simulator) -> list[int]:
    m = sim.model
    rig = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "pw_camera_rig")
    return [g for g in range(m.ngeom) if (m.geom_contype[g] or m.geom_conaffinity[g]) and m.geom_bodyid[g] != rig]


def _move_is_free(sim: Simulator, start: np.ndarray, end: np.ndarray) -> tuple[bool, str]:
    """Independent verdict on a move, with the current data's geometry: (free, why not)."""
    rig = mujoco.mj_name2id(sim.model, mujoco.mjtObj.mjOBJ_BODY, "pw_camera_rig")
    geomid = np.zeros(1, dtype=np.int32)
    x = mujoco.mj_ray(sim.model, sim.data, start, end - start, None, 1, rig, geomid)
    if 0 <= x <= 1:
        return False, f"segment hits geom {int(geomid[0])} at {x:.3f}"
    clearance = sim.config.camera.clearance
    for g in _solid(sim):
        d = _signed_distance(sim.model, sim.data, g, end)
        if d < clearance:
            return False, f"end {d:.4f} m from geom {g}"
    return True, ""


@pytest.mark.parametrize("which", SCENES)
def test_random_camera_walks_never_cross_or_enter_geometry(which: str, world_config: WorldConfig) -> None:
    rng = np.random.default_rng(int.from_bytes(hashlib.sha256(which.encode()).digest()[:4], "little"))
    step = world_config.camera.move_step
    with _simulator(which, world_config) as sim:
        state = sim.reset().state
        positions = {sim.decode(state).p.pos}
        for _ in range(STEPS):
            ws = sim.restore(state)
            here = np.asarray(ws.p.pos)
            offered = {a.kind for a in sim.actions(state) if a.is_camera}
            sim.restore(state)
            for kind in MOVES:
                delta = move_delta(ws.p, kind, step)
                assert delta is not None
                target = ws.p.moved(delta)
                if kind in offered:
                    free, why = _move_is_free(sim, here, np.asarray(target.pos))
                    assert free, f"{which}: offered {kind.value} from {ws.p} although {why}"
                elif sim.scene.in_bounds(target.pos):
                    # a move that stays in bounds but is not offered must really be blocked
                    free, _ = _move_is_free(sim, here, np.asarray(target.pos))
                    assert not free, f"{which}: {kind.value} from {ws.p} refused although it is free"
                    with pytest.raises(ActionNotExecutable, match="camera would"):
                        sim.advance(state, kind.value)
            choices = sorted(k.value for k in offered)
            moves = [c for c in choices if c.startswith("move_")]
            pick = moves if moves and rng.random() < 0.7 else choices
            state = sim.advance(state, str(rng.choice(pick))).state
            positions.add(sim.decode(state).p.pos)
        # the walk went places (not a camera stuck in a corner)
        assert len(positions) >= 8, positions


def _wall_scene(wall_x: float, thickness: float = 0.02) -> str:
    return (
        "<mujoco><worldbody>"
        f'<body name="wall"><geom type="box" size="{thickness / 2} 1 1" pos="{wall_x + thickness / 2} 0 1"/></body>'
        "</worldbody></mujoco>"
    )


START = CameraPose((0.0, 0.0, 1.0), 0.0, 0.0)
BOUNDS = ((-2.0, -2.0, 0.5), (2.0, 2.0, 2.0))


def _wall_sim(wall_x: float, config: WorldConfig) -> Simulator:
    return Simulator.for_scene(
        _wall_scene(wall_x), [{"name": "wall"}], config=config, start_camera=START, camera_bounds=BOUNDS
    )


def test_a_move_through_a_thin_wall_is_refused(world_config: WorldConfig) -> None:
    with _wall_sim(0.15, world_config) as sim:  # the move ends 0.08 m behind a 2 cm wall
        root = sim.reset().state
        assert "move_forward" not in {a.name for a in sim.actions(root)}
        with pytest.raises(ActionNotExecutable, match="pass through object 'wall'"):
            sim.step(root, "move_forward")
        assert "turn_left" in {a.name for a in sim.actions(root)}  # turning in place stays allowed


def test_a_visual_only_wall_is_solid_to_the_camera(world_config: WorldConfig) -> None:
    # no contacts (contype = conaffinity = 0), but drawn: it hides what is behind it
    mjcf = _wall_scene(0.15).replace('<geom type="box"', '<geom type="box" contype="0" conaffinity="0"')
    with Simulator.for_scene(mjcf, [{"name": "wall"}], world_config, start_camera=START, camera_bounds=BOUNDS) as sim:
        assert "move_forward" not in {a.name for a in sim.actions(sim.reset().state)}
    hidden = mjcf.replace('conaffinity="0"', 'conaffinity="0" group="4"')  # not drawn: no obstacle
    with Simulator.for_scene(hidden, [{"name": "wall"}], world_config, start_camera=START, camera_bounds=BOUNDS) as sim:
        assert "move_forward" in {a.name for a in sim.actions(sim.reset().state)}


def test_a_move_that_ends_within_the_clearance_is_refused(world_config: WorldConfig) -> None:
    with _wall_sim(0.3, world_config) as sim:  # the move would end 0.05 m in front of the wall
        root = sim.reset().state
        with pytest.raises(
            ActionNotExecutable, match=r"end 0\.050 m from object 'wall', inside its clearance of 0\.1 m"
        ):
            sim.advance(root, "move_forward")
        assert {"move_backward", "move_left", "turn_right"} <= {a.name for a in sim.actions(root)}
    with _wall_sim(0.4, world_config) as sim:  # 0.15 m: free
        assert "move_forward" in {a.name for a in sim.actions(sim.reset().state)}


def test_clearance_is_configurable(world_config: WorldConfig) -> None:
    tight = world_config.model_copy(update={"camera": CameraConfig(clearance=0.04)})
    with _wall_sim(0.3, tight) as sim:
        assert "move_forward" in {a.name for a in sim.actions(sim.reset().state)}


def test_a_start_camera_within_the_clearance_is_refused(world_config: WorldConfig) -> None:
    with pytest.raises(SceneError, match="start camera position .* 0.050 m from object 'wall'"):
        Simulator.for_scene(
            _wall_scene(0.05), [{"name": "wall"}], config=world_config, start_camera=START, camera_bounds=BOUNDS
        )


ROOM = """<mujoco><worldbody>
<light pos="0 0 3"/>
<geom name="floor" type="plane" size="10 10 0.1" rgba="0.5 0.5 0.5 1"/>
<geom name="wall" type="box" pos="0.3 0 0.5" size="0.01 1 0.5" rgba="1 0 0 1"/>
<geom name="corner_a" type="box" pos="9 9 0.5" size="0.5 0.5 0.5"/>
<geom name="corner_b" type="box" pos="-9 -9 0.5" size="0.5 0.5 0.5"/>
<body name="ball" pos="1.0 0 0.5"><geom type="sphere" size="0.15" rgba="0 0 1 1"/></body>
</worldbody></mujoco>"""


def test_a_room_scale_scene_cannot_clip_a_wall_open() -> None:
    # MuJoCo's default near plane (0.01 x extent) reaches ~0.2 m in a 20 m room, past the
    # clearance: a camera just outside the clearance would see through the wall
    config = WorldConfig.model_validate({"render": {"width": 64, "height": 48}})
    start = CameraPose((0.18, 0.0, 0.5), 0.0, 0.0)  # 0.11 m from the wall's face
    with Simulator.for_scene(ROOM, [{"name": "ball"}], config, start_camera=start) as sim:
        root = sim.reset()
        rgb = root.observation.rgb.astype(int)
        wall = (rgb[..., 0] > 150) & (rgb[..., 1] < 80) & (rgb[..., 2] < 80)
        assert wall.mean() == 1.0  # the wall fills the view; nothing behind it shows
        assert sim.decode(root.state).z.seen == () and "ball" not in root.observation.seen


def test_an_image_too_wide_for_the_near_plane_is_refused() -> None:
    from pw_ray.errors import ConfigError

    config = WorldConfig.model_validate({"render": {"width": 1280, "height": 16}, "camera": {"clearance": 0.05}})
    with pytest.raises(ConfigError, match="near clipping plane"):
        Simulator.for_scene(ROOM, [{"name": "ball"}], config, start_camera=CameraPose((-0.5, 0.0, 0.5), 0.0, 0.0))


DROP = """<mujoco><worldbody>
<geom name="floor" type="plane" size="3 3 0.1"/>
<body name="box" pos="0 0 0.05"><geom type="box" size="0.15 0.15 0.05" rgba="1 0 0 1"/></body>
<body name="tall" pos="0.6 0 0.21"><freejoint/><geom type="cylinder" size="0.07 0.2" rgba="0 1 0 1"/></body>
</worldbody></mujoco>"""


@pytest.mark.parametrize(("eye", "offered"), [((-0.05, 0.0, 0.3), False), ((-0.6, 0.0, 0.5), True)])
def test_nothing_is_put_down_onto_the_camera(world_config: WorldConfig, eye: tuple[float, ...], offered: bool) -> None:
    registry = [{"name": "box", "container": True}, {"name": "tall", "graspable": True}]
    start = CameraPose.looking_at(eye, (0.6, 0.0, 0.0))
    allowed = ["camera", "pick_up", "put_inside", "put_back"]
    with Simulator.for_scene(DROP, registry, world_config, start_camera=start, allowed_actions=allowed) as sim:
        held = sim.step(sim.reset().state, "pick_up tall").state
        names = {a.name for a in sim.actions(held)}
        assert ("put tall inside box" in names) is offered
        assert "put back tall" in names  # its home is far from the camera either way
        if not offered:
            with pytest.raises(ActionNotExecutable, match="would come down"):
                sim.step(held, "put tall inside box")
        else:
            child = sim.step(held, "put tall inside box")
            pos = np.asarray(sim.decode(child.state).p.pos)
            assert sim._body.nearest(sim.data, pos, world_config.camera.clearance) is None
