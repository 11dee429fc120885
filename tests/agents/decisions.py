"""Every decision the offline agents take on a few built-in questions, as plain data.

Run as a script it prints them as JSON (the determinism test runs it in two processes); with
``--mini`` over every ``builtin:mini`` question, to compare a change's decisions with a saved run.
"""

from __future__ import annotations

import asyncio
import json
import sys
from typing import Any

from pw_ray.agents import build_agents
from pw_ray.cluster.local import LocalWorld
from pw_ray.config import ActiveConfig, RenderConfig, SearchConfig, WorldConfig
from pw_ray.search.baselines import active
from pw_ray.search.parallel_world import ParallelWorldSearch
from pw_ray.tasks import load_tasks
from pw_ray.tasks.records import TaskRecord

#: small renders and short searches: the test checks sameness, not accuracy
WORLD = WorldConfig(render=RenderConfig(width=96, height=72))
SEARCH = SearchConfig(max_steps=2)
ACTIVE = ActiveConfig(max_steps=3)
SUBCATEGORIES = ("Partial Occlusion", "Counting w Occlusion", "Inclined Plane")


def tasks() -> list[TaskRecord]:
    mini = load_tasks("builtin:mini")
    return [next(t for t in mini if t.small_task == s) for s in SUBCATEGORIES]


def without_targets(task: TaskRecord) -> TaskRecord:
    """The record with ``metadata.mujoco.targets`` removed."""
    mujoco = {k: v for k, v in task.metadata["mujoco"].items() if k != "targets"}
    return task.model_copy(update={"metadata": {**task.metadata, "mujoco": mujoco}})


def decisions(task: TaskRecord) -> dict[str, Any]:
    agents = build_agents("offline")
    out: dict[str, Any] = {}
    for method in ("active", "parallelworld"):
        world = LocalWorld(task, WORLD, agents.needs)  # what a run renders for these agents
        try:
            if method == "active":
                result = asyncio.run(active(task, world, agents, ACTIVE))
            else:
                result = asyncio.run(ParallelWorldSearch(SEARCH, agents).solve(task, world))
        finally:
            asyncio.run(world.close())
        out[method] = {
            "route": result.route,
            "answer": result.answer,
            "confidence": result.confidence,
            "checkpoints": [(c.step, c.answer, c.confidence) for c in result.checkpoints],
            "ranks": [n["rank"] for n in result.nodes],
        }
    return out


if __name__ == "__main__":
    chosen = list(load_tasks("builtin:mini")) if "--mini" in sys.argv[1:] else tasks()
    json.dump({t.id: decisions(t) for t in chosen}, sys.stdout, sort_keys=True)
