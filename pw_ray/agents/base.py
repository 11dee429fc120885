"""The agent roles' contracts: what each agent is handed and what it returns.

Agents receive exactly what a vision-language model would: the question, its options, reference
images and the images of a route or of candidate branches (with depth and segmentation channels).
They never receive ground truth or scene-author knowledge: :meth:`Question.from_task` drops the
answer and the registry's ``targets`` (which name the objects that decide the question).

Actions cross these contracts as :class:`~pw_ray.world.actions.Action` objects; their names are
text only inside a prompt (:mod:`pw_ray.agents.vlm`) and in traces.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from contextlib import AbstractContextManager, contextmanager
from contextvars import ContextVar
from dataclasses import dataclass, field
from typing import Any, Protocol, TypeVar

from pw_ray.errors import ActionError
from pw_ray.tasks.records import TaskRecord
from pw_ray.world.actions import Action
from pw_ray.world.observation import EncodedImage, Needs, Observation


@dataclass(frozen=True)
class Question:
    """A task as agents see it: no answer."""

    id: str
    text: str
    options: Any
    answer_type: str
    category: str
    subcategory: str
    reference_images: tuple[EncodedImage, ...] = field(default=(), repr=False)
    """The task's reference images as stored (:func:`pw_ray.tasks.references.load_reference_images`)."""

    @classmethod
    def from_task(cls, task: TaskRecord, reference_images: Sequence[EncodedImage] = ()) -> Question:
        return cls(
            id=task.id,
            text=task.question,
            options=task.options,
            answer_type=task.answer_type,
            category=task.big_task,
            subcategory=task.small_task,
            reference_images=tuple(reference_images),
        )

    @property
    def option_texts(self) -> list[str]:
        if isinstance(self.options, dict):
            return [str(v) for v in self.options.values()]
        return [str(v) for v in self.options or ()]


@dataclass(frozen=True, eq=False)
class View:
    """One step of a route: the actions that led here, the post-action image, and for physical
    actions the intermediate frames (evidence for the verifier only)."""

    actions: tuple[Action, ...]
    observation: Observation
    frames: tuple[Observation, ...] = ()

    @property
    def last_action(self) -> Action | None:
        return self.actions[-1] if self.actions else None


@dataclass(frozen=True, eq=False)
class Candidate:
    """A branch offered to the verifier: an id, its full action sequence and what it shows.

    ``route`` is the candidate's own parent chain (root first, the parent last), which may differ
    from the history (the current top route) when several branches are kept; empty means the
    candidate extends the history.
    """

    id: str
    view: View
    route: tuple[View, ...] = field(default=(), repr=False)


@dataclass(frozen=True)
class AnswerReply:
    """The answer agent's reply: free-text answer, confidence in [0, 1], reasoning."""

    answer: str
    confidence: float
    reasoning: str = ""


@dataclass(frozen=True)
class ActiveReply:
    """The Active policy's reply: the next action, or that it stops, and its current answer.

    ``action`` is ``None`` when the policy stops (``stop``) and when its reply named no action it
    was offered (an invalid reply: ``reasoning`` says what it named); the Active loop ends on
    either, with different stop reasons.
    """

    action: Action | None
    reasoning: str
    answer: str
    confidence: float
    stop: bool = False

    def __post_init__(self) -> None:
        if self.stop and self.action is not None:
            raise ActionError(f"an Active reply that stops names no action, got stop with {self.action.name!r}")


@dataclass(frozen=True)
class Selection:
    """A verifier's chosen subset: the ids its reply named, in its order (first = rank 1), as
    named (unknown ids and repeats included: the search reads them), or that the reply could
    not be read at all (``readable=False``, ``ids`` empty)."""

    ids: tuple[str, ...]
    readable: bool = True


class Verifier(Protocol):
    """Ranks candidates (``rank``: the returned list orders every candidate id, most informative
    first) or selects among them (``select``: the ones worth keeping, best first; told ``keep``,
    exactly that many, else as many as it judges worth keeping)."""

    async def rank(self, question: Question, history: Sequence[View], candidates: Sequence[Candidate]) -> list[str]: ...

    async def select(
        self, question: Question, history: Sequence[View], candidates: Sequence[Candidate], *, keep: int | None
    ) -> Selection: ...


@dataclass(frozen=True)
class Earlier:
    """An earlier checkpoint, as the answer agent may be told it (``search.answer_evidence``
    ``top1-route`` and ``all``): its step, answer, confidence and whether Valid() accepted it."""

    step: int
    answer: str
    confidence: float
    conclusive: bool


class Answerer(Protocol):
    """Answers from the route's post-action observations (one per depth) and the reference images.

    With ``force=True`` it must pick an answer even when unsure (the baselines' final choice).
    With ``frames=True`` the views' intermediate frames are evidence too, and ``route`` may be
    any list of views (``search.answer_evidence``); ``earlier`` are the earlier checkpoints.
    """

    async def answer(
        self,
        question: Question,
        route: Sequence[View],
        *,
        force: bool = False,
        frames: bool = False,
        earlier: Sequence[Earlier] = (),
    ) -> AnswerReply: ...


class ActivePolicy(Protocol):
    """Chooses one of ``actions`` (those executable now), or stops, from the current observation
    and the history (no lookahead); ``earlier`` are its earlier replies, told as text when the
    history it is shown is a window of its views (``active.view_window``)."""

    async def act(
        self, question: Question, history: Sequence[View], actions: Sequence[Action], *, earlier: Sequence[Earlier] = ()
    ) -> ActiveReply: ...


@dataclass(frozen=True)
class Agents:
    """The three roles, from one backend, and what they use of each observation."""

    verifier: Verifier
    answerer: Answerer
    policy: ActivePolicy
    needs: Needs = field(default_factory=Needs)
    """The channels the roles read (and in what form): the world renders and ships only these."""


T = TypeVar("T")


@dataclass
class Queued:
    """Seconds agent calls spent queued for a resource shared with other questions (the offline
    agents' one thread) before their own work began: time the question waited, not time it used."""

    seconds: float = 0.0


_queued: ContextVar[Queued | None] = ContextVar("pw_ray_agents_queued", default=None)


@contextmanager
def scoped(var: ContextVar[T | None], value: T) -> Iterator[T]:
    """``var`` holds ``value`` inside the block (in this task and the tasks it starts), so that
    a concurrent question, in its own task, keeps its own account."""
    token = var.set(value)
    try:
        yield value
    finally:
        var.reset(token)


def counting_queued() -> AbstractContextManager[Queued]:
    """Add up what :func:`note_queued` reports for the agent calls made inside."""
    return scoped(_queued, Queued())


def note_queued(seconds: float) -> None:
    """Report that an agent call waited ``seconds`` for a shared resource before it began (a
    no-op outside :func:`counting_queued`)."""
    queued = _queued.get()
    if queued is not None:
        queued.seconds += seconds
