"""Passive and Active baselines: one view; one action per step with the ESI stop rules."""

from __future__ import annotations

import asyncio

import pytest

from pw_ray.agents.base import ActiveReply
from pw_ray.config import ActiveConfig
from pw_ray.errors import ActionError
from pw_ray.search.baselines import active, passive
from pw_ray.tasks.answers import score
from pw_ray.world.actions import Action
from pw_ray.world.observation import EncodedImage

from .fakes import A, B, C, FakeWorld, ScriptedAnswerer, ScriptedPolicy, ScriptedVerifier, agents
from .test_parallel_world import LOW, TASK


def move(action: str, answer: str = "unknown", confidence: float = 0.0) -> ActiveReply:
    return ActiveReply(Action.parse(action), "", answer, confidence)


def stop(answer: str = "unknown", confidence: float = 0.0) -> ActiveReply:
    return ActiveReply(None, "", answer, confidence, stop=True)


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
    policy = ScriptedPolicy([move(A, "pencil", 0.9), move(B, "pencil", 0.9), move(C, "pencil", 0.9)])
    cfg = ActiveConfig(min_steps=2, threshold=0.8)
    result = asyncio.run(active(TASK, FakeWorld(), agents(ScriptedVerifier(), ScriptedAnswerer([]), policy), cfg))
    assert policy.offered == [[A, B, C]] * 3
    assert result.route == [A, B] and result.stats.stop_reason == "confident" and score(TASK, result.parsed)


def test_active_stop_action_budget_and_forced_final_choice() -> None:
    answerer = ScriptedAnswerer([("straw", 0.1)])
    stops = ScriptedPolicy([move(A), stop("not sure")])
    result = asyncio.run(active(TASK, FakeWorld(), agents(ScriptedVerifier(), answerer, stops), ActiveConfig()))
    assert result.stats.stop_reason == "stop" and result.route == [A]
    assert answerer.routes == [[(), (A,)]]  # the last answer abstained: one forced choice over the history
    assert answerer.forces == [True] and result.forced
    assert result.answer == "straw" and score(TASK, result.parsed) is False
    budget = ScriptedPolicy([move(A, "pencil", 0.5)])
    final = ScriptedAnswerer([("pencil", 0.6)])
    capped = asyncio.run(
        active(TASK, FakeWorld(), agents(ScriptedVerifier(), final, budget), ActiveConfig(max_steps=4))
    )
    assert capped.stats.stop_reason == "budget" and len(capped.route) == 4 and budget.calls == 5
    # valid but not confident at the budget: forced, like every method
    assert final.forces == [True] and len(final.routes[0]) == 5 and capped.forced and capped.answer == "pencil"


def test_active_is_not_forced_when_it_stops_confident() -> None:
    answerer = ScriptedAnswerer([("straw", 0.1)])
    policy = ScriptedPolicy([move(A, "pencil", 0.95)])
    result = asyncio.run(active(TASK, FakeWorld(), agents(ScriptedVerifier(), answerer, policy), ActiveConfig()))
    assert result.stats.stop_reason == "confident" and not result.forced and answerer.routes == []


def test_active_ends_on_an_action_it_was_not_offered_and_says_which() -> None:
    answerer = ScriptedAnswerer([("straw", 0.1)])
    policy = ScriptedPolicy([move(A), move("turn_left", "pencil", 0.5)])  # offered: A, B, C
    result = asyncio.run(active(TASK, FakeWorld(), agents(ScriptedVerifier(), answerer, policy), ActiveConfig()))
    assert result.stats.stop_reason == "invalid action" and result.route == [A] and result.stats.steps == 1
    assert "'turn_left' is not one of the executable actions" in result.checkpoints[1].reasoning
    assert answerer.forces == [True] and answerer.routes == [[(), (A,)]] and result.forced
    # a policy that finds its model's reply invalid names no action, and is not stopping
    invalid = ScriptedPolicy([ActiveReply(None, "invalid reply: 'fly' is not an action name", "pencil", 0.9)])
    cfg = ActiveConfig(min_steps=1)
    result = asyncio.run(active(TASK, FakeWorld(), agents(ScriptedVerifier(), answerer, invalid), cfg))
    assert result.stats.stop_reason == "invalid action" and result.route == []
    assert result.checkpoints[0].reasoning == "invalid reply: 'fly' is not an action name"


def test_a_reply_that_stops_names_no_action() -> None:
    with pytest.raises(ActionError, match="stops names no action"):
        ActiveReply(Action.parse(A), "", "x", 0.0, stop=True)


# -- the released baselines' options ---------------------------------------------------------


def _moves(*names: str, answer: str = "unknown", confidence: float = 0.1) -> list[ActiveReply]:
    return [ActiveReply(Action.parse(n), "r", answer, confidence) for n in names]


def test_the_view_window_shows_the_current_view_and_the_last_ones_with_earlier_replies_as_text() -> None:
    policy = ScriptedPolicy(_moves(A, A, A, A))
    answerer = ScriptedAnswerer([("pencil", 0.0)])
    config = ActiveConfig(max_steps=4, view_window=2)
    result = asyncio.run(active(TASK, FakeWorld(), agents(ScriptedVerifier(), answerer, policy), config))
    assert [len(h) for h in policy.histories] == [1, 2, 3, 3, 3]
    assert policy.histories[-1] == [(A, A), (A, A, A), (A, A, A, A)]
    assert [len(e) for e in policy.earlier] == [0, 1, 2, 3, 4]
    assert answerer.routes == [policy.histories[-1]] and result.forced  # the forced choice sees the window
    plain = ScriptedPolicy(_moves(A))
    asyncio.run(active(TASK, FakeWorld(), agents(ScriptedVerifier(), answerer, plain), ActiveConfig(max_steps=3)))
    assert [len(h) for h in plain.histories] == [1, 2, 3, 4] and plain.earlier == [[]] * 4


def test_an_invalid_action_takes_the_default_move_instead_of_ending() -> None:
    invalid = [ActiveReply(None, "named a wall", "unknown", 0.1), *_moves(B)]
    policy = ScriptedPolicy(invalid)
    config = ActiveConfig(max_steps=3, invalid_action="default move")
    world = FakeWorld(lambda path: [A, B])  # B is move_forward
    result = asyncio.run(active(TASK, world, agents(ScriptedVerifier(), ScriptedAnswerer(LOW), policy), config))
    assert result.route[0] == "move_forward" and result.stats.stop_reason == "budget"
    assert "move_forward instead" in result.checkpoints[0].reasoning
    # where the default move is not executable, the run ends as before
    ended = asyncio.run(
        active(
            TASK,
            FakeWorld(lambda path: [A, C]),
            agents(ScriptedVerifier(), ScriptedAnswerer(LOW), ScriptedPolicy(invalid)),
            config,
        )
    )
    assert ended.stats.stop_reason == "invalid action"


def test_abstained_forcing_keeps_the_latest_valid_answer_and_forces_only_when_there_is_none() -> None:
    replies = [*_moves(A, answer="straw", confidence=0.2), *_moves(A, answer="unknown")]
    answerer = ScriptedAnswerer([("pencil", 0.0)])
    config = ActiveConfig(max_steps=2, force="abstained")
    result = asyncio.run(
        active(TASK, FakeWorld(), agents(ScriptedVerifier(), answerer, ScriptedPolicy(replies)), config)
    )
    assert (result.answer, result.forced, answerer.routes) == ("straw", False, [])
    none = asyncio.run(
        active(TASK, FakeWorld(), agents(ScriptedVerifier(), answerer, ScriptedPolicy(_moves(A))), config)
    )
    assert (none.answer, none.forced) == ("pencil", True)
    paper = asyncio.run(
        active(
            TASK, FakeWorld(), agents(ScriptedVerifier(), answerer, ScriptedPolicy(replies)), ActiveConfig(max_steps=2)
        )
    )
    assert paper.forced and paper.answer == "pencil"


def test_the_released_passive_is_one_forced_prompt() -> None:
    answerer = ScriptedAnswerer([("straw", 0.3)])
    refs = [EncodedImage(b"png", "image/png")]
    roles = agents(ScriptedVerifier(), answerer)
    result = asyncio.run(passive(TASK, FakeWorld(), roles, ActiveConfig(passive_forced=True), references=refs))
    assert answerer.forces == [True] and result.stats.answer_calls == 1
    assert (result.answer, result.forced, len(result.checkpoints)) == ("straw", True, 1)
    assert answerer.references == [0]  # the released passive shows no reference image
    paper = ScriptedAnswerer([("straw", 0.3)])
    asyncio.run(passive(TASK, FakeWorld(), agents(ScriptedVerifier(), paper), references=refs))
    assert paper.references == [1, 1]
