"""The :class:`Method` type and its registry: one object per method name of ``config.method``.

The client solves with ``METHODS[name].solve``; the benchmark takes a method's identity settings,
its width label and its call budget from it; the report's tables list the methods in registry
order. Nothing above this package branches on a method's name.
"""

from __future__ import annotations

import json
from abc import ABC, abstractmethod
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any, get_args

from pw_ray.agents.base import Agents
from pw_ray.config import MethodName, RunConfig, SearchConfig
from pw_ray.errors import ConfigError
from pw_ray.search.interfaces import TaskWorld
from pw_ray.search.result import SolveResult
from pw_ray.tasks.records import TaskRecord
from pw_ray.world.observation import EncodedImage, Needs


@dataclass
class Calls:
    """Calls of one role: how many, their images and their text tokens."""

    calls: int = 0
    images: int = 0
    text_tokens: int = 0

    def add(self, images: int, text_tokens: int, calls: int = 1) -> None:
        self.calls += calls
        self.images += images
        self.text_tokens += text_tokens * calls


def prompt_tokens(system: str, schema: Mapping[str, object], task: TaskRecord) -> int:
    """A call's text tokens, estimated as a quarter of its characters: system prompt, schema,
    question and options."""
    return (len(system) + len(json.dumps(schema)) + len(task.question) + len(json.dumps(task.options))) // 4


def reference_count(task: TaskRecord) -> int:
    """How many reference images every call about ``task`` carries."""
    spec = task.mujoco
    return len(spec.reference_images) if spec is not None else 0


def flatten(prefix: str, value: Any) -> dict[str, Any]:
    """``{"a": {"b": 1}}`` -> ``{"prefix.a.b": 1}``; lists stay values."""
    if isinstance(value, Mapping) and value:
        out: dict[str, Any] = {}
        for key, inner in value.items():
            out.update(flatten(f"{prefix}.{key}", inner))
        return out
    return {prefix: value}


def without_added_defaults(settings: dict[str, Any], added: Mapping[str, Any]) -> dict[str, Any]:
    """``settings`` without the keys of ``added`` while they hold the value given there: settings
    added after rows were written, whose value there reproduces what those rows ran, so that the
    rows keep their identity (and run again once such a setting changes)."""
    return {k: v for k, v in settings.items() if k not in added or v != added[k]}


class Method(ABC):
    """One way of answering a question on a world with agents."""

    name: str
    """Its name in ``config.method`` and in result rows."""
    label: str
    """Its column in the report's Table 1."""
    frames = False
    """Whether its agents are shown the intermediate frames of physical actions (so the world
    renders them)."""
    widths = False
    """Whether it keeps a width of branches per step: its rows name the width (``schedule`` or
    ``K=k``) and Table 2 compares them."""

    def needs(self, agents: Needs, search: SearchConfig) -> Needs:
        """What the world renders and ships for one solve: what its agents use, plus what the
        trace keeps (route images and thumbnails).

        Route images are the agents' own encoding where they have one; otherwise a JPEG, because
        the actor cannot know which candidates will end on the route and so encodes every one (a
        JPEG costs a small part of a PNG, which costs more than the render: docs/world.md).
        """
        image = agents.image if agents.image != "none" or not search.route_images else "jpeg"
        return replace(agents, image=image, thumbnail=search.thumbnails, frames=agents.frames and self.frames)

    def width(self, fixed_k: int | None, search: SearchConfig | None = None) -> str:
        """The width its rows record: ``K=k`` for a fixed width, ``verifier`` (``verifier K=k``
        when told) for a verifier-selected one (of ``search``, the variant's), else ``schedule``
        or ``-``."""
        if fixed_k:
            return f"K={fixed_k}"
        if self.widths and search is not None and search.schedule.kind == "verifier":
            told = search.schedule.verifier_k
            return f"verifier K={told}" if told else "verifier"
        return "schedule" if self.widths else "-"

    @abstractmethod
    def settings(self, config: RunConfig) -> dict[str, Any]:
        """The settings of ``config`` that change its results, as ``{dotted key: value}`` (part
        of a row's identity: changing any of them reruns the row)."""

    @abstractmethod
    async def solve(
        self,
        task: TaskRecord,
        world: TaskWorld,
        agents: Agents,
        references: Sequence[EncodedImage],
        config: RunConfig,
    ) -> SolveResult:
        """Answer ``task`` (without its ground truth) on ``world`` with ``agents``."""

    @abstractmethod
    def calls(self, task: TaskRecord, actions: int, config: RunConfig, max_images: int) -> tuple[Calls, Calls]:
        """(verifier calls, answer and policy calls) of one question run to its step budget, with
        ``actions`` executable at the start and at most ``max_images`` images per request."""


METHODS: dict[str, Method] = {}
"""Every method by name, in the order the report's tables list them."""


def register(method: Method) -> Method:
    """Add ``method`` to :data:`METHODS` (each method module registers its own)."""
    if method.name not in get_args(MethodName):
        raise ConfigError(f"method {method.name!r} is not in pw_ray.config.MethodName: add its name there")
    METHODS[method.name] = method
    return method


def method_named(name: str) -> Method:
    """The registered method ``name``; an unknown name is a ConfigError listing the known ones."""
    try:
        return METHODS[name]
    except KeyError:
        raise ConfigError(f"unknown method {name!r} (choose from {', '.join(METHODS)})") from None
