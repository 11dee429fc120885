"""``pw-ray bench --dry-run``: what a run would do, and what it could cost, before it runs.

The estimate is an upper bound from the search's budget: every question runs to its step
budget L (no confident early stop, no duplicate pruning). With ``A`` the executable actions at
the start state (measured on the first task of each subcategory), ``R`` the task's reference
images and ``K_t`` the width kept at step t (``K_0 = 1``), per question:

- Passive: 1 answer call with ``R + 1`` images.
- Active: ``L + 1`` policy calls, the i-th with the ``i`` images of its history (i = 1 .. L+1),
  and one forced answer call with ``R + L + 1`` images.
- ParallelWorld: at each step t = 1 .. L, ``C_t = K_{t-1} * A`` candidates; one verifier call
  with ``R + t + C_t`` images (split into ``ceil(C_t / (M - R - t)) + 1`` calls when that is
  more than ``provider.max_images_per_request = M``, each repeating the ``R + t`` route images),
  and one answer call with ``R + t + 1`` images.

Input tokens are ``IMAGE_TOKENS`` (the rate limiter's flat per-image estimate, plus 10 for its
label) per image and a quarter of the characters of the call's text: system prompt, schema,
question and options. Output tokens are at most ``provider.max_tokens`` per call. Cost prices
verifier calls at ``verifier_model`` and the others at ``answer_model`` from
``provider.prices``; a model without a price makes the cost ``unknown``. Offline agents make the
same agent calls, send nothing and cost nothing.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from pw_ray.agents.backends import provider_for
from pw_ray.config import ActiveConfig, ProviderConfig, RunConfig, SearchConfig, VariantConfig
from pw_ray.errors import PwRayError, one_line
from pw_ray.methods import Calls, method_named
from pw_ray.tasks.records import TaskRecord
from pw_ray.vlm.messages import IMAGE_TOKENS

LABEL_TOKENS = 10


@dataclass
class Estimate:
    """The upper bound for one variant's questions to run."""

    variant: str
    method: str
    agents: str
    questions: int
    calls: int = 0
    images: int = 0
    input_tokens: int = 0
    output_tokens: int = 0
    cost: float | None = 0.0
    """Dollars; ``None`` when a model has no price."""
    models: bool = True
    """Whether its agents call a model; offline ones send nothing, so images, tokens and cost read ``–``."""


def _price(provider: ProviderConfig, model: str, calls: Calls) -> float | None:
    price = provider.prices.get(model)
    if price is None:
        return None
    tokens_in = calls.images * (IMAGE_TOKENS + LABEL_TOKENS) + calls.text_tokens
    return (tokens_in * price.input + calls.calls * provider.max_tokens * price.output) / 1_000_000


def estimate(
    config: RunConfig,
    todo: Sequence[tuple[VariantConfig, TaskRecord]],
    searches: dict[str, SearchConfig],
    actions_of: dict[str, int],
    actives: dict[str, ActiveConfig] | None = None,
) -> list[Estimate]:
    """One :class:`Estimate` per variant of ``config.bench`` for the (variant, task) pairs in ``todo``.

    ``actions_of`` maps task ids to their executable actions at the start (``A``); ``searches``
    and ``actives`` are each variant's settings (``config.active`` for one not in ``actives``).
    """
    providers = {name: provider_for(name, config) for name in config.agent_backends()}
    out = {}
    for v in config.bench.variants:
        agents = v.agents or config.agents
        out[v.name] = Estimate(v.name, v.method, agents, 0, models=providers[agents] is not None)
    for variant, task in todo:
        est = out[variant.name]
        est.questions += 1
        provider = providers[est.agents]
        max_images = provider.max_images_per_request if provider is not None else 16
        active = (actives or {}).get(variant.name, config.active)
        effective = config.model_copy(update={"search": searches[variant.name], "active": active})
        verifier, answer = method_named(variant.method).calls(task, actions_of[task.id], effective, max_images)
        est.calls += verifier.calls + answer.calls
        if provider is None:
            continue  # offline agents: the same calls, nothing sent, nothing paid
        for calls, model in ((verifier, provider.verifier_model), (answer, provider.answer_model)):
            est.images += calls.images
            est.input_tokens += calls.images * (IMAGE_TOKENS + LABEL_TOKENS) + calls.text_tokens
            est.output_tokens += calls.calls * provider.max_tokens
            cost = _price(provider, model, calls) if calls.calls else 0.0
            est.cost = None if est.cost is None or cost is None else est.cost + cost
    return list(out.values())


def start_actions(config: RunConfig, tasks: Sequence[TaskRecord]) -> tuple[dict[str, int], dict[str, str]]:
    """``A`` per task (executable actions at the start state of the first task of its subcategory
    whose world builds), and why each task whose world does not build fails, by task id.

    A run records such a task as a failed row and goes on; the estimate leaves it out the same way
    rather than refusing the whole run."""
    from pw_ray.config import RenderConfig
    from pw_ray.world.simulator import Simulator

    world = config.world.model_copy(update={"render": RenderConfig(width=16, height=16)})  # only counting
    by_kind: dict[tuple[str, str], int] = {}
    out: dict[str, int] = {}
    failing: dict[str, str] = {}
    for task in tasks:
        kind = (task.big_task, task.small_task)
        try:
            task.load_scene(world)  # what an actor does first: compiled once per scene
            if kind not in by_kind:
                with Simulator.for_task(task, world) as sim:
                    by_kind[kind] = len(sim.actions(sim.reset().state))
        except PwRayError as exc:
            failing[task.id] = f"{type(exc).__name__}: {one_line(exc)}"
            continue
        out[task.id] = by_kind[kind]
    return out, failing


def _dollars(cost: float | None) -> str:
    return "unknown" if cost is None else f"${cost:.2f}"


def table(estimates: Sequence[Estimate]) -> str:
    """The estimates as an aligned text table."""
    head = ("variant", "method", "agents", "to run", "calls", "images", "input tokens", "output tokens", "cost")
    rows = [head] + [
        (
            e.variant,
            e.method,
            e.agents,
            str(e.questions),
            str(e.calls),
            *((str(e.images), str(e.input_tokens), str(e.output_tokens), _dollars(e.cost)) if e.models else ("–",) * 4),
        )
        for e in estimates
    ]
    widths = [max(len(r[i]) for r in rows) for i in range(len(head))]
    return "\n".join(
        "  ".join(c.ljust(w) if i < 3 else c.rjust(w) for i, (c, w) in enumerate(zip(r, widths, strict=True)))
        for r in rows
    )


def dry_run(config: RunConfig, out: Path) -> str:
    """What ``pw-ray bench`` would do in ``out``: rows kept, rerun (and why) and new, and the
    estimate per variant. Reads only: nothing is run or written."""
    from pw_ray.bench.log import RunFolder
    from pw_ray.bench.runner import load_suites, plan_bench, variant_config

    bench = config.bench
    tasks, _ = load_suites(bench.suites, skip_bad=bench.skip_bad, limit=bench.limit)
    plan, _ = plan_bench(config, RunFolder(out), tasks)
    variants = {v.name: variant_config(config, v) for v in bench.variants}
    searches = {name: c.search for name, c in variants.items()}
    actives = {name: c.active for name, c in variants.items()}
    todo_tasks = list({t.id: t for _, t in plan.todo}.values())
    actions_of, failing = start_actions(config, todo_tasks)
    todo = [(v, t) for v, t in plan.todo if t.id not in failing]
    estimates = estimate(config, todo, searches, actions_of, actives)
    lines = [
        f"Dry run: nothing is run or written. {len(tasks)} tasks x {len(bench.variants)} variants into {out}:",
        f"  {plan.kept} rows kept, {len(plan.stale)} rerun, {len(plan.failed)} failed to retry, {plan.new} new.",
    ]
    lines += [f"  rerun because {reason}" for reason in plan.reasons]
    if failing:
        rows = len(plan.todo) - len(todo)
        lines += [
            f"  {len(failing)} tasks ({rows} rows) would be failed rows: their world does not build. A run records "
            "them and goes on; the next run retries them. `pw-ray tasks check FILE` lists every problem.",
            *(f"    {task_id}: {why}" for task_id, why in failing.items()),
        ]
    lines += [
        "",
        "Upper bound if every question runs to its step budget (formula: docs/operations.md, Dry runs):",
        table(estimates),
    ]
    return "\n".join(lines)
