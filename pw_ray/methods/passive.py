"""Passive Single-View: answer from the start view alone (a forced choice below the threshold)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from pw_ray.agents.base import Agents
from pw_ray.agents.vlm import ANSWER_SCHEMA, ANSWER_SYSTEM
from pw_ray.config import RunConfig
from pw_ray.methods.base import Calls, Method, prompt_tokens, reference_count
from pw_ray.search.baselines import passive
from pw_ray.search.interfaces import TaskWorld
from pw_ray.search.result import SolveResult
from pw_ray.tasks.records import TaskRecord
from pw_ray.world.observation import EncodedImage


class PassiveMethod(Method):
    name = "passive"
    label = "Passive"

    def settings(self, config: RunConfig) -> dict[str, Any]:
        # Passive forces a final choice when its one answer is below the Active threshold, or
        # asks only the forced choice (then the threshold changes nothing)
        if config.active.passive_forced:
            return {"active.passive_forced": True}
        return {"active.threshold": config.active.threshold}

    async def solve(
        self,
        task: TaskRecord,
        world: TaskWorld,
        agents: Agents,
        references: Sequence[EncodedImage],
        config: RunConfig,
    ) -> SolveResult:
        images = config.search.route_images
        return await passive(task, world, agents, config.active, images=images, references=references)

    def calls(self, task: TaskRecord, actions: int, config: RunConfig, max_images: int) -> tuple[Calls, Calls]:
        answer = Calls()
        answer.add(reference_count(task) + 1, prompt_tokens(ANSWER_SYSTEM, ANSWER_SCHEMA, task))
        return Calls(), answer
