"""What the verifier and the answer agent are shown (``search.verifier_evidence``,
``verifier_candidates``, ``answer_evidence``, ``answer_images``), with a scripted world, counted
per prompt with the VLM agents' own prompt builders."""

from __future__ import annotations

import asyncio
import json
from typing import Any

from pw_ray.agents.base import Question
from pw_ray.agents.vlm import VLMBackend, vlm_agents
from pw_ray.config import ProviderConfig, ScheduleConfig, SearchConfig
from pw_ray.search.parallel_world import HEAVY_FRAMES, ParallelWorldSearch, all_evidence, even_sample
from pw_ray.search.tree import Node
from pw_ray.vlm.messages import Prompt, Reply, Usage

from .fakes import A, B, C, FakeWorld, ScriptedAnswerer, ScriptedVerifier, agents, names
from .test_parallel_world import LOW, TASK


def test_the_even_sample_picks_the_documented_indices() -> None:
    items = list(range(10))
    assert even_sample(items, 4) == [0, 3, 6, 9]  # round(i * 9 / 3)
    assert even_sample(list(range(6)), 3) == [0, 2, 5]  # round(2.5) is 2: Python's rounding, as released
    assert even_sample(items, 1) == [9]  # the last alone
    assert even_sample(items, 0) == items == even_sample(items, 10)
    assert even_sample(list(range(3)), 2) == [0, 2]


class Recording(ScriptedVerifier):
    """Also records the history and candidate routes of each call."""

    def __init__(self) -> None:
        super().__init__()
        self.histories: list[list[tuple[str, ...]]] = []
        self.routes: list[list[int]] = []

    async def rank(self, question: Question, history: Any, candidates: Any) -> list[str]:
        self.histories.append([names(v) for v in history])
        self.routes.append([len(c.route) for c in candidates])
        return await super().rank(question, history, candidates)


def run(config: SearchConfig, verifier: ScriptedVerifier, answerer: ScriptedAnswerer, world: FakeWorld | None = None):  # type: ignore[no-untyped-def]
    return asyncio.run(ParallelWorldSearch(config, agents(verifier, answerer)).solve(TASK, world or FakeWorld()))


def test_the_verifier_is_offered_only_the_even_sample() -> None:
    verifier = Recording()
    fixed = ScheduleConfig(kind="fixed", fixed_k=3)
    result = run(
        SearchConfig(max_steps=2, dedupe=False, schedule=fixed, verifier_candidates=4), verifier, ScriptedAnswerer(LOW)
    )
    assert [len(c) for c in verifier.calls] == [3, 4]  # 3 fit; 9 are sampled to 4
    step2 = [n for n in result.nodes if n["depth"] == 2]
    offered = [step2[i] for i in (0, 3, 5, 8)]  # round(i * 8 / 3)
    assert [n["action"] for n in offered] == [A, A, C, C]
    assert {n["id"] for n in step2 if n["rank"] is not None} == {n["id"] for n in offered}
    assert set(result.steps[1].kept) <= {n["id"] for n in offered}


def test_candidates_evidence_shows_the_verifier_no_route_history() -> None:
    """No history; each candidate still carries its parent chain (which the offline verifier
    measures gains against and the VLM prompt does not show)."""
    fixed = ScheduleConfig(kind="fixed", fixed_k=2)
    paper, released = Recording(), Recording()
    run(SearchConfig(max_steps=2, schedule=fixed), paper, ScriptedAnswerer(LOW))
    run(SearchConfig(max_steps=2, schedule=fixed, verifier_evidence="candidates"), released, ScriptedAnswerer(LOW))
    assert paper.histories == [[()], [(), (A,)]] and paper.routes[1] == [2] * 6
    assert released.histories == [[], []] and released.routes == paper.routes


def test_top1_route_evidence_drops_the_start_view_and_tells_the_earlier_checkpoints() -> None:
    answerer = ScriptedAnswerer([("unknown", 0.1), ("pencil", 0.3), ("pencil", 0.9)])
    run(SearchConfig(max_steps=3, answer_evidence="top1-route"), ScriptedVerifier(), answerer)
    assert answerer.routes == [[(A,)], [(A,), (A, A)], [(A,), (A, A), (A, A, A)]]
    assert answerer.frames == [True] * 3
    assert [[(e.step, e.answer, e.conclusive) for e in calls] for calls in answerer.earlier] == [
        [],
        [(1, "unknown", False)],
        [(1, "unknown", False), (2, "pencil", True)],
    ]
    paper = ScriptedAnswerer(LOW)
    run(SearchConfig(max_steps=2), ScriptedVerifier(), paper)
    assert paper.routes[0] == [(), (A,)] and paper.frames == [False] * 3 and paper.earlier == [[]] * 3


def test_all_evidence_shows_every_kept_node_and_its_cap_samples_each_step() -> None:
    fixed = ScheduleConfig(kind="fixed", fixed_k=2)
    answerer = ScriptedAnswerer(LOW)
    run(SearchConfig(max_steps=3, schedule=fixed, answer_evidence="all"), ScriptedVerifier(), answerer)
    assert [len(r) for r in answerer.routes] == [2, 4, 6, 6]  # the forced choice sees them too
    capped = ScriptedAnswerer(LOW)
    config = SearchConfig(max_steps=3, schedule=fixed, answer_evidence="all", answer_images=3)
    run(config, ScriptedVerifier(), capped)
    # one node per step: the even sample of one is the last of the step's two kept (released rule)
    assert capped.routes[2] == [(B,), (A, B), (A, A, B)]
    assert len(capped.routes[1]) == 3


def _node(i: int, depth: int, frames: int = 0) -> Node:
    """A node with ``frames`` intermediate frames, then (as pw_ray stores them) its own image."""
    node = Node(i, None, None, depth, b"", "")
    node.frames = tuple(object() for _ in range(frames + 1 if frames else 0))  # type: ignore[misc]
    return node


def test_all_evidence_keeps_only_the_last_steps_once_frames_are_heavy() -> None:
    light = [[_node(0, 1)], [_node(1, 2)], [_node(2, 3, HEAVY_FRAMES - 1)]]
    assert [n.id for n in all_evidence(light, 0)] == [0, 1, 2]
    heavy = [[_node(0, 1)], [_node(1, 2)], [_node(2, 3, HEAVY_FRAMES)]]
    assert [n.id for n in all_evidence(heavy, 0)] == [1, 2]


def _vlm_run(config: SearchConfig, world: FakeWorld) -> list[Prompt]:
    prompts: list[Prompt] = []

    async def complete(prompt: Prompt, model: str) -> Reply:
        prompts.append(prompt)
        if prompt.schema_name in ("ranking", "selection"):
            ids = [p.split()[1].rstrip(":") for p in prompt.parts if isinstance(p, str) and p.startswith("Candidate ")]
            key = "ranking" if prompt.schema_name == "ranking" else "selected"
            text = json.dumps({key: ids[:1], "reasoning": "r"})
        else:
            text = json.dumps({"answer": "unknown", "confidence": 0.1, "reasoning": "r"})
        return Reply(text, Usage(1, 1), model, images=prompt.images)

    backend = VLMBackend(ProviderConfig(api_key_env=""), complete)
    asyncio.run(ParallelWorldSearch(config, vlm_agents(backend)).solve(TASK, world))
    return prompts


def _images(prompts: list[Prompt], schema: str) -> list[int]:
    return [p.images for p in prompts if p.schema_name == schema]


def test_each_evidence_mode_sends_exactly_its_images() -> None:
    # every child of B carries 3 frames: 2 shown before its image; speculation off: one call each
    world = lambda: FakeWorld(lambda path: [A, B], frames={B: 3})  # noqa: E731
    base = {"max_steps": 2, "speculate": False, "schedule": ScheduleConfig(kind="fixed", fixed_k=1)}
    # the verifier always keeps candidate "0", the child of A: the route is root, A, A/A
    paper = _vlm_run(SearchConfig(**base), world())
    # ranking: history (1, then 2) + A's image + B's image and 2 frames; answers: the route
    assert _images(paper, "ranking") == [1 + 1 + 3, 2 + 1 + 3]
    assert _images(paper, "answer") == [2, 3, 3]
    released = _vlm_run(SearchConfig(**base, verifier_evidence="candidates", answer_evidence="top1-route"), world())
    assert _images(released, "ranking") == [1 + 3, 1 + 3]  # no history
    assert _images(released, "answer") == [1, 2, 2]  # no start view
    frames = _vlm_run(
        SearchConfig(**{**base, "schedule": ScheduleConfig(kind="fixed", fixed_k=2)}, answer_evidence="top1-route"),
        FakeWorld(lambda path: [B], frames={B: 3}),
    )
    assert _images(frames, "answer") == [3, 6, 6]  # each route node: its image and 2 frames
    chosen = _vlm_run(SearchConfig(**{**base, "schedule": ScheduleConfig(kind="verifier")}), world())
    assert _images(chosen, "selection") == [1 + 1 + 3, 2 + 1 + 3]


def test_the_images_shown_to_the_verifier_are_counted() -> None:
    fixed = ScheduleConfig(kind="fixed", fixed_k=1)
    world = lambda: FakeWorld(lambda path: [A, B], frames={B: 3})  # noqa: E731
    paper = run(SearchConfig(max_steps=2, schedule=fixed), ScriptedVerifier(), ScriptedAnswerer(LOW), world())
    assert paper.stats.verifier_images == (1 + 1 + 3) + (2 + 1 + 3)  # route, A's image, B's and 2 frames
    config = SearchConfig(max_steps=2, schedule=fixed, verifier_evidence="candidates")
    released = run(config, ScriptedVerifier(), ScriptedAnswerer(LOW), world())
    assert released.stats.verifier_images == (1 + 3) * 2
