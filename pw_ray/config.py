"""Typed run configuration: one pydantic root, :class:`RunConfig`, loaded from YAML.

Every field has a default and a docstring (the docstrings are the configuration reference);
unknown keys are errors that name the key and the file. Later layers add their own sections
to :class:`RunConfig` rather than inventing separate configuration objects.
"""

from __future__ import annotations

import warnings
from contextvars import ContextVar
from pathlib import Path
from typing import Any, Literal, TypeVar

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from pw_ray.errors import ConfigError

#: The ``anthropic-version`` header the current anthropic SDK sends (``_constants.py``; the SDK
#: range is pinned in pyproject's test extras and checked by tests/vlm/test_sdk_types.py).
ANTHROPIC_API_VERSION = "2026-10-21"

#: The largest frame a renderer can draw: every scene is built with an offscreen buffer of at
#: least this size (``world/scene.py``), and MuJoCo cannot render beyond its buffer.
MAX_RENDER_WIDTH, MAX_RENDER_HEIGHT = 1280, 960

MethodName = Literal["parallelworld", "active", "passive"]
"""The names of the methods :mod:`pw_ray.methods` registers. Config sits below the methods, so
it holds their names, not their modules; the registry refuses to load when the two disagree."""

OFFLINE = "offline"
"""The agents backend that calls no model (the offline perception agents); every other backend
name is a model provider: ``vlm`` or a preset (:mod:`pw_ray.agents.backends`)."""


#: An observation channel (``world.observation`` renders and ships them). Defined here, at the
#: bottom, so that loading a config imports no numpy or Pillow.
Channel = Literal["rgb", "depth", "segmentation"]

#: Where the config being validated comes from (a file, ``--set ...``, ``RunConfig(...)``), while
#: a validation runs; ``None`` outside one.
_SOURCE: ContextVar[str | None] = ContextVar("pw_ray_config_source", default=None)


def _text_keys(data: Any, source: str, path: str = "") -> None:
    """Every mapping key is text: pydantic passes nested sections to ``__init__`` as keyword
    arguments, which would fail with a TypeError on a YAML key such as ``1:``."""
    items = data.items() if isinstance(data, dict) else enumerate(data) if isinstance(data, list | tuple) else ()
    for key, value in items:
        if isinstance(data, dict) and not isinstance(key, str):
            raise ConfigError(f"{source}: {path}{key!r}: keys must be text, got {type(key).__name__}")
        _text_keys(value, source, f"{path}{key}.")


class _Section(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, use_attribute_docstrings=True)

    def __init__(self, **data: Any) -> None:
        # keyword construction (``RunConfig(pool={...})``) is public API, so its errors are
        # ConfigErrors; pydantic also calls this for nested sections, whose errors the outermost
        # validation reports with the whole key path
        if _SOURCE.get() is not None:
            super().__init__(**data)
            return
        source = f"{type(self).__name__}(...)"
        _text_keys(data, source)
        token = _SOURCE.set(source)
        try:
            super().__init__(**data)
        except ValidationError as exc:
            raise ConfigError(format_validation_error(exc, source)) from exc
        finally:
            _SOURCE.reset(token)


class RenderConfig(_Section):
    """How observations are rendered."""

    width: int = Field(320, ge=16, le=MAX_RENDER_WIDTH)
    """Image width in pixels (at most 1280: the scenes' offscreen buffer)."""
    height: int = Field(240, ge=16, le=MAX_RENDER_HEIGHT)
    """Image height in pixels (at most 960: the scenes' offscreen buffer)."""
    shadows: bool = False
    """Render shadows. Off by default: on the CPU renderer they make every frame several times
    slower (docs/world.md, "Measured cost")."""
    reflections: bool = True
    """Render reflective materials (needed for mirror scenes)."""
    antialias: bool = True
    """Multisample rgb-only frames (what a VLM sees; the scene's ``offsamples``), at a cost on
    Mesa's CPU renderer (docs/world.md, "Measured cost"); frames with depth or segmentation are
    never multisampled (their channels must agree per pixel)."""
    channels: tuple[Channel, ...] = ("rgb", "depth", "segmentation")
    """Channels of each post-action observation of ``Simulator.step`` when not told otherwise
    (a run renders what its agents declare, ``Agents.needs``). rgb and depth are one render
    pass, segmentation a second."""
    frame_channels: tuple[Channel, ...] = ("rgb", "segmentation")
    """Channels the intermediate frames of physical actions may carry (of those a run needs)."""

    @model_validator(mode="after")
    def _rgb_first(self) -> RenderConfig:
        for name in ("channels", "frame_channels"):
            value = getattr(self, name)
            if "rgb" not in value:
                raise ValueError(f"{name} must include 'rgb', got {list(value)}")
            if len(set(value)) != len(value):
                raise ValueError(f"{name} lists a channel twice: {list(value)}")
        return self


class CameraConfig(_Section):
    """The agent camera and its actions (ESI-Bench vocabulary and step sizes)."""

    move_step: float = Field(0.25, gt=0)
    """Metres per move_forward/backward/left/right/up/down. Moves stay level."""
    turn_step_deg: float = Field(15.0, gt=0, le=90)
    """Degrees per turn_left/right/up/down."""
    pitch_limit_deg: float = Field(60.0, gt=0, lt=90)
    """Pitch is clamped to [-limit, +limit]; a turn that cannot move is not offered."""
    fovy_deg: float = Field(60.0, gt=5, lt=170)
    """Vertical field of view of an injected camera rig."""
    bounds_margin: float = Field(1.0, ge=0)
    """When a scene gives no camera bounds: metres added around the objects' bounding box."""
    clearance: float = Field(0.1, gt=0, le=1)
    """Metres the camera keeps from every solid geom (the camera is a body): a move whose straight
    path crosses a geom, or that ends closer than this to one, is not executable; turning in place
    always is. It must exceed the distance from the eye to the corners of the near clipping plane
    (0.042 m for the built-in scenes: znear 0.029 m at fovy 60 and 4:3), or surfaces would be cut
    open in view; 0.1 m, a small camera head, leaves a margin of more than 2x and still lets a
    0.25 m move reach any gap wider than 0.2 m."""
    seen_min_deg: float = Field(1.8, gt=0, le=30)
    """Smallest apparent size (degrees) at which an object counts as seen: the rays that decide
    what the camera saw form a grid through the view frustum, evenly spaced in the image, whose
    spacing is at most this angle (37 x 50 rays at fovy 60 and 4:3), so any object covering a
    square this wide in the image is hit by one. 1.8 degrees is what the suite's smallest objects
    (5 cm across) subtend from 1.59 m, beyond the table's farthest corner from the start camera
    (1.58 m)."""


class SettleConfig(_Section):
    """How physical actions settle the physics."""

    max_steps: int = Field(1500, ge=1)
    """Step cap: a physical action stops stepping here even if the world is still moving."""
    min_steps: int = Field(10, ge=0)
    """Always step at least this many times after an action."""
    rest_velocity: float = Field(0.005, gt=0)
    """The world is at rest when every joint speed is below this (m/s or rad/s) ..."""
    rest_steps: int = Field(25, ge=1)
    """... for this many consecutive steps."""
    frame_every: int = Field(60, ge=1)
    """Keep an intermediate frame every this many physics steps (plus the final one)."""
    max_frames: int = Field(8, ge=1)
    """At most this many intermediate frames per action (evenly thinned if more)."""
    push_speed: float = Field(0.6, gt=0)
    """Initial speed (m/s) a push gives an object."""
    drop_clearance: float = Field(0.01, ge=0)
    """Gap (m) left under an object placed on, inside or onto something before it drops."""


class WorldConfig(_Section):
    """The MuJoCo world layer: rendering, camera actions and physics settling."""

    render: RenderConfig = RenderConfig()
    """Observation rendering."""
    camera: CameraConfig = CameraConfig()
    """Camera actions."""
    settle: SettleConfig = SettleConfig()
    """Physical actions."""


class WidthConfig(_Section):
    """Branch widths at odd steps for one task category (even steps always keep 1)."""

    early: int = Field(3, ge=1)
    """Width of the first odd steps."""
    stable: int = Field(2, ge=1)
    """Width of the later odd steps."""
    early_steps: int = Field(3, ge=1)
    """Odd steps ``t <= early_steps`` use ``early``."""


class ScheduleConfig(_Section):
    """The width schedule K_t = g(t, q)."""

    kind: Literal["alternating", "fixed", "verifier"] = "alternating"
    """``alternating``: odd steps keep several branches (wider early), even steps keep 1;
    ``fixed``: every step keeps ``fixed_k`` (the ablation); ``verifier``: the verifier returns
    the subset of candidates to keep, in its order, and every one it names is kept (the authors'
    released code, docs/search.md "Paper, released code and pw_ray")."""
    fixed_k: int = Field(3, ge=1, le=16)
    """K for ``kind: fixed`` (the paper ablates 2, 3 and 4)."""
    verifier_k: int | None = Field(None, ge=1, le=16)
    """For ``kind: verifier``: the verifier is told to keep this many, and at most this many of
    its choice are kept (the released code's fixed top-K); unset, the verifier decides how many."""
    max_keep: int | None = Field(None, ge=1)
    """For ``kind: verifier``: keep at most this many per step whatever the reply (the verifier
    is not told); unset, no cap, as in the released code."""
    default: WidthConfig = WidthConfig()
    """Odd-step widths for categories not listed in ``categories``."""
    categories: dict[str, WidthConfig] = Field(
        default_factory=lambda: {
            "Perceptual Grounding": WidthConfig(early=3, stable=2),
            "Enumerative Perception": WidthConfig(early=4, stable=2),
            "Spatial Relations": WidthConfig(early=3, stable=2),
            "Metric Comparison": WidthConfig(early=3, stable=2),
            "Physical Structure": WidthConfig(early=3, stable=2),
            "Physical Dynamics": WidthConfig(early=4, stable=2),
        }
    )
    """Odd-step widths per task category (``big_task``)."""

    @model_validator(mode="after")
    def _told_within_cap(self) -> ScheduleConfig:
        if self.verifier_k is not None and self.max_keep is not None and self.verifier_k > self.max_keep:
            raise ValueError(f"verifier_k={self.verifier_k} asks for more than max_keep={self.max_keep} keeps")
        return self


class SearchConfig(_Section):
    """ParallelWorld search: budget, stopping, schedule, replay and the two speed-ups."""

    max_steps: int = Field(15, ge=1, le=100)
    """L: the step budget."""
    gamma: float = Field(0.8, ge=0, le=1)
    """Stop at the first checkpoint whose confidence exceeds gamma with a valid answer."""
    schedule: ScheduleConfig = ScheduleConfig()
    """The width schedule."""
    verifier_evidence: Literal["route+candidates", "candidates"] = "route+candidates"
    """What the verifier is shown beside the question and its reference images:
    ``route+candidates`` the current top route and each candidate with its own parent chain
    (the paper's V(q, I_ref, H_{t-1}, τ_c, e(c))); ``candidates`` each candidate's action path,
    image and frames only, no route (the released code, which leaves history out "to avoid
    anchoring")."""
    verifier_candidates: int = Field(0, ge=0)
    """Offer the verifier at most this many candidates, picked evenly over the step's candidates
    (indices round(i (N-1) / (n-1)); the last alone for 1); the rest are neither ranked nor kept.
    The released code's ``--verifier-max-images``, which counts candidates, not their frames.
    0 = offer every candidate (a VLM verifier then ranks or selects in chunks beyond
    ``provider.max_images_per_request``)."""
    answer_evidence: Literal["route", "top1-route", "all"] = "route"
    """What the answer agent answers from: ``route`` the top route's post-action images, the start
    view first (the paper); ``top1-route`` the top route's nodes after the start, each with its
    action frames, and the earlier checkpoints as text (answer, confidence, conclusive), as the
    released code's default; ``all`` every node any step kept, with frames and the earlier
    checkpoints, capped by ``answer_images`` (the released ``all`` mode)."""
    answer_images: int = Field(0, ge=0)
    """For ``answer_evidence: all``: at most this many nodes, sampled evenly within each step's
    kept nodes as the released ``--final-max-images`` does (it counts nodes); 0 = no cap."""
    final_choice: Literal["extra", "last checkpoint"] = "extra"
    """How a search that reaches L without a valid answer above gamma ends: ``extra`` asks the
    answer agent once more, for a forced choice (pw_ray's one rule for every method);
    ``last checkpoint`` asks the checkpoint at L itself as the forced choice and takes it as
    final, with no call after it (the released code). A search that ends before L (no action
    left, only duplicate worlds) asks the extra forced call either way."""
    forced_checkpoints: Literal["final", "declared"] = "final"
    """Which checkpoint answers are forced choices: ``final`` only the final answer (pw_ray's
    rule); ``declared`` also every checkpoint of a subcategory whose task family declares it
    (``Family.forced_every_checkpoint``: Partial Occlusion, as the released code forces its
    occlusion questions)."""
    replay: Literal["always", "verify", "trust"] = "trust"
    """What a kept child's state, images and actions come from: ``trust`` the exact child the
    expansion computed (one simulation per child; restores are bit-exact, so a replay would
    give the same bytes), ``always`` replay the kept actions from their parents' snapshots (the
    paper), ``verify`` replay and compare with the candidate, recording mismatches (for a
    cluster whose actors may differ in build). docs/search.md has the measured cost of each."""
    dedupe: bool = True
    """Skip candidates whose world equals a sibling's or an ancestor's on their route."""
    speculate: bool = True
    """Run the answer call for step t while step t+1 expands; results are identical either way."""
    route_images: bool = False
    """Return the final route's images in ``SolveResult.route_images``: encoded on the actors, as
    the VLM saw them (``provider.image_format``) or, for agents that read raw arrays, JPEG.
    ``pw-ray bench`` writes them next to each trace, and turns this on unless the config sets it."""
    thumbnails: int = Field(0, ge=0, le=1280)
    """Keep a JPEG of every rendered candidate, at most this many pixels on its longer side, in
    ``SolveResult.thumbnails``; 0 = off. ``pw-ray bench`` makes them for the report's candidates:
    96 unless the config sets it, and none where ``route_images`` is off; its traces store those of
    the kept nodes (``bench.trace: route``) or all of them (``full``)."""


class ActiveConfig(_Section):
    """The Active Exploration baseline."""

    max_steps: int = Field(15, ge=1, le=100)
    """Step budget."""
    min_steps: int = Field(1, ge=0)
    """Do not stop on confidence before this many steps."""
    threshold: float = Field(0.8, ge=0, le=1)
    """Stop once confidence reaches this (after ``min_steps``)."""
    view_window: int = Field(0, ge=0)
    """Show the policy, and its forced choice, the current view and at most this many views
    before it, with its earlier replies (answer, confidence, whether valid) as text; 0 = every
    view and no text (the paper's history). The released baseline shows the last 5."""
    invalid_action: Literal["end", "default move"] = "end"
    """A reply naming no action it was offered: ``end`` the run (stop reason ``invalid action``);
    ``default move`` take ``move_forward`` instead and go on (the run ends where it is not
    executable), the released baseline's fallback action. A VLM reply that cannot be read at all
    is a ``stop`` either way (pw_ray's policy contract); the released code moves forward then too."""
    force: Literal["unconfident", "abstained"] = "unconfident"
    """When the run ends with a forced choice: ``unconfident`` unless its last reply is valid and
    reached ``threshold`` (pw_ray's one rule for every method); ``abstained`` only when no reply
    of the run was valid, the final answer otherwise being the latest valid one (the released
    baseline, which forces only "not sure")."""
    passive_forced: bool = False
    """Passive asks one forced-choice prompt over the start view, without the reference images,
    and takes it (the released passive baseline), instead of an answer followed by a forced
    choice when it is below ``threshold``."""


class PoolConfig(_Section):
    """The simulator pool."""

    backend: Literal["ray", "local"] = "ray"
    """``ray``: simulator actors on a Ray cluster; ``local``: one simulator per question in this
    process (no Ray; for debugging)."""
    actors: int = Field(2, ge=1)
    """Simulator actors (each takes one CPU)."""
    batch_size: int = Field(32, ge=1)
    """Most (parent, action) pairs per actor call; a step's pairs are split evenly over the
    actors up to this size. Each call costs the driver Ray's per-call overhead, so fewer, larger
    calls cost less of its CPU (benchmarks/rollout_bench.py compares 8 and 32)."""
    max_in_flight: int = Field(2, ge=1)
    """Calls queued per actor at once."""
    call_timeout_s: float = Field(120.0, gt=0)
    """A call that takes longer counts as a failure of its actor."""
    max_retries: int = Field(3, ge=0)
    """Times a batch is resubmitted after actor failures before the run fails."""
    render_threads: int = Field(1, ge=0)
    """Rasterizer threads of Mesa's CPU renderer per actor (``LP_NUM_THREADS``); 1 matches the one
    CPU each actor reserves, 0 lets Mesa use every core."""


class Price(_Section):
    """Price of one model, in dollars per million tokens."""

    input: float = Field(0.0, ge=0)
    """Dollars per million input tokens."""
    output: float = Field(0.0, ge=0)
    """Dollars per million output tokens."""


class ProviderConfig(_Section):
    """A vision-language model API (used when ``agents`` is not ``offline``)."""

    name: str = "openai"
    """Provider id; the cluster-wide rate limit is shared per (name, model)."""
    api: Literal["openai", "anthropic"] = "openai"
    """Wire format: OpenAI-compatible Chat Completions (OpenAI, vLLM, SGLang, Gemini) or Anthropic Messages."""
    dialect: Literal["openai", "openai-compatible", "gemini", "zhipu", "anthropic"] | None = None
    """Which service's request rules apply (see docs/vlm.md): ``openai`` (api.openai.com:
    ``max_completion_tokens``, reasoning-model rules), ``openai-compatible`` (vLLM, SGLang:
    ``max_tokens``), ``gemini`` (Gemini's OpenAI endpoint), ``zhipu`` (Zhipu's OpenAI-compatible
    API for GLM), ``anthropic``. Unset: ``openai`` for ``api: openai``, ``anthropic`` for
    ``api: anthropic``."""
    base_url: str = "https://api.openai.com/v1"
    """API root; requests go to ``{base_url}/chat/completions`` or ``{base_url}/messages``."""
    api_key_env: str = "OPENAI_API_KEY"
    """Environment variable holding the API key (empty: send no key, e.g. a local server)."""
    verifier_model: str = "gpt-5.5"
    """Model that ranks candidates."""
    answer_model: str = "gpt-5.4"
    """Model that answers (and drives the Active baseline)."""
    structured_output: bool = True
    """Send ``response_format: json_schema`` (strict); off for servers without it."""
    image_format: Literal["png", "jpeg"] = "jpeg"
    """How images are encoded for the request: ``jpeg`` (compact; ~10-20 KB at 320x240) or
    ``png`` (lossless). The simulator actors encode each image once, so the driver never holds
    raw arrays for a VLM run."""
    jpeg_quality: int = Field(90, ge=1, le=95)
    """JPEG quality (Pillow's scale; above 95 it only grows the file)."""
    image_detail: Literal["auto", "low", "high"] = "auto"
    """OpenAI ``image_url.detail``."""
    max_tokens: int = Field(1024, ge=1)
    """Output token limit per call (sent as ``max_completion_tokens`` to OpenAI, where it includes
    reasoning tokens; as ``max_tokens`` elsewhere)."""
    temperature: float | None = Field(None, ge=0, le=2)
    """Sampling temperature; unset sends none, so the model's default applies. OpenAI reasoning
    models (GPT-5 family, o-series) accept only their default (1); Anthropic accepts 0 to 1."""
    policy_temperature: float | None = Field(None, ge=0, le=2)
    """The Active policy's calls only: their temperature in place of ``temperature`` (the
    released Active samples its policy at 0.2, every other call at 0). The same models refuse
    it as refuse ``temperature``."""
    policy_top_p: float | None = Field(None, gt=0, le=1)
    """The Active policy's calls only: nucleus sampling's ``top_p`` (the released Active's 0.9);
    unset sends none. OpenAI reasoning models accept none but the default (1); Anthropic takes
    one of temperature and top_p, not both, and only on models that take sampling."""
    reasoning_effort: Literal["none", "minimal", "low", "medium", "high", "xhigh"] | None = None
    """``reasoning_effort`` for models that reason (OpenAI GPT-5 family and o-series, Gemini);
    unset sends none. Not every model accepts every value (see docs/vlm.md)."""
    timeout_s: float = Field(60.0, gt=0)
    """Bound on one whole request attempt (connect, send, wait, read), not on each read."""
    max_retries: int = Field(4, ge=0)
    """Retries of a transient failure."""
    max_server_delay_s: float = Field(120.0, ge=0)
    """Longest server-requested retry delay honoured; a longer one fails the call."""
    max_limiter_wait_s: float = Field(3600.0, gt=0)
    """Longest one call may wait on the cluster's shared rate limiter before it fails (a
    question's deadline, not a rate: a longer wait means a stuck limiter or a run far over its
    quota). The wait does not count against the worker's own call timeout."""
    requests_per_minute: int = Field(500, ge=1)
    """Cluster-wide request limit per model."""
    tokens_per_minute: int = Field(2_000_000, ge=1)
    """Cluster-wide token limit per model (estimated before, reconciled after each call)."""
    max_concurrency: int = Field(32, ge=1)
    """Cluster-wide requests in flight per model."""
    window_s: float = Field(60.0, gt=0)
    """Length of the rate-limit window (requests and tokens per window of this length)."""
    max_images_per_request: int = Field(16, ge=2)
    """Larger frontiers are ranked in chunks, then the chunk winners in a final call."""
    anthropic_version: str = ANTHROPIC_API_VERSION
    """``anthropic-version`` header: by default the version the current anthropic SDK sends, under
    which no model takes ``temperature``; an older one (``2023-06-01``) lets Claude 4.6 and
    earlier take it."""
    extra_body: dict[str, Any] = Field(default_factory=dict)
    """Provider-specific request fields sent as they are (e.g. GLM's ``thinking``); only the
    fields docs/vlm.md lists for the dialect are accepted, never one pw_ray sets itself."""
    workers: int = Field(2, ge=1)
    """VLM worker actors (I/O bound; no CPU reserved) the agents send their calls through."""
    prices: dict[str, Price] = Field(default_factory=dict)
    """Price table per model name, for cost estimates; a model without a price costs "unknown"
    (``None``), never 0."""

    @model_validator(mode="after")
    def _dialect_fits_api(self) -> ProviderConfig:
        if self.dialect is not None and (self.dialect == "anthropic") != (self.api == "anthropic"):
            raise ValueError(f"dialect {self.dialect!r} does not speak api {self.api!r}")
        return self

    @property
    def effective_dialect(self) -> str:
        """The dialect in effect (``dialect``, or the one ``api`` implies)."""
        return self.dialect or ("anthropic" if self.api == "anthropic" else "openai")


class VariantConfig(_Section):
    """One method setting of a benchmark run."""

    name: str
    """Label in results and tables, e.g. ``ParallelWorld`` or ``K=3``."""
    method: MethodName = "parallelworld"
    """The method."""
    fixed_k: int | None = Field(None, ge=1, le=16)
    """For ParallelWorld: a fixed width K instead of the configured schedule."""
    agents: str | None = None
    """Agents backend for this variant (``offline``, ``vlm`` or a provider preset); default: the run's ``agents``."""
    profile: str | None = None
    """A config YAML (e.g. ``configs/search/official.yaml``, a path from the current directory)
    whose ``search`` and ``active`` sections this variant runs with instead of the run's, so that
    profiles run side by side; its ``method`` must be the variant's, and its other sections are
    not used (the world, the agents and the provider stay the run's)."""


def _default_variants() -> tuple[VariantConfig, ...]:
    return (
        VariantConfig(name="Passive", method="passive"),
        VariantConfig(name="Active", method="active"),
        VariantConfig(name="ParallelWorld", method="parallelworld"),
        VariantConfig(name="K=2", method="parallelworld", fixed_k=2),
        VariantConfig(name="K=3", method="parallelworld", fixed_k=3),
        VariantConfig(name="K=4", method="parallelworld", fixed_k=4),
    )


class BenchConfig(_Section):
    """A benchmark run: suites x variants, written to a resumable results folder."""

    suites: tuple[str, ...] = ("builtin:mini",)
    """Task sources (as for ``load_tasks``): ``builtin``, ``builtin:mini``, files or folders."""
    variants: tuple[VariantConfig, ...] = Field(default_factory=_default_variants)
    """Methods and width settings to run on every task."""
    limit: int | None = Field(None, ge=1)
    """At most this many tasks per suite (for smoke runs)."""
    progress: Literal["auto", "bar", "lines", "off"] = "auto"
    """Progress display: ``auto`` (a live bar when stdout is a terminal, else plain lines), ``bar``,
    ``lines`` or ``off``."""
    progress_every_s: float = Field(30.0, gt=0)
    """Seconds between plain progress lines (for log files and ``ray job logs``)."""
    skip_bad: bool = False
    """Leave out bad task records (listed in the log) instead of stopping."""
    trace: Literal["none", "route", "full"] = "route"
    """What each (variant, question) keeps beside its row (``--trace``): ``none`` nothing (the
    report has its tables and verdicts, the question pages no tree or images); ``route`` what the
    report shows: the tree (every candidate's action, rank and parent), route, checkpoints, the
    route's images, and a JPEG thumbnail of each node kept at its step (``search.thumbnails``, 96
    pixels unless set; a node of the final route shows its route image); ``full`` the same with
    every candidate's image, kept or not, at the render size. Images are stored once per
    question; sizes per row are in docs/report.md."""

    @model_validator(mode="before")
    @classmethod
    def _traces_flag(cls, data: Any) -> Any:
        """``traces: true/false`` of older configs reads as ``trace: route/none``, with a warning."""
        if not isinstance(data, dict) or "traces" not in data:
            return data
        if "trace" in data:
            raise ValueError("bench.traces is the old form of bench.trace: set only bench.trace")
        warnings.warn(
            f"{_SOURCE.get() or '<config>'}: bench.traces is deprecated, use bench.trace: route or none",
            FutureWarning,
            stacklevel=2,
        )
        flag = data["traces"]
        rest = {k: v for k, v in data.items() if k != "traces"}
        return {**rest, "trace": ("route" if flag else "none") if isinstance(flag, bool) else flag}

    @field_validator("variants")
    @classmethod
    def _unique_variants(cls, variants: tuple[VariantConfig, ...]) -> tuple[VariantConfig, ...]:
        # a variant's name is half of its rows' identity: two of one name would share rows
        names = [v.name for v in variants]
        twice = sorted({n for n in names if names.count(n) > 1})
        if twice:
            raise ValueError(f"variant names must be unique, but {twice} is used more than once")
        return variants

    @field_validator("suites")
    @classmethod
    def _unique_suites(cls, suites: tuple[str, ...]) -> tuple[str, ...]:
        twice = sorted({s for s in suites if suites.count(s) > 1})
        if twice:
            raise ValueError(f"{twice} listed more than once (each of its tasks would run twice)")
        return suites


class RunConfig(_Section):
    """Root of a pw_ray configuration. Load from YAML with :meth:`from_yaml`."""

    method: MethodName = "parallelworld"
    """Which method ``ParallelWorld.solve`` runs."""
    agents: str = OFFLINE
    """Agent backend: ``offline`` (no network), ``vlm`` (the ``provider`` section), or a provider
    preset: a name shipped in ``pw_ray/presets/`` (``openai``, ``anthropic``, ``gemini``, ``vllm``)
    or a path to such a YAML file."""
    provider: ProviderConfig = ProviderConfig()
    """The model API for ``agents: vlm``; with a preset, the keys set here override the preset's."""
    concurrency: int = Field(4, ge=1)
    """Questions solved at once by ``solve_many``."""
    world: WorldConfig = WorldConfig()
    """World layer settings."""
    search: SearchConfig = SearchConfig()
    """ParallelWorld search settings."""
    active: ActiveConfig = ActiveConfig()
    """Active Exploration baseline settings."""
    pool: PoolConfig = PoolConfig()
    """Simulator pool settings."""
    bench: BenchConfig = BenchConfig()
    """Benchmark runs (``pw-ray bench``)."""

    @model_validator(mode="before")
    @classmethod
    def _renamed_keys(cls, data: Any) -> Any:
        """Old configs load: a renamed key moves to its new name, with a warning that names both."""
        if not isinstance(data, dict):
            return data
        for old, new in RENAMED_KEYS.items():
            (old_section, old_key), (new_section, new_key) = old.split("."), new.split(".")
            section, target = data.get(old_section), data.get(new_section, {})
            if not isinstance(section, dict) or old_key not in section or not isinstance(target, dict):
                continue  # nothing to move, or a section of the wrong type, which validation reports
            if new_key in target:
                raise ValueError(f"{old} is the old name of {new}: set only {new}")
            warnings.warn(
                f"{_SOURCE.get() or '<config>'}: {old} is deprecated, use {new} (it loads as {new} for now)",
                FutureWarning,
                stacklevel=2,
            )
            rest = {k: v for k, v in section.items() if k != old_key}
            data = {**data, old_section: rest, new_section: {**target, new_key: section[old_key]}}
        return data

    def agent_backends(self) -> list[str]:
        """Every agents backend this config names, once each: its ``agents`` first, then those
        its benchmark variants name."""
        return list(dict.fromkeys([self.agents, *(v.agents for v in self.bench.variants if v.agents)]))

    @classmethod
    def from_yaml(cls, path: str | Path) -> RunConfig:
        """Load a YAML file; errors name the file and the offending key."""
        path = Path(path)
        try:
            raw = yaml.safe_load(path.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError) as exc:
            raise ConfigError(f"{path}: cannot read config: {exc}") from exc
        except yaml.YAMLError as exc:
            raise ConfigError(f"{path}: invalid YAML: {exc}") from exc
        return cls.from_dict(raw or {}, source=str(path))

    @classmethod
    def from_dict(cls, data: Any, source: str = "<config>") -> RunConfig:
        """Validate a mapping; errors name ``source`` and the offending key."""
        if not isinstance(data, dict):
            raise ConfigError(f"{source}: expected a mapping at the top level, got {type(data).__name__}")
        return validate(cls, data, source)


#: Old key -> new key: an old config still loads, with a FutureWarning naming both.
RENAMED_KEYS = {
    "bench.images": "search.route_images",  # one setting had two names; the search's is the one it reads
    "bench.thumbnails": "search.thumbnails",
}

Section = _Section
"""The base of every config section (unknown keys are errors; frozen)."""

SectionT = TypeVar("SectionT", bound=_Section)


def validate(model: type[SectionT], data: Any, source: str) -> SectionT:
    """``model.model_validate(data)``; errors are one ConfigError naming ``source`` and each key."""
    _text_keys(data, source)
    token = _SOURCE.set(source)
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        raise ConfigError(format_validation_error(exc, source)) from exc
    finally:
        _SOURCE.reset(token)


def format_validation_error(exc: ValidationError, source: str) -> str:
    """One line per problem: ``source: key.path: message``."""
    lines = []
    for err in exc.errors():
        key = ".".join(str(part) for part in err["loc"])
        if err["type"] == "extra_forbidden":
            renamed = f" (renamed to {RENAMED_KEYS[key]})" if key in RENAMED_KEYS else ""
            lines.append(f"{source}: unknown key '{key}'{renamed}")
        elif err["type"] == "value_error" and "error" in err.get("ctx", {}):
            where = f"{key}: " if key else ""
            lines.append(f"{source}: {where}{err['ctx']['error']}")  # our validators' own words
        else:
            lines.append(f"{source}: {key or '<root>'}: {err['msg']}")
    return "\n".join(lines)
