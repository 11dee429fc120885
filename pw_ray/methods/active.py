"""Active Exploration: one policy-chosen action per step, from the policy's own history."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from pw_ray.agents.base import Agents
from pw_ray.agents.vlm import ACTIVE_SCHEMA, ACTIVE_SYSTEM, ANSWER_SCHEMA, ANSWER_SYSTEM
from pw_ray.config import RunConfig
from pw_ray.methods.base import Calls, Method, flatten, prompt_tokens, reference_count, without_added_defaults
from pw_ray.search.baselines import active
from pw_ray.search.interfaces import TaskWorld
from pw_ray.search.result import SolveResult
from pw_ray.tasks.records import TaskRecord
from pw_ray.world.observation import EncodedImage

#: Active settings added with the released code's profile, at the values that do what Active did
#: before them (rows written before keep their identity).
ADDED = {"active.view_window": 0, "active.invalid_action": "end", "active.force": "unconfident"}


class ActiveMethod(Method):
    name = "active"
    label = "Active"

    def settings(self, config: RunConfig) -> dict[str, Any]:
        settings = flatten("active", config.active.model_dump(mode="json"))
        settings.pop("active.passive_forced")  # Passive's
        return without_added_defaults(settings, ADDED)

    async def solve(
        self,
        task: TaskRecord,
        world: TaskWorld,
        agents: Agents,
        references: Sequence[EncodedImage],
        config: RunConfig,
    ) -> SolveResult:
        images = config.search.route_images
        return await active(task, world, agents, config.active, images=images, references=references)

    def calls(self, task: TaskRecord, actions: int, config: RunConfig, max_images: int) -> tuple[Calls, Calls]:
        # L + 1 policy calls, the i-th with the i images of its history, then a forced answer
        steps = config.active.max_steps
        policy_text = prompt_tokens(ACTIVE_SYSTEM, ACTIVE_SCHEMA, task)
        answer = Calls()
        for i in range(1, steps + 2):
            answer.add(i, policy_text)
        answer.add(reference_count(task) + steps + 1, prompt_tokens(ANSWER_SYSTEM, ANSWER_SCHEMA, task))
        return Calls(), answer
