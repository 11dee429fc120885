"""Stateless VLM worker actors: I/O-bound, no renderer, many calls in flight at once.

Every worker waits on the same named limiter actor per (provider, model), so the whole cluster
stays under one rate limit however many workers and nodes there are.
"""

from __future__ import annotations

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

    Workers read the API key from their own environment, which Ray workers inherit from the node
    (``ray start``, or the process that ran ``ray.init``). The key is never sent as an argument or
    through a runtime_env, which Ray would write to its logs.
    """
    import ray

    remote = ray.remote(VLMWorker).options(num_cpus=0, max_concurrency=256)
    return [remote.remote(config, models) for _ in range(count)]
