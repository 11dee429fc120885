"""Actions and their stable names.

Every action has a canonical ``name`` that :meth:`Action.parse` reads back::

    move_forward | move_backward | move_left | move_right | move_up | move_down
    turn_left | turn_right | turn_up | turn_down
    pick_up <obj>
    place <obj> on <obj>
    put <obj> inside <container>
    put back <obj>
    push <obj> forward|backward|left|right
    put <obj> on slope
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from enum import Enum

from pw_ray.errors import ActionParseError, ConfigError


class Kind(str, Enum):
    """Action kinds; the camera ones are named as in ESI-Bench."""

    MOVE_FORWARD = "move_forward"
    MOVE_BACKWARD = "move_backward"
    MOVE_LEFT = "move_left"
    MOVE_RIGHT = "move_right"
    MOVE_UP = "move_up"
    MOVE_DOWN = "move_down"
    TURN_LEFT = "turn_left"
    TURN_RIGHT = "turn_right"
    TURN_UP = "turn_up"
    TURN_DOWN = "turn_down"
    PICK_UP = "pick_up"
    PLACE = "place"
    PUT_INSIDE = "put_inside"
    PUT_BACK = "put_back"
    PUSH = "push"
    PUT_ON_SLOPE = "put_on_slope"

    @property
    def is_camera(self) -> bool:
        return self in CAMERA_KINDS


CAMERA_KINDS = frozenset(k for k in Kind if k.value.startswith(("move_", "turn_")))
PHYSICAL_KINDS = tuple(k for k in Kind if k not in CAMERA_KINDS)
PUSH_DIRECTIONS = ("forward", "backward", "left", "right")


@dataclass(frozen=True, order=True)
class Action:
    """One action; build it with the class methods or :meth:`parse`."""

    kind: Kind
    obj: str | None = None
    target: str | None = None
    direction: str | None = None

    @property
    def name(self) -> str:
        k = self.kind
        if k.is_camera:
            return k.value
        if k is Kind.PICK_UP:
            return f"pick_up {self.obj}"
        if k is Kind.PLACE:
            return f"place {self.obj} on {self.target}"
        if k is Kind.PUT_INSIDE:
            return f"put {self.obj} inside {self.target}"
        if k is Kind.PUT_BACK:
            return f"put back {self.obj}"
        if k is Kind.PUSH:
            return f"push {self.obj} {self.direction}"
        return f"put {self.obj} on slope"

    @property
    def is_camera(self) -> bool:
        return self.kind.is_camera

    def __str__(self) -> str:
        return self.name

    @classmethod
    def parse(cls, text: str) -> Action:
        """Read an action name (whitespace-insensitive); raise :class:`ActionParseError`."""
        if not isinstance(text, str):
            raise ActionParseError(f"action name must be a string, got {type(text).__name__}")
        words = text.split()
        if not words:
            raise ActionParseError("empty action name")
        head = words[0]
        if len(words) == 1:
            try:
                kind = Kind(head)
            except ValueError:
                pass
            else:
                if kind.is_camera:
                    return cls(kind)
        elif head == "pick_up" and len(words) == 2:
            return cls(Kind.PICK_UP, obj=words[1])
        elif head == "place" and len(words) == 4 and words[2] == "on":
            return cls(Kind.PLACE, obj=words[1], target=words[3])
        elif head == "put" and len(words) == 3 and words[1] == "back":
            return cls(Kind.PUT_BACK, obj=words[2])
        elif head == "put" and len(words) == 4 and words[2] == "inside":
            return cls(Kind.PUT_INSIDE, obj=words[1], target=words[3])
        elif head == "put" and len(words) == 4 and words[2:] == ["on", "slope"]:
            return cls(Kind.PUT_ON_SLOPE, obj=words[1])
        elif head == "push" and len(words) == 3 and words[2] in PUSH_DIRECTIONS:
            return cls(Kind.PUSH, obj=words[1], direction=words[2])
        raise ActionParseError(
            f"cannot parse action {text!r}; expected one of: "
            + ", ".join(sorted(k.value for k in CAMERA_KINDS))
            + ", 'pick_up <obj>', 'place <obj> on <obj>', 'put <obj> inside <container>', "
            "'put back <obj>', 'push <obj> forward|backward|left|right', 'put <obj> on slope'"
        )


def camera_actions() -> list[Action]:
    """All camera actions, in their canonical order."""
    return [Action(k) for k in Kind if k.is_camera]


def parse_allowed(allowed: Iterable[str] | None) -> frozenset[Kind]:
    """Action kinds from names: ``camera`` (all camera actions), a kind such as ``pick_up``, or ``all``."""
    if allowed is None:
        return frozenset(Kind)
    if isinstance(allowed, str):  # iterating it would read "camera" as six one-letter kinds
        raise ConfigError(f"allowed actions must be a list of kinds, got the string {allowed!r}")
    kinds: set[Kind] = set()
    for item in allowed:
        if item == "all":
            kinds.update(Kind)
        elif item == "camera":
            kinds.update(CAMERA_KINDS)
        else:
            try:
                kinds.add(Kind(item))
            except ValueError:
                choices = ", ".join(["all", "camera"] + [k.value for k in Kind])
                raise ConfigError(f"unknown action kind {item!r} in allowed actions (choose from {choices})") from None
    return frozenset(kinds)
