"""The released code's stop and forcing rules (``search.final_choice``, the record's
``forced_every_checkpoint``), with scripted agents."""

from __future__ import annotations

import asyncio
import dataclasses

import pytest

from pw_ray.config import SearchConfig
from pw_ray.search.parallel_world import ParallelWorldSearch
from pw_ray.tasks.families import FAMILIES
from pw_ray.tasks.records import FORCED_EVERY_CHECKPOINT, TaskRecord, forced_every_checkpoint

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


def test_a_record_that_asks_forces_every_checkpoint() -> None:
    forced = TASK.model_copy(update={"metadata": {FORCED_EVERY_CHECKPOINT: True}})
    assert forced_every_checkpoint(forced) and not forced_every_checkpoint(TASK)
    answerer = ScriptedAnswerer([("unknown", 0.1), ("straw", 0.5), ("pencil", 0.9)])
    result = run(SearchConfig(max_steps=5), answerer, forced)
    assert answerer.forces == [True, True, True]
    assert (result.stats.stop_reason, result.forced, result.answer) == ("confident", True, "pencil")
    # only a true value asks: a string is not a flag
    loose = TASK.model_copy(update={"metadata": {FORCED_EVERY_CHECKPOINT: "yes"}})
    assert not forced_every_checkpoint(loose)


def test_a_family_declares_the_flag_in_its_records_and_no_built_in_family_does() -> None:
    assert not any(f.forced_every_checkpoint for f in FAMILIES)
    family = FAMILIES[0]
    plain = family.instance(0).record
    assert FORCED_EVERY_CHECKPOINT not in plain.metadata
    flagged = dataclasses.replace(family, forced_every_checkpoint=True).instance(0).record
    assert forced_every_checkpoint(flagged)
    rest = {k: v for k, v in flagged.metadata.items() if k != FORCED_EVERY_CHECKPOINT}
    assert rest == plain.metadata
