"""The object registry's schema: what a scene's author says about each object (no MuJoCo).

Task records carry registries, so this module is imported wherever records are read; it must
stay free of MuJoCo for the search and the task schema to import without it.
"""

from __future__ import annotations

import re
from typing import Any

from pydantic import BaseModel, ConfigDict, field_validator, model_validator

OBJECT_NAME = re.compile(r"^[A-Za-z][A-Za-z0-9_]*$")


class ObjectSpec(BaseModel):
    """One entry of a scene's object registry."""

    model_config = ConfigDict(extra="forbid", frozen=True, use_attribute_docstrings=True)

    name: str
    """Registry name used in actions and answers (letters, digits, underscores)."""
    body: str = ""
    """MJCF body that is this object (defaults to ``name``)."""
    category: str = "object"
    """Object category, e.g. ``pencil``, ``cube``, ``container``."""
    display_name: str = ""
    """Human-readable name shown to agents (defaults to ``name`` with spaces)."""
    movable: bool | None = None
    """Whether physics and pushes may move it; ``None`` means: it has a free joint."""
    graspable: bool = False
    """Whether ``pick_up`` is offered for it (needs a free joint)."""
    container: bool = False
    """Whether ``put <obj> inside`` it is offered."""
    slope: bool = False
    """Whether it is the scene's inclined plane (``put <obj> on slope``)."""

    @model_validator(mode="before")
    @classmethod
    def _fill_defaults(cls, data: Any) -> Any:
        if isinstance(data, dict):
            data = dict(data)
            name = data.get("name", "")
            data.setdefault("body", name)
            if not data.get("body"):
                data["body"] = name
            if not data.get("display_name"):
                data["display_name"] = str(name).replace("_", " ")
        return data

    @field_validator("name")
    @classmethod
    def _check_name(cls, name: str) -> str:
        if not OBJECT_NAME.match(name):
            raise ValueError(f"object name {name!r} must start with a letter and use only letters, digits and '_'")
        return name
