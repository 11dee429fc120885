"""Agent roles (verifier, answer agent, Active policy) and their offline perception backends."""

from pw_ray.agents.base import (
    ActivePolicy,
    ActiveReply,
    Agents,
    Answerer,
    AnswerReply,
    Candidate,
    Question,
    Verifier,
    View,
)
from pw_ray.agents.offline import OFFLINE, OfflineActivePolicy, OfflineAnswerer, OfflineVerifier, offline_agents
from pw_ray.agents.perception import Percept, merge, perceive
from pw_ray.errors import ConfigError


def build_agents(backend: str) -> Agents:
    """The agents of a backend that calls no model (``offline``), by name. Model backends need a
    run config and workers: :func:`pw_ray.agents.backends.open_backend`."""
    if backend == OFFLINE:
        return offline_agents()
    raise ConfigError(f"build_agents() builds only {OFFLINE!r} agents, got {backend!r} (model backends: open_backend)")


__all__ = [
    "OFFLINE",
    "ActivePolicy",
    "ActiveReply",
    "Agents",
    "AnswerReply",
    "Answerer",
    "Candidate",
    "OfflineActivePolicy",
    "OfflineAnswerer",
    "OfflineVerifier",
    "Percept",
    "Question",
    "Verifier",
    "View",
    "build_agents",
    "merge",
    "offline_agents",
    "perceive",
]
