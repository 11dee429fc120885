"""pw_ray: verifier-guided, multi-horizon test-time search for embodied reasoning, on Ray."""

import os

# MuJoCo picks its GL backend when it is first imported; headless EGL is the default here.
os.environ.setdefault("MUJOCO_GL", "egl")
if os.environ["MUJOCO_GL"] == "egl":
    os.environ.setdefault("PYOPENGL_PLATFORM", "egl")

from pw_ray import errors
from pw_ray.config import RunConfig
from pw_ray.errors import PwRayError
from pw_ray.world import Action, CameraPose, Observation, Simulator, Transition

__version__ = "0.1.0"

__all__ = [
    "Action",
    "CameraPose",
    "Observation",
    "PwRayError",
    "RunConfig",
    "Simulator",
    "Transition",
    "__version__",
    "errors",
]
