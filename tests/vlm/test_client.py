"""VLMClient against a real loopback server: request bodies, retries, fail-fast errors, secrets."""

from __future__ import annotations

import asyncio
import base64
import email.utils
import json
import logging
import math
import time

import numpy as np
import pytest
from anthropic._constants import ANTHROPIC_API_VERSION

from pw_ray.config import Price, ProviderConfig
from pw_ray.errors import VLMRequestError, VLMResponseError, VLMRetryError
from pw_ray.vlm.client import VLMClient
from pw_ray.vlm.messages import Image, Prompt, extract_json
from pw_ray.world.imaging import encode_png

from .server import LoopbackServer, Scripted, anthropic_reply, openai_reply

KEY = "sk-test-SECRET-4c0ffee"
PNG = encode_png(np.zeros((8, 8, 3), np.uint8))
SCHEMA = {
    "type": "object",
    "properties": {"answer": {"type": "string"}},
    "required": ["answer"],
    "additionalProperties": False,
}
PROMPT = Prompt("You are careful.", ("Question: which?", Image("view 1", PNG), Image("view 2", PNG)), SCHEMA, "answer")


@pytest.fixture()
def server():  # type: ignore[no-untyped-def]
    with LoopbackServer() as s:
        yield s


@pytest.fixture(autouse=True)
def api_key(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("PW_TEST_KEY", KEY)


def provider(server: LoopbackServer, **kw: object) -> ProviderConfig:
    base = {"name": "test", "base_url": server.url, "api_key_env": "PW_TEST_KEY", "timeout_s": 2.0, "max_retries": 3}
    return ProviderConfig.model_validate({**base, **kw})


def call(cfg: ProviderConfig, prompt: Prompt = PROMPT, model: str = "m1") -> object:
    async def go() -> object:
        client = VLMClient(cfg)
        try:
            return await client.complete(prompt, model)
        finally:
            await client.aclose()

    return asyncio.run(go())


def test_openai_request_body_and_headers(server: LoopbackServer) -> None:
    reply = call(provider(server, image_detail="high", prices={"m1": Price(input=2.0, output=8.0)}))
    (arrival,) = server.arrivals
    assert arrival.path == "/v1/chat/completions"
    assert arrival.headers["authorization"] == f"Bearer {KEY}"
    body = arrival.body
    assert body["model"] == "m1" and body["messages"][0] == {"role": "system", "content": "You are careful."}
    # OpenAI's rules: max_completion_tokens, and no temperature unless the config sets one
    assert body["max_completion_tokens"] == 1024 and "max_tokens" not in body and "temperature" not in body
    content = body["messages"][1]["content"]
    images = [c for c in content if c["type"] == "image_url"]
    assert [c["text"] for c in content if c["type"] == "text"] == ["Question: which?", "[view 1]", "[view 2]"]
    assert len(images) == 2 and images[0]["image_url"]["detail"] == "high"
    assert images[0]["image_url"]["url"] == "data:image/png;base64," + base64.b64encode(PNG).decode()
    assert body["response_format"] == {
        "type": "json_schema",
        "json_schema": {"name": "answer", "schema": SCHEMA, "strict": True},
    }
    assert reply.usage.input_tokens == 120 and reply.images == 2  # type: ignore[attr-defined]
    assert reply.cost == pytest.approx((120 * 2 + 30 * 8) / 1e6)  # type: ignore[attr-defined]
    unpriced = call(provider(server, structured_output=False))
    assert "response_format" not in server.arrivals[-1].body
    assert unpriced.cost is None  # type: ignore[attr-defined]  # no price: unknown, not free


def test_anthropic_request_body_and_headers(server: LoopbackServer) -> None:
    reply = call(provider(server, api="anthropic"))
    (arrival,) = server.arrivals
    assert arrival.path == "/v1/messages"
    # the version the installed anthropic SDK sends: pw_ray keeps up with it
    assert arrival.headers["x-api-key"] == KEY and arrival.headers["anthropic-version"] == ANTHROPIC_API_VERSION
    assert "authorization" not in {k.lower() for k in arrival.headers}
    body = arrival.body
    blocks = body["messages"][0]["content"]
    image = next(b for b in blocks if b["type"] == "image")
    assert image["source"] == {"type": "base64", "media_type": "image/png", "data": base64.b64encode(PNG).decode()}
    assert "JSON schema" in body["system"] and body["max_tokens"] == 1024 and "temperature" not in body
    # images before text (Anthropic's vision guide): the question follows the images
    assert [b["type"] for b in blocks] == ["text", "image", "text", "image", "text"]
    assert blocks[-1]["text"] == "Question: which?" and blocks[0]["text"] == "[view 1]"
    assert extract_json(reply.text)["answer"] == "pencil"  # type: ignore[attr-defined]


@pytest.mark.parametrize(
    "headers",
    [{"retry-after-ms": "300"}, {"retry-after": "0.3"}],
    ids=["retry-after-ms", "retry-after seconds"],
)
def test_429_waits_the_server_delay(server: LoopbackServer, headers: dict[str, str]) -> None:
    server.script(Scripted(429, {"error": {"message": "slow down", "code": "rate_limit_exceeded"}}, headers))
    reply = call(provider(server))
    first, second = server.arrivals
    assert second.time - first.time >= 0.3
    assert reply.retries == 1 and reply.rate_limited == 1  # type: ignore[attr-defined]


def test_429_with_an_http_date(server: LoopbackServer) -> None:
    # an HTTP date holds whole seconds: 1-2 s ahead now, however long the first request takes
    retry_at = math.floor(time.time()) + 2
    server.script(
        Scripted(429, {"error": {"message": "later"}}, {"retry-after": email.utils.formatdate(retry_at, usegmt=True)})
    )
    call(provider(server))
    _, second = server.arrivals
    assert second.time >= retry_at - 0.05  # not before the date the server named (less clock jitter)


def test_5xx_are_retried_with_backoff_and_x_should_retry_is_obeyed(server: LoopbackServer) -> None:
    server.script(Scripted(500, {"error": {"message": "boom"}}), Scripted(503, "upstream down"))
    reply = call(provider(server))
    assert len(server.arrivals) == 3 and reply.retries == 2  # type: ignore[attr-defined]
    server.script(Scripted(500, {"error": {"message": "do not"}}, {"x-should-retry": "false"}))
    with pytest.raises(VLMRequestError, match="HTTP 500"):
        call(provider(server))
    assert len(server.arrivals) == 4


def test_retries_run_out(server: LoopbackServer) -> None:
    server.script(*[Scripted(502, "bad gateway")] * 3)
    with pytest.raises(VLMRetryError, match="gave up after 3 attempts; last: HTTP 502"):
        call(provider(server, max_retries=2))


def test_a_reply_slower_than_the_timeout_is_retried(server: LoopbackServer) -> None:
    server.script(Scripted(delay=1.5))
    reply = call(provider(server, timeout_s=0.5))
    assert len(server.arrivals) == 2 and reply.retries == 1  # type: ignore[attr-defined]


def test_an_unreadable_200_is_retried_then_becomes_an_abstention(server: LoopbackServer) -> None:
    # not JSON, then no message content: transient, retried, and the third reply is read
    server.script(Scripted(200, "{this is not json"), Scripted(200, {"choices": [{"message": {"content": None}}]}))
    reply = call(provider(server))
    assert len(server.arrivals) == 3 and reply.retries == 2 and reply.text and not reply.unreadable  # type: ignore[attr-defined]
    # every attempt unreadable: an empty reply that says why, not an exception
    server.script(*[Scripted(200, {"choices": []})] * 2)
    reply = call(provider(server, max_retries=1, prices={"m1": {"input": 1.0, "output": 2.0}}))
    assert reply.text == "" and "no choices" in reply.unreadable  # type: ignore[attr-defined]
    assert reply.cost is None  # type: ignore[attr-defined]  # priced and billed, but its usage is unknown
    server.script(*[Scripted(200, {"content": [], "stop_reason": "max_tokens"})] * 2)
    reply = call(provider(server, api="anthropic", max_retries=1))
    assert "raise provider.max_tokens" in reply.unreadable  # type: ignore[attr-defined]


def test_timeout_bounds_the_whole_request_not_each_read(server: LoopbackServer) -> None:
    # each read comes well within 0.5 s, but the whole reply takes 20 x 0.1 s: the first attempt
    # must be abandoned at timeout_s (a per-read timeout alone would wait the 2 s out)
    server.script(Scripted(trickle=0.1))
    reply = call(provider(server, timeout_s=0.5))
    assert len(server.arrivals) == 2 and reply.retries == 1  # type: ignore[attr-defined]


def test_server_error_text_is_redacted_of_the_key(server: LoopbackServer) -> None:
    echo = {"error": {"message": f"Incorrect API key provided: {KEY}", "type": "invalid_request_error"}}
    server.script(Scripted(401, echo))
    with pytest.raises(VLMRequestError) as info:
        call(provider(server))
    assert KEY not in str(info.value) and "[redacted]" in str(info.value)
    server.script(*[Scripted(500, f"upstream said {KEY}")] * 2)
    with pytest.raises(VLMRetryError) as retried:
        call(provider(server, max_retries=1))
    assert KEY not in str(retried.value) and "[redacted]" in str(retried.value)


def test_gemini_and_vllm_error_bodies_are_read(server: LoopbackServer) -> None:
    cfg = provider(server, max_retries=0)
    server.script(Scripted(400, [{"error": {"code": 400, "message": "bad thing", "status": "INVALID_ARGUMENT"}}]))
    with pytest.raises(VLMRequestError, match="bad thing"):
        call(cfg)
    server.script(Scripted(400, {"object": "error", "message": "At most 1 image(s)", "type": "BadRequestError"}))
    with pytest.raises(VLMRequestError, match=r"At most 1 image\(s\)"):
        call(cfg)


def test_fail_fast_errors_say_what_to_fix(server: LoopbackServer) -> None:
    server.script(Scripted(429, {"error": {"message": "You exceeded your quota", "code": "insufficient_quota"}}))
    with pytest.raises(VLMRequestError, match="quota is exhausted"):
        call(provider(server))
    assert len(server.arrivals) == 1  # not retried
    server.script(Scripted(401, {"error": {"message": "Incorrect API key provided"}}))
    with pytest.raises(VLMRequestError, match="PW_TEST_KEY|api_key_env"):
        call(provider(server))
    server.script(Scripted(404, {"error": {"message": "model not found"}}))
    with pytest.raises(VLMRequestError, match="base_url and the model names"):
        call(provider(server))
    assert len(server.arrivals) == 3


def test_an_over_long_retry_delay_is_not_waited_for(server: LoopbackServer) -> None:
    server.script(Scripted(429, {"error": {"message": "come back tomorrow"}}, {"retry-after": "3600"}))
    started = time.perf_counter()
    with pytest.raises(VLMRetryError, match=r"retry after 3600 s, longer than provider.max_server_delay_s = 120 s"):
        call(provider(server))
    assert time.perf_counter() - started < 2 and len(server.arrivals) == 1


def test_missing_key_variable(server: LoopbackServer, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("PW_TEST_KEY")
    with pytest.raises(VLMRequestError, match="PW_TEST_KEY is not set"):
        call(provider(server))
    call(provider(server, api_key_env=""))  # a local server without keys
    assert "authorization" not in {k.lower() for k in server.arrivals[-1].headers}


def test_the_key_never_leaks(server: LoopbackServer, caplog: pytest.LogCaptureFixture) -> None:
    caplog.set_level(logging.DEBUG)
    texts: list[str] = []
    for scripted in (
        Scripted(401, {"error": {"message": f"bad key {KEY}"}}),
        Scripted(500, KEY),
        Scripted(200, "{bad" + KEY),
    ):
        server.script(scripted, *([scripted] * 3))
        try:
            texts.append(repr(call(provider(server, max_retries=0))))
        except Exception as exc:  # every error text is checked
            texts += [str(exc), repr(exc)]
    cfg = provider(server)
    texts += [repr(cfg), repr(VLMClient(cfg)), cfg.model_dump_json(), caplog.text]
    assert texts and all(KEY not in t for t in texts)


def test_json_extraction_fallback() -> None:
    assert extract_json('{"a": 1}') == {"a": 1}
    assert extract_json('Sure! ```json\n{"a": [1, 2]}\n``` hope that helps') == {"a": [1, 2]}
    assert extract_json('The answer: {"a": "x}y", "b": {"c": "\\"q\\""}} -- done') == {"a": "x}y", "b": {"c": '"q"'}}
    with pytest.raises(VLMResponseError, match="no JSON object"):
        extract_json("I cannot answer that.")


class _SlowLimiter:
    """A limiter that makes every call wait a little before it may go."""

    async def acquire(self, tokens: int) -> int:
        await asyncio.sleep(0.05)
        return 1

    async def release(self, gid: int, used_tokens: int | None = None, headers: object = None) -> None:
        return None

    async def pause(self, seconds: float) -> None:
        return None


def test_a_reply_says_how_long_it_waited_for_the_limiter(server: LoopbackServer) -> None:
    cfg = provider(server)

    async def go() -> tuple[object, object]:
        limited, free = VLMClient(cfg, {"m1": _SlowLimiter()}), VLMClient(cfg)
        try:
            return await limited.complete(PROMPT, "m1"), await free.complete(PROMPT, "m1")
        finally:
            await limited.aclose()
            await free.aclose()

    limited, free = asyncio.run(go())
    assert limited.limiter_wait_s >= 0.05 and limited.latency_s >= limited.limiter_wait_s  # type: ignore[attr-defined]
    assert free.limiter_wait_s == 0.0  # type: ignore[attr-defined]


def test_images_over_a_documented_limit_are_refused_before_sending() -> None:
    from pw_ray.vlm.messages import anthropic_body, check_images, image_size
    from pw_ray.world.imaging import encode_jpeg

    frame = np.zeros((30, 2100, 3), np.uint8)
    assert image_size(encode_png(frame)) == image_size(encode_jpeg(frame)) == (2100, 30)
    claude = ProviderConfig(api="anthropic", api_key_env="")
    wide = Image("wide", encode_png(frame))
    check_images(Prompt("s", (wide,) * 20), claude)  # 8000 px allowed up to 20 images ...
    with pytest.raises(VLMRequestError, match="2100 px on a side; anthropic accepts 2000"):
        check_images(Prompt("s", (wide,) * 21), claude)  # ... 2000 px beyond
    with pytest.raises(VLMRequestError, match="image/bmp; Anthropic accepts"):
        anthropic_body(Prompt("s", (Image("x", PNG, "image/bmp"),)), "claude-sonnet-4-5", claude)
    with pytest.raises(VLMRequestError, match="101 images in one request; anthropic accepts 100"):
        check_images(Prompt("s", (Image("x", PNG),) * 101), claude)


def test_a_reference_image_the_provider_refuses_is_refused_naming_the_record_and_file() -> None:
    from pw_ray import load_tasks
    from pw_ray.errors import TaskError
    from pw_ray.vlm.messages import check_references
    from pw_ray.world.observation import EncodedImage

    task = load_tasks("builtin:mini")[0]
    metadata = {**task.metadata, "mujoco": {**task.metadata["mujoco"], "reference_images": ["a.png", "wide.png"]}}
    task = task.model_copy(update={"metadata": metadata})
    small, wide = (
        EncodedImage(PNG, "image/png"),
        EncodedImage(encode_png(np.zeros((1, 2100, 3), np.uint8)), "image/png"),
    )
    claude = ProviderConfig(api="anthropic", api_key_env="")
    check_references(task, (small, wide), claude)  # 8000 px allowed: no request carries more than 16 images
    many = claude.model_copy(update={"max_images_per_request": 21})
    with pytest.raises(
        TaskError,
        match=rf"record {task.id}: metadata.mujoco.reference_images\[1\] 'wide.png' is "
        "2100 px on a side; anthropic accepts 2000 here",
    ):
        check_references(task, (small, wide), many)  # a later step's 21-image request would refuse it
    check_references(task, (small, wide), ProviderConfig(api_key_env=""))  # OpenAI has no side limit


@pytest.mark.parametrize(
    ("cfg", "model", "message"),
    [
        ({"temperature": 0.0}, "gpt-5.4", "accept only the default temperature"),
        ({"temperature": 0.0}, "o4-mini", "accept only the default temperature"),
        ({"reasoning_effort": "low"}, "gpt-4o", "not a reasoning model"),
        # under the current anthropic-version no model takes sampling parameters; under the old
        # one, Claude 4.6 and earlier do (0 to 1) and later models answer 400
        ({"api": "anthropic", "temperature": 0.0}, "claude-sonnet-5-6", "accepts no sampling parameters"),
        ({"api": "anthropic", "temperature": 0.0}, "claude-sonnet-4-5", "accepts no sampling parameters"),
        (
            {"api": "anthropic", "anthropic_version": "2023-06-01", "temperature": 0.0},
            "claude-opus-4-8",
            "accepts no sampling parameters",
        ),
        (
            {"api": "anthropic", "anthropic_version": "2023-06-01", "temperature": 1.5},
            "claude-sonnet-4-5",
            "Anthropic accepts 0 to 1",
        ),
        ({"dialect": "gemini", "reasoning_effort": "none"}, "gemini-3.8-flash", "cannot turn thinking off"),
        ({"dialect": "zhipu", "extra_body": {"thinking": {"type": "on"}}}, "glm-4.5v", "enabled.*disabled"),
        ({"dialect": "zhipu", "extra_body": {"guided_json": {}}}, "glm-4.5v", "not a documented zhipu request field"),
        ({"extra_body": {"temperature": 0.5}}, "gpt-5.5", "not a documented openai request field"),
        ({"api": "anthropic", "reasoning_effort": "low"}, "claude-sonnet-4-5", "has no reasoning_effort"),
        ({"dialect": "gemini", "reasoning_effort": "xhigh"}, "gemini-2.5-flash", "accepts none, low, medium, high"),
        ({"api": "anthropic", "max_images_per_request": 150}, "claude-sonnet-4-5", "at most 100 images"),
    ],
)
def test_options_a_model_rejects_fail_before_any_call(cfg: dict[str, object], model: str, message: str) -> None:
    from pw_ray.errors import ConfigError
    from pw_ray.vlm.dialects import check_options

    provider = ProviderConfig.model_validate({"api_key_env": "", **cfg})
    with pytest.raises(ConfigError, match=message):
        check_options(provider, model)
    # the defaults suit every family
    defaults = {"api_key_env": "", "api": provider.api, "dialect": provider.dialect}
    check_options(ProviderConfig.model_validate(defaults), model)


def test_strict_schemas_are_checked_before_sending() -> None:
    from pw_ray.errors import ConfigError
    from pw_ray.vlm.dialects import check_strict_schema

    check_strict_schema(SCHEMA, "answer")
    loose = {"type": "object", "properties": {"a": {"type": "string"}}, "required": ["a"]}
    with pytest.raises(ConfigError, match="additionalProperties: false"):
        check_strict_schema(loose, "x")
    nested = {**SCHEMA, "properties": {"answer": {**loose, "additionalProperties": False, "required": []}}}
    nested["required"] = ["answer"]
    with pytest.raises(ConfigError, match=r"at answer: strict mode needs every property required, not \['a'\]"):
        check_strict_schema(nested, "x")


class _CountingLimiter:
    """A limiter that admits at once and records what each release says was used."""

    def __init__(self) -> None:
        self.released: list[int | None] = []

    async def acquire(self, tokens: int) -> int:
        return len(self.released)

    async def release(self, gid: int, used_tokens: int | None = None, headers: object = None) -> None:
        self.released.append(used_tokens)

    async def pause(self, seconds: float) -> None:
        pass


def test_a_billed_reply_without_usable_content_is_charged_everywhere(server: LoopbackServer) -> None:
    """Cut off at max_tokens twice: retried once with the hint, then an abstention whose tokens
    and cost are in the reply, the ledger and the limiter's accounting."""
    from pw_ray.agents.vlm import VLMBackend
    from pw_ray.vlm.client import TRUNCATED_HINT

    cut = openai_reply(None, finish_reason="length", usage=(500, 1024))
    server.script(Scripted(200, cut), Scripted(200, cut))
    cfg = provider(server, prices={"m1": Price(input=2.0, output=8.0)})
    limiter = _CountingLimiter()

    async def go() -> object:
        client = VLMClient(cfg, {"m1": limiter})
        try:
            backend = VLMBackend(cfg, client.complete)
            assert await backend.ask("q", PROMPT, "m1") is None  # an abstention, not an exception
            return backend.take("q")
        finally:
            await client.aclose()

    ledger = asyncio.run(go())
    assert len(server.arrivals) == 2  # max_retries is 3: truncation is retried once only
    sent = [[p["text"] for p in a.body["messages"][1]["content"] if p["type"] == "text"] for a in server.arrivals]
    assert TRUNCATED_HINT not in sent[0] and sent[1][-1] == TRUNCATED_HINT
    assert limiter.released == [1524, 1524]
    assert (ledger.input_tokens, ledger.output_tokens) == (1000, 2048)  # type: ignore[attr-defined]
    assert ledger.cost == pytest.approx((1000 * 2 + 2048 * 8) / 1e6)  # type: ignore[attr-defined]
    assert (ledger.calls, ledger.unusable_replies, ledger.invalid_replies) == (1, 2, 1)  # type: ignore[attr-defined]


def test_a_truncated_reply_read_on_the_retry_charges_both_attempts(server: LoopbackServer) -> None:
    server.script(Scripted(200, openai_reply(None, finish_reason="length", usage=(500, 1024))))
    reply = call(provider(server))
    assert len(server.arrivals) == 2 and reply.text and not reply.unreadable  # type: ignore[attr-defined]
    assert reply.usage.input_tokens == 620 and reply.unusable == 1  # type: ignore[attr-defined]


@pytest.mark.parametrize(
    ("api", "body", "reason"),
    [
        ("openai", openai_reply(None, refusal="I can't help with that."), "message.refusal: I can't help with that."),
        ("openai", openai_reply("", finish_reason="content_filter"), "finish_reason 'content_filter'"),
        (
            "anthropic",
            anthropic_reply([{"type": "text", "text": "No."}], stop_reason="refusal"),
            "stop_reason 'refusal': No.",
        ),
    ],
    ids=["openai-refusal", "openai-content-filter", "anthropic-refusal"],
)
def test_a_refusal_is_named_billed_and_never_retried(
    server: LoopbackServer, api: str, body: dict[str, object], reason: str
) -> None:
    from pw_ray.agents.vlm import VLMBackend
    from pw_ray.errors import VLMRefusal

    server.script(*[Scripted(200, body)] * 4)
    cfg = provider(server, api=api, prices={"m1": Price(input=1.0, output=1.0)})
    with pytest.raises(VLMRefusal) as info:
        call(cfg)
    assert len(server.arrivals) == 1  # deterministic: asking again would be refused again
    assert reason in str(info.value) and "\n" not in str(info.value)
    assert info.value.reply.usage.input_tokens == 120 and info.value.reply.cost == pytest.approx(150 / 1e6)

    async def ask() -> object:
        client = VLMClient(cfg)
        try:
            backend = VLMBackend(cfg, client.complete)
            assert await backend.ask("q", PROMPT, "m1") is None  # the agents abstain
            return backend.take("q")
        finally:
            await client.aclose()

    ledger = asyncio.run(ask())
    assert len(server.arrivals) == 2  # one more request, no repair after a refusal
    assert (ledger.calls, ledger.refusals, ledger.invalid_replies, ledger.input_tokens) == (1, 1, 0, 120)  # type: ignore[attr-defined]
    assert ledger.unusable_replies == 1  # type: ignore[attr-defined]


def test_thinking_and_tool_use_blocks_are_not_the_answer(server: LoopbackServer) -> None:
    thinking = {"type": "thinking", "thinking": '{"answer": "straw"}', "signature": "sig"}
    tool = {"type": "tool_use", "id": "toolu_1", "name": "look", "input": {}}
    text = {"type": "text", "text": '{"answer": "pencil"}'}
    server.script(Scripted(200, anthropic_reply([thinking, text])))
    assert extract_json(call(provider(server, api="anthropic")).text) == {"answer": "pencil"}  # type: ignore[attr-defined]
    server.script(*[Scripted(200, anthropic_reply([thinking, tool]))] * 2)
    reply = call(provider(server, api="anthropic", max_retries=1))
    assert "no text content (blocks: ['thinking', 'tool_use'])" in reply.unreadable  # type: ignore[attr-defined]
    assert reply.usage.input_tokens == 240 and reply.unusable == 2  # type: ignore[attr-defined]


def test_a_request_over_the_services_size_limit_is_refused_before_sending(server: LoopbackServer) -> None:
    # noise does not compress: nine 1200x900 PNGs of about 4.3 MB of base64 each (under Anthropic's
    # 5 MB per image) make a body over its 32 MB per request
    noise = np.random.default_rng(0).integers(0, 256, (900, 1200, 3), dtype=np.uint8)
    big = Image("noise", encode_png(noise))
    prompt = Prompt("s", ("Question: which?", *(big,) * 9))
    with pytest.raises(VLMRequestError, match=r"the request is \d+ bytes; anthropic accepts at most 33554432 bytes"):
        call(provider(server, api="anthropic"), prompt)
    assert server.arrivals == []
    call(provider(server, api="anthropic"), Prompt("s", ("Question: which?", *(big,) * 7)))  # under it: sent
    assert len(server.arrivals) == 1


def test_the_schema_is_in_the_system_prompt_wherever_the_request_cannot_enforce_it(server: LoopbackServer) -> None:
    call(provider(server))  # json_schema enforces it: the system prompt is the prompt's own
    call(provider(server, dialect="zhipu", structured_output=True))  # json_object: valid JSON, any shape
    call(provider(server, structured_output=False))
    enforced, glm, plain = (a.body for a in server.arrivals)
    assert enforced["messages"][0]["content"] == "You are careful."
    assert glm["response_format"] == {"type": "json_object"} and "response_format" not in plain
    for body in (glm, plain):
        assert body["messages"][0]["content"].endswith(json.dumps(SCHEMA))
