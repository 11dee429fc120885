"""Offline perception agents: verifier, answer agent and Active policy without any model call.

They stand in for the VLMs so that everything runs with no network. They see what a VLM would
see (question, options, images with depth and segmentation of what is visible, the executable
action names) and measure it with :mod:`pw_ray.agents.perception`:

- :mod:`.kinds` classifies a question once; :mod:`.handlers` holds one handler per kind;
- :mod:`.calibration` holds every constant (derived from geometry) and the one confidence rule;
- :mod:`.scene` finds what the question is about and its region; :mod:`.occupancy` maps that
  region from depth and measures information gain, which :mod:`.verifier` ranks by and
  :mod:`.policy` predicts.
"""

from pw_ray.agents.base import Agents
from pw_ray.agents.offline.answerer import OfflineAnswerer
from pw_ray.agents.offline.calibration import CALIBRATION, Calibration, confidence
from pw_ray.agents.offline.kinds import QuestionKind, classify
from pw_ray.agents.offline.policy import OfflineActivePolicy
from pw_ray.agents.offline.verifier import OfflineVerifier
from pw_ray.config import OFFLINE
from pw_ray.world.observation import Needs


def offline_agents() -> Agents:
    """The three offline roles; they read rgb, depth and segmentation of each post-action view,
    never the intermediate frames."""
    return Agents(OfflineVerifier(), OfflineAnswerer(), OfflineActivePolicy(), needs=Needs(frames=False))


__all__ = [
    "CALIBRATION",
    "OFFLINE",
    "Calibration",
    "OfflineActivePolicy",
    "OfflineAnswerer",
    "OfflineVerifier",
    "QuestionKind",
    "classify",
    "confidence",
    "offline_agents",
]
