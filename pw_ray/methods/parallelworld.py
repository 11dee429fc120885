"""ParallelWorld: verifier-guided search over branched worlds (the paper's profile)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from pw_ray.agents.base import Agents
from pw_ray.agents.vlm import ANSWER_SCHEMA, ANSWER_SYSTEM, RANKING_SCHEMA, VERIFIER_SYSTEM
from pw_ray.config import RunConfig, ScheduleConfig
from pw_ray.methods.base import Calls, Method, flatten, prompt_tokens, reference_count, without_added_defaults
from pw_ray.search.interfaces import TaskWorld
from pw_ray.search.parallel_world import ParallelWorldSearch
from pw_ray.search.result import SolveResult
from pw_ray.search.schedule import width
from pw_ray.tasks.records import TaskRecord
from pw_ray.world.observation import EncodedImage

#: Search settings added with the released code's profile, at the values that do what the
#: search did before them (rows written before keep their identity).
ADDED = {
    "search.verifier_evidence": "route+candidates",
    "search.verifier_candidates": 0,
    "search.answer_evidence": "route",
    "search.answer_images": 0,
    "search.final_choice": "extra",
    "search.forced_checkpoints": "final",
}


#: The schedule an unbounded verifier-selected width is estimated by (its defaults).
_ALTERNATING = ScheduleConfig()


class ParallelWorldMethod(Method):
    name = "parallelworld"
    label = "ParallelWorld"
    frames = True  # the verifier judges physical actions by their intermediate frames
    widths = True

    def settings(self, config: RunConfig) -> dict[str, Any]:
        search = config.search
        data = search.model_dump(mode="json")
        # the schedule's unused half cannot change anything
        unused = {
            "alternating": ("fixed_k", "verifier_k", "max_keep"),
            "fixed": ("default", "categories", "verifier_k", "max_keep"),
            "verifier": ("fixed_k", "default", "categories"),
        }[search.schedule.kind]
        data["schedule"] = {k: v for k, v in data["schedule"].items() if k not in unused}
        return without_added_defaults(flatten("search", data), ADDED)

    async def solve(
        self,
        task: TaskRecord,
        world: TaskWorld,
        agents: Agents,
        references: Sequence[EncodedImage],
        config: RunConfig,
    ) -> SolveResult:
        return await ParallelWorldSearch(config.search, agents).solve(task, world, references)

    def calls(self, task: TaskRecord, actions: int, config: RunConfig, max_images: int) -> tuple[Calls, Calls]:
        # each step t: one verifier call over the route and C_t = K_{t-1} * A candidates (split into
        # chunks, each repeating the route, beyond max_images), and one answer call
        search, refs = config.search, reference_count(task)
        rank_text = prompt_tokens(VERIFIER_SYSTEM, RANKING_SCHEMA, task)
        answer_text = prompt_tokens(ANSWER_SYSTEM, ANSWER_SCHEMA, task)
        verifier, answer = Calls(), Calls()
        kept = 1
        routeless = search.verifier_evidence == "candidates"  # the verifier sees no route
        for t in range(1, search.max_steps + 1):
            candidates = kept * actions
            fixed = refs + (0 if routeless else t)
            if fixed + candidates <= max_images or candidates <= 2:
                verifier.add(fixed + candidates, rank_text)
            else:
                chunks = math.ceil(candidates / max(2, max_images - fixed))
                verifier.add(fixed * (chunks + 1) + candidates, rank_text, calls=chunks + 1)
            answer.add(refs + t + 1, answer_text)
            # a verifier-selected width without a bound keeps what the verifier chooses, which no
            # estimate can know: it is taken as the alternating schedule's width at t (stated in
            # docs/operations.md), not as every candidate (A**t)
            bound = width(t, task.big_task, search.schedule) or width(t, task.big_task, _ALTERNATING)
            kept = min(bound, candidates)
        return verifier, answer
