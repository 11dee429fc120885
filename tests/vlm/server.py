"""A loopback server that emulates the OpenAI, Gemini (OpenAI endpoint), vLLM and Anthropic APIs.

It rejects, with the service's own error body and status, what the real service rejects (the
rules and their sources are listed in docs/vlm.md, "What the test server rejects"); a rejected
request is logged with its error (``server.rejected``), so a test can demand none. Each request
is logged (arrival time, path, headers, JSON body). Scripted responses are served first, in
order, to requests that pass the rules; then every request gets a well-formed reply.

``dialect`` picks the rules: ``openai`` (api.openai.com), ``gemini``, ``openai-compatible``
(vLLM), ``anthropic``; unset, the path decides (``/messages``: Anthropic, otherwise vLLM's rules,
the most lenient OpenAI-compatible ones).
"""

from __future__ import annotations

import base64
import binascii
import io
import json
import re
import threading
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from typing import Any

from anthropic.types import Message
from openai.types.chat import ChatCompletion
from PIL import Image as PILImage
from typing_extensions import get_type_hints

from tests.vlm.sdk_types import REQUEST_TYPES, problems

DIALECTS = ("openai", "gemini", "openai-compatible", "zhipu", "anthropic")
MB = 1024 * 1024

# -- what each service accepts (sources: docs/vlm.md) ---------------------------------------------

#: Chat Completions request fields: the openai SDK's own request type is the list.
OPENAI_FIELDS = frozenset(get_type_hints(REQUEST_TYPES["openai"]))
#: vLLM's extra sampling and structured-output fields (docs.vllm.ai, OpenAI-Compatible Server,
#: "Extra Parameters"; the guided_* fields were removed in favour of structured_outputs).
VLLM_FIELDS = OPENAI_FIELDS | frozenset(
    [
        "best_of", "use_beam_search", "top_k", "min_p", "repetition_penalty", "length_penalty", "min_tokens",
        "skip_special_tokens", "structured_outputs", "chat_template_kwargs", "add_generation_prompt", "echo",
    ]
)  # fmt: skip
#: The fields Gemini's OpenAI compatibility page documents for chat completions.
GEMINI_FIELDS = frozenset(
    [
        "model",
        "messages",
        "max_tokens",
        "max_completion_tokens",
        "temperature",
        "top_p",
        "n",
        "stop",
        "stream",
        "stream_options",
        "response_format",
        "reasoning_effort",
        "tools",
        "tool_choice",
        "seed",
        "presence_penalty",
        "frequency_penalty",
        "extra_body",
    ]
)
#: Zhipu's chat completions (docs.bigmodel.cn): the OpenAI fields it documents, plus its own.
ZHIPU_FIELDS = frozenset(
    ["model", "messages", "max_tokens", "temperature", "top_p", "stream", "stop", "tools", "tool_choice",
     "response_format", "thinking", "do_sample", "request_id", "user_id"]
)  # fmt: skip
#: Messages request fields: the anthropic SDK's own request type is the list.
ANTHROPIC_FIELDS = frozenset(get_type_hints(REQUEST_TYPES["anthropic"]))
#: Sampling fields the current SDK no longer declares: the API takes them only under an older
#: anthropic-version, and only from models up to Claude 4.6 (docs/vlm.md).
ANTHROPIC_SAMPLING = ("temperature", "top_p", "top_k")
ANTHROPIC_CURRENT = "2026-10-21"
CLAUDE_VERSION = re.compile(r"^claude-[a-z]+-(\d+)(?:-(\d))?(?:-\d{8})?$")
OPENAI_REASONING = re.compile(r"^(o\d|gpt-5)")
OPENAI_EFFORTS = ("none", "minimal", "low", "medium", "high", "xhigh")
GEMINI_EFFORTS = ("none", "low", "medium", "high")
GEMINI_ALWAYS_THINKING = re.compile(r"pro|^gemini-3\.8-flash")
DATA_URL = re.compile(r"^data:(image/(?:png|jpeg|webp|gif));base64,(.*)$", re.S)
ANTHROPIC_MEDIA = ("image/jpeg", "image/png", "image/gif", "image/webp")
ANTHROPIC_VERSIONS = ("2023-06-01", "2023-01-01", ANTHROPIC_CURRENT)
PIL_MIME = {"PNG": "image/png", "JPEG": "image/jpeg", "GIF": "image/gif", "WEBP": "image/webp"}


class Rejected(Exception):
    """A request the emulated service refuses: the HTTP status and the service's error body."""

    def __init__(self, status: int, body: Any) -> None:
        super().__init__(json.dumps(body))
        self.status = status
        self.body = body


def _openai_error(message: str, param: str | None = None, code: str | None = None, status: int = 400) -> Rejected:
    return Rejected(
        status, {"error": {"message": message, "type": "invalid_request_error", "param": param, "code": code}}
    )


def _gemini_error(message: str, status: int = 400) -> Rejected:
    name = {400: "INVALID_ARGUMENT", 401: "UNAUTHENTICATED", 404: "NOT_FOUND"}.get(status, "INVALID_ARGUMENT")
    return Rejected(status, [{"error": {"code": status, "message": message, "status": name}}])


def _vllm_error(message: str, status: int = 400) -> Rejected:
    # vLLM's ErrorResponse, flat (as in vllm-project/vllm#13513)
    return Rejected(
        status, {"object": "error", "message": message, "type": "BadRequestError", "param": None, "code": status}
    )


def _zhipu_error(message: str, status: int = 400) -> Rejected:
    # Zhipu's error object: a numeric code as text and a message (docs.bigmodel.cn, error codes)
    return Rejected(status, {"error": {"code": "1210", "message": message}})


def _anthropic_error(message: str, kind: str = "invalid_request_error", status: int = 400) -> Rejected:
    return Rejected(status, {"type": "error", "error": {"type": kind, "message": message}})


def _decode_image(data: str, err: Callable[[str], Rejected], where: str) -> tuple[bytes, str, tuple[int, int]]:
    try:
        raw = base64.b64decode(data, validate=True)
    except (binascii.Error, ValueError):
        raise err(f"{where}: invalid base64 data") from None
    try:
        with PILImage.open(io.BytesIO(raw)) as img:
            img.load()
            return raw, PIL_MIME.get(img.format or "", "unknown"), img.size
    except Exception:  # whatever PIL raises: the bytes are not an image
        raise err(f"{where}: could not process image") from None


# -- OpenAI-compatible rules ----------------------------------------------------------------------


def check_chat(body: Any, headers: dict[str, str], dialect: str, api_key: str | None, max_images: int) -> list[str]:
    """Raise :class:`Rejected` for what ``dialect``'s service rejects; return the fields it ignores."""
    err = {"openai": _openai_error, "gemini": _gemini_error, "zhipu": _zhipu_error}.get(dialect, _vllm_error)
    auth = headers.get("authorization", "")
    if api_key is not None and auth != f"Bearer {api_key}":
        if dialect == "openai":
            raise _openai_error("Incorrect API key provided.", code="invalid_api_key", status=401)
        raise err("API key not valid. Please pass a valid API key.", status=401)
    if not isinstance(body, dict):
        if dialect == "openai":
            raise _openai_error("We could not parse the JSON body of your request.")
        raise err("Invalid JSON payload received.")
    ignored: list[str] = []
    known = {"openai": OPENAI_FIELDS, "gemini": GEMINI_FIELDS, "zhipu": ZHIPU_FIELDS}.get(dialect)
    for name in body:
        if known is not None and name not in known:
            if dialect == "openai":
                raise _openai_error(f"Unrecognized request argument supplied: {name}")
            raise err(f'Invalid JSON payload received. Unknown name "{name}": Cannot find field.')
        if known is None and name not in VLLM_FIELDS:
            ignored.append(name)  # vLLM logs and ignores fields it does not know
    model = body.get("model")
    if not isinstance(model, str) or not model:
        raise (
            _openai_error("you must provide a model parameter", "model")
            if dialect == "openai"
            else err("model is required")
        )
    reasoning = dialect == "openai" and bool(OPENAI_REASONING.match(model))
    if reasoning and "max_tokens" in body:
        raise _openai_error(
            "Unsupported parameter: 'max_tokens' is not supported with this model. Use 'max_completion_tokens' instead.",
            "max_tokens",
            "unsupported_parameter",
        )
    for name in ("max_tokens", "max_completion_tokens"):
        if name in body and (not isinstance(body[name], int) or isinstance(body[name], bool) or body[name] < 1):
            raise (
                _openai_error(f"Invalid '{name}': expected an integer >= 1.", name, "invalid_value")
                if dialect == "openai"
                else err(f"{name} must be at least 1")
            )
    if "temperature" in body:
        t = body["temperature"]
        if not isinstance(t, (int, float)) or isinstance(t, bool) or not 0 <= t <= 2:
            raise (
                _openai_error(f"Invalid 'temperature': {t!r} is not between 0 and 2.", "temperature", "invalid_value")
                if dialect == "openai"
                else err("temperature must be between 0 and 2")
            )
        if reasoning and t != 1:
            raise _openai_error(
                f"Unsupported value: 'temperature' does not support {t} with this model. "
                "Only the default (1) value is supported.",
                "temperature",
                "unsupported_value",
            )
    if "top_p" in body:
        p = body["top_p"]
        if not isinstance(p, (int, float)) or isinstance(p, bool) or not 0 <= p <= 1:
            raise (
                _openai_error(f"Invalid 'top_p': {p!r} is not between 0 and 1.", "top_p", "invalid_value")
                if dialect == "openai"
                else err("top_p must be between 0 and 1")
            )
        if reasoning and p != 1:
            raise _openai_error("Unsupported parameter: 'top_p' is not supported with this model.", "top_p")
    if "reasoning_effort" in body:
        effort = body["reasoning_effort"]
        if dialect == "openai" and not reasoning:
            raise _openai_error("Unrecognized request argument supplied: reasoning_effort")
        if dialect == "openai" and effort not in OPENAI_EFFORTS:
            raise _openai_error(f"Invalid value: '{effort}'.", "reasoning_effort", "invalid_value")
        if dialect == "gemini":
            if effort not in GEMINI_EFFORTS:
                raise err(f"Invalid reasoning_effort: {effort}. Valid values are: high, low, medium, none")
            if effort == "none" and GEMINI_ALWAYS_THINKING.search(model):
                raise err("This model only works in thinking mode.")
    if dialect == "zhipu":
        _check_zhipu(body)
    _check_response_format(body.get("response_format"), dialect, err)
    _check_chat_messages(body.get("messages"), dialect, err, max_images)
    # last, the SDK's request type over what the service shares with OpenAI (its own fields are
    # the SDK's extra_body): whatever the documented rules above did not name
    found = problems(body, dialect, extra=(set(body) - OPENAI_FIELDS) | set(ignored))
    if found:
        raise (
            _openai_error(f"Invalid request: {found[0]}", found[0].split(":")[0], "invalid_value")
            if dialect == "openai"
            else err(f"Invalid request: {found[0]}")
        )
    return ignored


def _check_zhipu(body: dict[str, Any]) -> None:
    """GLM's own rules (docs.bigmodel.cn, chat completions): temperature in (0, 1], thinking
    enabled or disabled, response_format text or json_object only."""
    t = body.get("temperature")
    if t is not None and (not isinstance(t, (int, float)) or not 0 < t <= 1):
        raise _zhipu_error("temperature must be in (0.0, 1.0]")
    thinking = body.get("thinking")
    if thinking is not None and (not isinstance(thinking, dict) or thinking.get("type") not in ("enabled", "disabled")):
        raise _zhipu_error("thinking.type must be 'enabled' or 'disabled'")
    fmt = body.get("response_format")
    if fmt is not None and (not isinstance(fmt, dict) or fmt.get("type") not in ("text", "json_object")):
        raise _zhipu_error("response_format.type must be 'text' or 'json_object'")


def _check_response_format(fmt: Any, dialect: str, err: Callable[..., Rejected]) -> None:
    if fmt is None:
        return
    if not isinstance(fmt, dict) or fmt.get("type") not in ("text", "json_object", "json_schema"):
        raise (
            err("Invalid 'response_format.type'.")
            if dialect != "openai"
            else _openai_error("Invalid value for 'response_format.type'.", "response_format.type", "invalid_value")
        )
    if fmt["type"] != "json_schema":
        return
    spec = fmt.get("json_schema")
    if not isinstance(spec, dict) or not isinstance(spec.get("name"), str):
        raise _openai_error(
            "Missing required parameter: 'response_format.json_schema.name'.",
            "response_format.json_schema.name",
            "missing_required_parameter",
        )
    if dialect == "openai" and not re.fullmatch(r"[a-zA-Z0-9_-]{1,64}", spec["name"]):
        raise _openai_error(
            "Invalid 'response_format.json_schema.name': string does not match pattern.",
            "response_format.json_schema.name",
            "invalid_value",
        )
    if dialect == "openai" and spec.get("strict"):
        problem = _strict_problem(spec.get("schema"), "")
        if problem:
            raise _openai_error(
                f"Invalid schema for response_format '{spec['name']}': {problem}",
                "response_format",
                "invalid_json_schema",
            )


def _strict_problem(node: Any, context: str) -> str:
    """OpenAI structured outputs, strict mode: objects forbid extra keys and require every property."""
    if not isinstance(node, dict):
        return ""
    if node.get("type") == "object":
        if node.get("additionalProperties") is not False:
            return f"In context=({context}), 'additionalProperties' is required to be supplied and to be false."
        props = node.get("properties", {})
        missing = [k for k in props if k not in node.get("required", [])]
        if missing:
            return f"In context=({context}), 'required' is required to be supplied and to be an array including every key in properties. Missing '{missing[0]}'."
        for key, sub in props.items():
            found = _strict_problem(sub, f"{context}, 'properties', '{key}'" if context else f"'properties', '{key}'")
            if found:
                return found
    if "items" in node:
        return _strict_problem(node["items"], f"{context}, 'items'")
    return ""


def _check_chat_messages(messages: Any, dialect: str, err: Callable[..., Rejected], max_images: int) -> None:
    openai = dialect == "openai"
    if messages is None:
        raise (
            _openai_error("Missing required parameter: 'messages'.", "messages", "missing_required_parameter")
            if openai
            else err("messages is required")
        )
    if not isinstance(messages, list) or not messages:
        raise (
            _openai_error("[] is too short - 'messages'", "messages", "empty_array")
            if openai
            else err("messages must not be empty")
        )
    roles = ("system", "developer", "user", "assistant", "tool", "function")
    images = 0
    total = 0
    for i, message in enumerate(messages):
        if not isinstance(message, dict) or message.get("role") not in roles:
            role = message.get("role") if isinstance(message, dict) else None
            raise (
                _openai_error(
                    f"Invalid value: '{role}'. Supported values are: {roles}.", f"messages[{i}].role", "invalid_value"
                )
                if openai
                else err(f"messages[{i}].role: invalid role {role!r}")
            )
        content = message.get("content")
        if isinstance(content, str):
            continue
        if not isinstance(content, list):
            raise (
                _openai_error(f"Invalid type for 'messages[{i}].content'.", f"messages[{i}].content", "invalid_type")
                if openai
                else err(f"messages[{i}].content: invalid type")
            )
        for j, part in enumerate(content):
            where = f"messages[{i}].content[{j}]"
            kind = part.get("type") if isinstance(part, dict) else None
            if kind == "text":
                if not isinstance(part.get("text"), str):
                    raise (
                        _openai_error(f"Invalid type for '{where}.text'.", f"{where}.text", "invalid_type")
                        if openai
                        else err(f"{where}.text: expected a string")
                    )
            elif kind == "image_url" and message["role"] == "user":
                images += 1
                total += _check_image_url(part.get("image_url"), where, dialect, err)
            else:
                raise (
                    _openai_error(
                        f"Invalid value: '{kind}'. Supported values are: 'text', 'image_url', 'input_audio', and 'file'.",
                        f"{where}.type",
                        "invalid_value",
                    )
                    if openai
                    else err(f"{where}.type: unsupported content part {kind!r}")
                )
    if dialect == "gemini" and not any(m.get("role") == "user" for m in messages):
        raise err("* GenerateContentRequest.contents: contents is not specified")
    if dialect == "openai" and (images > 500 or total > 50 * MB):
        raise _openai_error(
            f"Too many images or image bytes in one request: {images} images, {total} bytes (limits 500 and 50 MB).",
            "messages",
            "image_limit",
        )
    if dialect == "gemini" and total > 20 * MB:
        raise err(f"Request payload size exceeds the limit: {total} image bytes > 20 MB inline data.")
    if dialect == "openai-compatible" and images > max_images:
        raise err(f"At most {max_images} image(s) may be provided in one request.")


def _check_image_url(spec: Any, where: str, dialect: str, err: Callable[..., Rejected]) -> int:
    openai = dialect == "openai"
    if not isinstance(spec, dict) or not isinstance(spec.get("url"), str):
        raise (
            _openai_error(
                f"Missing required parameter: '{where}.image_url.url'.",
                f"{where}.image_url.url",
                "missing_required_parameter",
            )
            if openai
            else err(f"{where}.image_url.url is required")
        )
    extra = sorted(set(spec) - ({"url", "detail"} if dialect == "openai" else {"url"}))
    if dialect == "gemini" and extra:
        raise err(
            f"Invalid JSON payload received. Unknown name \"{extra[0]}\" at '{where}.image_url': Cannot find field."
        )
    if "detail" in spec and spec["detail"] not in ("auto", "low", "high", "original"):
        raise _openai_error(
            f"Invalid value: '{spec['detail']}'. Supported values are: 'auto', 'low', 'high', and 'original'.",
            f"{where}.image_url.detail",
            "invalid_value",
        )
    match = DATA_URL.match(spec["url"])
    if not match:
        raise (
            _openai_error(
                f"Invalid '{where}.image_url.url'. Expected a base64-encoded data URL with an image MIME type "
                "(e.g. 'data:image/png;base64,...').",
                f"{where}.image_url.url",
                "invalid_value",
            )
            if openai
            else err(f"{where}.image_url.url: expected a base64 data URL of a png, jpeg, webp or gif image")
        )

    def fail(message: str) -> Rejected:
        if openai:
            return _openai_error(
                "You uploaded an unsupported image. Please make sure your image is valid.", None, "invalid_image_format"
            )
        return err(message)

    raw, _, _ = _decode_image(match.group(2), fail, where)
    if openai and len(raw) > 20 * MB:
        raise _openai_error(f"{where}: image exceeds 20 MB.", f"{where}.image_url", "image_too_large")
    return len(raw)


# -- Anthropic rules --------------------------------------------------------------------------------


def check_messages(body: Any, headers: dict[str, str], api_key: str | None) -> None:
    """Raise :class:`Rejected` for what the Anthropic Messages API rejects."""
    key = headers.get("x-api-key")
    if key is None and api_key is not None:
        raise _anthropic_error("x-api-key header is required", "authentication_error", 401)
    if api_key is not None and key != api_key:
        raise _anthropic_error("invalid x-api-key", "authentication_error", 401)
    version = headers.get("anthropic-version")
    if version is None:
        raise _anthropic_error("anthropic-version: header is required")
    if version not in ANTHROPIC_VERSIONS:
        raise _anthropic_error(f'anthropic-version: "{version}" is not a valid version')
    if not isinstance(body, dict):
        raise _anthropic_error("There was an issue with your request body: invalid JSON")
    model = body.get("model")
    for name in body:
        if name in ANTHROPIC_SAMPLING and version != ANTHROPIC_CURRENT and _claude_takes_sampling(model):
            continue
        if name in ANTHROPIC_SAMPLING and version != ANTHROPIC_CURRENT:
            raise _anthropic_error(f"`{name}` is deprecated for this model.")
        if name not in ANTHROPIC_FIELDS:
            raise _anthropic_error(f"{name}: Extra inputs are not permitted")
    for name in ("model", "max_tokens", "messages"):
        if name not in body:
            raise _anthropic_error(f"{name}: Field required")
    if not isinstance(body["max_tokens"], int) or isinstance(body["max_tokens"], bool) or body["max_tokens"] < 1:
        raise _anthropic_error("max_tokens: Input should be greater than or equal to 1")
    if "temperature" in body:
        t = body["temperature"]
        if not isinstance(t, (int, float)) or isinstance(t, bool) or not 0 <= t <= 1:
            raise _anthropic_error("temperature: Input should be less than or equal to 1")
    if "temperature" in body and "top_p" in body:
        raise _anthropic_error(
            "`temperature` and `top_p` cannot both be specified for this model. Please use only one."
        )
    system = body.get("system")
    if not (system is None or isinstance(system, str)) and (
        not isinstance(system, list) or any(not isinstance(b, dict) or b.get("type") != "text" for b in system)
    ):
        raise _anthropic_error("system: Input should be a valid string or a list of text blocks")
    messages = body["messages"]
    if not isinstance(messages, list) or not messages:
        raise _anthropic_error("messages: at least one message is required")
    images: list[tuple[str, tuple[int, int]]] = []
    for i, message in enumerate(messages):
        role = message.get("role") if isinstance(message, dict) else None
        if role == "system":
            raise _anthropic_error(
                'messages: Unexpected role "system". The Messages API accepts a top-level `system` parameter, '
                'not "system" as an input message role.'
            )
        if role not in ("user", "assistant"):
            raise _anthropic_error(f"messages.{i}.role: Input should be 'user' or 'assistant'")
        if i == 0 and role != "user":
            raise _anthropic_error('messages: first message must use the "user" role')
        content = message.get("content")
        if isinstance(content, str):
            if not content:
                raise _anthropic_error(f"messages.{i}: all messages must have non-empty content")
            continue
        if not isinstance(content, list) or not content:
            raise _anthropic_error(f"messages.{i}: all messages must have non-empty content")
        for j, block in enumerate(content):
            where = f"messages.{i}.content.{j}"
            kind = block.get("type") if isinstance(block, dict) else None
            if kind == "text":
                if not isinstance(block.get("text"), str) or not block["text"]:
                    raise _anthropic_error("messages: text content blocks must be non-empty")
            elif kind == "image":
                images.append((where, _check_anthropic_image(block.get("source"), where)))
            else:
                raise _anthropic_error(
                    f"{where}.type: Input tag '{kind}' found using 'type' does not match any of the expected tags"
                )
    if len(images) > 100:
        raise _anthropic_error(f"messages: Too many images in request: {len(images)} > 100")
    cap = 2000 if len(images) > 20 else 8000
    for where, size in images:
        if max(size) > cap:
            which = "for many-image requests" if cap == 2000 else "allowed"
            raise _anthropic_error(
                f"{where}.image.source.base64.data: At least one of the image dimensions exceed max {which} size: {cap} pixels"
            )
    # last, the SDK's request type: whatever the documented rules above did not name
    found = problems(body, "anthropic", extra=ANTHROPIC_SAMPLING)
    if found:
        raise _anthropic_error(found[0])


def _claude_takes_sampling(model: Any) -> bool:
    match = CLAUDE_VERSION.match(model) if isinstance(model, str) else None
    return match is not None and (int(match.group(1)), int(match.group(2) or 0)) <= (4, 6)


def _check_anthropic_image(source: Any, where: str) -> tuple[int, int]:
    if not isinstance(source, dict) or source.get("type") not in ("base64", "url", "file"):
        raise _anthropic_error(
            f"{where}.image.source: Input tag found using 'type' does not match any of the expected tags: 'base64', 'url', 'file'"
        )
    if source["type"] != "base64":
        return (0, 0)
    media = source.get("media_type")
    if media not in ANTHROPIC_MEDIA:
        raise _anthropic_error(
            f"{where}.image.source.base64.media_type: Input should be 'image/jpeg', 'image/png', 'image/gif' or 'image/webp'"
        )
    data = source.get("data")
    if not isinstance(data, str):
        raise _anthropic_error(f"{where}.image.source.base64.data: Field required")
    if len(data) > 5 * MB:
        raise _anthropic_error(
            f"{where}.image.source.base64: image exceeds 5 MB maximum: {len(data)} bytes > {5 * MB} bytes"
        )
    _, actual, size = _decode_image(
        data, lambda m: _anthropic_error(f"{where}.image.source.base64.data: {m.split(': ', 1)[-1]}"), where
    )
    if actual != media:
        raise _anthropic_error(
            f"{where}.image.source.base64.data: The image was specified using the {media} media type, "
            f"but the image appears to be a {actual} image"
        )
    return size


# -- replies ------------------------------------------------------------------------------------------


def schema_reply(body: Any) -> str:
    """A reply that fits the request's JSON schema (ranking, answer or active step), for end-to-end runs.

    It reads only what a model would: the schema and the prompt text (candidate ids, options,
    executable actions); it answers with middling confidence so that searches run to their budget.
    """
    texts = _texts(body)
    schema = None
    try:
        schema = body["response_format"]["json_schema"]["schema"]
    except (KeyError, TypeError):
        system = body.get("system", "") if isinstance(body, dict) else ""
        messages = body.get("messages") if isinstance(body, dict) else None
        first = messages[0] if isinstance(messages, list) and messages else None
        if not system and isinstance(first, dict) and first.get("role") == "system":
            system = first.get("content", "")  # a chat body without json_schema states it here
        if isinstance(system, str) and "JSON schema" in system:
            try:
                schema = json.loads(system.rsplit("\n", 1)[-1])
            except json.JSONDecodeError:
                schema = None
    props = (schema or {}).get("properties", {})
    joined = "\n".join(texts)
    if "ranking" in props:
        ids = re.findall(r"^Candidate (\S+?):", joined, flags=re.M)
        return json.dumps({"ranking": ids[::-1], "reasoning": "later candidates look more informative"})
    if "selected" in props:  # a subset: the last and the first candidate offered
        ids = re.findall(r"^Candidate (\S+?):", joined, flags=re.M)
        return json.dumps({"selected": list(dict.fromkeys(ids[-1:] + ids[:1])), "reasoning": "the two ends"})
    options = re.findall(r"^Options: (.*)$", joined, flags=re.M)
    answer = options[0].split("; ")[0] if options else "unknown"
    reply: dict[str, Any] = {"answer": answer, "confidence": 0.5, "reasoning": "from the images"}
    if "action" in props:
        acts = re.findall(r"^Executable actions: (.*)$", joined, flags=re.M)
        reply["action"] = acts[0].split("; ")[0] if acts else "stop"
    return json.dumps(reply)


def _texts(body: Any) -> list[str]:
    out: list[str] = []
    for message in body.get("messages", []) if isinstance(body, dict) else []:
        content = message.get("content") if isinstance(message, dict) else None
        if isinstance(content, str):
            out.append(content)
        for part in content if isinstance(content, list) else []:
            if isinstance(part, dict) and part.get("type") == "text":
                out.append(str(part.get("text", "")))
    return out


def estimate_usage(body: Any) -> tuple[int, int]:
    """Rough token counts of a request: 4 characters a token, images by the providers' formulas."""
    chars = len(json.dumps(body.get("system", ""))) if isinstance(body, dict) else 0
    images = 0
    for message in body.get("messages", []) if isinstance(body, dict) else []:
        content = message.get("content")
        parts = content if isinstance(content, list) else [{"type": "text", "text": str(content)}]
        for part in parts:
            if part.get("type") == "text":
                chars += len(part.get("text", ""))
            elif part.get("type") in ("image", "image_url"):
                images += 1
    # a small render: OpenAI 85 + 170 per 512 px tile (one tile), Anthropic w*h/750 (about 100)
    return chars // 4 + 255 * images, 60


def openai_reply(
    content: str | None,
    *,
    model: str = "m",
    finish_reason: str = "stop",
    refusal: str | None = None,
    usage: tuple[int, int] | None = (120, 30),
) -> dict[str, Any]:
    """A Chat Completions reply built by the openai SDK's own response model (``ChatCompletion``),
    so its shape is the SDK's: refusals, content filters and truncation included."""
    data: dict[str, Any] = {
        "id": "chatcmpl-loopback",
        "object": "chat.completion",
        "created": int(time.time()),
        "model": model,
        "choices": [
            {
                "index": 0,
                "message": {"role": "assistant", "content": content, "refusal": refusal},
                "finish_reason": finish_reason,
            }
        ],
    }
    if usage is not None:
        data["usage"] = {"prompt_tokens": usage[0], "completion_tokens": usage[1], "total_tokens": sum(usage)}
    return ChatCompletion.model_validate(data).model_dump(mode="json", exclude_unset=True)


def anthropic_reply(
    content: list[dict[str, Any]],
    *,
    model: str = "m",
    stop_reason: str = "end_turn",
    usage: tuple[int, int] | None = (120, 30),
) -> dict[str, Any]:
    """A Messages reply built by the anthropic SDK's own response model (``Message``): text,
    thinking and tool-use blocks, refusals and truncation in the SDK's shape."""
    data: dict[str, Any] = {
        "id": "msg_loopback",
        "type": "message",
        "role": "assistant",
        "model": model,
        "content": content,
        "stop_reason": stop_reason,
        "stop_sequence": None,
        "usage": {"input_tokens": (usage or (0, 0))[0], "output_tokens": (usage or (0, 0))[1]},
    }
    dumped = Message.model_validate(data).model_dump(mode="json", exclude_unset=True)
    if usage is None:
        dumped.pop("usage")  # the SDK requires usage; a reply without it is the broken server's
    return dumped


@dataclass
class Scripted:
    status: int = 200
    body: Any = None  # dict -> JSON; str/bytes -> sent as is; None -> the default reply
    headers: dict[str, str] = field(default_factory=dict)
    delay: float = 0.0
    trickle: float = 0.0
    """Seconds between the body's 20 chunks: a reply that never stalls one read for long."""


@dataclass
class Arrival:
    time: float
    path: str
    headers: dict[str, str]
    body: Any
    status: int = 200
    rejected: Any = None
    """The error body the emulated service answered with, when it refused the request."""
    ignored: list[str] = field(default_factory=list)
    """Fields the service ignores (vLLM), for tests that want none."""
    billed: tuple[int, int] | None = None
    """The (input, output) tokens the default reply reported: what the emulated service bills."""


class LoopbackServer:
    """``with LoopbackServer() as server: server.url``; script with ``server.script(...)``."""

    def __init__(
        self,
        latency: float = 0.0,
        reply_text: str = '{"answer": "pencil", "confidence": 0.9, "reasoning": "ok"}',
        responder: Callable[[Any], str] | None = None,
        dialect: str | None = None,
        api_key: str | None = None,
        usage: tuple[int, int] | None = (120, 30),
        max_images: int = 16,
    ) -> None:
        """``api_key``: the key the service accepts (``None``: any, as vLLM without ``--api-key``);
        ``usage``: the usage every reply reports (``None``: estimated from the request);
        ``max_images``: vLLM's ``--limit-mm-per-prompt`` (deploy/vllm.md sets 16)."""
        if dialect is not None and dialect not in DIALECTS:
            raise ValueError(f"unknown dialect {dialect!r} (choose from {DIALECTS})")
        self.latency = latency
        self.reply_text = reply_text
        self.responder = responder
        self.dialect = dialect
        self.api_key = api_key
        self.usage = usage
        self.max_images = max_images
        self.queue: deque[Scripted] = deque()
        self.arrivals: list[Arrival] = []
        self.lock = threading.Lock()
        server = self

        class Handler(BaseHTTPRequestHandler):
            protocol_version = "HTTP/1.1"

            def log_message(self, *args: object) -> None:  # quiet
                pass

            def do_POST(self) -> None:
                length = int(self.headers.get("content-length", 0))
                raw = self.rfile.read(length)
                try:
                    body = json.loads(raw)
                except json.JSONDecodeError:
                    body = raw.decode(errors="replace")
                headers = {k.lower(): v for k, v in self.headers.items()}
                arrival = Arrival(time.time(), self.path, dict(self.headers), body)
                try:
                    arrival.ignored = server.check(self.path, body, headers, len(raw))
                except Rejected as exc:
                    arrival.status, arrival.rejected = exc.status, exc.body
                with server.lock:
                    server.arrivals.append(arrival)
                    scripted = Scripted(arrival.status, arrival.rejected) if arrival.rejected is not None else None
                    if scripted is None:
                        scripted = server.queue.popleft() if server.queue else Scripted()
                time.sleep(scripted.delay or server.latency)
                if scripted.body is None:
                    arrival.billed = server.billed(body)
                payload = scripted.body if scripted.body is not None else server.default_reply(self.path, body)
                data = (
                    payload
                    if isinstance(payload, bytes)
                    else (payload.encode() if isinstance(payload, str) else json.dumps(payload).encode())
                )
                try:
                    self.send_response(scripted.status)
                    self.send_header("content-type", "application/json")
                    self.send_header("content-length", str(len(data)))
                    for k, v in scripted.headers.items():
                        self.send_header(k, v)
                    self.end_headers()
                    if scripted.trickle:
                        step = max(1, len(data) // 20)
                        for i in range(0, len(data), step):
                            self.wfile.write(data[i : i + step])
                            self.wfile.flush()
                            time.sleep(scripted.trickle)
                    else:
                        self.wfile.write(data)
                except (BrokenPipeError, ConnectionResetError):  # the client gave up (timeout)
                    pass

        self.httpd = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        self.httpd.daemon_threads = True
        self.thread = threading.Thread(target=self.httpd.serve_forever, daemon=True)

    def check(self, path: str, body: Any, headers: dict[str, str], size: int = 0) -> list[str]:
        """The emulated service's rules for one request of ``size`` bytes: raise :class:`Rejected`,
        or return ignored fields."""
        dialect = self.dialect or ("anthropic" if path.endswith("/messages") else "openai-compatible")
        wanted = "/v1/messages" if dialect == "anthropic" else "/v1/chat/completions"
        if path != wanted:
            raise Rejected(404, {"error": {"message": f"Not found: {path}", "type": "not_found_error"}})
        if dialect == "anthropic" and size > 32 * MB:  # answered by Cloudflare before the API
            raise _anthropic_error("Request exceeds the maximum allowed number of bytes.", "request_too_large", 413)
        if dialect == "anthropic":
            check_messages(body, headers, self.api_key)
            return []
        return check_chat(body, headers, dialect, self.api_key, self.max_images)

    @property
    def rejected(self) -> list[Arrival]:
        """The requests the emulated service refused."""
        with self.lock:
            return [a for a in self.arrivals if a.rejected is not None]

    def billed(self, body: Any) -> tuple[int, int]:
        """The usage a default reply to ``body`` reports."""
        return self.usage if self.usage is not None else estimate_usage(body)

    def default_reply(self, path: str, body: Any = None) -> dict[str, Any]:
        text = self.responder(body) if self.responder is not None else self.reply_text
        inp, out = self.billed(body)
        model = body.get("model", "") if isinstance(body, dict) else ""
        if path.endswith("/messages"):
            return anthropic_reply([{"type": "text", "text": text}], model=model, usage=(inp, out))
        return openai_reply(text, model=model, usage=(inp, out))

    def script(self, *responses: Scripted) -> None:
        with self.lock:
            self.queue.extend(responses)

    @property
    def url(self) -> str:
        return f"http://127.0.0.1:{self.httpd.server_address[1]}/v1"

    def __enter__(self) -> LoopbackServer:
        self.thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.httpd.shutdown()
        self.httpd.server_close()
