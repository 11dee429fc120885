"""``pw-ray tasks check``: every problem of a task file, found before a run would meet them.

A run finds a bad record only when a simulator builds its world, and then only the first
problem. Here every record is read (the loader's checks: JSON, fields, reference images,
duplicate ids), its targets are checked against its registry, and its world is built and reset
the way a simulator actor does it (the MJCF compiles, every registry body exists, the start
camera is free), at a tiny render size. Every problem is one line that starts with the file,
the line and the record and names the field.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

from pw_ray.config import RenderConfig, WorldConfig
from pw_ray.errors import MJCFError, PwRayError, TaskError, UnknownObjectError
from pw_ray.tasks.loader import TaskList, load_tasks
from pw_ray.tasks.records import TaskRecord
from pw_ray.tasks.scenes import record_where, scene_source, target_problem

_FIELD = {MJCFError: "metadata.mujoco.scene", UnknownObjectError: "metadata.mujoco.objects"}
"""The field a world-building error is about, by its class (others: ``metadata.mujoco``)."""


def check_tasks(source: str | Path, world: WorldConfig | None = None) -> tuple[TaskList, list[str]]:
    """The records of ``source`` that load, and every problem found in all of them."""
    tasks = load_tasks(source, skip_bad=True)
    world = (world or WorldConfig()).model_copy(update={"render": RenderConfig(width=16, height=16)})
    problems = list(tasks.errors)
    for task in tasks:
        problems += record_problems(task, world)
    return tasks, problems


def record_problems(task: TaskRecord, world: WorldConfig) -> list[str]:
    """Every problem of one loaded record's world (empty when it builds and resets)."""
    return list(_problems(task, world))


def _problems(task: TaskRecord, world: WorldConfig) -> Iterator[str]:
    try:
        problem = target_problem(task)
    except PwRayError:  # an unknown built-in scene, which scene_source reports below
        problem = None
    if problem:
        yield problem
    try:
        scene_source(task)
    except TaskError as exc:
        yield str(exc)
        return
    except PwRayError as exc:
        yield f"{record_where(task)}: metadata.mujoco.scene: {exc}"
        return
    if problem:
        return  # building would only repeat the targets problem
    from pw_ray.world.simulator import Simulator  # MuJoCo loads only when a world is built

    try:
        with Simulator.for_task(task, world) as sim:
            sim.reset()
    except TaskError as exc:
        yield str(exc)
    except PwRayError as exc:
        field = next((f for cls, f in _FIELD.items() if isinstance(exc, cls)), "metadata.mujoco")
        yield f"{record_where(task)}: {field}: {exc}"
