"""The agent camera pose ``p``: a level position plus yaw and pitch.

The camera rig is a mocap body, so the pose is also inside the MuJoCo state ``s``; keeping
``p`` as (position, yaw, pitch) makes camera actions exact (15 + -15 == 0 in floating point)
and lets moves stay level whatever the pitch.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pw_ray.errors import TaskError
from pw_ray.world.actions import Kind

#: Decimal places positions are rounded to after a move, so that a move and its reverse
#: return to bit-identical positions despite cos/sin rounding.
POSITION_DECIMALS = 9


@dataclass(frozen=True)
class CameraPose:
    """Camera position (metres, world frame), yaw about +z and pitch (degrees, + looks up).

    Yaw 0 looks along +x; yaw 90 looks along +y.
    """

    pos: tuple[float, float, float]
    yaw: float = 0.0
    pitch: float = 0.0

    def forward(self) -> np.ndarray:
        """Level unit vector the camera faces."""
        rad = math.radians(self.yaw)
        return np.array([math.cos(rad), math.sin(rad), 0.0])

    def left(self) -> np.ndarray:
        """Level unit vector to the camera's left."""
        rad = math.radians(self.yaw)
        return np.array([-math.sin(rad), math.cos(rad), 0.0])

    def quat(self) -> np.ndarray:
        """Orientation of the rig body (w, x, y, z): yaw about z, then pitch about the body's y."""
        half_yaw = math.radians(self.yaw) / 2
        half_pitch = -math.radians(self.pitch) / 2  # rotating about +y tilts +x downwards
        qz = np.array([math.cos(half_yaw), 0.0, 0.0, math.sin(half_yaw)])
        qy = np.array([math.cos(half_pitch), 0.0, math.sin(half_pitch), 0.0])
        return _quat_mul(qz, qy)

    def moved(self, delta: np.ndarray) -> CameraPose:
        pos = tuple(round(float(a + b), POSITION_DECIMALS) for a, b in zip(self.pos, delta, strict=True))
        return CameraPose(pos=(pos[0], pos[1], pos[2]), yaw=self.yaw, pitch=self.pitch)

    def turned(self, dyaw: float = 0.0, dpitch: float = 0.0) -> CameraPose:
        yaw = self.yaw + dyaw
        # keep yaw in (-180, 180] so equal headings have equal numbers
        while yaw > 180.0:
            yaw -= 360.0
        while yaw <= -180.0:
            yaw += 360.0
        return CameraPose(pos=self.pos, yaw=yaw, pitch=self.pitch + dpitch)

    def to_dict(self) -> dict[str, object]:
        return {"pos": list(self.pos), "yaw": self.yaw, "pitch": self.pitch}

    @classmethod
    def from_dict(cls, data: object) -> CameraPose:
        """A pose from ``{pos: [x, y, z], yaw: deg, pitch: deg}``; a bad one is a :class:`TaskError`."""
        if not isinstance(data, dict):
            raise TaskError(f"camera pose must be a mapping with 'pos', 'yaw', 'pitch', got {data!r:.80}")
        unknown = sorted(str(k) for k in set(data) - {"pos", "yaw", "pitch"})
        if unknown:
            raise TaskError(f"camera pose has unknown key(s) {unknown} (known: pos, yaw, pitch)")
        if "pos" not in data:
            raise TaskError("camera pose needs 'pos': [x, y, z]")
        pos = data["pos"]
        if not isinstance(pos, (list, tuple)) or len(pos) != 3:
            raise TaskError(f"camera 'pos' must be 3 numbers, got {pos!r:.80}")
        x, y, z = (_number(v, "'pos'") for v in pos)
        yaw, pitch = _number(data.get("yaw", 0.0), "'yaw'"), _number(data.get("pitch", 0.0), "'pitch'")
        return cls(pos=(x, y, z), yaw=yaw, pitch=pitch)

    @classmethod
    def looking_at(cls, pos: tuple[float, float, float], target: tuple[float, float, float]) -> CameraPose:
        """A pose at ``pos`` facing ``target``."""
        d = np.asarray(target, dtype=float) - np.asarray(pos, dtype=float)
        yaw = math.degrees(math.atan2(d[1], d[0]))
        pitch = math.degrees(math.atan2(d[2], math.hypot(d[0], d[1])))
        return cls(pos=pos, yaw=round(yaw, 6), pitch=round(pitch, 6))


def _number(value: object, what: str) -> float:
    # bools are ints to Python, but never a coordinate
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise TaskError(f"camera {what}: expected a finite number, got {value!r:.40}")
    return float(value)


def move_delta(pose: CameraPose, kind: Kind, step: float) -> np.ndarray | None:
    """The displacement of camera move ``kind`` from ``pose`` by ``step`` metres: level moves
    follow the camera's heading, up and down are vertical (``None`` for any other action)."""
    moves = {
        Kind.MOVE_FORWARD: pose.forward,
        Kind.MOVE_BACKWARD: lambda: -pose.forward(),
        Kind.MOVE_LEFT: pose.left,
        Kind.MOVE_RIGHT: lambda: -pose.left(),
        Kind.MOVE_UP: lambda: np.array([0.0, 0.0, 1.0]),
        Kind.MOVE_DOWN: lambda: np.array([0.0, 0.0, -1.0]),
    }
    direction = moves.get(kind)
    return None if direction is None else direction() * step


def _quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return np.array(
        [
            w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
            w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
            w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
        ]
    )


#: Orientation of the camera inside the rig body: MuJoCo cameras look along their -z with +y
#: up; the rig's +x is forward and +z up, so camera x = -rig y, camera y = rig z, camera z = -rig x.
CAMERA_IN_RIG_QUAT = (0.5, 0.5, -0.5, -0.5)
