"""Passive and Active baselines: one view; one action per step with the ESI stop rules."""

from __future__ import annotations

import asyncio

from pw_ray.agents.base import ActiveReply
from pw_ray.config import ActiveConfig
from pw_ray.search.baselines import active, passive
from pw_ray.tasks.answers import score

from .fakes import FakeWorld, ScriptedAnswerer, ScriptedPolicy, ScriptedVerifier, act, agents, letters
from .test_parallel_world import TASK


def move(action: str, answer: str = "unknown", confidence: float = 0.0) -> ActiveReply:
    return ActiveReply(action if action == "stop" else act(action).name, "", answer, confidence)


def test_passive_answers_from_the_start_view_only() -> None:
    answerer = ScriptedAnswerer([("pencil", 0.9)])
    result = asyncio.run(passive(TASK, FakeWorld(), agents(ScriptedVerifier(), answerer)))
    assert answerer.routes == [[()]] and score(TASK, result.parsed) and result.route == []
    assert answerer.forces == [False] and not result.forced  # valid and confident: nothing forced


def test_passive_forces_a_final_choice_when_the_single_view_is_not_enough() -> None:
    # its budget is zero steps: an unconfident answer is followed at once by the forced choice
    answerer = ScriptedAnswerer([("pencil", 0.3), ("straw", 0.2)])
    result = asyncio.run(passive(TASK, FakeWorld(), agents(ScriptedVerifier(), answerer), ActiveConfig(threshold=0.8)))
    assert answerer.routes == [[()], [()]] and answerer.forces == [False, True]
    assert result.forced and result.answer == "straw" and result.stats.answer_calls == 2
    assert result.to_dict()["forced"] is True


def test_active_stops_on_confidence_only_after_min_steps() -> None:
    policy = ScriptedPolicy([move("a", "pencil", 0.9), move("b", "pencil", 0.9), move("c", "pencil", 0.9)])
    cfg = ActiveConfig(min_steps=2, threshold=0.8)
    result = asyncio.run(active(TASK, FakeWorld(), agents(ScriptedVerifier(), ScriptedAnswerer([]), policy), cfg))
    assert (
        letters(result.route) == ("a", "b") and result.stats.stop_reason == "confident" and score(TASK, result.parsed)
    )


def test_active_stop_action_budget_and_forced_final_choice() -> None:
    answerer = ScriptedAnswerer([("straw", 0.1)])
    stop = ScriptedPolicy([move("a"), move("stop", "not sure")])
    result = asyncio.run(active(TASK, FakeWorld(), agents(ScriptedVerifier(), answerer, stop), ActiveConfig()))
    assert result.stats.stop_reason == "stop" and letters(result.route) == ("a",)
    assert answerer.routes == [[(), ("a",)]]  # the last answer abstained: one forced choice over the history
    assert answerer.forces == [True] and result.forced
    assert result.answer == "straw" and score(TASK, result.parsed) is False
    budget = ScriptedPolicy([move("a", "pencil", 0.5)])
    final = ScriptedAnswerer([("pencil", 0.6)])
    capped = asyncio.run(
        active(TASK, FakeWorld(), agents(ScriptedVerifier(), final, budget), ActiveConfig(max_steps=4))
    )
    assert capped.stats.stop_reason == "budget" and len(capped.route) == 4 and budget.calls == 5
    # valid but not confident at the budget: forced, like every method
    assert final.forces == [True] and len(final.routes[0]) == 5 and capped.forced and capped.answer == "pencil"


def test_active_is_not_forced_when_it_stops_confident() -> None:
    answerer = ScriptedAnswerer([("straw", 0.1)])
    policy = ScriptedPolicy([move("a", "pencil", 0.95)])
    result = asyncio.run(active(TASK, FakeWorld(), agents(ScriptedVerifier(), answerer, policy), ActiveConfig()))
    assert result.stats.stop_reason == "confident" and not result.forced and answerer.routes == []
