"""pw_ray: verifier-guided, multi-horizon test-time search for embodied reasoning, on Ray."""

import os
import sys


def _default_to_egl() -> None:
    """Make headless EGL the GL backend unless the user chose one.

    MuJoCo picks its backend when it is first imported; if it was imported before pw_ray with
    no MUJOCO_GL set, it chose GLFW (which needs a display), so switch its renderer to EGL.
    """
    if "MUJOCO_GL" in os.environ:
        return
    os.environ["MUJOCO_GL"] = "egl"
    os.environ.setdefault("PYOPENGL_PLATFORM", "egl")
    if "mujoco" in sys.modules:
        from mujoco import egl
        from mujoco.rendering.classic import gl_context, renderer

        gl_context.GLContext = egl.GLContext
        renderer.GLContext = egl.GLContext


_default_to_egl()

from typing import TYPE_CHECKING

from pw_ray._lazy import lazy_exports

if TYPE_CHECKING:
    from pw_ray import errors, tasks
    from pw_ray.client import ParallelWorld
    from pw_ray.config import RunConfig
    from pw_ray.errors import PwRayError
    from pw_ray.tasks import load_tasks
    from pw_ray.world import Action, CameraPose, Observation, Simulator, Transition

__getattr__, __dir__ = lazy_exports(
    __name__,
    {
        "Action": "pw_ray.world.actions",
        "CameraPose": "pw_ray.world.camera",
        "Observation": "pw_ray.world.observation",
        "ParallelWorld": "pw_ray.client",
        "PwRayError": "pw_ray.errors",
        "RunConfig": "pw_ray.config",
        "Simulator": "pw_ray.world.simulator",
        "Transition": "pw_ray.world.simulator",
        "errors": "pw_ray.errors",
        "load_tasks": "pw_ray.tasks.loader",
        "tasks": "pw_ray.tasks",
    },
)

__version__ = "0.1.0"

__all__ = [
    "Action",
    "CameraPose",
    "Observation",
    "ParallelWorld",
    "PwRayError",
    "RunConfig",
    "Simulator",
    "Transition",
    "__version__",
    "errors",
    "load_tasks",
    "tasks",
]
