"""The released code's stop and forcing rules (``search.final_choice``, ``search.forced_checkpoints``
with the families' ``forced_every_checkpoint``), with scripted agents."""

from __future__ import annotations

import asyncio

import pytest

from pw_ray.config import SearchConfig
from pw_ray.search.parallel_world import ParallelWorldSearch
from pw_ray.tasks.families import BY_SLUG, FAMILIES, forced_every_checkpoint
from pw_ray.tasks.records import TaskRecord

from .fakes import FakeWorld, ScriptedAnswerer, ScriptedVerifier, agents
from .test_parallel_world import LOW, TASK


def run(config: SearchConfig, answerer: ScriptedAnswerer, task: TaskRecord = TASK):  # type: ignore[no-untyped-def]
    return asyncio.run(ParallelWorldSearch(config, agents(ScriptedVerifier(), answerer)).solve(task, FakeWorld()))


@pytest.mark.parametrize("speculate", [True, False])
def test_the_last_checkpoint_is_the_forced_final_answer_with_no_extra_call(speculate: bool) -> None:
    answerer = ScriptedAnswerer([("unknown", 0.1), ("unknown", 0.2), ("straw", 0.4)])
    result = run(SearchConfig(max_steps=3, final_choice="last checkpoint", speculate=speculate), answerer)
    assert answerer.forces == [False, False, True]
    assert result.stats.answer_calls == 3 and len(result.checkpoints) == 3
    assert (result.answer, result.forced, result.stats.stop_reason) == ("straw", True, "budget")
    paper = ScriptedAnswerer([("unknown", 0.1), ("unknown", 0.2), ("straw", 0.4)])
    extra = run(SearchConfig(max_steps=3, speculate=speculate), paper)
    assert paper.forces == [False, False, False, True] and extra.stats.answer_calls == 4


def test_a_confident_last_checkpoint_stops_confident_but_was_forced() -> None:
    answerer = ScriptedAnswerer([("unknown", 0.1), ("pencil", 0.9)])
    result = run(SearchConfig(max_steps=2, final_choice="last checkpoint"), answerer)
    assert (result.stats.stop_reason, result.forced, result.stats.answer_calls) == ("confident", True, 2)


def test_an_early_end_still_asks_the_extra_forced_choice() -> None:
    answerer = ScriptedAnswerer(LOW)
    world = FakeWorld(lambda path: [] if path else ["move_up"])  # one step, then nothing to do
    config = SearchConfig(max_steps=5, final_choice="last checkpoint")
    result = asyncio.run(ParallelWorldSearch(config, agents(ScriptedVerifier(), answerer)).solve(TASK, world))
    assert result.stats.stop_reason == "no executable action"
    assert answerer.forces == [False, True] and result.forced


#: TASK is a Partial Occlusion question, the one subcategory whose family declares the flag
OCCLUDED = TASK
#: ... and this one is of no registered family
OTHER = TASK.model_copy(update={"small_task": "A Subcategory Of No Family"})


def test_a_declared_subcategory_is_forced_at_every_checkpoint_only_where_the_profile_says() -> None:
    assert forced_every_checkpoint(OCCLUDED) and not forced_every_checkpoint(OTHER)
    script = [("unknown", 0.1), ("straw", 0.5), ("pencil", 0.9)]
    answerer = ScriptedAnswerer(script)
    result = run(SearchConfig(max_steps=5, forced_checkpoints="declared"), answerer, OCCLUDED)
    assert answerer.forces == [True, True, True]
    assert (result.stats.stop_reason, result.forced, result.answer) == ("confident", True, "pencil")
    # the paper's profile (the default) forces only the final answer, whatever the family declares
    paper = ScriptedAnswerer(script)
    assert run(SearchConfig(max_steps=5), paper, OCCLUDED).forced is False
    assert paper.forces == [False, False, False]
    # and a subcategory no family declares is not forced under the released profile either
    other = ScriptedAnswerer(script)
    run(SearchConfig(max_steps=5, forced_checkpoints="declared"), other, OTHER)
    assert other.forces == [False, False, False]


def test_only_partial_occlusion_declares_the_flag_and_records_do_not_carry_it() -> None:
    assert [f.slug for f in FAMILIES if f.forced_every_checkpoint] == ["occlusion"]
    record = BY_SLUG["occlusion"].instance(0).record
    assert forced_every_checkpoint(record) and "forced_every_checkpoint" not in record.metadata
