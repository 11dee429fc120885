"""Agent backends: the agents behind a backend name (``agents: ...``), what they spend, and their end.

A backend name is one of :data:`BACKENDS` (``offline``: the perception agents, no network) or a
model provider: ``vlm`` (the config's ``provider`` section) or a preset, shipped or a path, with
that section merged over it. :func:`provider_for` is the one place a backend name becomes a
provider (through :func:`pw_ray.vlm.presets.resolve_provider`, the one place a preset is read
and merged); :func:`open_backend` the one place a backend is made. Callers never ask which kind
they hold: every backend has agents, what they read of an observation (:attr:`AgentBackend.needs`),
a ledger per solve (:meth:`AgentBackend.usage`; an offline one stays at zero) and
:meth:`AgentBackend.close`.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from contextlib import AbstractContextManager, contextmanager
from typing import Protocol

from pw_ray.agents.base import Agents
from pw_ray.agents.offline import offline_agents
from pw_ray.agents.vlm import Ledger, VLMBackend, vlm_agents
from pw_ray.config import OFFLINE, ProviderConfig, RunConfig
from pw_ray.tasks.records import TaskRecord
from pw_ray.vlm.messages import Prompt, Reply, check_references
from pw_ray.vlm.presets import preflight, resolve_provider
from pw_ray.world.observation import EncodedImage, Needs


class Workers(Protocol):
    """Where a provider backend sends its calls (the VLM worker actors)."""

    async def complete(self, prompt: Prompt, model: str) -> Reply: ...

    def close(self) -> None: ...


StartWorkers = Callable[[ProviderConfig], Workers]
"""Starts the workers of a provider, on the first call that needs them."""


class AgentBackend:
    """The agents of one backend name and what they hold (the base holds nothing to check,
    charge or close)."""

    name: str
    agents: Agents
    provider: ProviderConfig | None = None
    """The model API behind the agents; ``None`` when they call no model."""
    uses_ray = False
    """Whether its calls go through Ray actors (Ray must then start in the caller's thread)."""

    @property
    def needs(self) -> Needs:
        """What its agents read of each observation."""
        return self.agents.needs

    def check(self, task: TaskRecord, references: Sequence[EncodedImage]) -> None:
        """Refuse a question its agents cannot take, before any simulator work (nothing by default)."""

    def usage(self) -> AbstractContextManager[Ledger]:
        """A fresh ledger charged with this backend's model calls made in this context."""
        return _empty()

    def close(self) -> None:
        """Release what the backend started (nothing by default)."""


@contextmanager
def _empty() -> Iterator[Ledger]:
    yield Ledger()  # no model: nothing is ever charged to it


class OfflineBackend(AgentBackend):
    """The offline perception agents: no network, nothing to pay, nothing to close."""

    def __init__(self) -> None:
        self.name = OFFLINE
        self.agents = offline_agents()


class ProviderBackend(AgentBackend):
    """The VLM agents of one provider; their calls go through workers started on first use."""

    uses_ray = True

    def __init__(self, name: str, provider: ProviderConfig, start_workers: StartWorkers) -> None:
        preflight(provider, name)  # before Ray: a missing key fails here, in one line
        self.name = name
        self.provider = provider
        self._start_workers = start_workers
        self._workers: Workers | None = None
        self.vlm = VLMBackend(provider, self._complete)
        """The model calls and their ledgers (``vlm.complete`` is the seam tests replace)."""
        self.agents = vlm_agents(self.vlm)

    async def _complete(self, prompt: Prompt, model: str) -> Reply:
        if self._workers is None:
            self._workers = self._start_workers(self.vlm.config)
        return await self._workers.complete(prompt, model)

    def check(self, task: TaskRecord, references: Sequence[EncodedImage]) -> None:
        check_references(task, references, self.vlm.config)

    def usage(self) -> AbstractContextManager[Ledger]:
        return self.vlm.account()

    def close(self) -> None:
        if self._workers is not None:
            self._workers.close()
            self._workers = None


BACKENDS: dict[str, Callable[[], AgentBackend]] = {OFFLINE: OfflineBackend}
"""The backends that call no model, by name. Every other name is a model provider
(:func:`provider_for`), whose agents are the VLM agents of :class:`ProviderBackend`."""


def provider_for(name: str, config: RunConfig) -> ProviderConfig | None:
    """The provider that runs for backend ``name`` under ``config``; ``None`` for one of
    :data:`BACKENDS`. An unknown preset is a ConfigError that lists the known names."""
    return None if name in BACKENDS else resolve_provider(config, name)


def open_backend(name: str, config: RunConfig, start_workers: StartWorkers) -> AgentBackend:
    """The backend ``name`` (``offline``, ``vlm`` or a provider preset) of a run config; a
    provider's key, URL and options are checked here, before anything starts."""
    provider = provider_for(name, config)
    if provider is None:
        return BACKENDS[name]()
    return ProviderBackend(name, provider, start_workers)


def check_backends(config: RunConfig, *, keys: bool = True) -> None:
    """Fail at once, before anything starts, on a backend that ``config`` names (its agents and
    its variants') and that cannot run: an unknown preset and, with ``keys``, a missing API key, a
    bad URL or options."""
    for name in config.agent_backends():
        provider = provider_for(name, config)
        if keys and provider is not None:
            preflight(provider, name)
