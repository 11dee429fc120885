"""Row identity: settings that change results, task content and code version decide a resume."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml

from pw_ray import RunConfig, load_tasks
from pw_ray.bench import read_rows, run_bench
from pw_ray.bench.identity import settings_hash, task_hash, variant_settings
from pw_ray.bench.log import SUPERSEDED
from pw_ray.bench.runner import variant_search
from pw_ray.errors import ConfigError
from pw_ray.overrides import apply_sets, select_variants, set_limit
from pw_ray.tasks.export import export_tasks


def _hashes(config: RunConfig) -> dict[str, str]:
    return {
        v.name: settings_hash(variant_settings(config, v, variant_search(config, v))) for v in config.bench.variants
    }


def test_only_settings_that_change_results_are_identity() -> None:
    base = RunConfig()
    same = apply_sets(
        base,
        [
            "concurrency=9",
            "bench.limit=2",
            "bench.progress=off",
            "bench.trace=none",
            "pool.actors=7",
            "pool.call_timeout_s=5",
            "search.speculate=false",
            "provider.timeout_s=3",
            "provider.requests_per_minute=1",
            "provider.prices={gpt-5.4: {input: 1, output: 2}}",
        ],
    )
    assert _hashes(same) == _hashes(base)
    steps = _hashes(apply_sets(base, ["search.max_steps=6"]))
    changed = {name for name, h in steps.items() if h != _hashes(base)[name]}
    assert changed == {"ParallelWorld", "K=2", "K=3", "K=4"}  # the baselines do not use search
    # a fixed width makes the alternating schedule's widths irrelevant, and the other way round
    widths = _hashes(apply_sets(base, ["search.schedule.default.early=5"]))
    assert widths["K=2"] == _hashes(base)["K=2"] and widths["ParallelWorld"] != _hashes(base)["ParallelWorld"]
    render = _hashes(apply_sets(base, ["world.render.width=100"]))
    assert all(render[n] != h for n, h in _hashes(base).items())  # every method sees the images
    model = _hashes(apply_sets(base, ["agents=vlm", "provider.temperature=0.5"]))
    assert model != _hashes(apply_sets(base, ["agents=vlm"]))


def test_the_policys_sampling_is_identity_once_set_and_absent_while_unset() -> None:
    vlm = apply_sets(RunConfig(), ["agents=vlm"])
    variant = vlm.bench.variants[0]
    unset = variant_settings(vlm, variant, variant_search(vlm, variant))
    assert not any(k.startswith("provider.policy_") for k in unset)  # rows written before keep their hash
    sampled = _hashes(apply_sets(vlm, ["provider.policy_temperature=0.2"]))
    assert all(sampled[n] != h for n, h in _hashes(vlm).items())


def test_passive_rows_depend_on_the_threshold_that_forces_their_choice() -> None:
    base = RunConfig()
    lower = _hashes(apply_sets(base, ["active.threshold=0.3"]))
    assert lower["Passive"] != _hashes(base)["Passive"]


def test_set_and_limit_keep_what_the_config_left_to_a_preset() -> None:
    from pw_ray.vlm.presets import resolve_provider

    base = RunConfig.from_dict({"agents": "anthropic", "provider": {"max_tokens": 512}})
    for changed in (set_limit(base, 2), apply_sets(base, ["concurrency=4", "bench.variants.1.fixed_k=2"])):
        assert resolve_provider(changed, "anthropic") == resolve_provider(base, "anthropic")
        assert _hashes(changed) == _hashes(base)  # paid rows resume after --limit / --set
    assert resolve_provider(base, "anthropic").max_tokens == 512


def test_set_variants_and_limit_name_what_is_wrong() -> None:
    base = RunConfig()
    assert apply_sets(base, ["search.max_steps=6", "bench.variants.0.name=P"]).bench.variants[0].name == "P"
    assert apply_sets(base, ["bench.suites=[builtin, x.jsonl]"]).bench.suites == ("builtin", "x.jsonl")
    with pytest.raises(ConfigError, match=r"--set search\.max_stepz=6: unknown key 'search\.max_stepz'"):
        apply_sets(base, ["search.max_stepz=6"])
    with pytest.raises(ConfigError, match=r"--set search\.gamma=high: search\.gamma: "):
        apply_sets(base, ["search.gamma=high"])
    with pytest.raises(ConfigError, match="expected KEY=VALUE"):
        apply_sets(base, ["search.gamma"])
    with pytest.raises(ConfigError, match=r"'bench\.variants\.9': expected an index below 6"):
        apply_sets(base, ["bench.variants.9.name=x"])
    assert [v.name for v in select_variants(base, ["K=2,Passive"]).bench.variants] == ["Passive", "K=2"]
    with pytest.raises(ConfigError, match=r"unknown variant\(s\) \['K=9'\] \(this config has: Passive, Active"):
        select_variants(base, ["K=9"])
    assert set_limit(base, 3).bench.limit == 3
    with pytest.raises(ConfigError, match="bench.limit"):
        set_limit(base, 0)


BENCH = """
agents: offline
concurrency: 2
pool: {backend: local}
world: {render: {width: 96, height: 72}}
search: {route_images: false}
active: {max_steps: 2}
bench:
  suites: [%s]
  variants:
    - {name: Passive, method: passive}
    - {name: Active, method: active}
"""


def test_a_resume_keeps_what_still_holds_and_reruns_only_what_changed(tmp_path: Path) -> None:
    tasks_file = export_tasks(load_tasks("builtin:mini")[:2], tmp_path / "tasks")
    config = RunConfig.from_dict(yaml.safe_load(BENCH % tasks_file))
    out = tmp_path / "run"
    first = run_bench(set_limit(config, 1), out, progress=False)  # the documented smoke run first
    assert first.ran == 2
    # a wider run with other speed settings reuses the paid rows
    second = run_bench(apply_sets(config, ["concurrency=1", "bench.trace=none"]), out, progress=False)
    assert (second.skipped, second.ran, second.rerun) == (2, 2, 0)
    rows = {(r["variant"], r["task_id"]): r for r in read_rows(out / "results.jsonl")}
    # change one result setting and the MJCF file of the second task
    task_ids = [t.id for t in load_tasks(tasks_file)]
    scene = tasks_file.parent / "scenes" / f"{task_ids[1]}.xml"
    scene.write_text(scene.read_text() + "\n<!-- edited -->\n")
    third = run_bench(apply_sets(config, ["active.max_steps=1"]), out, progress=False)
    assert third.rerun == 3 and third.skipped == 1 and third.ran == 3
    assert any("variant Active: active.max_steps 2 -> 1" in r for r in third.reasons)
    assert any(f"task contents changed: {task_ids[1]}" in r for r in third.reasons)
    after = read_rows(out / "results.jsonl")
    assert len({(r["variant"], r["task_id"]) for r in after}) == len(after) == 4
    assert {(r["variant"], r["task_id"]) for r in read_rows(out / SUPERSEDED)} == {
        ("Active", task_ids[0]),
        ("Active", task_ids[1]),
        ("Passive", task_ids[1]),
    }
    kept = next(r for r in after if (r["variant"], r["task_id"]) == ("Passive", task_ids[0]))
    assert kept == rows[("Passive", task_ids[0])]  # untouched, byte for byte the same row
    meta = json.loads((out / "run.json").read_text())
    assert {"pw_ray", "mujoco", "ray", "python", "git_commit", "started", "ended"} <= set(meta)
    assert [s["planned"] for s in meta["sessions"]] == [
        {"kept": 0, "rerun": 0, "new": 2},
        {"kept": 2, "rerun": 0, "new": 2},
        {"kept": 1, "rerun": 3, "new": 0},
    ]
    assert list(meta["task_files"]) == [str(tasks_file)] and len(meta["task_files"][str(tasks_file)]) == 16
    assert task_hash(load_tasks(tasks_file)[1]) == next(r["task_hash"] for r in after if r["task_id"] == task_ids[1])


def test_the_first_look_runs_rows_the_mini_run_keeps() -> None:
    configs = Path(__file__).resolve().parents[2] / "configs" / "bench"
    first, mini = RunConfig.from_yaml(configs / "first-look.yaml"), RunConfig.from_yaml(configs / "mini.yaml")
    assert first.bench.suites == ("builtin:sample",)
    by_name = {v.name: v for v in mini.bench.variants}
    assert {v.method for v in first.bench.variants} == {"passive", "active", "parallelworld"}
    for variant in first.bench.variants:
        mine = settings_hash(variant_settings(first, variant, variant_search(first, variant)))
        theirs = by_name[variant.name]
        assert mine == settings_hash(variant_settings(mini, theirs, variant_search(mini, theirs))), variant.name
