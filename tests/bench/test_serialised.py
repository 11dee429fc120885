"""Rows and traces hold stop reasons, prune reasons and faults as the same strings as ever."""

from __future__ import annotations

import asyncio
import json
from pathlib import Path
from typing import Any, get_args

from pw_ray.bench.report import load_results
from pw_ray.bench.runner import row_of
from pw_ray.config import ActiveConfig, SearchConfig, VariantConfig
from pw_ray.search.baselines import active
from pw_ray.search.parallel_world import ParallelWorldSearch
from pw_ray.search.result import StopReason
from tests.search.fakes import FakeWorld, L, R, ScriptedAnswerer, ScriptedPolicy, ScriptedVerifier, agents
from tests.search.test_baselines import move
from tests.search.test_parallel_world import TASK

from .report_runs import row


def _json(data: Any) -> Any:
    return json.loads(json.dumps(data))


def test_a_search_row_and_trace_hold_plain_strings() -> None:
    world = FakeWorld(lambda path: [L, R])  # L then R repeats the root: a pruned duplicate
    world.plant_on_replay = (L,)
    cfg = SearchConfig(max_steps=2, replay="verify")
    result = asyncio.run(
        ParallelWorldSearch(cfg, agents(ScriptedVerifier(), ScriptedAnswerer([("x", 0.1)]))).solve(TASK, world)
    )
    saved = _json(row_of(VariantConfig(name="ParallelWorld"), TASK, result).data())
    assert saved["stop_reason"] == "budget"
    # a forced answer's row keeps why the agent could not decide; other rows carry no such field
    assert result.forced and saved["forced_reasoning"] == result.reasoning
    trace = _json(result.to_dict())
    assert trace["stats"]["stop_reason"] == "budget" and trace["stats"]["replay_mismatches"] == 1
    assert trace["replay_faults"] == [f"step 1: replay of {L!r} gave a different state than its candidate"]
    assert {n["pruned"] for n in trace["nodes"]} == {None, "duplicate"}
    assert {n["action"] for n in trace["nodes"]} == {None, L, R}


def test_an_active_row_names_the_invalid_action_stop(tmp_path: Path) -> None:
    offline = agents(ScriptedVerifier(), ScriptedAnswerer([("x", 0.1)]), ScriptedPolicy([move(L)]))
    result = asyncio.run(active(TASK, FakeWorld(), offline, ActiveConfig()))  # offered: A, B, C
    saved = _json(row_of(VariantConfig(name="Active", method="active"), TASK, result).data())
    assert saved["stop_reason"] == "invalid action" and saved["stop_reason"] in get_args(StopReason)
    # a row written before stop reasons were a closed set still loads, its reason as written
    (tmp_path / "results.jsonl").write_text(
        json.dumps(saved) + "\n" + json.dumps(row("Active", "a2", False, stop_reason="invalid action 'fly'")) + "\n"
    )
    assert [r["stop_reason"] for r in load_results(tmp_path)] == ["invalid action", "invalid action 'fly'"]
