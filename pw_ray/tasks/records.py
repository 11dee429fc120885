"""ESI-Bench-compatible task records and their MuJoCo extension.

A record has ESI-Bench's fields (``id, big_task, small_task, runner_task, scene, room, question,
answer, answer_type, options_json, image_paths_json, metadata_json``); the ``*_json`` fields may
be JSON strings (as in ESI's files) or already-decoded values. What pw_ray needs to build the
MuJoCo world lives under ``metadata["mujoco"]`` (see :class:`MujocoSpec` and docs/tasks.md).
Ground truth (``answer``) is never handed to an agent.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator

from pw_ray.config import WorldConfig
from pw_ray.errors import TaskError
from pw_ray.world.actions import parse_allowed
from pw_ray.world.registry import ObjectSpec

if TYPE_CHECKING:
    from pw_ray.world.scene import Scene

ANSWER_TYPES = ("choice", "count", "sequence", "yesno")
BUILTIN_SCENE_PREFIX = "builtin:"


class MujocoSpec(BaseModel):
    """``metadata.mujoco``: how to build the task's MuJoCo world."""

    model_config = ConfigDict(extra="forbid", frozen=True, use_attribute_docstrings=True)

    scene: str = ""
    """MJCF file path relative to the task file, or ``builtin:<scene id>``. Leave empty with ``mjcf``."""
    mjcf: str = ""
    """Inline MJCF text (generated tasks carry their scene this way)."""
    objects: tuple[ObjectSpec, ...] = ()
    """The object registry: name -> body, category, display name and flags."""
    camera: dict[str, Any] | None = None
    """Start camera pose: ``{pos: [x, y, z], yaw: deg, pitch: deg}``."""
    camera_bounds: tuple[tuple[float, float, float], tuple[float, float, float]] | None = None
    """Box the camera must stay inside: ``[[xmin, ymin, zmin], [xmax, ymax, zmax]]``."""
    actions: tuple[str, ...] = ("camera",)
    """Allowed action kinds: ``camera``, ``all`` or kinds such as ``pick_up``, ``push``."""
    targets: tuple[str, ...] = ()
    """Registry names of the task-relevant objects (what the verifier should look for)."""
    reference_images: tuple[str, ...] = ()
    """Reference image files (relative to the task file) shown to every agent."""

    @field_validator("actions")
    @classmethod
    def _known_kinds(cls, actions: tuple[str, ...]) -> tuple[str, ...]:
        parse_allowed(actions)  # an unknown kind fails as the record loads, naming file and record
        return actions

    @property
    def builtin_id(self) -> str | None:
        """The built-in scene's id where ``scene`` is ``builtin:<scene id>``, else ``None``."""
        return self.scene[len(BUILTIN_SCENE_PREFIX) :] if self.scene.startswith(BUILTIN_SCENE_PREFIX) else None


class TaskRecord(BaseModel):
    """One question. Build with :func:`pw_ray.load_tasks` or :meth:`from_record`."""

    model_config = ConfigDict(extra="forbid", frozen=True, use_attribute_docstrings=True)

    id: str
    """Unique record id."""
    big_task: str
    """ESI category, e.g. ``Perceptual Grounding``."""
    small_task: str
    """ESI subcategory, e.g. ``Partial Occlusion``."""
    runner_task: str = ""
    """ESI runner name (informational)."""
    scene: str = ""
    """ESI scene name (informational; the MuJoCo scene is ``metadata.mujoco``)."""
    room: str = ""
    """ESI room name (informational)."""
    question: str
    """The question text shown to agents."""
    answer: Any = None
    """Ground truth: text, a number as text, a list of acceptable sequences, or a dict of parts."""
    answer_type: str = "choice"
    """``choice``, ``count``, ``sequence`` or ``yesno``."""
    options: Any = Field(default_factory=list)
    """Options: a list, or a dict of labelled options (ESI ``options_json``)."""
    image_paths: tuple[str, ...] = ()
    """Images named by the record (ESI ``image_paths_json``)."""
    metadata: dict[str, Any] = Field(default_factory=dict)
    """Free-form metadata (ESI ``metadata_json``); ``metadata.mujoco`` builds the world."""
    source: str = Field(default="", exclude=True)
    """File the record came from (not serialized); relative paths resolve against it."""
    where: str = Field(default="", exclude=True)
    """Where it was read, file and line (``tasks.jsonl:3``), for messages (not serialized)."""

    @field_validator("id", mode="before")
    @classmethod
    def _id_as_text(cls, value: Any) -> Any:
        return str(value) if isinstance(value, int) else value

    @field_validator("answer_type")
    @classmethod
    def _known_type(cls, value: str) -> str:
        if value not in ANSWER_TYPES:
            raise ValueError(f"unknown answer_type {value!r} (allowed: {', '.join(ANSWER_TYPES)})")
        return value

    # -- construction from ESI-style dicts --------------------------------------------------

    @classmethod
    def from_record(cls, raw: Any, where: str, source: str | Path = "") -> TaskRecord:
        """Validate one raw record; errors name ``where`` (file and line), the id and the field. No
        file is read: :func:`pw_ray.load_tasks` checks the reference images, the world the scene."""
        if not isinstance(raw, dict):
            raise TaskError(f"{where}: a task record must be a JSON object, got {type(raw).__name__}")
        data = dict(raw)
        rid = data.get("id", "?")
        for esi, ours in (
            ("options_json", "options"),
            ("image_paths_json", "image_paths"),
            ("metadata_json", "metadata"),
        ):
            if esi in data:
                if ours in data:
                    raise TaskError(f"{where}: record {rid}: give either {esi!r} or {ours!r}, not both")
                data[ours] = _maybe_json(data.pop(esi), where, rid, esi)
        if isinstance(data.get("answer"), str) and data["answer"][:1] in "[{":
            data["answer"] = _maybe_json(data["answer"], where, rid, "answer")
        try:
            record = cls.model_validate({**data, "source": str(source), "where": where})
        except ValidationError as exc:
            problems = "; ".join(_describe(err) for err in exc.errors())
            raise TaskError(f"{where}: record {rid}: {problems}") from exc
        record.mujoco  # validate the extension now, not when the world is built  # noqa: B018
        return record

    # -- views --------------------------------------------------------------------------------

    @property
    def category(self) -> str:
        return self.big_task

    @property
    def subcategory(self) -> str:
        return self.small_task

    @property
    def mujoco(self) -> MujocoSpec | None:
        """The MuJoCo extension, or ``None`` for a record without one (e.g. raw ESI-Bench)."""
        raw = self.metadata.get("mujoco")
        if raw is None:
            return None
        try:
            return MujocoSpec.model_validate(raw)
        except ValidationError as exc:
            problems = "; ".join(_describe(err, prefix="metadata.mujoco.") for err in exc.errors())
            raise TaskError(f"{self.where or self.source or '<record>'}: record {self.id}: {problems}") from exc

    @property
    def targets(self) -> tuple[str, ...]:
        spec = self.mujoco
        return spec.targets if spec else ()

    @property
    def allowed_actions(self) -> Sequence[str] | None:
        spec = self.mujoco
        return spec.actions if spec else None

    def without_answer(self) -> TaskRecord:
        """A copy with the ground truth removed: what agents may see."""
        return self.model_copy(update={"answer": None})

    def to_esi(self) -> dict[str, Any]:
        """The record in ESI's on-disk shape (``*_json`` fields as JSON strings)."""
        answer = self.answer if isinstance(self.answer, str) or self.answer is None else json.dumps(self.answer)
        return {
            "id": self.id,
            "big_task": self.big_task,
            "small_task": self.small_task,
            "runner_task": self.runner_task,
            "scene": self.scene,
            "room": self.room,
            "question": self.question,
            "answer": answer,
            "answer_type": self.answer_type,
            "options_json": json.dumps(self.options),
            "image_paths_json": json.dumps(list(self.image_paths)),
            "metadata_json": json.dumps(self.metadata, sort_keys=True),
        }

    # -- the world ----------------------------------------------------------------------------

    def load_scene(self, config: WorldConfig) -> Scene:
        """Compile this task's MuJoCo scene (cached per process); see :mod:`pw_ray.tasks.scenes`."""
        from pw_ray.tasks.scenes import load_task_scene  # MuJoCo loads only when a world is built

        return load_task_scene(self, config)


def _maybe_json(value: Any, where: str, rid: Any, field: str) -> Any:
    if not isinstance(value, str):
        return value
    if value.strip() == "":
        return [] if field != "metadata_json" else {}
    try:
        return json.loads(value)
    except json.JSONDecodeError as exc:
        if field == "answer":
            return value  # a plain-text answer that happens to start with a bracket
        raise TaskError(f"{where}: record {rid}: field {field!r} is not valid JSON: {exc}") from exc


def _describe(err: Any, prefix: str = "") -> str:
    key = prefix + ".".join(str(p) for p in err["loc"])
    if err["type"] == "extra_forbidden":
        return f"unknown field {key!r}"
    if err["type"] == "missing":
        return f"field {key!r} is missing"
    if err["type"] == "value_error" and "error" in err.get("ctx", {}):
        return f"field {key!r}: {err['ctx']['error']}"  # our validators' own words
    return f"field {key!r}: {err['msg']}"
