"""Shipped presets: package data, merged under the run config, preflighted, and accepted end to end.

A new preset file in pw_ray/presets/ gets every test here by being there (the tests parametrize
over the shipped presets).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import threading
import time
import zipfile
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import pytest

import pw_ray
from pw_ray import ParallelWorld
from pw_ray.config import Price, ProviderConfig, RunConfig
from pw_ray.errors import ConfigError
from pw_ray.vlm.presets import load_preset, merge, preflight, preset_names, resolve_provider
from pw_ray.vlm.ratelimit import existing_limiter

from ..conftest import TEST_API_KEY
from .server import LoopbackServer, schema_reply

ROOT = Path(__file__).resolve().parents[2]
PRESETS = preset_names()
#: Two built-in questions of different categories; small renders and two steps keep it cheap.
ROOT = Path(__file__).resolve().parents[2]
QUESTIONS = ("occlusion-000", "counting-000")
CHEAP: dict[str, Any] = {
    "pool": {"backend": "local"},
    "world": {"render": {"width": 96, "height": 72}},
    "search": {"max_steps": 2},
    # two steps before Active may stop, so that its calls go on after the limiters are killed
    "active": {"min_steps": 2, "max_steps": 2},
}


def test_the_presets_are_package_data_and_load_from_any_directory(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    assert PRESETS == ["anthropic", "gemini", "glm", "openai", "vllm"]
    monkeypatch.chdir(tmp_path)  # nothing is looked up in the current directory
    for name in PRESETS:
        preset = load_preset(name)
        assert preset.dialect is not None and preset.name == name
    with pytest.raises(
        ConfigError, match=r"unknown agents backend or provider preset 'nope' \(known: offline, vlm, anthropic"
    ):
        load_preset("nope")
    own = tmp_path / "mine.yaml"
    own.write_text("provider: {name: mine, base_url: 'http://gpu-box:8000/v1', api_key_env: ''}\n")
    assert load_preset(str(own)).base_url == "http://gpu-box:8000/v1"
    own.write_text("provider: {nmae: typo}\n")
    with pytest.raises(ConfigError, match=r"mine.yaml: unknown key 'provider.nmae'"):
        load_preset(str(own))


@pytest.mark.slow
def test_the_wheel_ships_the_presets(tmp_path: Path) -> None:
    setuptools = pytest.importorskip("setuptools")
    if int(setuptools.__version__.split(".")[0]) < 77:  # pyproject's build-system requirement
        pytest.skip(f"setuptools {setuptools.__version__} here; building the wheel offline needs >= 77")
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "wheel",
            "--no-deps",
            "--no-build-isolation",
            "-q",
            "-w",
            str(tmp_path),
            str(ROOT),
        ],
        check=True,
        capture_output=True,
        cwd=tmp_path,
    )
    (wheel,) = tmp_path.glob("pw_ray-*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    assert {f"pw_ray/presets/{n}.yaml" for n in PRESETS} <= set(names)


def test_run_config_provider_keys_merge_over_the_preset() -> None:
    config = RunConfig.from_dict(
        {
            "agents": "openai",
            "provider": {
                "base_url": "http://proxy:9/v1",
                "max_tokens": 321,
                "prices": {"gpt-5.5": {"input": 1.25, "output": 10}},
            },
        }
    )
    merged = resolve_provider(config, "openai")
    preset = load_preset("openai")
    assert (merged.base_url, merged.max_tokens) == ("http://proxy:9/v1", 321)  # set: the run config wins
    assert (merged.verifier_model, merged.dialect, merged.reasoning_effort) == (  # unset: the preset's
        preset.verifier_model,
        "openai",
        preset.reasoning_effort,
    )
    assert merged.prices == {"gpt-5.5": Price(input=1.25, output=10)}
    # prices merge per model; the same merge through ParallelWorld's keyword overrides
    both = merge(merged, ProviderConfig.model_validate({"prices": {"gpt-5.4": {"input": 1, "output": 2}}}))
    assert set(both.prices) == {"gpt-5.5", "gpt-5.4"} and both.base_url == "http://proxy:9/v1"
    assert resolve_provider(config, "vlm") == config.provider


#: A model that takes sampling: Claude 4.6 under the older anthropic-version
OLD_CLAUDE = {
    "anthropic_version": "2023-06-01",
    "answer_model": "claude-sonnet-4-6",
    "verifier_model": "claude-sonnet-4-6",
}
ANTHROPIC_KEY = {"ANTHROPIC_API_KEY": "k"}


@pytest.mark.parametrize(
    ("name", "provider", "env", "message"),
    [
        ("openai", {}, {}, "environment variable OPENAI_API_KEY is not set"),
        ("anthropic", {"base_url": "api.anthropic.com/v1"}, {"ANTHROPIC_API_KEY": "k"}, "must be an http(s) URL"),
        ("openai", {"temperature": 0.0}, {"OPENAI_API_KEY": "k"}, "accept only the default temperature"),
        ("gemini", {"reasoning_effort": "none"}, {"GEMINI_API_KEY": "k"}, "cannot turn thinking off"),
        ("vllm", {"max_images_per_request": 4}, {}, None),
        ("openai", {"policy_top_p": 0.9}, {"OPENAI_API_KEY": "k"}, "accept only the default top_p"),
        # Claude 4.6 under the older API version takes sampling, but one of temperature and top_p
        ("anthropic", {**OLD_CLAUDE, "policy_temperature": 0.2, "policy_top_p": 0.9}, ANTHROPIC_KEY, "not both"),
        ("anthropic", {**OLD_CLAUDE, "policy_top_p": 0.9}, ANTHROPIC_KEY, None),
    ],
)
def test_preflight_refuses_in_one_line_before_anything_starts(
    monkeypatch: pytest.MonkeyPatch, name: str, provider: dict[str, Any], env: dict[str, str], message: str | None
) -> None:
    for var in ("OPENAI_API_KEY", "ANTHROPIC_API_KEY", "GEMINI_API_KEY"):
        monkeypatch.delenv(var, raising=False)
    for var, value in env.items():
        monkeypatch.setenv(var, value)
    config = RunConfig.from_dict({"agents": name, "provider": provider})
    if message is None:
        preflight(resolve_provider(config, name), name)
        ParallelWorld(config).close()  # nothing started: no Ray, no pool
        return
    with pytest.raises(ConfigError) as info:
        ParallelWorld(config)
    assert message in str(info.value) and "\n" not in str(info.value)
    assert f"agents {name!r}" in str(info.value)


def test_the_cli_preflight_fails_before_ray(tmp_path: Path) -> None:
    cfg = tmp_path / "run.yaml"
    cfg.write_text("agents: offline\nbench:\n  variants:\n    - {name: GPT, method: active, agents: openai}\n")
    env = {k: v for k, v in os.environ.items() if k not in ("OPENAI_API_KEY", "RAY_ADDRESS")}
    out = tmp_path / "out"
    done = subprocess.run(
        [sys.executable, "-m", "pw_ray", "bench", "--config", str(cfg), "--out", str(out)],
        capture_output=True,
        text=True,
        env={**env, "PYTHONPATH": str(ROOT)},
        timeout=120,
    )
    assert done.returncode == 2
    assert done.stderr.strip().splitlines() == [
        "pw-ray: error: agents 'openai' (provider 'openai'): environment variable OPENAI_API_KEY is not set; "
        "export it where Ray starts (workers read the key from their own environment), or set provider.api_key_env"
    ]
    assert not out.exists()  # nothing ran: no results folder, no Ray session


def _kill_limiters(server: LoopbackServer, name: str, models: Iterable[str], killed: list[tuple[str, float]]) -> None:
    """Kill the provider's shared limiters once one more request has reached ``server``."""
    import ray

    after, deadline = len(server.arrivals), time.monotonic() + 60
    while len(server.arrivals) <= after and time.monotonic() < deadline:
        time.sleep(0.005)
    for model in models:
        handle = existing_limiter(name, model)
        if handle is not None:
            ray.kill(handle, no_restart=True)
            killed.append((handle._actor_id.hex(), time.time()))


@pytest.mark.ray
@pytest.mark.parametrize("name", PRESETS)
def test_every_preset_runs_two_questions_end_to_end_with_no_rejected_request(ray_cluster: object, name: str) -> None:
    # and with its shared limiters killed mid-run: the calls go on through recreated ones
    preset = load_preset(name)
    keyed = bool(preset.api_key_env)
    tasks = [pw_ray.load_tasks("builtin:mini").by_id(q) for q in QUESTIONS]
    models = list(dict.fromkeys([preset.verifier_model, preset.answer_model]))
    with LoopbackServer(
        dialect=preset.effective_dialect, api_key=TEST_API_KEY if keyed else None, responder=schema_reply, usage=None
    ) as server:
        # the run config points the preset at the loopback server; everything else is the preset's
        provider: dict[str, Any] = {"base_url": server.url, **({"api_key_env": "PW_TEST_API_KEY"} if keyed else {})}
        results = {}
        with ParallelWorld(agents=name, provider=provider, **CHEAP) as pw:
            for method in ("parallelworld", "active"):
                killed: list[tuple[str, float]] = []
                killer = threading.Thread(
                    target=_kill_limiters, args=(server, preset.name, models, killed), daemon=True
                )
                killer.start()
                results[method] = pw.solve_many(tasks, method=method)  # a crashed question raises here
                killer.join(timeout=60)
                assert killed, f"{method}: no call reached the server"
                assert [a for a in server.arrivals if a.time > max(t for _, t in killed)], method  # calls went on
                live = {h._actor_id.hex() for h in map(lambda m: existing_limiter(preset.name, m), models) if h}
                assert live - {k for k, _ in killed}, method  # through a recreated limiter
        assert server.rejected == [], json.dumps([a.rejected for a in server.rejected])[:2000]
        assert all(not a.ignored for a in server.arrivals)
    for method, rows in results.items():
        assert [r.task_id for r in rows] == list(QUESTIONS)
        for r in rows:
            assert r.method == method and r.stats.model_calls >= 1 and r.stats.images_sent >= 1
            assert r.stats.cost is None  # the shipped presets have no prices: unknown, not $0
    bodies = [a.body for a in server.arrivals]
    models = {b["model"] for b in bodies}
    assert models == {preset.verifier_model, preset.answer_model}
    token_key = {"openai": "max_completion_tokens"}.get(preset.effective_dialect, "max_tokens")
    assert all(b[token_key] == preset.max_tokens for b in bodies)


def test_an_unpriced_model_costs_unknown_through_ledgers_progress_and_reports() -> None:
    from pw_ray.agents.vlm import Ledger
    from pw_ray.bench.progress import BenchProgress
    from pw_ray.bench.report import summarize, to_markdown
    from pw_ray.vlm.messages import Reply, Usage

    ledger = Ledger()
    ledger.add(Reply("x", Usage(10, 5), "priced", cost=0.25))
    assert ledger.cost == 0.25
    ledger.add(Reply("x", Usage(10, 5), "unpriced"))  # no price: cost None
    ledger.add(Reply("x", Usage(10, 5), "priced", cost=0.25))
    assert ledger.cost is None  # a partial sum would read as cheaper than it was
    row = {
        "variant": "Active", "method": "active", "width": "schedule", "category": "c", "subcategory": "s",
        "correct": True, "agent_calls": 3, "model_calls": 3, "input_tokens": 30, "output_tokens": 15,
        "rate_limited": 0, "cost": None, "wall_s": 1.0, "steps": 1,
    }  # fmt: skip
    progress = BenchProgress({"Active": 2}, mode="off")
    progress.update({**row, "cost": 0.5})
    progress.update(row)
    snapshot = progress.snapshot()
    assert snapshot.cost is None and "cost unknown" in snapshot.line()
    summary = summarize([row, {**row, "cost": 0.5}])
    assert summary["per_variant"]["Active"]["cost"] is None
    assert "| unknown |" in to_markdown(summary)


def test_an_unreadable_reply_is_one_abstention_without_a_repair_call() -> None:
    import asyncio

    from pw_ray.agents.vlm import VLMBackend
    from pw_ray.vlm.messages import Prompt, Reply, Usage

    sent: list[Prompt] = []

    async def complete(prompt: Prompt, model: str) -> Reply:
        sent.append(prompt)
        return Reply("", Usage(), model, unreadable="reply has no message content")

    backend = VLMBackend(ProviderConfig(api_key_env=""), complete)
    assert asyncio.run(backend.ask("q", Prompt("s", ("x",)), "m")) is None
    ledger = backend.take("q")
    assert len(sent) == 1 and ledger.calls == 1 and ledger.invalid_replies == 1


@pytest.mark.ray
@pytest.mark.parametrize("name", PRESETS)
def test_every_preset_runs_the_released_profiles_with_no_rejected_request(ray_cluster: object, name: str) -> None:
    """configs/search/*official.yaml on two built-in questions, against the strict emulation of
    the preset's service: the subset selection, the top-1 route with frames and checkpoint text,
    the windowed Active, the one-prompt Passive, and the request profile (512 tokens)."""
    import yaml

    preset = load_preset(name)
    keyed = bool(preset.api_key_env)
    tasks = [pw_ray.load_tasks("builtin:mini").by_id(q) for q in QUESTIONS]
    with LoopbackServer(
        dialect=preset.effective_dialect, api_key=TEST_API_KEY if keyed else None, responder=schema_reply, usage=None
    ) as server:
        results = {}
        for profile in ("official", "active_official", "passive_official"):
            raw = yaml.safe_load((ROOT / "configs" / "search" / f"{profile}.yaml").read_text())
            raw["provider"] = {
                **raw.get("provider", {}),
                "base_url": server.url,
                **({"api_key_env": "PW_TEST_API_KEY"} if keyed else {}),
            }
            raw = {**raw, "agents": name, "pool": CHEAP["pool"], "world": CHEAP["world"]}
            raw["search"] = {**raw.get("search", {}), "max_steps": 2}
            raw["active"] = {**raw.get("active", {}), "max_steps": 2}
            with ParallelWorld(RunConfig.from_dict(raw, source=profile)) as pw:
                results[profile] = pw.solve_many(tasks)
        assert server.rejected == [], json.dumps([a.rejected for a in server.rejected])[:2000]
        assert all(not a.ignored for a in server.arrivals)
    for rows in results.values():
        assert [r.task_id for r in rows] == list(QUESTIONS)
        assert all(r.stats.model_calls >= 1 for r in rows)
    searched = results["official"]
    assert all(r.stats.selection_unreadable == r.stats.selection_empty == 0 for r in searched)
    assert all(r.forced for r in searched)  # the last checkpoint is the forced choice (confidence 0.5)
    assert all(r.stats.answer_calls == r.stats.steps for r in searched)  # no call after it
    assert all(r.stats.answer_calls == 1 for r in results["passive_official"])
    bodies = [a.body for a in server.arrivals]
    token_key = {"openai": "max_completion_tokens"}.get(preset.effective_dialect, "max_tokens")
    limits = {b[token_key] for b in bodies}
    assert 512 in limits and limits <= {512, preset.max_tokens}  # the baselines keep the preset's
    assert not any("reasoning_effort" in b for b in bodies if b[token_key] == 512)
