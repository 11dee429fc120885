"""World layer: MuJoCo scenes, restorable states, actions and rendering. No Ray, no search.

The plain types (actions, camera poses, observations and what to render of them, transitions, the
object registry) import without MuJoCo.
"""

from typing import TYPE_CHECKING

from pw_ray._lazy import lazy_exports
from pw_ray.world.actions import Action, Kind
from pw_ray.world.camera import CameraPose
from pw_ray.world.imaging import decode_image, encode_jpeg, encode_png
from pw_ray.world.observation import EncodedImage, Needs, Observation, SeenObject
from pw_ray.world.registry import ObjectSpec
from pw_ray.world.transition import ObjectState, StepInfo, Transition

if TYPE_CHECKING:
    from pw_ray.world.builtin import BUILTIN_SCENES, BuiltinScene, builtin_scene
    from pw_ray.world.scene import Scene, load_scene, model_fingerprint
    from pw_ray.world.simulator import SceneSource, Simulator
    from pw_ray.world.state import Interaction, WorldState

# the MuJoCo-backed half loads on first use, so the plain types above import without MuJoCo
__getattr__, __dir__ = lazy_exports(
    __name__,
    {
        "BUILTIN_SCENES": "pw_ray.world.builtin",
        "BuiltinScene": "pw_ray.world.builtin",
        "builtin_scene": "pw_ray.world.builtin",
        "Scene": "pw_ray.world.scene",
        "load_scene": "pw_ray.world.scene",
        "model_fingerprint": "pw_ray.world.scene",
        "SceneSource": "pw_ray.world.simulator",
        "Simulator": "pw_ray.world.simulator",
        "Interaction": "pw_ray.world.state",
        "WorldState": "pw_ray.world.state",
    },
)

__all__ = [
    "BUILTIN_SCENES",
    "Action",
    "BuiltinScene",
    "CameraPose",
    "EncodedImage",
    "Interaction",
    "Kind",
    "Needs",
    "ObjectSpec",
    "ObjectState",
    "Observation",
    "Scene",
    "SceneSource",
    "SeenObject",
    "Simulator",
    "StepInfo",
    "Transition",
    "WorldState",
    "builtin_scene",
    "decode_image",
    "encode_jpeg",
    "encode_png",
    "load_scene",
    "model_fingerprint",
]
