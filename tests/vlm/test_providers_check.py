"""`pw-ray providers check`: one request per model against each preset's strict loopback server,
the preflight's line and no request without the key, the provider's refusal in one line.

Parametrized over the shipped presets, so a new preset file is checked by being there.
"""

from __future__ import annotations

import asyncio
import os
from pathlib import Path

import pytest

from pw_ray.cli import main
from pw_ray.config import ProviderConfig
from pw_ray.errors import ConfigError
from pw_ray.vlm.check import MAX_TOKENS, _check_model, _Guard
from pw_ray.vlm.client import VLMClient
from pw_ray.vlm.presets import load_preset, preflight, preset_names

from ..conftest import TEST_API_KEY
from .server import LoopbackServer, Scripted

PRESETS = preset_names()
KEYED = [name for name in PRESETS if load_preset(name).api_key_env]


def _models(preset: ProviderConfig) -> list[str]:
    return list(dict.fromkeys((preset.verifier_model, preset.answer_model)))


def _server(preset: ProviderConfig) -> LoopbackServer:
    """The preset's service, accepting only the planted key (or any, for a preset without one)."""
    return LoopbackServer(dialect=preset.effective_dialect, api_key=TEST_API_KEY if preset.api_key_env else None)


def _check(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, list[str]]:
    status = main(["providers", "check", *args])
    out, err = capsys.readouterr()
    assert TEST_API_KEY not in out + err
    return status, out.splitlines()


@pytest.fixture
def keys(monkeypatch: pytest.MonkeyPatch) -> None:
    """Every shipped preset's key variable set to the planted key."""
    for name in KEYED:
        monkeypatch.setenv(load_preset(name).api_key_env, TEST_API_KEY)


@pytest.mark.parametrize("name", PRESETS)
def test_every_preset_is_accepted_with_one_request_per_model(
    name: str, keys: None, capsys: pytest.CaptureFixture[str]
) -> None:
    preset = load_preset(name)
    with _server(preset) as server:
        status, lines = _check(capsys, name, "--base-url", server.url)
    assert status == 0, lines
    assert len(lines) == len(_models(preset))
    for line, model in zip(lines, _models(preset), strict=True):
        assert line.startswith(f"{name} {model} (") and ": accepted: " in line
        assert "120 input + 30 output tokens" in line  # what the server's usage says
    assert [a.body["model"] for a in server.arrivals] == _models(preset)
    assert server.rejected == []
    limit = "max_completion_tokens" if preset.effective_dialect == "openai" else "max_tokens"
    assert all(a.body[limit] == MAX_TOKENS for a in server.arrivals)


@pytest.mark.parametrize("name", KEYED)
def test_without_the_key_the_preflight_line_and_no_request(
    name: str, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    preset = load_preset(name)
    monkeypatch.delenv(preset.api_key_env, raising=False)
    with pytest.raises(ConfigError) as expected:
        preflight(preset, name)
    with _server(preset) as server:
        status, lines = _check(capsys, name, "--base-url", server.url)
    assert status == 2
    assert lines == [f"{name}: not checked: {expected.value}"]
    assert server.arrivals == []


def test_a_refused_request_prints_the_providers_message_once_and_is_not_retried(
    keys: None, capsys: pytest.CaptureFixture[str]
) -> None:
    preset = load_preset("openai")
    error = {
        "error": {"message": f"Invalid image for key {TEST_API_KEY}.\nTry again.", "type": "invalid_request_error"}
    }
    with _server(preset) as server:
        server.script(Scripted(400, error))
        status, lines = _check(capsys, "openai", "--base-url", server.url)
    assert status == 1
    verifier, answer = lines
    assert verifier.startswith(f"openai {preset.verifier_model} (verifier): rejected: HTTP 400: ")
    assert "Invalid image for key [redacted]. | Try again." in verifier  # one line, key redacted
    assert ": accepted: " in answer
    assert len(server.arrivals) == 2  # one per model: the 400 was not sent again


@pytest.mark.parametrize("name", KEYED)
def test_a_wrong_key_is_the_providers_401(
    name: str, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    preset = load_preset(name)
    monkeypatch.setenv(preset.api_key_env, "sk-wrong-key-4711")
    with _server(preset) as server:
        status, lines = _check(capsys, name, "--base-url", server.url)
    assert status == 1
    assert all(": rejected: HTTP 401: " in line for line in lines)
    assert len(server.arrivals) == len(lines) == len(_models(preset))
    assert not any("sk-wrong-key-4711" in line for line in lines)


def test_one_429_is_waited_out_a_5xx_and_a_second_429_are_not(keys: None, capsys: pytest.CaptureFixture[str]) -> None:
    busy = Scripted(429, {"error": {"message": "Rate limit reached", "type": "requests"}}, {"retry-after-ms": "10"})
    with _server(load_preset("openai")) as server:
        server.script(busy)
        status, lines = _check(capsys, "openai", "--base-url", server.url)
        assert status == 0 and lines[0].endswith("(after one 429)") and len(server.arrivals) == 3
        server.script(busy, busy, Scripted(503, {"error": {"message": "overloaded"}}))
        status, lines = _check(capsys, "openai", "--base-url", server.url)
        assert status == 1 and len(server.arrivals) == 6
    assert ": rejected: HTTP 429: " in lines[0] and "Rate limit reached" in lines[0]
    assert lines[1].endswith(": rejected: HTTP 503: overloaded")


def test_a_reply_cut_short_by_the_one_token_limit_is_accepted_and_not_retried(
    keys: None, capsys: pytest.CaptureFixture[str]
) -> None:
    # an OpenAI reasoning model spends the one token on reasoning: no text, finish_reason length
    empty = {
        "id": "chatcmpl-1",
        "object": "chat.completion",
        "choices": [{"index": 0, "message": {"role": "assistant", "content": ""}, "finish_reason": "length"}],
        "usage": {"prompt_tokens": 95, "completion_tokens": 1, "total_tokens": 96},
    }
    with _server(load_preset("openai")) as server:
        server.script(Scripted(200, empty))
        status, lines = _check(capsys, "openai", "--base-url", server.url)
    assert status == 0
    assert ": accepted: " in lines[0] and lines[0].endswith("95 input + 1 output tokens, finish_reason length")
    assert len(server.arrivals) == 2


@pytest.mark.parametrize("status", [200, 500])
def test_whatever_the_clients_retry_policy_the_check_sends_one_request(status: int, keys: None) -> None:
    # the client retries an unreadable 200 and a 500 when it may; the check's transport does not let it
    empty = {"choices": [{"index": 0, "message": {"role": "assistant", "content": ""}, "finish_reason": "length"}]}
    cfg = load_preset("openai").model_copy(update={"max_retries": 3, "max_tokens": MAX_TOKENS})
    with _server(cfg) as server:
        server.script(Scripted(status, empty if status == 200 else {"error": {"message": "boom"}}))
        cfg = cfg.model_copy(update={"base_url": server.url})

        async def one() -> tuple[str, str]:
            guard = _Guard()
            client = VLMClient(cfg, transport=guard)
            try:
                return await _check_model(client, guard, cfg, cfg.verifier_model)
            finally:
                await client.aclose()

        verdict, detail = asyncio.run(one())
    assert len(server.arrivals) == 1
    if status == 200:
        assert verdict == "accepted" and detail.endswith("finish_reason length")
    else:
        assert (verdict, detail) == ("rejected", "HTTP 500")


def test_a_2xx_that_is_not_an_api_reply_accepted_nothing(keys: None, capsys: pytest.CaptureFixture[str]) -> None:
    with _server(load_preset("anthropic")) as server:
        server.script(Scripted(200, "<html>Sign in to the proxy</html>"))
        status, lines = _check(capsys, "anthropic", "--base-url", server.url)
    assert status == 1
    assert lines[0].endswith(f"failed: HTTP 200, but not a Messages reply: is {server.url} the API root?")
    assert len(server.arrivals) == 1


def test_no_server_is_a_failure_naming_the_url(keys: None, capsys: pytest.CaptureFixture[str]) -> None:
    with LoopbackServer() as server:
        url = server.url  # a port nothing listens on once the server is gone
    status, lines = _check(capsys, "vllm", "--base-url", url)
    assert status == 1
    model = load_preset("vllm").verifier_model
    assert len(lines) == 1
    assert lines[0].startswith(f"vllm {model} (verifier, answer): failed: no response from {url}: connection failed")


def test_without_a_preset_every_shipped_one_and_those_without_keys_are_skipped(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    for name in KEYED:
        monkeypatch.delenv(load_preset(name).api_key_env, raising=False)
    unkeyed = [name for name in PRESETS if name not in KEYED]
    with LoopbackServer(dialect="openai-compatible") as server:
        status, lines = _check(capsys, "--base-url", server.url)
    for name in KEYED:
        assert any(line.startswith(f"{name}: skipped: ") and "is not set" in line for line in lines)
    assert {a.body["model"] for a in server.arrivals} == {m for n in unkeyed for m in _models(load_preset(n))}
    assert status == (0 if unkeyed else 2)


def test_the_config_names_what_to_check_and_merges_over_the_preset(
    tmp_path: Path, keys: None, capsys: pytest.CaptureFixture[str]
) -> None:
    config = tmp_path / "run.yaml"
    config.write_text("agents: openai\nprovider: {answer_model: gpt-5.4-mini}\n")
    with _server(load_preset("openai")) as server:
        status, lines = _check(capsys, "--config", str(config), "--base-url", server.url)
    assert status == 0 and len(lines) == 2
    assert [a.body["model"] for a in server.arrivals] == [load_preset("openai").verifier_model, "gpt-5.4-mini"]
    config.write_text("agents: offline\n")
    assert main(["providers", "check", "--config", str(config)]) == 2
    assert "only offline agents" in capsys.readouterr().err


def test_the_list_names_every_preset_and_whether_its_key_is_set(
    keys: None, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    if KEYED:
        monkeypatch.delenv(load_preset(KEYED[0]).api_key_env)
    assert main(["providers", "list"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert [line.split(":")[0] for line in lines] == PRESETS
    for name, line in zip(PRESETS, lines, strict=True):
        env = load_preset(name).api_key_env
        state = "no key" if not env else f"${env} {'set' if os.environ.get(env) else 'unset'}"
        assert line.endswith(state)
    assert TEST_API_KEY not in "\n".join(lines)
