"""What solving one question returns: the answer, its correctness, the route and a full trace.

Why a search stopped, why a node was pruned and what kind of fault was detected are closed sets
of strings (``Literal`` types that mypy checks): results, traces, bench rows and reports hold
exactly these strings, so rows written by older runs read the same.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any, Literal

StopReason = Literal[
    "confident",
    "budget",
    "no executable action",
    "only duplicate worlds",
    "stop",
    "invalid action",
    "single view",
]
"""Why a method stopped exploring.

- ``confident``: a valid answer whose confidence passed the method's threshold;
- ``budget``: the step budget (``L``, or Active's ``max_steps``);
- ``no executable action``: ParallelWorld's retained branches offer no action;
- ``only duplicate worlds``: every ParallelWorld candidate repeats a world of its route;
- ``stop``: the Active policy stopped;
- ``invalid action``: the Active policy named an action it was not offered;
- ``single view``: Passive, whose budget is the start view.
"""

PruneReason = Literal["duplicate"]
"""Why a node was neither rendered nor ranked: ``duplicate``, the same world as a sibling or an
ancestor on its route."""

FaultKind = Literal["probe mismatch", "replay state mismatch", "replay image mismatch"]
"""A world simulated twice that differed: the rendered child's state is not the probed one
(``probe mismatch``), or a kept child's replay from its parent gave another state (``replay state
mismatch``) or the same state but another image (``replay image mismatch``)."""


@dataclass(frozen=True)
class Fault:
    """A detected fault: one action, simulated again at one step, gave a different child."""

    kind: FaultKind
    step: int
    action: str
    """The action's name."""

    @property
    def message(self) -> str:
        """One line, as results and traces hold it."""
        if self.kind == "probe mismatch":
            return f"step {self.step}: {self.action!r} gave a different state when rendered than when probed"
        if self.kind == "replay state mismatch":
            return f"step {self.step}: replay of {self.action!r} gave a different state than its candidate"
        return f"step {self.step}: replay of {self.action!r} rendered a different image than its candidate"

    def __str__(self) -> str:
        return self.message


@dataclass
class Checkpoint:
    """The answer agent's reply at one step, and whether Valid() accepted it."""

    step: int
    answer: str
    confidence: float
    valid: bool
    reasoning: str = ""


@dataclass
class StepTrace:
    """One search step."""

    step: int
    width: int
    candidates: int
    """|C_t|: executable actions summed over the retained branches."""
    rendered: int
    duplicates: int
    kept: list[int]
    seconds: dict[str, float] = field(default_factory=dict)


@dataclass
class Stats:
    """Counts and timings for one question."""

    steps: int = 0
    stop_reason: StopReason | None = None
    """``None`` only while the method runs."""
    candidates: int = 0
    renders: int = 0
    duplicates_pruned: int = 0
    replay_mismatches: int = 0
    """Detected faults of every kind (:data:`FaultKind`): worlds that differed when simulated again."""
    verifier_calls: int = 0
    answer_calls: int = 0
    policy_calls: int = 0
    verifier_images: int = 0
    """Images shown to the verifier, over all its calls: route views, candidate images and their
    action frames (reference images not counted; a VLM verifier repeats the route per chunk, which
    this does not count)."""
    selection_unreadable: int = 0
    """Verifier-selected steps (``schedule.kind: verifier``) whose reply could not be read: they
    kept the fallback (the first ``verifier_k`` candidates, or the first one)."""
    selection_empty: int = 0
    """Verifier-selected steps whose reply named no candidate on offer: they kept the first
    ``verifier_k`` candidates, or every one."""
    speculative_cancelled: int = 0
    wall_s: float = 0.0
    model_calls: int = 0
    """HTTP calls to the model API (VLM agents; repairs and chunks included)."""
    input_tokens: int = 0
    output_tokens: int = 0
    images_sent: int = 0
    model_retries: int = 0
    rate_limited: int = 0
    """429 responses seen."""
    invalid_replies: int = 0
    unusable_replies: int = 0
    """Billed provider replies whose content could not be used (unreadable, cut off, refused);
    counted in the tokens and the cost."""
    refusals: int = 0
    """Model calls refused by the model or withheld by a content filter (each an abstention)."""
    cost: float | None = 0.0
    """Estimated dollars, from the provider's price table; ``None`` (unknown) when a model that
    was called has no price."""
    busy_s: float | None = None
    """Seconds of work the question used: ``sim_s + agent_s`` (wall time also counts waiting for
    simulators and models that other questions hold). ``None`` when not measured."""
    sim_s: float | None = None
    """Simulator seconds, as the simulators measured them (opening the world, probes, renders)."""
    agent_s: float | None = None
    """Seconds inside agent calls, less the rate-limiter waits where those are known."""
    limiter_wait_s: float | None = None
    """Seconds agent calls waited for the cluster-wide rate limiter; 0 for offline agents,
    ``None`` where not measured."""

    @property
    def agent_calls(self) -> int:
        return self.verifier_calls + self.answer_calls + self.policy_calls


@dataclass
class SolveResult:
    """The outcome of one method on one question."""

    task_id: str
    method: str
    answer: str
    """The answer agent's final text."""
    parsed: Any
    """Valid(answer): the normalized answer, or ``None`` when invalid."""
    confidence: float
    reasoning: str
    correct: bool | None
    """``None`` when the task carries no ground truth; the search never grades (the client does,
    after the search, so the driver never holds the answer)."""
    route: list[str]
    """Action names along the final top-1 route."""
    stats: Stats
    checkpoints: list[Checkpoint] = field(default_factory=list)
    steps: list[StepTrace] = field(default_factory=list)
    nodes: list[dict[str, Any]] = field(default_factory=list)
    """Every node: id, parent, action, depth, verifier rank, kept / pruned."""
    replay_faults: list[Fault] = field(default_factory=list)
    """Every detected fault, in order; serialised as their messages."""
    route_images: list[bytes] = field(default_factory=list, repr=False)
    """Each route observation as the world encoded it (PNG, or the JPEG a VLM run's models saw),
    root first (when ``search.route_images`` is on)."""
    thumbnails: dict[int, bytes] = field(default_factory=dict, repr=False)
    """Node id -> small JPEG of every rendered node (when ``search.thumbnails`` is on)."""
    forced: bool = False
    """The final answer came from a forced final choice (``force=True``): the method reached
    the end of its exploration (the step budget, or no step left to take) without a valid and
    confident answer."""

    def __repr__(self) -> str:  # the whole trace is in the fields; a repr is for a glance
        confidence = f"{self.confidence:.2f}" if isinstance(self.confidence, float) else repr(self.confidence)
        return (
            f"SolveResult(task_id={self.task_id!r}, method={self.method!r}, answer={_clip(self.answer)!r}, "
            f"confidence={confidence}, correct={self.correct}, steps={self.stats.steps})"
        )

    def to_dict(self) -> dict[str, Any]:
        out = asdict(self)
        out.pop("route_images")
        out.pop("thumbnails")
        out["stats"]["agent_calls"] = self.stats.agent_calls
        out["parsed"] = list(self.parsed) if isinstance(self.parsed, tuple) else self.parsed
        out["replay_faults"] = [f.message for f in self.replay_faults]
        return out

    def decisions(self) -> dict[str, Any]:
        """Everything except timings: equal for equal runs (speculation on or off, faults or not)."""
        out = self.to_dict()
        for key in ("wall_s", "busy_s", "sim_s", "agent_s", "limiter_wait_s"):
            out["stats"].pop(key)
        out["stats"].pop("speculative_cancelled")
        out["stats"].pop("renders")  # includes speculative work, which depends on timing
        for key in ("model_calls", "input_tokens", "output_tokens", "images_sent", "cost"):
            out["stats"].pop(key)  # cancelled speculative model calls count too
        for step in out["steps"]:
            step.pop("seconds")
        return out


def _clip(text: str, limit: int = 60) -> str:
    return text if len(text) <= limit else text[: limit - 3] + "..."
