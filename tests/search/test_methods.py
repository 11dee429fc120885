"""The method registry: one Method per name of config.method, and everything else built from it."""

from __future__ import annotations

import asyncio
from typing import get_args

import pytest

from pw_ray.bench.report.tables import METHOD_COLUMNS
from pw_ray.config import ActiveConfig, MethodName, RunConfig, ScheduleConfig, SearchConfig
from pw_ray.errors import ConfigError
from pw_ray.methods import METHODS, Method, method_named
from pw_ray.methods.base import register

from .fakes import FakeWorld, ScriptedAnswerer, ScriptedVerifier, agents
from .test_parallel_world import TASK


def test_every_config_method_is_registered_in_the_report_order() -> None:
    assert set(METHODS) == set(get_args(MethodName))
    assert list(METHODS) == ["passive", "active", "parallelworld"]  # the baselines first, as the paper's tables
    assert METHOD_COLUMNS == (("passive", "Passive"), ("active", "Active"), ("parallelworld", "ParallelWorld"))
    assert all(isinstance(m, Method) and m.name == name for name, m in METHODS.items())


def test_an_unknown_method_names_the_known_ones() -> None:
    with pytest.raises(ConfigError, match="unknown method 'greedy' \\(choose from passive, active, parallelworld\\)"):
        method_named("greedy")

    class Greedy(type(METHODS["passive"])):  # type: ignore[misc]
        name = "greedy"
        label = "Greedy"

    with pytest.raises(ConfigError, match="not in pw_ray.config.MethodName"):
        register(Greedy())
    assert "greedy" not in METHODS


def test_widths_and_settings_follow_the_method() -> None:
    assert [METHODS[m].width(None) for m in METHODS] == ["-", "-", "schedule"]
    assert METHODS["parallelworld"].width(3) == "K=3"
    config = RunConfig()
    assert METHODS["passive"].settings(config) == {"active.threshold": config.active.threshold}
    from pw_ray.methods.active import ADDED

    later = {k.split(".")[1] for k in ADDED} | {"passive_forced"}  # at their defaults; Passive's
    assert set(METHODS["active"].settings(config)) == {f"active.{k}" for k in ActiveConfig.model_fields} - {
        f"active.{k}" for k in later
    }
    fixed = config.model_copy(update={"search": SearchConfig(schedule=ScheduleConfig(kind="fixed", fixed_k=2))})
    pw = METHODS["parallelworld"].settings(fixed)
    assert pw["search.schedule.fixed_k"] == 2 and not any(k.startswith("search.schedule.default") for k in pw)


def test_settings_added_later_are_identity_only_once_they_change() -> None:
    from pw_ray.methods.parallelworld import ADDED

    config = RunConfig()
    paper = METHODS["parallelworld"].settings(config)
    assert not set(ADDED) & set(paper)  # rows written before these settings keep their identity
    assert all(SearchConfig.model_fields[k.split(".")[1]].default == v for k, v in ADDED.items())
    for key, value in {"answer_evidence": "all", "verifier_candidates": 4}.items():
        changed = config.model_copy(update={"search": SearchConfig(**{key: value})})
        assert METHODS["parallelworld"].settings(changed)[f"search.{key}"] == value
    chosen = SearchConfig(schedule=ScheduleConfig(kind="verifier", verifier_k=2))
    pw = METHODS["parallelworld"].settings(config.model_copy(update={"search": chosen}))
    assert pw["search.schedule.verifier_k"] == 2 and "search.schedule.fixed_k" not in pw


@pytest.mark.parametrize("name", list(METHODS))
def test_each_method_solves_through_the_registry(name: str) -> None:
    config = RunConfig.from_dict({"search": {"max_steps": 2}, "active": {"max_steps": 2}})
    roles = agents(ScriptedVerifier(), ScriptedAnswerer([("pencil", 0.9)]))
    result = asyncio.run(METHODS[name].solve(TASK.without_answer(), FakeWorld(), roles, [], config))
    assert result.method == name and result.answer == "pencil" and result.correct is None
