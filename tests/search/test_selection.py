"""The verifier-selected width (``search.schedule.kind: verifier``), with scripted agents."""

from __future__ import annotations

import asyncio

import pytest

from pw_ray.agents.base import Selection
from pw_ray.config import ScheduleConfig, SearchConfig
from pw_ray.errors import ConfigError
from pw_ray.search.parallel_world import ParallelWorldSearch, selected_ids

from .fakes import A, B, C, FakeWorld, ScriptedAnswerer, ScriptedVerifier, agents
from .test_parallel_world import LOW, TASK


def run(schedule: ScheduleConfig, verifier: ScriptedVerifier, steps: int = 1):  # type: ignore[no-untyped-def]
    config = SearchConfig(max_steps=steps, schedule=schedule, dedupe=False)
    return asyncio.run(ParallelWorldSearch(config, agents(verifier, ScriptedAnswerer(LOW))).solve(TASK, FakeWorld()))


def by_name(*wanted: str):  # type: ignore[no-untyped-def]
    """A reply naming the candidates whose last action is each of ``wanted``, in that order."""

    def pick(offered: dict[str, tuple[str, ...]], keep: int | None) -> Selection:
        return Selection(tuple(cid for name in wanted for cid, path in offered.items() if path[-1] == name))

    return pick


def kept_actions(result) -> list[list[str]]:  # type: ignore[no-untyped-def]
    by_id = {n["id"]: n for n in result.nodes}
    return [[by_id[i]["action"] for i in step.kept] for step in result.steps]


def test_every_returned_id_is_kept_in_the_verifiers_order() -> None:
    result = run(ScheduleConfig(kind="verifier"), ScriptedVerifier(pick=by_name(C, A)))
    assert kept_actions(result) == [[C, A]]
    assert result.steps[0].width == 2
    assert [n["rank"] for n in result.nodes if n["action"] in (C, A, B)] == [1, None, 0]  # A, B, C offered
    assert result.stats.selection_unreadable == result.stats.selection_empty == 0


def test_unknown_and_repeated_ids_are_dropped_without_a_fallback() -> None:
    pick = lambda offered, keep: Selection(("99", "2", "2", "0"))  # noqa: E731
    result = run(ScheduleConfig(kind="verifier"), ScriptedVerifier(pick=pick))
    assert kept_actions(result) == [[C, A]]
    assert result.stats.selection_empty == 0


def test_an_unreadable_reply_keeps_the_first_candidate_and_is_counted() -> None:
    result = run(ScheduleConfig(kind="verifier"), ScriptedVerifier(pick=lambda o, k: Selection((), readable=False)), 2)
    assert kept_actions(result) == [[A], [A]]
    assert result.stats.selection_unreadable == 2
    assert result.stats.selection_empty == 0


def test_a_reply_naming_no_candidate_keeps_every_one_and_is_counted() -> None:
    result = run(ScheduleConfig(kind="verifier"), ScriptedVerifier(pick=lambda o, k: Selection(("nope",))))
    assert kept_actions(result) == [[A, B, C]]
    assert result.stats.selection_empty == 1
    assert result.stats.selection_unreadable == 0


def test_fixed_k_is_told_to_the_verifier_and_bounds_what_is_kept() -> None:
    verifier = ScriptedVerifier(pick=by_name(C, B, A))
    result = run(ScheduleConfig(kind="verifier", verifier_k=2), verifier, 2)
    assert verifier.told == [2, 2]
    assert [len(k) for k in kept_actions(result)] == [2, 2]
    assert kept_actions(result)[0] == [C, B]


def test_fixed_k_fallbacks_keep_the_first_k() -> None:
    unreadable = run(
        ScheduleConfig(kind="verifier", verifier_k=2), ScriptedVerifier(pick=lambda o, k: Selection((), False))
    )
    empty = run(ScheduleConfig(kind="verifier", verifier_k=2), ScriptedVerifier(pick=lambda o, k: Selection(())))
    assert kept_actions(unreadable) == kept_actions(empty) == [[A, B]]


def test_the_cap_is_not_told_but_bounds_every_outcome() -> None:
    verifier = ScriptedVerifier(pick=lambda o, k: Selection(("nope",)))
    result = run(ScheduleConfig(kind="verifier", max_keep=2), verifier)
    assert verifier.told == [None]
    assert kept_actions(result) == [[A, B]]


def test_selected_ids_rules() -> None:
    ids = ["0", "1", "2", "3"]
    assert selected_ids(Selection(("3", "1")), ids, None, None) == (["3", "1"], None)
    assert selected_ids(Selection(("3", "1", "0")), ids, 2, None) == (["3", "1"], None)
    assert selected_ids(Selection(("3", "1", "0")), ids, None, 1) == (["3"], None)
    assert selected_ids(Selection((), False), ids, None, None) == (["0"], "unreadable")
    assert selected_ids(Selection((), False), ids, 3, None) == (["0", "1", "2"], "unreadable")
    assert selected_ids(Selection(()), ids, None, None) == (ids, "empty")
    assert selected_ids(Selection(()), ids, None, 2) == (["0", "1"], "empty")


def test_a_told_k_above_the_cap_is_a_config_error() -> None:
    with pytest.raises(ConfigError, match="verifier_k=3"):
        ScheduleConfig(kind="verifier", verifier_k=3, max_keep=2)
