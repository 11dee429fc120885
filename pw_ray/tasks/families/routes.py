"""The families' start pose and the witness routes: camera actions from the start pose that show
an instance's deciding evidence.

Routes are built with :class:`~pw_ray.config.CameraConfig`'s defaults (move and turn steps, pitch
limit), the steps the simulator takes unless a run changes them, so a changed default changes the
routes with it instead of silently breaking them.
"""

from __future__ import annotations

import math

from pw_ray.config import CameraConfig
from pw_ray.world.builtin import BOX_FLOOR, TABLE_TOP

START_POS, START_PITCH = (-0.9, 0.0, 1.05), -15.0
START_CAMERA = {"pos": list(START_POS), "yaw": 0.0, "pitch": START_PITCH}
CAMERA_BOUNDS = [[-1.6, -1.2, 0.8], [1.6, 1.2, 2.0]]
#: the camera steps the routes assume
CAMERA = CameraConfig()


def route(
    look_at: tuple[float, float, float], *, forward: int = 0, left: int = 0, up: int = 0, camera: CameraConfig = CAMERA
) -> tuple[str, ...]:
    """Camera actions from the start pose: move (forward, then sideways, then up), then turn to
    face ``look_at`` as nearly as ``camera``'s turn steps allow."""
    x0, y0, z0 = START_POS
    step = camera.move_step
    x, y, z = x0 + forward * step, y0 + left * step, z0 + up * step
    yaw = math.degrees(math.atan2(look_at[1] - y, look_at[0] - x))
    pitch = math.degrees(math.atan2(look_at[2] - z, math.hypot(look_at[0] - x, look_at[1] - y)))
    pitch = max(-camera.pitch_limit_deg, min(camera.pitch_limit_deg, pitch))
    turns = round(yaw / camera.turn_step_deg)
    tilts = round((pitch - START_PITCH) / camera.turn_step_deg)
    return (
        ("move_forward",) * forward
        + ("move_left" if left > 0 else "move_right",) * abs(left)
        + ("move_up",) * up
        + ("turn_left" if turns > 0 else "turn_right",) * abs(turns)
        + ("turn_up" if tilts > 0 else "turn_down",) * abs(tilts)
    )


def steps_to(x: float) -> int:
    """Whole forward moves from the start pose that come nearest to ``x``."""
    return round((x - START_POS[0]) / CAMERA.move_step)


def sideways_first(actions: tuple[str, ...]) -> tuple[str, ...]:
    """``actions`` with their sideways moves first: out to the side before going forward, so the
    camera does not pass just above (or into) what stands in front of it."""
    sideways = ("move_left", "move_right")
    return tuple(a for a in actions if a in sideways) + tuple(a for a in actions if a not in sideways)


def over_screen(point: tuple[float, float]) -> tuple[str, ...]:
    """Two steps in, three up, and look down over the screen at ``point`` on the table (steeply
    enough to see past what stands in front of it behind the screen)."""
    return route((point[0], point[1], TABLE_TOP + 0.03), forward=2, up=3)


def side_on(near: tuple[float, float], far: tuple[float, float]) -> tuple[str, ...]:
    """Step aside (three steps to the left) and forward level with the pair, then face it: its gap
    is then seen across the line of sight instead of along it."""
    mid = ((near[0] + far[0]) / 2, (near[1] + far[1]) / 2)
    # sideways first: going forward first would pass right above the pair
    return sideways_first(route((mid[0], mid[1], TABLE_TOP + 0.03), forward=steps_to(mid[0]), left=3))


def look_down_into(point: tuple[float, float]) -> tuple[str, ...]:
    """Three steps in, two up, and look down as steeply as allowed into the deep box at ``point``."""
    return route((point[0], point[1], BOX_FLOOR), forward=3, up=2)


def from_side(sign: int, point: tuple[float, float]) -> tuple[str, ...]:
    """Three steps in and four to side ``sign`` (the sight line then passes a side screen's outer
    edge by 10 cm or more), then face ``point``."""
    return route((point[0], point[1], TABLE_TOP + 0.03), forward=3, left=4 * sign)


def aside_then_forward(point: tuple[float, float], side: int, forward: int = 4) -> tuple[str, ...]:
    """Three steps out to side ``side`` (+1 left, -1 right), then ``forward`` steps, then face
    ``point``: round a cabinet to its open side, or a wall past its open end."""
    # sideways first: going forward first would pass just above (or into) what is in the way
    return sideways_first(route((point[0], point[1], TABLE_TOP + 0.03), forward=forward, left=3 * side))
