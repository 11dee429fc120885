"""Stateless VLM worker actors: I/O-bound, no renderer, many calls in flight at once.

Every worker waits on the same named limiter actor per (provider, model), so the whole cluster
stays under one rate limit however many workers and nodes there are.
"""

from __future__ import annotations

import os
from typing import Any

from pw_ray.config import ProviderConfig
from pw_ray.vlm.client import ActorLimiter, VLMClient
from pw_ray.vlm.messages import Prompt, Reply
from pw_ray.vlm.ratelimit import Limits, limiter_actor


def limits_of(config: ProviderConfig) -> Limits:
    return Limits(
        requests=config.requests_per_minute,
        tokens=config.tokens_per_minute,
        concurrency=config.max_concurrency,
        window_s=config.window_s,
    )


def shared_limiters(config: ProviderConfig, models: list[str]) -> dict[str, ActorLimiter]:
    """The cluster-wide limiter of each model (created on first use, then shared by name)."""
    return {m: ActorLimiter(limiter_actor(config.name, m, limits_of(config))) for m in models}


class VLMWorker:
    """An async actor that sends prompts through the shared limiters."""

    def __init__(self, config: ProviderConfig, models: list[str]) -> None:
        self.client = VLMClient(config, shared_limiters(config, models))

    async def complete(self, prompt: Prompt, model: str) -> Reply:
        return await self.client.complete(prompt, model)


def start_workers(config: ProviderConfig, models: list[str], count: int) -> list[Any]:
    """``count`` worker actors (no CPU reserved: they wait on the network).

    The API key variable named by the config is handed to the workers' environment (Ray's
    runtime_env), never passed as an argument, so it stays out of task arguments and reprs.
    """
    import ray

    env = {config.api_key_env: os.environ[config.api_key_env]} if os.environ.get(config.api_key_env) else {}
    options: dict[str, Any] = {"num_cpus": 0, "max_concurrency": 256}
    if env:
        options["runtime_env"] = {"env_vars": env}
    remote = ray.remote(VLMWorker).options(**options)
    return [remote.remote(config, models) for _ in range(count)]
