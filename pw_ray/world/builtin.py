"""Built-in scenes, written in code from MuJoCo primitives (no binary assets).

Each built-in scene is a :class:`BuiltinScene`: MJCF text, an object registry, a start camera
pose and the action kinds it offers. The task suite builds its scenes the same way.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

from pw_ray.config import WorldConfig
from pw_ray.errors import SceneError
from pw_ray.world.camera import CameraPose
from pw_ray.world.scene import ObjectSpec, Scene, load_scene

#: Shared look: a checker floor, a sky-ish background and soft light from above.
ROOM_ASSETS = """
    <texture name="sky" type="skybox" builtin="gradient" rgb1=".62 .74 .88" rgb2=".93 .95 .98" width="64" height="64"/>
    <texture name="floor_tex" type="2d" builtin="checker" rgb1=".82 .80 .76" rgb2=".70 .68 .64" width="256" height="256"/>
    <material name="floor" texture="floor_tex" texrepeat="8 8" reflectance="0"/>
    <material name="wood" rgba=".55 .38 .22 1"/>
    <material name="mirror" rgba=".92 .94 .96 1" reflectance="0.9" specular="1" shininess="1"/>
"""
ROOM_WORLD = """
    <light name="sun" pos="0 0 4" dir="0 0 -1" directional="true" diffuse=".7 .7 .7" specular=".2 .2 .2"/>
    <light name="fill" pos="-2 -2 3" dir="1 1 -1" diffuse=".35 .35 .35"/>
    <geom name="floor" type="plane" size="6 6 .1" material="floor"/>
"""


def mjcf_document(model_name: str, assets: str, world: str, *, timestep: float = 0.002) -> str:
    """Wrap asset and worldbody fragments into a complete MJCF document."""
    return f"""<mujoco model="{model_name}">
  <compiler angle="degree"/>
  <option timestep="{timestep}" integrator="implicitfast"/>
  <default><geom condim="6" friction=".9 .02 .002" solref=".004 1"/></default>
  <visual><headlight ambient=".35 .35 .35" diffuse=".3 .3 .3"/><rgba haze=".85 .9 .95 1"/></visual>
  <asset>{ROOM_ASSETS}{assets}</asset>
  <worldbody>{ROOM_WORLD}{world}
  </worldbody>
</mujoco>
"""


def table(
    name: str = "table",
    pos: tuple[float, float] = (0.0, 0.0),
    size: tuple[float, float] = (0.6, 0.4),
    height: float = 0.75,
) -> str:
    """A static table whose top surface is at ``height``."""
    x, y = pos
    sx, sy = size
    legs = "".join(
        f'<geom type="box" size=".03 .03 {height / 2 - 0.02:.4f}" pos="{lx:.3f} {ly:.3f} {height / 2 - 0.02:.4f}" material="wood"/>'
        for lx in (x - sx + 0.05, x + sx - 0.05)
        for ly in (y - sy + 0.05, y + sy - 0.05)
    )
    return (
        f'<body name="{name}"><geom name="{name}_top" type="box" size="{sx} {sy} .02" '
        f'pos="{x} {y} {height - 0.02}" material="wood"/>{legs}</body>'
    )


def open_box(
    name: str,
    pos: tuple[float, float, float],
    half: tuple[float, float, float],
    rgba: str,
    wall: float = 0.008,
    free: bool = False,
) -> str:
    """An open-top container (bottom and four walls); ``pos`` is the centre of its bottom."""
    hx, hy, hz = half
    joint = "<freejoint/>" if free else ""
    return (
        f'<body name="{name}" pos="{pos[0]} {pos[1]} {pos[2]}">{joint}'
        f'<geom type="box" size="{hx} {hy} {wall}" pos="0 0 {wall}" rgba="{rgba}" mass=".2"/>'
        f'<geom type="box" size="{wall} {hy} {hz}" pos="{hx - wall} 0 {hz}" rgba="{rgba}" mass=".05"/>'
        f'<geom type="box" size="{wall} {hy} {hz}" pos="{-hx + wall} 0 {hz}" rgba="{rgba}" mass=".05"/>'
        f'<geom type="box" size="{hx} {wall} {hz}" pos="0 {hy - wall} {hz}" rgba="{rgba}" mass=".05"/>'
        f'<geom type="box" size="{hx} {wall} {hz}" pos="0 {-hy + wall} {hz}" rgba="{rgba}" mass=".05"/>'
        "</body>"
    )


@dataclass(frozen=True)
class BuiltinScene:
    """A scene written in code; satisfies the simulator's ``SceneSource`` protocol."""

    id: str
    mjcf: str
    registry: tuple[ObjectSpec, ...]
    start_camera: CameraPose
    allowed_actions: Sequence[str] | None = None
    camera_bounds: tuple[tuple[float, float, float], tuple[float, float, float]] | None = None
    description: str = field(default="", compare=False)

    def load_scene(self, config: WorldConfig) -> Scene:
        return load_scene(
            self.mjcf,
            self.registry,
            name=self.id,
            start_camera=self.start_camera,
            camera_bounds=self.camera_bounds,
            camera=config.camera,
        )


def _tabletop() -> BuiltinScene:
    world = (
        table()
        + '<body name="red_cube" pos="-0.15 -0.12 0.78"><freejoint/><geom type="box" size=".03 .03 .03" rgba=".85 .15 .12 1" mass=".1"/></body>'
        + '<body name="blue_cylinder" pos="0.05 0.12 0.80"><freejoint/><geom type="cylinder" size=".025 .05" rgba=".15 .3 .85 1" mass=".1"/></body>'
        + '<body name="green_ball" pos="-0.3 0.15 0.78"><freejoint/><geom type="sphere" size=".03" rgba=".2 .7 .25 1" mass=".05"/></body>'
        + '<body name="yellow_block" pos="0.35 -0.05 0.78"><freejoint/><geom type="box" size=".025 .04 .03" rgba=".95 .8 .1 1" mass=".1"/></body>'
        + '<body name="screen"><geom type="box" size=".01 .16 .12" pos="0.25 -0.05 0.87" rgba=".6 .6 .65 1"/></body>'
        + open_box("tray", (0.1, -0.2, 0.73), (0.09, 0.07, 0.04), ".75 .75 .8 1")
        + '<body name="ramp"><geom type="box" size=".16 .1 .01" pos="-0.35 -0.2 0.82" euler="0 -20 0" rgba=".5 .45 .4 1"/></body>'
    )
    registry = (
        ObjectSpec(name="red_cube", category="cube", graspable=True),
        ObjectSpec(name="blue_cylinder", category="cylinder", graspable=True),
        ObjectSpec(name="green_ball", category="ball", graspable=True),
        ObjectSpec(name="yellow_block", category="block", graspable=True),
        ObjectSpec(name="tray", category="container", container=True),
        ObjectSpec(name="ramp", category="slope", slope=True),
        ObjectSpec(name="table", category="furniture"),
    )
    return BuiltinScene(
        id="tabletop",
        mjcf=mjcf_document("tabletop", "", world),
        registry=registry,
        start_camera=CameraPose(pos=(-0.9, 0.0, 1.25), yaw=0.0, pitch=-30.0),
        camera_bounds=((-1.6, -1.2, 0.8), (1.6, 1.2, 2.0)),
        description="A table with four small objects, a screen hiding one of them, a tray and a ramp.",
    )


BUILTIN_SCENES: dict[str, Callable[[], BuiltinScene]] = {"tabletop": _tabletop}


def builtin_scene(scene_id: str) -> BuiltinScene:
    """A built-in scene by id."""
    try:
        return BUILTIN_SCENES[scene_id]()
    except KeyError:
        raise SceneError(
            f"unknown built-in scene {scene_id!r} (available: {', '.join(sorted(BUILTIN_SCENES))})"
        ) from None
