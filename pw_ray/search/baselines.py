"""The baselines on the same agents: Passive Single-View and Active Exploration."""

from __future__ import annotations

import time

from pw_ray.agents.base import Question, View
from pw_ray.config import ActiveConfig
from pw_ray.search.interfaces import Agents, TaskWorld
from pw_ray.search.result import Checkpoint, SolveResult, Stats
from pw_ray.tasks.answers import parse_answer, score
from pw_ray.tasks.records import TaskRecord
from pw_ray.world.imaging import encode_png


def _result(
    task: TaskRecord,
    method: str,
    final: Checkpoint,
    route: list[str],
    stats: Stats,
    checkpoints: list[Checkpoint],
    views: list[View] | None = None,
) -> SolveResult:
    parsed = parse_answer(task.without_answer(), final.answer)
    return SolveResult(
        route_images=[encode_png(v.observation.rgb) for v in views or []],
        task_id=task.id,
        method=method,
        answer=final.answer,
        parsed=parsed,
        confidence=final.confidence,
        reasoning=final.reasoning,
        correct=score(task, parsed) if task.answer is not None else None,
        route=route,
        stats=stats,
        checkpoints=checkpoints,
    )


async def passive(task: TaskRecord, world: TaskWorld, agents: Agents, *, images: bool = False) -> SolveResult:
    """Answer from the start view alone (one forced answer call)."""
    started = time.perf_counter()
    question = Question.from_task(task.without_answer())
    root = await world.reset()
    reply = await agents.answerer.answer(question, [View((), root.observation)], force=True)
    valid = parse_answer(task.without_answer(), reply.answer) is not None
    final = Checkpoint(0, reply.answer, float(reply.confidence), valid, reply.reasoning)
    stats = Stats(steps=0, stop_reason="single view", answer_calls=1, renders=world.renders)
    stats.wall_s = time.perf_counter() - started
    return _result(task, "passive", final, [], stats, [final], [View((), root.observation)] if images else None)


async def active(
    task: TaskRecord, world: TaskWorld, agents: Agents, config: ActiveConfig, *, images: bool = False
) -> SolveResult:
    """ESI-Bench-style Active Exploration: one model-chosen action per step.

    The policy answers ``{action, reasoning, answer, confidence}`` from its history; the run
    stops at confidence >= threshold after ``min_steps`` steps, on ``stop``, or at the budget,
    and asks for a forced final choice when the last answer abstains.
    """
    started = time.perf_counter()
    blind = task.without_answer()
    question = Question.from_task(blind)
    stats = Stats()
    root = await world.reset()
    history = [View((), root.observation)]
    state = root.state
    checkpoints: list[Checkpoint] = []
    route: list[str] = []
    for step in range(config.max_steps + 1):
        (actions,) = await world.actions([state])
        reply = await agents.policy.act(question, history, actions)
        stats.policy_calls += 1
        valid = parse_answer(blind, reply.answer) is not None
        checkpoints.append(Checkpoint(step, reply.answer, float(reply.confidence), valid, reply.reasoning))
        if valid and step >= config.min_steps and reply.confidence >= config.threshold:
            stats.stop_reason = "confident"
            break
        if reply.action == "stop":
            stats.stop_reason = "stop"
            break
        if step == config.max_steps:
            stats.stop_reason = "budget"
            break
        if reply.action not in actions:
            stats.stop_reason = f"invalid action {reply.action!r}"
            break
        (child,) = await world.expand([(state, reply.action)])
        route.append(reply.action)
        history.append(View(tuple(route), child.observation, child.frames))
        state = child.state
        stats.steps = step + 1
    final = checkpoints[-1]
    if not final.valid:
        forced = await agents.answerer.answer(question, history, force=True)
        stats.answer_calls += 1
        final = Checkpoint(
            final.step,
            forced.answer,
            float(forced.confidence),
            parse_answer(blind, forced.answer) is not None,
            forced.reasoning,
        )
        checkpoints.append(final)
    stats.renders = world.renders
    stats.wall_s = time.perf_counter() - started
    return _result(task, "active", final, route, stats, checkpoints, history if images else None)
