"""The strict loopback server refuses what each real service refuses, with the service's error body.

Each rule is shown both ways: a request the client builds passes, and the same request broken in
one place is refused. So the emulation cannot silently accept everything.
"""

from __future__ import annotations

import base64
import copy
import io
from collections.abc import Callable
from typing import Any

import httpx
import numpy as np
import pytest
from PIL import Image as PILImage

from pw_ray.config import ProviderConfig
from pw_ray.vlm.messages import Image, Prompt, anthropic_body, openai_body
from pw_ray.world.imaging import encode_jpeg, encode_png

from .server import MB, LoopbackServer

KEY = "sk-test-strict-1234"
PNG = encode_png(np.full((24, 32, 3), 90, np.uint8))
SCHEMA = {
    "type": "object",
    "properties": {"answer": {"type": "string"}, "confidence": {"type": "number"}},
    "required": ["answer", "confidence"],
    "additionalProperties": False,
}
PROMPT = Prompt("Be careful.", ("Question: which?", Image("step 0", PNG), Image("step 1", PNG)), SCHEMA, "answer")

Body = dict[str, Any]


def body_for(dialect: str, model: str, **cfg: Any) -> Body:
    provider = ProviderConfig.model_validate(
        {"api": "anthropic" if dialect == "anthropic" else "openai", "dialect": dialect, "api_key_env": "", **cfg}
    )
    build = anthropic_body if dialect == "anthropic" else openai_body
    return build(PROMPT, model, provider)


def post(server: LoopbackServer, body: Any, headers: dict[str, str] | None = None) -> httpx.Response:
    path = "/messages" if server.dialect == "anthropic" else "/chat/completions"
    if headers is None:
        headers = (
            {"x-api-key": KEY, "anthropic-version": "2023-06-01"}
            if server.dialect == "anthropic"
            else {"authorization": f"Bearer {KEY}"}
        )
    return httpx.post(server.url + path, json=body, headers=headers, timeout=10)


@pytest.fixture(scope="module")
def servers() -> Any:
    with (
        LoopbackServer(dialect="openai", api_key=KEY) as openai,
        LoopbackServer(dialect="anthropic", api_key=KEY) as anthropic,
        LoopbackServer(dialect="gemini", api_key=KEY) as gemini,
        LoopbackServer(dialect="openai-compatible", max_images=2) as vllm,
    ):
        yield {"openai": openai, "anthropic": anthropic, "gemini": gemini, "openai-compatible": vllm}


def _png_url(data: bytes, mime: str = "image/png") -> str:
    return f"data:{mime};base64,{base64.b64encode(data).decode()}"


def _image_part(body: Body) -> Body:
    return next(p for p in body["messages"][1]["content"] if p["type"] == "image_url")


def _anthropic_image(body: Body) -> Body:
    return next(b for b in body["messages"][0]["content"] if b["type"] == "image")


def _big_png(side: int) -> bytes:
    buf = io.BytesIO()
    PILImage.new("RGB", (side, 8)).save(buf, "PNG")
    return buf.getvalue()


# (dialect, model, how to break the client's own body, expected status, text in the error message)
Break = Callable[[Body], None]
CASES: list[tuple[str, str, Break, int, str]] = [
    (
        "openai",
        "gpt-5.5",
        lambda b: b.update(max_tokens=b.pop("max_completion_tokens")),
        400,
        "Use 'max_completion_tokens'",
    ),
    ("openai", "gpt-5.4", lambda b: b.update(temperature=0.0), 400, "Only the default (1) value is supported"),
    ("openai", "o3", lambda b: b.update(temperature=0.2), 400, "'temperature' does not support 0.2"),
    (
        "openai",
        "gpt-4o",
        lambda b: b.update(reasoning_effort="low"),
        400,
        "Unrecognized request argument supplied: reasoning_effort",
    ),
    ("openai", "gpt-5.5", lambda b: b.update(reasoning_effort="extreme"), 400, "Invalid value: 'extreme'"),
    ("openai", "gpt-5.5", lambda b: b.update(top_k=5), 400, "Unrecognized request argument supplied: top_k"),
    ("openai", "gpt-5.5", lambda b: b.pop("messages"), 400, "Missing required parameter: 'messages'"),
    ("openai", "gpt-5.5", lambda b: b.update(messages=[]), 400, "too short"),
    (
        "openai",
        "gpt-5.5",
        lambda b: _image_part(b)["image_url"].update(url="data:image/bmp;base64,AAAA"),
        400,
        "data URL",
    ),
    (
        "openai",
        "gpt-5.5",
        lambda b: _image_part(b)["image_url"].update(url=_png_url(b"not an image")),
        400,
        "unsupported image",
    ),
    (
        "openai",
        "gpt-5.5",
        lambda b: _image_part(b)["image_url"].update(detail="ultra"),
        400,
        "'auto', 'low', 'high', and 'original'",
    ),
    ("openai", "gpt-5.5", lambda b: _image_part(b).update(type="picture"), 400, "Invalid value: 'picture'"),
    (
        "openai",
        "gpt-5.5",
        lambda b: b["response_format"]["json_schema"]["schema"].pop("additionalProperties"),
        400,
        "'additionalProperties' is required",
    ),
    (
        "openai",
        "gpt-5.5",
        lambda b: b["response_format"]["json_schema"]["schema"]["required"].pop(),
        400,
        "Missing 'confidence'",
    ),
    ("openai", "gpt-5.5", lambda b: b["messages"][1]["content"].extend([_image_part(b)] * 499), 400, "Too many images"),
    ("anthropic", "claude-sonnet-4-5", lambda b: b.pop("max_tokens"), 400, "max_tokens: Field required"),
    (
        "anthropic",
        "claude-sonnet-4-5",
        lambda b: b["messages"].insert(0, {"role": "system", "content": "x"}),
        400,
        "top-level `system` parameter",
    ),
    ("anthropic", "claude-sonnet-4-5", lambda b: b.update(messages=[]), 400, "at least one message is required"),
    (
        "anthropic",
        "claude-sonnet-4-5",
        lambda b: b["messages"].insert(0, {"role": "assistant", "content": "hi"}),
        400,
        'first message must use the "user" role',
    ),
    ("anthropic", "claude-sonnet-4-5", lambda b: b.update(temperature=1.5), 400, "temperature"),
    (
        "anthropic",
        "claude-sonnet-4-5",
        lambda b: b.update(max_completion_tokens=5),
        400,
        "max_completion_tokens: Extra inputs are not permitted",
    ),
    (
        "anthropic",
        "claude-sonnet-4-5",
        lambda b: _anthropic_image(b)["source"].update(media_type="image/bmp"),
        400,
        "media_type",
    ),
    (
        "anthropic",
        "claude-sonnet-4-5",
        lambda b: _anthropic_image(b)["source"].update(media_type="image/jpeg"),
        400,
        "appears to be a image/png image",
    ),
    (
        "anthropic",
        "claude-sonnet-4-5",
        lambda b: _anthropic_image(b)["source"].update(data="%%%"),
        400,
        "invalid base64",
    ),
    (
        "anthropic",
        "claude-sonnet-4-5",
        lambda b: _anthropic_image(b)["source"].update(data="A" * (5 * MB + 4)),
        400,
        "image exceeds 5 MB maximum",
    ),
    (
        "anthropic",
        "claude-sonnet-4-5",
        lambda b: _anthropic_image(b)["source"].update(data=base64.b64encode(_big_png(8001)).decode()),
        400,
        "8000 pixels",
    ),
    (
        "anthropic",
        "claude-sonnet-4-5",
        lambda b: b["messages"][0]["content"].extend([_anthropic_image(b)] * 100),
        400,
        "Too many images",
    ),
    (
        "anthropic",
        "claude-sonnet-4-5",
        lambda b: b["messages"][0]["content"].append({"type": "text", "text": ""}),
        400,
        "must be non-empty",
    ),
    (
        "gemini",
        "gemini-2.5-pro",
        lambda b: b.update(reasoning_effort="minimal"),
        400,
        "Valid values are: high, low, medium, none",
    ),
    ("gemini", "gemini-2.5-pro", lambda b: b.update(reasoning_effort="none"), 400, "only works in thinking mode"),
    ("gemini", "gemini-2.5-flash", lambda b: b.update(store=True), 400, 'Unknown name "store"'),
    (
        "gemini",
        "gemini-2.5-flash",
        lambda b: _image_part(b)["image_url"].update(detail="high"),
        400,
        'Unknown name "detail"',
    ),
    ("gemini", "gemini-2.5-flash", lambda b: b.update(messages=b["messages"][:1]), 400, "contents is not specified"),
    (
        "openai-compatible",
        "Qwen/Qwen2.5-VL-7B-Instruct",
        lambda b: b["messages"][1]["content"].append(_image_part(b)),
        400,
        "At most 2 image(s)",
    ),
    (
        "openai-compatible",
        "Qwen/Qwen2.5-VL-7B-Instruct",
        lambda b: _image_part(b)["image_url"].update(url=_png_url(encode_jpeg(np.zeros((8, 8, 3), np.uint8))[:40])),
        400,
        "could not process image",
    ),
]


@pytest.mark.parametrize(("dialect", "model", "breaks", "status", "text"), CASES)
def test_a_broken_request_is_refused_with_the_services_error_body(
    servers: dict[str, LoopbackServer], dialect: str, model: str, breaks: Break, status: int, text: str
) -> None:
    server = servers[dialect]
    body = body_for(dialect, model, reasoning_effort="low" if dialect == "gemini" else None)
    good = post(server, body)
    assert good.status_code == 200, good.text  # the client's own request passes ...
    broken = copy.deepcopy(body)
    breaks(broken)
    response = post(server, broken)  # ... and the same request broken in one place does not
    error = response.json()
    envelope = error[0] if isinstance(error, list) else error
    message = envelope["error"]["message"] if "error" in envelope else envelope["message"]
    assert response.status_code == status and text in message, response.text
    if dialect == "anthropic":
        assert error["type"] == "error" and error["error"]["type"] == "invalid_request_error"
    elif dialect == "gemini":
        assert error[0]["error"]["status"] == "INVALID_ARGUMENT" and error[0]["error"]["code"] == 400
    elif dialect == "openai":
        assert set(error["error"]) == {"message", "type", "param", "code"}
        assert error["error"]["type"] == "invalid_request_error"
    else:
        assert error["object"] == "error" and error["type"] == "BadRequestError" and error["code"] == 400
    assert server.rejected[-1].rejected == error


def test_headers_and_keys_are_checked(servers: dict[str, LoopbackServer]) -> None:
    anthropic, openai = servers["anthropic"], servers["openai"]
    body = body_for("anthropic", "claude-sonnet-4-5")
    response = post(anthropic, body, {"x-api-key": KEY})
    assert response.status_code == 400 and "anthropic-version: header is required" in response.text
    response = post(anthropic, body, {"x-api-key": KEY, "anthropic-version": "2024-13-45"})
    assert response.status_code == 400 and "is not a valid version" in response.text
    response = post(anthropic, body, {"anthropic-version": "2023-06-01"})
    assert response.status_code == 401 and response.json()["error"]["type"] == "authentication_error"
    response = post(openai, body_for("openai", "gpt-5.5"), {"authorization": "Bearer wrong"})
    assert response.status_code == 401 and response.json()["error"]["code"] == "invalid_api_key"
    # the wrong path for the API
    assert httpx.post(openai.url + "/messages", json={}, timeout=10).status_code == 404


def test_vllm_ignores_what_it_does_not_know(servers: dict[str, LoopbackServer]) -> None:
    vllm = servers["openai-compatible"]
    body = body_for("openai-compatible", "Qwen/Qwen2.5-VL-7B-Instruct")
    assert "max_tokens" in body and "detail" not in str(body)
    # guided_json was removed from vLLM (structured outputs use response_format): ignored, like any unknown
    response = post(vllm, {**body, "guided_json": SCHEMA, "bogus": 1})
    assert response.status_code == 200 and vllm.arrivals[-1].ignored == ["guided_json", "bogus"]
