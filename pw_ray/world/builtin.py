"""Built-in scenes, and the MJCF pieces that every scene written in code is built from (no
binary assets).

Each built-in scene is a :class:`BuiltinScene`: MJCF text, an object registry, a start camera
pose and the action kinds it offers. The task families (:mod:`pw_ray.tasks.families`) build
their scenes from the same pieces, kept here so that each piece's geometry has one definition.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from pw_ray.config import WorldConfig
from pw_ray.errors import SceneError
from pw_ray.world.camera import CameraPose
from pw_ray.world.registry import ObjectSpec

if TYPE_CHECKING:
    from pw_ray.world.scene import Scene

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


#: Height of the default table's top: what the task families' objects stand on.
TABLE_TOP = 0.75

#: The palette of the task families' objects (the names appear in questions and options).
COLOURS = {
    "red": ".85 .15 .12 1",
    "blue": ".15 .3 .85 1",
    "green": ".2 .7 .25 1",
    "yellow": ".95 .8 .1 1",
    "purple": ".55 .25 .7 1",
    "orange": ".95 .5 .1 1",
}
#: The shapes :func:`shape_body` builds.
SHAPES = ("cube", "ball", "cylinder", "pill")


def table(
    name: str = "table",
    pos: tuple[float, float] = (0.0, 0.0),
    size: tuple[float, float] = (0.6, 0.4),
    height: float = TABLE_TOP,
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


def shape_geom(shape: str, s: float, rgba: str) -> tuple[str, float]:
    """The geom of one of :data:`SHAPES` of size ``s``, and its half height."""
    common = f'rgba="{rgba}" mass=".1"'
    if shape == "cube":
        return f'<geom type="box" size="{s:.3f} {s:.3f} {s:.3f}" {common}/>', s
    if shape == "ball":
        return f'<geom type="sphere" size="{s:.3f}" {common}/>', s
    if shape == "cylinder":
        return f'<geom type="cylinder" size="{s:.3f} {1.4 * s:.3f}" {common}/>', 1.4 * s
    return f'<geom type="capsule" size="{0.7 * s:.3f} {0.8 * s:.3f}" {common}/>', 1.5 * s


def shape_body(name: str, shape: str, size: float, rgba: str, x: float, y: float, base: float = TABLE_TOP) -> str:
    """A free object standing on the surface at height ``base`` (the table top unless told)."""
    geom, half_height = shape_geom(shape, size, rgba)
    return f'<body name="{name}" pos="{x:.4f} {y:.4f} {base + half_height + 0.001:.4f}"><freejoint/>{geom}</body>'


def block(
    name: str, half: tuple[float, float, float], rgba: str, x: float, y: float, friction: float | None = None
) -> str:
    """A free box resting on the table; ``friction`` overrides the sliding friction."""
    hx, hy, hz = half
    fr = f' friction="{friction:.2f} .02 .002"' if friction is not None else ""
    return (
        f'<body name="{name}" pos="{x:.4f} {y:.4f} {TABLE_TOP + hz + 0.001:.4f}"><freejoint/>'
        f'<geom type="box" size="{hx:.3f} {hy:.3f} {hz:.3f}" rgba="{rgba}" mass=".1"{fr}/></body>'
    )


def column(name: str, x: float, y: float, half_height: float, rgba: str) -> str:
    """A free cylinder 2 cm in radius standing on the table."""
    return (
        f'<body name="{name}" pos="{x:.4f} {y:.4f} {TABLE_TOP + half_height + 0.001:.4f}"><freejoint/>'
        f'<geom type="cylinder" size=".02 {half_height:.4f}" rgba="{rgba}" mass=".1"/></body>'
    )


def post(name: str, x: float, y: float, radius: float, half_height: float, rgba: str) -> str:
    """A free cylinder of any radius standing on the table."""
    return (
        f'<body name="{name}" pos="{x:.4f} {y:.4f} {TABLE_TOP + half_height + 0.001:.4f}">'
        f'<freejoint/><geom type="cylinder" size="{radius:.4f} {half_height:.4f}" rgba="{rgba}" mass=".1"/>'
        "</body>"
    )


def screen(name: str, x: float, y: float, half_width: float, height: float) -> str:
    """A static grey screen standing on the table, facing along x."""
    return (
        f'<body name="{name}"><geom type="box" size=".01 {half_width:.3f} {height / 2:.3f}" '
        f'pos="{x:.3f} {y:.3f} {TABLE_TOP + height / 2:.3f}" rgba=".6 .6 .65 1"/></body>'
    )


def ramp(angle: float) -> str:
    """A static slippery ramp on the table, ``angle`` degrees steep, falling towards -x."""
    return (
        f'<body name="ramp"><geom type="box" size=".2 .1 .01" pos="0.25 0 {TABLE_TOP + 0.085:.3f}" '
        f'euler="0 {-angle:.2f} 0" rgba=".5 .45 .4 1" friction=".05 .02 .002"/></body>'
    )


#: Two screens on opposite sides of the table's centre line, 18 cm tall: from the task families'
#: start pose each hides what stands 0.26-0.36 m in x behind it (the sight line over its top edge
#: meets the table top 0.3 m beyond it), and only a move to its own side (or up) sees past it.
SIDE_SCREEN_X, SIDE_SCREEN_Y, SIDE_SCREEN_HALF, SIDE_SCREEN_HEIGHT = 0.12, 0.22, 0.13, 0.18
SIDE_SCREENS = "".join(
    screen(f"screen_{side}", SIDE_SCREEN_X, sign * SIDE_SCREEN_Y, SIDE_SCREEN_HALF, SIDE_SCREEN_HEIGHT)
    for side, sign in (("left", 1), ("right", -1))
)

#: The deep open boxes: 16 cm square outside, walls 12 cm tall. From the task families' start
#: pose (0.3 m above the wall tops, about 1 m away) the sight line over the near wall drops 1.7 cm
#: per 10 cm and stays above anything under 8.5 cm tall inside; a view from about 0.5 m higher
#: and nearer looks down inside.
BOX_HALF, BOX_WALL_HEIGHT, BOX_WALL = 0.08, 0.12, 0.008
BOX_FLOOR = TABLE_TOP + 2 * BOX_WALL


def deep_box(name: str, x: float, y: float, rgba: str) -> str:
    """A static deep open box standing on the table at (x, y)."""
    return open_box(name, (round(x, 4), round(y, 4), TABLE_TOP), (BOX_HALF, BOX_HALF, BOX_WALL_HEIGHT / 2), rgba)


#: A cabinet: a static box with a top, open on one side only (+y or -y), 20 cm square and 16 cm
#: tall outside. From the task families' start pose (x = -0.9, y = 0, 14 cm above its top) the
#: camera sees the closed front (-x) and the top; both side planes lie on either side of the
#: camera's y, so no straight sight line from there enters the side opening. What is inside
#: shows only through the opening, from a pose out past the open side's plane and level with the
#: cabinet, and from the start the unseen closed side and the unseen open one look the same.
CABINET_HALF, CABINET_HEIGHT, CABINET_WALL = 0.1, 0.16, 0.008


def cabinet(name: str, x: float, y: float, open_side: int, rgba: str) -> str:
    """A static cabinet standing on the table at (x, y), open towards ``open_side`` * y."""
    h, w, z = CABINET_HALF, CABINET_WALL, CABINET_HEIGHT / 2
    walls = [
        f'<geom type="box" size="{h} {h} {w}" pos="0 0 {2 * z - w}" rgba="{rgba}"/>',  # top
        f'<geom type="box" size="{w} {h} {z - w}" pos="{h - w} 0 {z - w}" rgba="{rgba}"/>',  # back
        f'<geom type="box" size="{w} {h} {z - w}" pos="{-h + w} 0 {z - w}" rgba="{rgba}"/>',  # front
        # the closed side: the one away from the opening
        f'<geom type="box" size="{h - 2 * w} {w} {z - w}" pos="0 {-open_side * (h - w)} {z - w}" rgba="{rgba}"/>',
    ]
    return f'<body name="{name}" pos="{x:.4f} {y:.4f} {TABLE_TOP}">{"".join(walls)}</body>'


#: A wall taller than the task families' start camera (50 cm, its top 20 cm above the camera)
#: across the middle of the table, with a return wall of the same height running back from one
#: of its ends (an L). From the start nothing behind the wall shows, the return wall included, so
#: both ends look alike; past the open end a view level with the table sees behind the wall,
#: past the other end the return wall blocks every level view. The other way is over the top of
#: a wall (the front one or the return), from nearly above it: the sight line over its top edge
#: reaches an object 15 cm behind it only from within 0.115 m of the wall's face even at 1.8 m
#: (the highest pose), so the camera has to rise at least 0.3 m above its start and pass above
#: the wall itself before a steep look down (about 9 actions) shows the object.
WALL_X, WALL_HALF, WALL_HEIGHT, WALL_RETURN = 0.1, 0.3, 0.5, 0.4


def l_wall(open_side: int) -> str:
    """The wall across the table and its return, which closes the end on the side ``-open_side``."""
    rgba = ".6 .6 .65 1"
    z = TABLE_TOP + WALL_HEIGHT / 2
    ry = -open_side * WALL_HALF
    return (
        f'<body name="wall"><geom type="box" size=".01 {WALL_HALF} {WALL_HEIGHT / 2}" pos="{WALL_X} 0 {z:.3f}" '
        f'rgba="{rgba}"/><geom type="box" size="{WALL_RETURN / 2} .01 {WALL_HEIGHT / 2}" '
        f'pos="{WALL_X + WALL_RETURN / 2:.3f} {ry} {z:.3f}" rgba="{rgba}"/></body>'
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
        from pw_ray.world.scene import load_scene  # the MJCF pieces above build text without MuJoCo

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
