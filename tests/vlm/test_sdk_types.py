"""Every request a shipped preset sends conforms to the provider SDK's own request type.

The requests are captured from the real client path (agents -> VLMBackend -> VLMClient -> HTTP)
on the strict loopback server: the verifier's ranking with reference images, history and a
candidate's frames; the answer, its repair after an unreadable reply; Active's steps and its
forced final choice. Each body is then walked against the SDK's TypedDict (tests/vlm/sdk_types.py).
"""

from __future__ import annotations

import asyncio
import json
from typing import Any, get_args

import numpy as np
import pytest
from anthropic._data.deprecated_models import DEPRECATED_MODELS
from anthropic.types.model_param import ModelParam
from openai.types.shared.chat_model import ChatModel

from pw_ray.agents.base import Candidate, Question, View
from pw_ray.agents.vlm import VLMBackend, vlm_agents
from pw_ray.config import ActiveConfig, ProviderConfig
from pw_ray.errors import ConfigError
from pw_ray.search.baselines import active
from pw_ray.vlm.client import VLMClient
from pw_ray.vlm.presets import load_preset, merge, preflight, preset_names
from pw_ray.world.actions import Action, Kind
from pw_ray.world.imaging import encode_png
from pw_ray.world.observation import EncodedImage

from ..conftest import TEST_API_KEY
from ..search.fakes import A, FakeWorld  # A: an action name FakeWorld offers
from ..search.test_parallel_world import TASK
from .sdk_types import problems
from .server import LoopbackServer, _texts
from .test_agents import OBS

REPAIR_MARK = "could not be read"
REF = EncodedImage(encode_png(np.full((6, 9, 3), 200, np.uint8)), "image/png")


def _responder(body: Any) -> str:
    """Replies that drive every kind of request: the first answer unreadable (so a repair is
    sent), Active's second step an action not offered (so the forced choice is sent)."""
    text = "\n".join(_texts(body))
    if '"selected"' in text:
        return json.dumps({"selected": ["1"], "reasoning": "r"})
    if "Candidate " in text:
        return json.dumps({"ranking": ["1", "0"], "reasoning": "r"})
    if "Executable actions" in text:
        action = "fly" if "Step 1:" in text else A
        return json.dumps({"action": action, "reasoning": "r", "answer": "pencil", "confidence": 0.4})
    if "even if unsure" in text or REPAIR_MARK in text:
        return json.dumps({"answer": "pencil", "confidence": 0.5, "reasoning": "r"})
    return "sorry, no JSON"


async def _every_kind_of_request(provider: ProviderConfig) -> None:
    client = VLMClient(provider)
    try:
        agents = vlm_agents(VLMBackend(provider, client.complete))
        question = Question("q1", "Which?", ["pencil", "straw"], "choice", "c", "s", reference_images=(REF,))
        moved = View((Action(Kind.PUSH, obj="pencil", direction="forward"),), OBS, frames=(OBS, OBS, OBS))
        history = [View((), OBS)]
        await agents.verifier.rank(
            question, history, [Candidate("0", moved), Candidate("1", View((Action(Kind.MOVE_UP),), OBS))]
        )
        offered = [Candidate("0", moved), Candidate("1", View((Action(Kind.MOVE_UP),), OBS))]
        for keep in (None, 1):  # the verifier-selected width, untold and told K
            assert (await agents.verifier.select(question, history, offered, keep=keep)).ids == ("1",)
        await agents.answerer.answer(question, history)  # unreadable, then repaired
        result = await active(TASK, FakeWorld(), agents, ActiveConfig())
        assert result.forced, "Active did not end with a forced choice"
    finally:
        await client.aclose()


@pytest.mark.parametrize("name", preset_names())
def test_every_request_of_every_preset_conforms_to_the_sdk_request_type(name: str) -> None:
    preset = load_preset(name)
    keyed = bool(preset.api_key_env)
    with LoopbackServer(
        dialect=preset.effective_dialect, api_key=TEST_API_KEY if keyed else None, responder=_responder
    ) as server:
        local = {"base_url": server.url, "api_key_env": "PW_TEST_API_KEY" if keyed else "", "max_retries": 0}
        asyncio.run(_every_kind_of_request(merge(preset, ProviderConfig.model_validate(local))))
    assert server.rejected == [], json.dumps([a.rejected for a in server.rejected])[:2000]
    texts = ["\n".join(_texts(a.body)) for a in server.arrivals]
    kinds = {
        "ranking": any("Candidate 0" in t and "candidate 0 frame 2" in t for t in texts),
        "answer": any('Return {"answer"' in t and REPAIR_MARK not in t and "unsure" not in t for t in texts),
        "repair": any(REPAIR_MARK in t for t in texts),
        "active": any("Executable actions" in t for t in texts),
        "forced": any("even if unsure" in t for t in texts),
    }
    assert all(kinds.values()), kinds
    extra = set(preset.extra_body)  # the provider's own documented fields: the SDK's extra_body
    for arrival in server.arrivals:  # the server checked them; here the check is the SDK's alone
        assert problems(arrival.body, preset.effective_dialect, extra=extra) == []
        images = [p for m in arrival.body["messages"] if isinstance(m["content"], list) for p in m["content"]]
        assert any(p["type"] in ("image", "image_url") for p in images)


#: The released Active's policy sampling, and the presets whose answer model accepts it
POLICY = {"policy_temperature": 0.2, "policy_top_p": 0.9}
SAMPLES_THE_POLICY = {"gemini", "glm", "vllm"}


@pytest.mark.parametrize("name", preset_names())
def test_the_policys_own_sampling_goes_on_its_calls_only_where_the_model_takes_it(name: str) -> None:
    preset = load_preset(name)
    keyed = bool(preset.api_key_env)
    with LoopbackServer(
        dialect=preset.effective_dialect, api_key=TEST_API_KEY if keyed else None, responder=_responder
    ) as server:
        local = {"base_url": server.url, "api_key_env": "PW_TEST_API_KEY" if keyed else "", "max_retries": 0}
        provider = merge(preset, ProviderConfig.model_validate({**local, **POLICY}))
        if name not in SAMPLES_THE_POLICY:
            # OpenAI's reasoning models and Anthropic's current API refuse sampling: one line, no request
            with pytest.raises(ConfigError, match=r"provider\.policy_(temperature|top_p)") as refused:
                preflight(provider)
            assert "\n" not in str(refused.value)
            return
        preflight(provider)
        asyncio.run(_every_kind_of_request(provider))
    assert server.rejected == [], json.dumps([a.rejected for a in server.rejected])[:2000]
    policy = [a.body for a in server.arrivals if "Executable actions" in "\n".join(_texts(a.body))]
    others = [a.body for a in server.arrivals if "Executable actions" not in "\n".join(_texts(a.body))]
    assert policy and others
    assert all((b["temperature"], b["top_p"]) == (0.2, 0.9) for b in policy)
    assert all("top_p" not in b and b.get("temperature") == preset.temperature for b in others)
    for body in server.arrivals:  # top_p is a field of the OpenAI SDK's request type
        assert problems(body.body, preset.effective_dialect, extra=set(preset.extra_body)) == []


@pytest.mark.parametrize(
    ("dialect", "field", "value", "message"),
    [
        ("anthropic", "temperature", 0.2, "temperature: not a field of MessageCreateParamsNonStreaming"),
        ("anthropic", "top_p", 0.9, "top_p: not a field of MessageCreateParamsNonStreaming"),
        ("openai", "max_tokens", 64, "max_tokens: deprecated for openai by the SDK"),
    ],
)
def test_the_sdk_check_fails_a_body_the_sdk_refuses(dialect: str, field: str, value: Any, message: str) -> None:
    preset = next(load_preset(n) for n in preset_names() if load_preset(n).effective_dialect == dialect)
    with LoopbackServer(dialect=dialect, responder=_responder) as server:
        local = {"base_url": server.url, "api_key_env": "", "max_retries": 0}
        asyncio.run(_every_kind_of_request(merge(preset, ProviderConfig.model_validate(local))))
    body = dict(server.arrivals[0].body)
    assert problems(body, dialect) == []
    body[field] = value
    assert message in problems(body, dialect)


def _listed(alias: Any) -> set[str]:
    """The string literals of a model-name type (a Union of a Literal and ``str``)."""
    out: set[str] = set()
    for arg in get_args(alias):
        out |= {a for a in get_args(arg) if isinstance(a, str)} or ({arg} if isinstance(arg, str) else set())
    return out


def test_the_presets_name_models_the_installed_sdks_list_and_do_not_deprecate() -> None:
    known = {"anthropic": _listed(ModelParam), "openai": _listed(ChatModel)}
    assert "claude-sonnet-5-6" in known["anthropic"] and "gpt-5.5" in known["openai"]  # the lists were read
    for name in preset_names():
        preset = load_preset(name)
        listed = known.get(preset.effective_dialect)
        if listed is None:  # Gemini, GLM, vLLM: no SDK list; docs/vlm.md names the source
            continue
        for model in {preset.verifier_model, preset.answer_model}:
            assert model in listed, f"preset {name!r}: {model!r} is not in the installed SDK's model list"
            assert model not in DEPRECATED_MODELS, f"preset {name!r}: {model!r} is deprecated by the SDK"
