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
    mjcf, objects, start = scene_source(task)
    problem = target_problem(task)
    if problem:
        raise TaskError(problem)
    return load_scene(
        mjcf,
        objects,
        name=f"task {task.id}",
        start_camera=start,
        camera_bounds=task.mujoco.camera_bounds if task.mujoco else None,
        camera=config.camera,
    )


def record_where(task: TaskRecord) -> str:
    """``file:line: record <id>``, the prefix of every message about ``task``."""
    return f"{task.where or task.source or '<record>'}: record {task.id}"


def scene_source(task: TaskRecord) -> tuple[str | Path, Sequence[ObjectSpec], CameraPose | None]:
    """The MJCF (text or file), the object registry and the start camera pose of ``task``; a
    TaskError names the field when the record has no scene, the file is missing or the pose is bad."""
    spec = task.mujoco
    where = record_where(task)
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
        return built.mjcf, spec.objects or built.registry, start or built.start_camera
    if spec.mjcf:
        return spec.mjcf, spec.objects, start
    if spec.scene:
        base = Path(task.source).parent if task.source else Path.cwd()
        mjcf = (base / spec.scene).resolve()
        if not mjcf.is_file():
            raise TaskError(f"{where}: metadata.mujoco.scene: MJCF file {str(mjcf)!r} does not exist")
        return mjcf, spec.objects, start
    raise TaskError(f"{where}: metadata.mujoco needs 'scene' (a file or builtin:<id>) or 'mjcf'")


def target_problem(task: TaskRecord) -> str | None:
    """Why ``metadata.mujoco.targets`` is wrong (names outside the object registry), or ``None``.
    Needs no scene file, so ``pw-ray tasks check`` reports it next to a missing file."""
    spec = task.mujoco
    if spec is None:
        return None
    objects = spec.objects
    if not objects and spec.builtin_id is not None:
        objects = builtin_scene(spec.builtin_id).registry
    names = {o.name for o in objects}
    unknown = [t for t in spec.targets if t not in names]
    if unknown:
        return f"{record_where(task)}: metadata.mujoco.targets: {unknown} are not in the object registry"
    return None
