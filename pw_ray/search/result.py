"""What solving one question returns: the answer, its correctness, the route and a full trace."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any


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
    stop_reason: str = ""
    candidates: int = 0
    renders: int = 0
    duplicates_pruned: int = 0
    replay_mismatches: int = 0
    verifier_calls: int = 0
    answer_calls: int = 0
    policy_calls: int = 0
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
    replay_faults: list[str] = field(default_factory=list)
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
