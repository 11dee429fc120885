"""The baselines on the same agents: Passive Single-View and Active Exploration.

Both follow the final-answer rule of every method: when exploration ends (the step budget, the
policy's ``stop``, nothing more to do) without a valid answer whose confidence reaches
``active.threshold``, the answer agent makes a forced final choice over what was seen, and the
result says ``forced``.
"""

from __future__ import annotations

import time
from collections.abc import Sequence

from pw_ray.agents.base import Earlier, Question, View
from pw_ray.config import ActiveConfig
from pw_ray.errors import ConfigError
from pw_ray.search.interfaces import Agents, TaskWorld
from pw_ray.search.result import Checkpoint, SolveResult, Stats
from pw_ray.tasks.answers import parse_answer
from pw_ray.tasks.records import TaskRecord
from pw_ray.world.actions import Action
from pw_ray.world.observation import EncodedImage

#: The move an Active run with ``invalid_action: default move`` takes for a reply naming no
#: executable action: the released baseline's fallback action.
DEFAULT_MOVE = Action.parse("move_forward")


def _result(
    task: TaskRecord,
    method: str,
    final: Checkpoint,
    route: list[str],
    stats: Stats,
    checkpoints: list[Checkpoint],
    views: list[View] | None = None,
    *,
    forced: bool = False,
) -> SolveResult:
    parsed = parse_answer(task.without_answer(), final.answer)
    return SolveResult(
        route_images=[_encoded(v) for v in views or []],
        task_id=task.id,
        method=method,
        answer=final.answer,
        parsed=parsed,
        confidence=final.confidence,
        reasoning=final.reasoning,
        correct=None,  # graded by the caller, which holds the ground truth
        route=route,
        stats=stats,
        checkpoints=checkpoints,
        forced=forced,
    )


def _encoded(view: View) -> bytes:
    """A route image as the world encoded it (the driver encodes nothing)."""
    if view.observation.image is None:
        raise ConfigError("route images need a world that encodes its images (Needs.image 'png' or 'jpeg')")
    return view.observation.image.data


async def _final_choice(
    question: Question,
    blind: TaskRecord,
    agents: Agents,
    views: list[View],
    last: Checkpoint,
    stats: Stats,
    earlier: Sequence[Earlier] = (),
) -> Checkpoint:
    """The forced final choice over ``views`` (ESI-Bench's force-final-choice)."""
    reply = await agents.answerer.answer(question, views, force=True, earlier=earlier)
    stats.answer_calls += 1
    valid = parse_answer(blind, reply.answer) is not None
    return Checkpoint(last.step, reply.answer, float(reply.confidence), valid, reply.reasoning)


async def passive(
    task: TaskRecord,
    world: TaskWorld,
    agents: Agents,
    config: ActiveConfig | None = None,
    *,
    images: bool = False,
    references: Sequence[EncodedImage] = (),
) -> SolveResult:
    """Answer from the start view alone: its budget is zero steps, so an answer that is not
    valid with confidence >= ``config.threshold`` is followed at once by the forced final choice."""
    config = config or ActiveConfig()
    started = time.perf_counter()
    blind = task.without_answer()
    question = Question.from_task(blind, references)
    root = await world.reset()
    assert root.observation is not None, "reset renders the start view"
    views = [View((), root.observation)]
    if config.passive_forced:
        # the released passive baseline: one forced-choice prompt over the start view alone
        # (without the reference images), taken as it is
        alone = Question.from_task(blind)
        reply = await agents.answerer.answer(alone, views, force=True)
        valid = parse_answer(blind, reply.answer) is not None
        final = Checkpoint(0, reply.answer, float(reply.confidence), valid, reply.reasoning)
        stats = Stats(steps=0, stop_reason="single view", answer_calls=1, renders=world.renders)
        stats.wall_s = time.perf_counter() - started
        return _result(task, "passive", final, [], stats, [final], views if images else None, forced=True)
    reply = await agents.answerer.answer(question, views)
    valid = parse_answer(blind, reply.answer) is not None
    final = Checkpoint(0, reply.answer, float(reply.confidence), valid, reply.reasoning)
    checkpoints = [final]
    stats = Stats(steps=0, stop_reason="single view", answer_calls=1)
    forced = not (valid and final.confidence >= config.threshold)
    if forced:
        final = await _final_choice(question, blind, agents, views, final, stats)
        checkpoints.append(final)
    stats.renders = world.renders
    stats.wall_s = time.perf_counter() - started
    return _result(task, "passive", final, [], stats, checkpoints, views if images else None, forced=forced)


async def active(
    task: TaskRecord,
    world: TaskWorld,
    agents: Agents,
    config: ActiveConfig,
    *,
    images: bool = False,
    references: Sequence[EncodedImage] = (),
) -> SolveResult:
    """ESI-Bench-style Active Exploration: one model-chosen action per step.

    The policy answers ``{action, reasoning, answer, confidence}`` from its history; the run
    stops at confidence >= threshold after ``min_steps`` steps, when the policy stops, on an
    action it was not offered, or at the budget; unless it stopped on a valid confident answer,
    it ends with a forced final choice over its history.
    """
    started = time.perf_counter()
    blind = task.without_answer()
    question = Question.from_task(blind, references)
    stats = Stats()
    root = await world.reset()
    assert root.observation is not None, "reset renders the start view"
    history = [View((), root.observation)]
    state, actions = root.state, root.actions
    checkpoints: list[Checkpoint] = []
    taken: list[Action] = []
    window = config.view_window

    def shown() -> list[View]:
        """The views the policy is shown: all, or the current one and ``window`` before it."""
        return history[-(window + 1) :] if window else history

    def told() -> tuple[Earlier, ...]:
        """Its earlier replies, told as text where the views are a window."""
        return tuple(Earlier(c.step, c.answer, c.confidence, c.valid) for c in checkpoints) if window else ()

    for step in range(config.max_steps + 1):
        reply = await agents.policy.act(question, shown(), actions, earlier=told())
        stats.policy_calls += 1
        valid = parse_answer(blind, reply.answer) is not None
        checkpoint = Checkpoint(step, reply.answer, float(reply.confidence), valid, reply.reasoning)
        checkpoints.append(checkpoint)
        if valid and step >= config.min_steps and reply.confidence >= config.threshold:
            stats.stop_reason = "confident"
            break
        if reply.stop:
            stats.stop_reason = "stop"
            break
        if step == config.max_steps:
            stats.stop_reason = "budget"
            break
        action = reply.action
        if action is None or action not in actions:
            if config.invalid_action == "default move" and DEFAULT_MOVE in actions:
                checkpoint.reasoning += f" [no executable action named: {DEFAULT_MOVE.name} instead]"
                action = DEFAULT_MOVE
            else:
                # a policy that found its own reply invalid (no action) has said why in its reasoning
                stats.stop_reason = "invalid action"
                if action is not None:
                    checkpoint.reasoning += f" [{action.name!r} is not one of the executable actions]"
                break
        (child,) = await world.expand([(state, action)])
        assert child.observation is not None, "expand renders"
        taken.append(action)
        history.append(View(tuple(taken), child.observation, child.frames))
        state, actions = child.state, child.actions
        stats.steps = step + 1
    final = checkpoints[-1]
    if config.force == "abstained":
        # the released rule: the latest valid answer of the run stands, whatever its confidence
        answered = [c for c in checkpoints if c.valid]
        forced = not answered
        final = answered[-1] if answered else final
    else:
        forced = not (final.valid and final.confidence >= config.threshold)
    if forced:
        final = await _final_choice(question, blind, agents, shown(), final, stats, told())
        checkpoints.append(final)
    stats.renders = world.renders
    stats.wall_s = time.perf_counter() - started
    route = [a.name for a in taken]  # names at the trace boundary
    return _result(task, "active", final, route, stats, checkpoints, history if images else None, forced=forced)
