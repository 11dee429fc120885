"""The task-family type: what a family declares, what it generates, and what its construction knows.

A family poses one subcategory: a generator ``make(rng, index)`` returns a :class:`Draft` (the
question, its ground truth and its scene, plus the :class:`Witness`), and :meth:`Family.instance`
turns it into a typed :class:`Instance`: the ESI-style record and, apart from it, the witness
(never part of the record, so no agent can read it).
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from pw_ray.tasks.families.routes import CAMERA_BOUNDS, START_CAMERA
from pw_ray.tasks.records import TaskRecord

#: How a family's answer is given: yes or no, one of the options, a whole number, or the options
#: in an order.
AnswerForm = Literal["yesno", "option", "integer", "sequence"]
#: The record's ``answer_type`` of each form: a yes/no question is a choice between its two
#: options, ``["yes", "no"]``.
ANSWER_TYPES: dict[AnswerForm, str] = {
    "yesno": "choice",
    "option": "choice",
    "integer": "count",
    "sequence": "sequence",
}
Tier = Literal["standard", "hard"]


@dataclass(frozen=True)
class Witness:
    """What an instance's construction knows about its evidence; for checks, never for agents."""

    deciding: tuple[str, ...]
    """Registry objects the answer depends on: an explorer must see each of them."""
    hidden: tuple[str, ...] = ()
    """Those of ``deciding`` that the start view does not show."""
    route: tuple[str, ...] = ()
    """Action names from the start state on whose views every ``deciding`` object is seen."""
    in_view: tuple[str, ...] = ()
    """Objects the start view does show (decoys of the options in plain view, the options' objects)."""
    side_on: tuple[str, str] | None = None
    """A pair whose gap decides the answer: seen end-on at the start, side-on on the route."""


@dataclass(frozen=True)
class Draft:
    """What a generator builds for one instance: the record's body and the witness."""

    question: str
    answer: str | list[list[str]]
    """The ground truth: an option, a count as text, or the list of acceptable orders."""
    options: list[str]
    mjcf: str
    objects: list[dict[str, object]]
    """The object registry, as ``metadata.mujoco.objects`` entries."""
    targets: list[str]
    witness: Witness


@dataclass(frozen=True)
class Instance:
    """One generated question: the record agents are given (without its answer) and what its
    construction knows about it."""

    record: TaskRecord
    witness: Witness


@dataclass(frozen=True)
class Family:
    """One subcategory's generator and what it declares about its questions."""

    slug: str
    """Short name: record ids are ``<slug>-<index>`` and ``metadata.generator`` is the slug."""
    category: str
    """ESI-Bench category (the record's ``big_task``), exactly as ESI-Bench names it."""
    subcategory: str
    """Subcategory (the record's ``small_task``): ESI-Bench's name where ``esi``, else pw_ray's own."""
    esi: bool
    """Whether ``subcategory`` is one of ESI-Bench's; ``False`` for a family that is pw_ray's own."""
    runner_task: str
    """The record's ``runner_task``: the kind of question, shared by related families."""
    answer_form: AnswerForm
    make: Callable[[np.random.Generator, int], Draft] = field(repr=False)
    """Builds instance ``index``'s :class:`Draft` from the generator seeded for it."""
    actions: tuple[str, ...] = ("camera",)
    """The action kinds the records allow (``metadata.mujoco.actions``); beyond ``camera``, the
    family's extra actions."""
    tier: Tier = "standard"
    """``standard`` or ``hard`` (two occluders, containers seen only from above, decoys)."""
    extra_inputs: tuple[str, ...] = ()
    """What agents are given besides the question and the views (e.g. reference images)."""
    forced_every_checkpoint: bool = False
    """Whether the released code asks every checkpoint of this subcategory as a forced choice (it
    does for its occlusion questions). Read by the search only where ``search.forced_checkpoints``
    is ``declared`` (the released profile); records do not carry it, so they keep their bytes."""

    @property
    def key(self) -> tuple[str, str]:
        """The registry key: (category, subcategory)."""
        return self.category, self.subcategory

    def seed(self, index: int) -> int:
        """Instance ``index``'s seed, derived from the slug and the index."""
        return int.from_bytes(hashlib.sha256(json.dumps([self.slug, index]).encode()).digest()[:4], "little")

    def instance(self, index: int) -> Instance:
        """Instance ``index``: the same record and witness, byte for byte, in every process."""
        seed = self.seed(index)
        draft = self.make(np.random.default_rng(seed), index)
        mujoco = {
            "mjcf": draft.mjcf,
            "objects": draft.objects,
            "actions": list(self.actions),
            "targets": draft.targets,
            "camera": START_CAMERA,
            "camera_bounds": CAMERA_BOUNDS,
        }
        metadata: dict[str, Any] = {"generator": self.slug, "tier": self.tier, "seed": seed, "mujoco": mujoco}
        raw = {
            "id": f"{self.slug}-{index:03d}",
            "big_task": self.category,
            "small_task": self.subcategory,
            "runner_task": self.runner_task,
            "scene": "pw_ray_builtin",
            "room": "tabletop",
            "question": draft.question,
            "answer": draft.answer,
            "answer_type": ANSWER_TYPES[self.answer_form],
            "options": draft.options,
            "metadata": metadata,
        }
        return Instance(TaskRecord.from_record(raw, where=f"builtin:{self.slug}"), draft.witness)
