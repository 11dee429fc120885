"""Agent backends: one type for offline and model agents, one place a backend name becomes a provider."""

from __future__ import annotations

import asyncio

import pytest

from pw_ray.agents.backends import (
    BACKENDS,
    OfflineBackend,
    ProviderBackend,
    check_backends,
    open_backend,
    provider_for,
)
from pw_ray.agents.vlm import Ledger
from pw_ray.config import OFFLINE, ProviderConfig, RunConfig
from pw_ray.errors import ConfigError
from pw_ray.vlm.messages import Prompt, Reply, Usage
from pw_ray.vlm.presets import resolve_provider

from ..conftest import TEST_API_KEY


def _no_workers(provider: ProviderConfig) -> object:
    raise AssertionError("no call was made, so no worker may start")


def _config(**data: object) -> RunConfig:
    return RunConfig.from_dict(data)


def test_offline_is_a_backend_with_no_provider_and_a_ledger_that_stays_at_zero() -> None:
    assert OFFLINE in BACKENDS and provider_for(OFFLINE, RunConfig()) is None
    backend = open_backend(OFFLINE, RunConfig(), _no_workers)  # type: ignore[arg-type]
    assert isinstance(backend, OfflineBackend) and backend.provider is None and not backend.uses_ray
    assert backend.needs == backend.agents.needs and not backend.needs.frames
    with backend.usage() as spent:
        assert spent == Ledger()
    backend.close()


def test_a_provider_backend_is_checked_when_opened_and_starts_workers_on_its_first_call(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.delenv("OPENAI_API_KEY", raising=False)
    config = _config(agents="openai")
    with pytest.raises(ConfigError, match="environment variable OPENAI_API_KEY is not set"):
        open_backend("openai", config, _no_workers)  # type: ignore[arg-type]
    monkeypatch.setenv("OPENAI_API_KEY", TEST_API_KEY)
    assert provider_for("openai", config) == resolve_provider(config, "openai")

    started: list[ProviderConfig] = []

    class Workers:
        closed = False

        async def complete(self, prompt: Prompt, model: str) -> Reply:
            return Reply("{}", Usage(3, 1), model, images=prompt.images)

        def close(self) -> None:
            Workers.closed = True

    def start(provider: ProviderConfig) -> Workers:
        started.append(provider)
        return Workers()

    backend = open_backend("openai", config, start)
    assert isinstance(backend, ProviderBackend) and backend.uses_ray and not started
    with backend.usage() as spent:
        asyncio.run(backend.vlm.ask("q1", Prompt("s", ("q",)), backend.vlm.config.answer_model))
    assert started == [backend.provider] and spent.calls == 1 and spent.input_tokens == 3
    backend.close()
    assert Workers.closed


def test_check_backends_covers_the_run_and_its_variants(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("OPENAI_API_KEY", raising=False)
    config = _config(bench={"variants": [{"name": "GPT", "method": "active", "agents": "openai"}]})
    assert config.agent_backends() == [OFFLINE, "openai"]
    check_backends(config, keys=False)  # presets only: a missing key is not checked
    with pytest.raises(ConfigError, match="agents 'openai'.*OPENAI_API_KEY"):
        check_backends(config)
    misspelt = _config(bench={"variants": [{"name": "GPT", "method": "active", "agents": "opnai"}]})
    with pytest.raises(ConfigError, match="unknown agents backend or provider preset 'opnai'"):
        check_backends(misspelt, keys=False)
