"""Small hand-built scenes for the offline agents' unit tests: a table, objects, one camera route."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from pw_ray import Simulator
from pw_ray.agents import Question, View
from pw_ray.config import WorldConfig
from pw_ray.world import CameraPose
from pw_ray.world.actions import Action, Kind
from pw_ray.world.builtin import mjcf_document, open_box, table

#: The agents' geometry is set for the default 320x240 camera.
DEFAULT = WorldConfig()
TOP = 0.75
#: What a view from the next pose of the route was reached by: the camera moved, the world did not.
LOOK = Action(Kind.TURN_LEFT)


def body(name: str, size: tuple[float, float, float], rgba: str, x: float, y: float, z: float = TOP) -> str:
    """A free box standing on the surface at height ``z``."""
    sx, sy, sz = size
    return (
        f'<body name="{name}" pos="{x} {y} {z + sz + 0.001}"><freejoint/>'
        f'<geom type="box" size="{sx} {sy} {sz}" rgba="{rgba}" mass=".1"/></body>'
    )


def screen(x: float, half_width: float = 0.2, height: float = 0.16) -> str:
    return (
        f'<body name="screen"><geom type="box" size=".01 {half_width} {height / 2}" '
        f'pos="{x} 0 {TOP + height / 2}" rgba=".6 .6 .65 1"/></body>'
    )


RED, BLUE, GREEN, YELLOW = ".85 .15 .12 1", ".15 .3 .85 1", ".2 .7 .25 1", ".95 .8 .1 1"


def views(
    world: str,
    registry: Sequence[dict[str, Any]],
    poses: Sequence[CameraPose],
    actions: Sequence[str] = (),
    allowed: Sequence[str] = ("all",),
) -> list[View]:
    """The route of views: one per camera pose, then the listed actions from the last pose."""
    xml = mjcf_document("unit", "", table() + world)
    out: list[View] = []
    for pose in poses:
        with Simulator.for_scene(xml, registry, config=DEFAULT, start_camera=pose, allowed_actions=allowed) as sim:
            root = sim.reset()
            out.append(View((LOOK,) * len(out), root.observation))
            state = root.state
            if pose is poses[-1]:
                done: list[Action] = []
                for name in actions:
                    action = Action.parse(name)
                    child = sim.step(state, action)
                    done.append(action)
                    out.append(View(tuple(done), child.observation, child.frames))
                    state = child.state
    return out


def question(text: str, options: Sequence[str], answer_type: str = "choice") -> Question:
    return Question(id="unit", text=text, options=list(options), answer_type=answer_type, category="", subcategory="")


#: Two columns and the height question about them (the region's and the verifier's tests).
COLUMNS: list[dict[str, Any]] = [
    {"name": "short", "category": "column", "display_name": "red column"},
    {"name": "tall", "category": "column", "display_name": "blue column"},
    {"name": "table", "category": "table"},
]
TALLER = question("Which is taller: the red column or the blue column?", ["red column", "blue column"])

FRONT = CameraPose.looking_at((-0.7, 0.0, 1.1), (0.1, 0.0, TOP))
SIDE = CameraPose.looking_at((0.1, -0.7, 0.95), (0.1, 0.0, TOP + 0.03))
ABOVE = CameraPose.looking_at((-0.25, 0.0, 1.5), (0.15, 0.0, TOP))

__all__ = [
    "ABOVE",
    "BLUE",
    "COLUMNS",
    "DEFAULT",
    "FRONT",
    "GREEN",
    "RED",
    "SIDE",
    "TALLER",
    "TOP",
    "YELLOW",
    "body",
    "open_box",
    "question",
    "screen",
    "views",
]
