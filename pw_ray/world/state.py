"""The runtime state ξ = (s, z, p, ω) and its versioned msgpack encoding.

``s`` is ``mj_getState(mjSTATE_INTEGRATION)`` (bit-exact on restore), stored with the names of
the signature's components, the MuJoCo version and the model fingerprint, never the integer
signature (its value changed between MuJoCo versions). ``z`` is the interaction state, ``p``
the camera pose and ``ω`` the poses of the registry objects. Decoding validates every field
and says which one is wrong.

Version 2 added ``z.seen`` (the objects seen on the route). Version 1 states are rejected with
:class:`~pw_ray.errors.StateVersionError` rather than read with an empty seen set: a state
that forgot what its route saw would offer different actions than the route it came from.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field, replace
from typing import Any

import msgpack
import mujoco
import numpy as np

from pw_ray.errors import StateFormatError, StateMismatchError, StateVersionError, TaskError
from pw_ray.world.camera import CameraPose

STATE_FORMAT = "pw_ray.state"
STATE_VERSION = 2
SIGNATURE = mujoco.mjtState.mjSTATE_INTEGRATION


def signature_names(signature: int = int(SIGNATURE)) -> list[str]:
    """Names of the single-component flags contained in ``signature``, in bit order."""
    names = []
    for member_name, member in mujoco.mjtState.__members__.items():
        value = int(member)
        if value and value & (value - 1) == 0 and signature & value and member_name != "mjNSTATE":
            names.append((value, member_name))
    return [n for _, n in sorted(names)]


SIGNATURE_NAMES = tuple(signature_names())


@dataclass(frozen=True)
class Interaction:
    """``z``: what the agent's interactions have changed beyond the physics."""

    held: str | None = None
    """The object in the agent's hand, if any."""
    home: tuple[float, ...] | None = None
    """Pose (x, y, z, qw, qx, qy, qz) the held object was picked up from (for ``put back``)."""
    placements: Mapping[str, str] = field(default_factory=dict)
    """Last placement of each object the agent moved: ``on:<obj>``, ``inside:<obj>``, ``slope``, ``back``."""
    flags: Mapping[str, Any] = field(default_factory=dict)
    """Task-specific flags (msgpack-serializable values)."""
    seen: tuple[str, ...] = ()
    """Registry names of the objects visible from the camera pose of some state on the route
    (root included), sorted. A physical action naming an object is executable only once it is here."""

    def saw(self, names: Iterable[str]) -> Interaction:
        """This interaction state with ``names`` added to :attr:`seen`."""
        return replace(self, seen=tuple(sorted({*self.seen, *names})))

    def to_dict(self) -> dict[str, Any]:
        return {
            "held": self.held,
            "home": list(self.home) if self.home is not None else None,
            "placements": dict(sorted(self.placements.items())),
            "flags": dict(sorted(self.flags.items())),
            "seen": list(self.seen),
        }


@dataclass(frozen=True)
class WorldState:
    """ξ decoded: ``s`` as a float64 vector plus ``z``, ``p`` and ``ω``."""

    s: np.ndarray
    z: Interaction
    p: CameraPose
    omega: Mapping[str, tuple[float, ...]]
    """Pose (x, y, z, qw, qx, qy, qz) of every registry object."""

    def encode(self, fingerprint: str) -> bytes:
        payload = {
            "format": STATE_FORMAT,
            "version": STATE_VERSION,
            "mujoco": mujoco.__version__,
            "model": fingerprint,
            "signature": list(SIGNATURE_NAMES),
            "s": np.ascontiguousarray(self.s, dtype="<f8").tobytes(),
            "z": self.z.to_dict(),
            "p": self.p.to_dict(),
            "omega": {name: list(pose) for name, pose in self.omega.items()},
        }
        return msgpack.packb(payload, use_bin_type=True)


def decode_state(blob: bytes, fingerprint: str, state_size: int, objects: Mapping[str, object]) -> WorldState:
    """Decode and validate a state for the model with ``fingerprint``."""
    if not isinstance(blob, (bytes, bytearray, memoryview)):
        raise StateFormatError(f"state must be bytes, got {type(blob).__name__}")
    try:
        payload = msgpack.unpackb(bytes(blob), raw=False, strict_map_key=True)
    except (msgpack.ExtraData, msgpack.FormatError, msgpack.StackError, ValueError, TypeError) as exc:
        raise StateFormatError(f"state is truncated or not msgpack ({len(blob)} bytes): {exc}") from exc
    if not isinstance(payload, dict) or payload.get("format") != STATE_FORMAT:
        raise StateFormatError("bytes are not a pw_ray state (field 'format' missing or wrong)")
    version = payload.get("version")
    if type(version) is not int or version != STATE_VERSION:  # True == 1, but it is no version
        raise StateVersionError(
            f"state format version {version!r} is not supported (this pw_ray reads {STATE_VERSION})"
        )
    if payload.get("mujoco") != mujoco.__version__:
        raise StateMismatchError(
            f"field 'mujoco': state was written by MuJoCo {payload.get('mujoco')!r}, this process runs {mujoco.__version__}"
        )
    if payload.get("model") != fingerprint:
        raise StateMismatchError(
            f"field 'model': state belongs to model {payload.get('model')!r}, not to this scene's model {fingerprint!r}"
        )
    if payload.get("signature") != list(SIGNATURE_NAMES):
        raise StateMismatchError(
            f"field 'signature': state holds components {payload.get('signature')!r}, expected {list(SIGNATURE_NAMES)}"
        )
    raw_s = _field(payload, "s", bytes)
    if len(raw_s) != 8 * state_size:
        raise StateFormatError(f"field 's': {len(raw_s)} bytes, the model's state needs {8 * state_size}")
    s = np.frombuffer(raw_s, dtype="<f8").astype(np.float64)

    z_raw = _field(payload, "z", dict)
    held = z_raw.get("held")
    if held is not None and (not isinstance(held, str) or held not in objects):
        raise StateFormatError(f"field 'z.held': {held!r} is not a registry object")
    home = z_raw.get("home")
    placements = _field(z_raw, "placements", dict, "z.")
    if not all(isinstance(k, str) and isinstance(v, str) for k, v in placements.items()):
        raise StateFormatError("field 'z.placements': expected a mapping of object names to strings")
    seen = _field(z_raw, "seen", list, "z.")
    if not all(isinstance(name, str) for name in seen):
        raise StateFormatError("field 'z.seen': expected a list of object names")
    unknown = [name for name in seen if name not in objects]
    if unknown:
        raise StateFormatError(f"field 'z.seen': {unknown!r} are not registry objects")
    if seen != sorted(set(seen)):
        raise StateFormatError("field 'z.seen': names must be sorted and unique")
    z = Interaction(
        held=held,
        home=_pose(home, "z.home") if home is not None else None,
        placements=dict(placements),
        flags=dict(_field(z_raw, "flags", dict, "z.")),
        seen=tuple(seen),
    )
    try:
        p = CameraPose.from_dict(_field(payload, "p", dict))
    except TaskError as exc:
        raise StateFormatError(f"field 'p': {exc}") from exc
    omega_raw = _field(payload, "omega", dict)
    if set(omega_raw) != set(objects):
        raise StateMismatchError(
            f"field 'omega': objects {sorted(omega_raw)} do not match the scene's registry {sorted(objects)}"
        )
    omega = {name: _pose(omega_raw[name], f"omega.{name}") for name in objects}
    return WorldState(s=s, z=z, p=p, omega=omega)


def _pose(value: Any, where: str) -> tuple[float, ...]:
    """A pose (x, y, z, qw, qx, qy, qz): seven numbers (ints or floats, never bools or strings)."""
    if (
        not isinstance(value, list)
        or len(value) != 7
        or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)
    ):
        raise StateFormatError(f"field '{where}': expected 7 numbers, got {value!r:.80}")
    return tuple(float(v) for v in value)


def _field(payload: dict[str, Any], key: str, kind: type, prefix: str = "") -> Any:
    if key not in payload:
        raise StateFormatError(f"field '{prefix}{key}' is missing")
    value = payload[key]
    if not isinstance(value, kind):
        raise StateFormatError(f"field '{prefix}{key}': expected {kind.__name__}, got {type(value).__name__}")
    return value


if SIGNATURE_NAMES[0] != "mjSTATE_TIME":  # Simulator.world_key zeroes s[0] as the time
    raise ImportError(f"unexpected MuJoCo state layout: {SIGNATURE_NAMES}")
