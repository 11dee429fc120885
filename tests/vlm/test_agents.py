"""VLM agents: total parsing, one repair then abstention, chunked ranking, an end-to-end run."""

from __future__ import annotations

import asyncio
import base64
import json
import logging
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from pw_ray import ParallelWorld, load_tasks
from pw_ray.agents.base import Candidate, Question, Selection, View
from pw_ray.agents.vlm import VLMBackend, VLMVerifier, total_ranking, vlm_agents
from pw_ray.config import ActiveConfig, Price, ProviderConfig
from pw_ray.search.baselines import active
from pw_ray.vlm.messages import Prompt, Reply, Usage
from pw_ray.world.actions import Action, Kind
from pw_ray.world.camera import CameraPose
from pw_ray.world.observation import Observation

from ..conftest import TEST_API_KEY as KEY
from ..search.fakes import A, FakeWorld
from ..search.test_parallel_world import TASK
from .server import LoopbackServer

OBS = Observation(rgb=np.zeros((8, 8, 3), np.uint8), camera=CameraPose((0.0, 0.0, 1.0)), labels=("",))
QUESTION = Question("q1", "Which?", ["pencil", "straw"], "choice", "Perceptual Grounding", "Partial Occlusion")


class Scripted:
    """A completer that replies from a list of texts and records the prompts."""

    def __init__(self, *texts: str) -> None:
        self.texts = list(texts)
        self.prompts: list[Prompt] = []

    async def __call__(self, prompt: Prompt, model: str) -> Reply:
        self.prompts.append(prompt)
        text = self.texts.pop(0) if len(self.texts) > 1 else self.texts[0]
        return Reply(text, Usage(10, 5), model, images=prompt.images)


def cfg(**kw: Any) -> ProviderConfig:
    return ProviderConfig.model_validate({"api_key_env": "", **kw})


@given(st.lists(st.one_of(st.sampled_from(["0", "1", "2", "3", "x", " 2 "]), st.integers(-1, 5)), max_size=12))
def test_rankings_are_made_total(raw: list[Any]) -> None:
    ids = ["0", "1", "2", "3"]
    out = total_ranking(raw, ids)
    assert sorted(out) == ids
    assert total_ranking("not a list", ids) == ids


def test_confidence_is_clamped_and_flagged() -> None:
    backend = VLMBackend(cfg(), Scripted('{"answer": "pencil", "confidence": 1.7, "reasoning": "sure"}'))
    agents = vlm_agents(backend)
    reply = asyncio.run(agents.answerer.answer(QUESTION, [View((), OBS)]))
    assert reply.confidence == 1.0 and "clamped" in reply.reasoning
    assert backend.take("q1").calls == 1


def test_a_malformed_reply_is_repaired_once_then_counts_as_an_abstention() -> None:
    repaired = Scripted("sorry, I cannot", '```json\n{"answer": "straw", "confidence": 0.6, "reasoning": "r"}\n```')
    backend = VLMBackend(cfg(), repaired)
    agents = vlm_agents(backend)
    assert asyncio.run(agents.answerer.answer(QUESTION, [View((), OBS)])).answer == "straw"
    assert "could not be read" in repaired.prompts[1].parts[-1]  # the repair instruction
    hopeless = Scripted("no json here")
    backend = VLMBackend(cfg(), hopeless)
    agents = vlm_agents(backend)
    reply = asyncio.run(agents.answerer.answer(QUESTION, [View((), OBS)]))
    assert (reply.answer, reply.confidence) == ("", 0.0) and len(hopeless.prompts) == 2
    assert backend.take("q1").invalid_replies == 1
    order = asyncio.run(
        agents.verifier.rank(QUESTION, [], [Candidate(str(i), View((Action(Kind.MOVE_UP),), OBS)) for i in range(3)])
    )
    assert order == ["0", "1", "2"]  # unreadable ranking: the candidates' own order


def test_large_frontiers_are_ranked_in_chunks_then_merged() -> None:
    def reverse(prompt: Prompt) -> str:
        ids = [p.split()[1].rstrip(":") for p in prompt.parts if isinstance(p, str) and p.startswith("Candidate ")]
        return json.dumps({"ranking": ids[::-1], "reasoning": "later is better"})

    prompts: list[Prompt] = []

    async def complete(prompt: Prompt, model: str) -> Reply:
        prompts.append(prompt)
        return Reply(reverse(prompt), Usage(), model, images=prompt.images)

    backend = VLMBackend(cfg(max_images_per_request=5), complete)
    candidates = [Candidate(str(i), View((Action(Kind.MOVE_UP),), OBS)) for i in range(12)]
    order = asyncio.run(VLMVerifier(backend).rank(QUESTION, [View((), OBS)], candidates))
    assert sorted(order, key=int) == [str(i) for i in range(12)]
    assert all(p.images <= 5 for p in prompts)
    assert len(prompts) > 3  # chunks, then the winners
    assert order[0] == "11"  # the best of the last chunk wins the final call


def test_a_selection_is_read_as_named_and_an_unreadable_one_says_so() -> None:
    candidates = [Candidate(str(i), View((Action(Kind.MOVE_UP),), OBS)) for i in range(3)]
    named = Scripted('{"selected": ["2", " 0 ", "9"], "reasoning": "r"}')
    selection = asyncio.run(VLMVerifier(VLMBackend(cfg(), named)).select(QUESTION, [], candidates, keep=None))
    assert selection == Selection(("2", "0", "9"))  # as named: the search drops the unknown id
    assert named.prompts[0].schema_name == "selection"
    assert "as many as add evidence" in named.prompts[0].parts[-1]
    told = Scripted('{"selected": "2", "reasoning": "not a list"}')
    selection = asyncio.run(VLMVerifier(VLMBackend(cfg(), told)).select(QUESTION, [], candidates, keep=2))
    assert selection == Selection(())  # readable, naming nothing
    assert "exactly 2 of them" in told.prompts[0].parts[-1]
    hopeless = Scripted("no json here")
    selection = asyncio.run(VLMVerifier(VLMBackend(cfg(), hopeless)).select(QUESTION, [], candidates, keep=None))
    assert selection == Selection((), readable=False)


def test_a_large_frontier_is_selected_in_chunks_joined_in_order() -> None:
    async def complete(prompt: Prompt, model: str) -> Reply:
        ids = [p.split()[1].rstrip(":") for p in prompt.parts if isinstance(p, str) and p.startswith("Candidate ")]
        return Reply(json.dumps({"selected": ids[-1:], "reasoning": "r"}), Usage(), model, images=prompt.images)

    backend = VLMBackend(cfg(max_images_per_request=5), complete)
    candidates = [Candidate(str(i), View((Action(Kind.MOVE_UP),), OBS)) for i in range(8)]
    selection = asyncio.run(VLMVerifier(backend).select(QUESTION, [View((), OBS)], candidates, keep=None))
    assert selection.ids == ("3", "7")  # chunks of 4 beside the history image, each its last
    assert backend.take("q1").calls == 2


def test_a_told_k_over_chunks_is_decided_in_a_final_round_not_by_chunk_order() -> None:
    prompts: list[Prompt] = []

    async def complete(prompt: Prompt, model: str) -> Reply:
        # each request keeps its highest ids, best first: the last chunk holds the best
        prompts.append(prompt)
        ids = [p.split()[1].rstrip(":") for p in prompt.parts if isinstance(p, str) and p.startswith("Candidate ")]
        best = sorted(ids, key=int, reverse=True)[:2]
        return Reply(json.dumps({"selected": best, "reasoning": "r"}), Usage(), model, images=prompt.images)

    backend = VLMBackend(cfg(max_images_per_request=5), complete)
    candidates = [Candidate(str(i), View((Action(Kind.MOVE_UP),), OBS)) for i in range(8)]
    selection = asyncio.run(VLMVerifier(backend).select(QUESTION, [View((), OBS)], candidates, keep=2))
    assert selection.ids == ("7", "6")  # joined in chunk order it would have been ("3", "2")
    assert len(prompts) == 3 and all(p.images <= 5 for p in prompts)
    assert all("exactly 2 of them" in p.parts[-1] for p in prompts)


@pytest.mark.ray
def test_parallelworld_over_a_vlm_end_to_end(
    ray_cluster: object, monkeypatch: pytest.MonkeyPatch, tmp_path: Any, caplog: pytest.LogCaptureFixture
) -> None:
    caplog.set_level(logging.DEBUG)

    def responder(body: Any) -> str:
        schema = body.get("response_format", {}).get("json_schema", {}).get("name")
        if schema == "ranking":
            return json.dumps({"ranking": ["9", "0", "0", "nope"], "reasoning": "r"})  # unknown and repeated ids
        return json.dumps({"answer": "the cylinder", "confidence": 0.95, "reasoning": "seen"})

    with LoopbackServer(responder=responder) as server:
        provider = ProviderConfig(
            name="loop-e2e",
            base_url=server.url,
            api_key_env="PW_TEST_API_KEY",
            verifier_model="v",
            answer_model="a",
            prices={"v": Price(input=1.0, output=2.0), "a": Price(input=1.0, output=2.0)},
        )
        task = load_tasks("builtin:mini").by_id("occlusion-000")
        with ParallelWorld(agents="vlm", provider=provider, pool={"backend": "local"}) as pw:
            result = pw.solve(task)
            # a speculative call cancelled by the search still goes out from its worker: let it land
            for _ in range(100):
                if len(server.arrivals) >= result.stats.model_calls:
                    break
                time.sleep(0.02)
            calls = len(server.arrivals)
            active = pw.solve(task, method="active")
        assert result.stats.steps == 1 and result.parsed == "cylinder"
        # every call is accounted for, the speculative ranking of step 2 included
        assert result.stats.model_calls == calls >= 2 and result.stats.input_tokens >= 120 * (calls - 1)
        assert result.stats.cost > 0
        assert active.stats.model_calls >= 1
        assert {a.path for a in server.arrivals} == {"/v1/chat/completions"}
        assert all(a.headers["authorization"] == f"Bearer {KEY}" for a in server.arrivals)
        out = tmp_path / "result.json"
        out.write_text(json.dumps([result.to_dict(), active.to_dict()]))
        assert KEY not in out.read_text() and KEY not in caplog.text and KEY not in repr(pw.config)
    # nor in anything Ray wrote for this session (worker, raylet and runtime_env logs)
    import ray

    session = Path(ray._private.worker._global_node.get_session_dir_path())
    leaked = [
        p
        for p in session.rglob("*")
        if p.is_file() and p.stat().st_size < 50_000_000 and KEY.encode() in p.read_bytes()
    ]
    assert leaked == []


def test_concurrent_solves_of_one_task_keep_separate_ledgers() -> None:
    """Both solves' calls are in flight together, so a ledger keyed by task id would mix them."""
    task = load_tasks("builtin:mini").by_id("occlusion-000")
    sent: list[int] = []
    both_sent = asyncio.Event()

    async def complete(prompt: Prompt, model: str) -> Reply:
        sent.append(len(sent))
        tokens = 100 if len(sent) == 1 else 7  # tells the two solves' accounts apart
        if len(sent) == 2:
            both_sent.set()
        await asyncio.wait_for(both_sent.wait(), timeout=30)
        text = '{"answer": "cylinder", "confidence": 0.9, "reasoning": "r"}'
        return Reply(text, Usage(tokens, 1), model, images=prompt.images, cost=tokens / 1000)

    with ParallelWorld(agents="vlm", provider=cfg(name="ledgers"), pool={"backend": "local"}) as pw:
        pw.session.backend("vlm").vlm.complete = complete  # type: ignore[attr-defined]  # the worker seam

        async def both() -> list[Any]:
            return list(await asyncio.gather(*(pw.solve_async(task, "passive") for _ in range(2))))

        results = asyncio.run(both())
    assert [r.stats.model_calls for r in results] == [1, 1]
    assert sorted(r.stats.input_tokens for r in results) == [7, 100]
    assert sorted(r.stats.cost for r in results) == pytest.approx([0.007, 0.1])


OFFERED = [Action(Kind.MOVE_FORWARD), Action(Kind.TURN_LEFT), Action(Kind.PICK_UP, obj="pencil")]


def _step(action: Any) -> str:
    return json.dumps({"action": action, "reasoning": "r", "answer": "pencil", "confidence": 0.4})


def test_the_active_policy_is_offered_action_names_and_its_reply_is_parsed() -> None:
    scripted = Scripted(_step("  pick_up   pencil "), _step("stop"))
    agents = vlm_agents(VLMBackend(cfg(), scripted))
    history = [View((), OBS), View((Action(Kind.TURN_LEFT),), OBS)]
    picked = asyncio.run(agents.policy.act(QUESTION, history, OFFERED))
    assert picked.action == Action(Kind.PICK_UP, obj="pencil") and not picked.stop
    parts = scripted.prompts[0].parts
    assert "Executable actions: move_forward; turn_left; pick_up pencil; stop" in parts
    assert "Step 1: after actions ['turn_left']" in parts
    stopped = asyncio.run(agents.policy.act(QUESTION, history, OFFERED))
    assert stopped.stop and stopped.action is None and stopped.answer == "pencil"


@pytest.mark.parametrize(
    ("named", "why"),
    [
        ("pick_up straw", "'pick_up straw' is not one of the executable actions"),
        ("turn_right", "'turn_right' is not one of the executable actions"),
        ("fly away", "'fly away' is not an action name"),
        (7, "'7' is not an action name"),
    ],
)
def test_an_active_reply_naming_an_action_not_offered_is_invalid(named: Any, why: str) -> None:
    backend = VLMBackend(cfg(), Scripted(_step(named)))
    agents = vlm_agents(backend)
    reply = asyncio.run(agents.policy.act(QUESTION, [View((), OBS)], OFFERED))
    assert reply.action is None and not reply.stop and f"[invalid reply: {why}]" in reply.reasoning
    assert (reply.answer, reply.confidence) == ("pencil", 0.4)
    assert backend.take("q1").calls == 1  # read, not repaired: the reply was well-formed


def test_active_over_a_vlm_ends_on_an_invalid_action_with_a_forced_choice() -> None:
    final = json.dumps({"answer": "straw", "confidence": 0.3, "reasoning": "forced"})
    agents = vlm_agents(VLMBackend(cfg(), Scripted(_step(A), _step("fly"), final)))
    result = asyncio.run(active(TASK, FakeWorld(), agents, ActiveConfig()))
    assert result.route == [A] and result.stats.stop_reason == "invalid action"
    assert "'fly' is not an action name" in result.checkpoints[1].reasoning
    assert result.forced and result.answer == "straw"


@pytest.mark.ray
def test_reference_images_reach_the_model_as_stored(ray_cluster: object, tmp_path: Path) -> None:
    """A task's reference images go to the model as the files hold them, before the views."""
    from PIL import Image as PILImage

    PILImage.new("RGB", (17, 11), (200, 30, 30)).save(tmp_path / "ref.png")
    record = load_tasks("builtin:mini").by_id("occlusion-000").model_dump(mode="json")
    record["metadata"]["mujoco"]["reference_images"] = ["ref.png"]
    (tmp_path / "t.jsonl").write_text(json.dumps(record) + "\n")
    task = load_tasks(tmp_path / "t.jsonl")[0]
    answer = json.dumps({"answer": "cylinder", "confidence": 0.95, "reasoning": "seen"})
    with LoopbackServer(reply_text=answer) as server:
        provider = ProviderConfig(
            name="loop-refs", base_url=server.url, api_key_env="PW_TEST_API_KEY", verifier_model="v", answer_model="a"
        )
        with ParallelWorld(agents="vlm", provider=provider, pool={"backend": "local"}) as pw:
            result = pw.solve(task, method="passive")
    assert result.parsed == "cylinder"
    (arrival,) = server.arrivals
    urls = [
        part["image_url"]["url"]
        for message in arrival.body["messages"]
        if isinstance(message["content"], list)
        for part in message["content"]
        if part.get("type") == "image_url"
    ]
    stored = base64.b64encode((tmp_path / "ref.png").read_bytes()).decode()
    assert urls[0] == f"data:image/png;base64,{stored}"  # the file itself, first
    assert len(urls) == 2 and urls[1].startswith("data:image/jpeg;base64,")  # then the start view


@pytest.mark.ray
def test_a_reference_image_the_provider_refuses_fails_its_question_before_any_work(
    ray_cluster: object, tmp_path: Path
) -> None:
    """Anthropic refuses images over 8000 px on a side: the question fails at once, naming the
    record and the file, with no request sent and no simulator opened."""
    from PIL import Image as PILImage

    from pw_ray.errors import TaskError

    PILImage.new("RGB", (8001, 1)).save(tmp_path / "strip.png")
    record = load_tasks("builtin:mini").by_id("occlusion-000").model_dump(mode="json")
    record["metadata"]["mujoco"]["reference_images"] = ["strip.png"]
    (tmp_path / "t.jsonl").write_text(json.dumps(record) + "\n")
    task = load_tasks(tmp_path / "t.jsonl")[0]
    with LoopbackServer(dialect="anthropic") as server:
        provider = ProviderConfig(
            name="claude-loop",
            api="anthropic",
            base_url=server.url,
            api_key_env="PW_TEST_API_KEY",
            verifier_model="v",
            answer_model="a",
        )
        with ParallelWorld(agents="vlm", provider=provider, pool={"backend": "local"}) as pw:
            pw.session.world = lambda *_: pytest.fail("a simulator was opened")  # type: ignore[method-assign]
            with pytest.raises(
                TaskError,
                match=r"occlusion-000: metadata.mujoco.reference_images\[0\] 'strip.png' is "
                "8001 px on a side; anthropic accepts 8000",
            ):
                pw.solve(task, method="passive")
    assert server.arrivals == []


def test_every_role_sees_the_reference_images_first() -> None:
    from pw_ray.agents.vlm import active_prompt, answer_prompt, verifier_prompt
    from pw_ray.world.observation import EncodedImage

    ref = EncodedImage(b"\x89PNG\r\n\x1a\nstored", "image/png")
    question = Question("q1", "Which?", ["pencil", "straw"], "choice", "c", "s", reference_images=(ref,))
    backend = VLMBackend(cfg(), Scripted("{}"))
    view = View((), OBS)
    prompts = [
        verifier_prompt(backend, question, [view], [Candidate("1", View((OFFERED[0],), OBS))]),
        answer_prompt(backend, question, [view]),
        active_prompt(backend, question, [view], OFFERED),
    ]
    for prompt in prompts:
        images = [p for p in prompt.parts if not isinstance(p, str)]
        assert (images[0].label, images[0].data, images[0].mime) == ("reference 1", ref.data, "image/png")
        assert len(images) >= 2  # then the views
