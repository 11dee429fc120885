"""A task record's MuJoCo world: where its scene comes from, checked against its registry.

Kept apart from :mod:`pw_ray.tasks.records` so that reading records never imports MuJoCo.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from pw_ray.config import WorldConfig
from pw_ray.errors import TaskError
from pw_ray.world.builtin import builtin_scene
from pw_ray.world.camera import CameraPose
from pw_ray.world.registry import ObjectSpec
from pw_ray.world.scene import Scene, load_scene

if TYPE_CHECKING:  # records.py imports this module when a record builds its world
    from pw_ray.tasks.records import TaskRecord


def load_task_scene(task: TaskRecord, config: WorldConfig) -> Scene:
    """Compile ``task``'s MuJoCo scene (cached per process)."""
    spec = task.mujoco
    where = f"{task.source or '<record>'}: record {task.id}"
    if spec is None:
        raise TaskError(
            f"{where}: scene {task.scene!r} has no MuJoCo counterpart (metadata.mujoco is missing); "
            "see docs/tasks.md for how to attach an MJCF scene"
        )
    start = None
    if spec.camera is not None:
        try:
            start = CameraPose.from_dict(spec.camera)
        except TaskError as exc:
            raise TaskError(f"{where}: metadata.mujoco.camera: {exc}") from exc
    if spec.builtin_id is not None:
        built = builtin_scene(spec.builtin_id)
        mjcf: str | Path = built.mjcf
        objects: Sequence[ObjectSpec] = spec.objects or built.registry
        start = start or built.start_camera
    elif spec.mjcf:
        mjcf, objects = spec.mjcf, spec.objects
    elif spec.scene:
        base = Path(task.source).parent if task.source else Path.cwd()
        mjcf = (base / spec.scene).resolve()
        if not mjcf.is_file():
            raise TaskError(f"{where}: metadata.mujoco.scene: MJCF file {str(mjcf)!r} does not exist")
        objects = spec.objects
    else:
        raise TaskError(f"{where}: metadata.mujoco needs 'scene' (a file or builtin:<id>) or 'mjcf'")
    names = {o.name for o in objects}
    unknown = [t for t in spec.targets if t not in names]
    if unknown:
        raise TaskError(f"{where}: metadata.mujoco.targets: {unknown} are not in the object registry")
    return load_scene(
        mjcf,
        objects,
        name=f"task {task.id}",
        start_camera=start,
        camera_bounds=spec.camera_bounds,
        camera=config.camera,
    )
