"""World layer: MuJoCo scenes, restorable states, actions and rendering. No Ray, no search."""

from pw_ray.world.actions import Action, Kind
from pw_ray.world.builtin import BUILTIN_SCENES, BuiltinScene, builtin_scene
from pw_ray.world.camera import CameraPose
from pw_ray.world.imaging import decode_image, encode_jpeg, encode_png
from pw_ray.world.render import Observation, SeenObject
from pw_ray.world.scene import ObjectSpec, Scene, load_scene, model_fingerprint
from pw_ray.world.simulator import ObjectState, SceneSource, Simulator, StepInfo, Transition
from pw_ray.world.state import Interaction, WorldState

__all__ = [
    "BUILTIN_SCENES",
    "Action",
    "BuiltinScene",
    "CameraPose",
    "Interaction",
    "Kind",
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
