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
from pw_ray.agents.offline import OfflineActivePolicy, OfflineAnswerer, OfflineVerifier
from pw_ray.agents.perception import Percept, merge, perceive
from pw_ray.errors import ConfigError
from pw_ray.world.observation import Needs

BACKENDS = ("offline",)


def build_agents(backend: str) -> Agents:
    """The agents of a backend by name (``offline``: the perception agents, no network)."""
    if backend == "offline":
        # they read rgb, depth and segmentation of each post-action view, never the frames
        return Agents(OfflineVerifier(), OfflineAnswerer(), OfflineActivePolicy(), needs=Needs(frames=False))
    raise ConfigError(f"unknown agents backend {backend!r} (available: {', '.join(BACKENDS)})")


__all__ = [
    "BACKENDS",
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
    "perceive",
]
