"""Agent roles (verifier, answer agent, Active policy) and their offline perception backends."""

from pw_ray.agents.base import (
    ActivePolicy,
    ActiveReply,
    Answerer,
    AnswerReply,
    Candidate,
    Question,
    Verifier,
    View,
)
from pw_ray.agents.offline import OfflineActivePolicy, OfflineAnswerer, OfflineVerifier
from pw_ray.agents.perception import Percept, merge, perceive

__all__ = [
    "ActivePolicy",
    "ActiveReply",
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
    "merge",
    "perceive",
]
