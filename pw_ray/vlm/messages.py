"""Provider-neutral requests and replies, and their OpenAI / Anthropic wire formats."""

from __future__ import annotations

import base64
import json
import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from pw_ray.config import ProviderConfig
from pw_ray.errors import TaskError, VLMRequestError, VLMResponseError
from pw_ray.vlm.dialects import ANTHROPIC_MEDIA_TYPES, LIMITS, check_options, check_strict_schema

if TYPE_CHECKING:
    from pw_ray.tasks.records import TaskRecord
    from pw_ray.world.observation import EncodedImage

#: Rough image cost for estimates before the call (tokens per image at default detail).
IMAGE_TOKENS = 800


@dataclass(frozen=True)
class Image:
    """An encoded image with the label the prompt refers to it by."""

    label: str
    data: bytes
    mime: str = "image/png"


@dataclass(frozen=True)
class Prompt:
    """One call: a system text, user parts (text and images in order), an optional JSON schema."""

    system: str
    parts: tuple[str | Image, ...]
    schema: dict[str, Any] | None = None
    schema_name: str = "reply"
    policy: bool = False
    """An Active policy call: sampled with ``provider.policy_temperature`` / ``policy_top_p``."""

    @property
    def images(self) -> int:
        return sum(isinstance(p, Image) for p in self.parts)

    def estimated_tokens(self, max_tokens: int) -> int:
        """Input estimate (4 characters a token, a flat cost per image) plus the output limit."""
        chars = len(self.system) + sum(len(p) for p in self.parts if isinstance(p, str))
        if self.schema:
            chars += len(json.dumps(self.schema))
        return chars // 4 + IMAGE_TOKENS * self.images + max_tokens


@dataclass(frozen=True)
class Usage:
    input_tokens: int = 0
    output_tokens: int = 0

    def __add__(self, other: Usage) -> Usage:
        return Usage(self.input_tokens + other.input_tokens, self.output_tokens + other.output_tokens)


@dataclass(frozen=True)
class Reply:
    """A model reply and what the call cost."""

    text: str
    usage: Usage
    model: str
    latency_s: float = 0.0
    limiter_wait_s: float = 0.0
    """Of ``latency_s``, seconds spent waiting for the rate limiter (every attempt)."""
    retries: int = 0
    rate_limited: int = 0
    """429 responses seen (and waited out) for this call."""
    images: int = 0
    cost: float | None = None
    """Dollars, from ``provider.prices``; ``None`` when the model has no price (unknown, not free)."""
    unreadable: str = ""
    """Why the server's 200 replies could not be used, when no attempt could (then ``text`` is
    empty and the call counts as an abstention); empty for a usable reply."""
    unusable: int = 0
    """Attempts the provider answered (and billed, where it said so) whose content could not be
    used: unreadable, cut off or refused. Their tokens are in ``usage``."""
    meta: dict[str, Any] = field(default_factory=dict)


def _b64(data: bytes) -> str:
    return base64.b64encode(data).decode()


def _image_problem(data: bytes, mime: str, dialect: str, many: bool) -> str | None:
    """Why ``dialect`` refuses this image on its own (media type, size, side), ``None`` when it
    does not; ``many``: in a request of more images than the service's ``many_images``."""
    limits = LIMITS[dialect]
    if dialect == "anthropic" and mime not in ANTHROPIC_MEDIA_TYPES:
        return f"is {mime}; Anthropic accepts {ANTHROPIC_MEDIA_TYPES}"
    # Anthropic measures the base64 text, the others the file
    size = len(_b64(data)) if dialect == "anthropic" else len(data)
    if limits.max_image_bytes is not None and size > limits.max_image_bytes:
        return f"is {size} bytes; {dialect} accepts {limits.max_image_bytes} per image"
    side = max(image_size(data))
    cap = limits.many_side_px if many else limits.max_side_px
    if cap is not None and side > cap:
        return f"is {side} px on a side; {dialect} accepts {cap} here"
    return None


def check_images(prompt: Prompt, cfg: ProviderConfig) -> None:
    """Refuse, before sending, a prompt whose images break the service's documented limits."""
    dialect = cfg.effective_dialect
    limits = LIMITS[dialect]
    images = [p for p in prompt.parts if isinstance(p, Image)]
    where = f"provider {cfg.name!r}"
    if limits.max_images is not None and len(images) > limits.max_images:
        raise VLMRequestError(f"{where}: {len(images)} images in one request; {dialect} accepts {limits.max_images}")
    many = limits.many_images is not None and len(images) > limits.many_images
    for image in images:
        problem = _image_problem(image.data, image.mime, dialect, many)
        if problem is not None:
            raise VLMRequestError(f"{where}: image {image.label!r} {problem}")
    total = sum(len(image.data) for image in images)
    if limits.max_total_bytes is not None and total > limits.max_total_bytes:
        raise VLMRequestError(
            f"{where}: {total} image bytes in one request; {dialect} accepts {limits.max_total_bytes}"
        )


def check_references(task: TaskRecord, references: Sequence[EncodedImage], cfg: ProviderConfig) -> None:
    """Refuse, before the question starts, a reference image the provider refuses on its own.

    Every prompt carries the references, so such an image would fail the question's first model
    call, after its first simulator work. Judged for the largest request the provider section
    allows (``max_images_per_request``): Anthropic's smaller side limit for requests of many
    images would otherwise fail the question only once its route grew.
    """
    dialect = cfg.effective_dialect
    limits = LIMITS[dialect]
    many = limits.many_images is not None and cfg.max_images_per_request > limits.many_images
    names = task.mujoco.reference_images if task.mujoco is not None else ()
    for index, (name, image) in enumerate(zip(names, references, strict=True)):
        problem = _image_problem(image.data, image.media_type, dialect, many)
        if problem is not None:
            raise TaskError(
                f"record {task.id}: metadata.mujoco.reference_images[{index}] {name!r} {problem} "
                f"(provider {cfg.name!r}); store it smaller"
            )


def image_size(data: bytes) -> tuple[int, int]:
    """(width, height) from a PNG or JPEG header, (0, 0) when neither (the server then decides)."""
    if data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) >= 24:
        return int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")
    i = 2
    while data[:2] == b"\xff\xd8" and i + 9 < len(data):
        if data[i] != 0xFF:
            break
        marker, length = data[i + 1], int.from_bytes(data[i + 2 : i + 4], "big")
        if 0xC0 <= marker <= 0xCF and marker not in (0xC4, 0xC8, 0xCC):
            return int.from_bytes(data[i + 7 : i + 9], "big"), int.from_bytes(data[i + 5 : i + 7], "big")
        i += 2 + length
    return 0, 0


def openai_body(prompt: Prompt, model: str, cfg: ProviderConfig) -> dict[str, Any]:
    """Chat Completions for OpenAI, Gemini's OpenAI endpoint, vLLM and SGLang (rules: dialects.py)."""
    dialect = cfg.effective_dialect
    check_options(cfg, model)
    check_images(prompt, cfg)
    content: list[dict[str, Any]] = []
    for part in prompt.parts:
        if isinstance(part, Image):
            content.append({"type": "text", "text": f"[{part.label}]"})
            image_url: dict[str, Any] = {"url": f"data:{part.mime};base64,{_b64(part.data)}"}
            if dialect == "openai":  # vLLM and Gemini do not document `detail`
                image_url["detail"] = cfg.image_detail
            content.append({"type": "image_url", "image_url": image_url})
        elif part:
            content.append({"type": "text", "text": part})
    # the schema travels in the request only as json_schema; otherwise the system prompt states it
    enforced = prompt.schema is not None and cfg.structured_output and dialect != "zhipu"
    system = prompt.system if enforced else _with_schema(prompt)
    body: dict[str, Any] = {
        "model": model,
        "messages": [{"role": "system", "content": system}, {"role": "user", "content": content}],
        # OpenAI deprecated max_tokens, and its reasoning models reject it; vLLM and Gemini document max_tokens
        ("max_completion_tokens" if dialect == "openai" else "max_tokens"): cfg.max_tokens,
    }
    body.update(sampling(prompt, cfg))
    if cfg.reasoning_effort is not None:
        body["reasoning_effort"] = cfg.reasoning_effort
    if prompt.schema is not None and cfg.structured_output:
        if dialect == "zhipu":  # GLM's response_format takes json_object only: the shape is in the prompt
            body["response_format"] = {"type": "json_object"}
        else:
            check_strict_schema(prompt.schema, prompt.schema_name)
            body["response_format"] = {
                "type": "json_schema",
                "json_schema": {"name": prompt.schema_name, "schema": prompt.schema, "strict": True},
            }
    return {**body, **cfg.extra_body}


def sampling(prompt: Prompt, cfg: ProviderConfig) -> dict[str, float]:
    """The call's sampling fields: ``provider.temperature``, or on an Active policy call its own
    ``policy_temperature`` (where set) and ``policy_top_p``; unset ones are not sent."""
    temperature = cfg.policy_temperature if prompt.policy and cfg.policy_temperature is not None else cfg.temperature
    out = {} if temperature is None else {"temperature": temperature}
    if prompt.policy and cfg.policy_top_p is not None:
        out["top_p"] = cfg.policy_top_p
    return out


def _with_schema(prompt: Prompt) -> str:
    """The system prompt, stating the reply's JSON schema when the prompt has one."""
    if prompt.schema is None:
        return prompt.system
    return (
        prompt.system
        + "\n\nReply with one JSON object that follows this JSON schema, and nothing else:\n"
        + json.dumps(prompt.schema)
    )


def anthropic_body(prompt: Prompt, model: str, cfg: ProviderConfig) -> dict[str, Any]:
    """Anthropic Messages: top-level ``system``, required ``max_tokens``, base64 image blocks.

    The text before the first image (the question) goes after the images: Anthropic's vision
    guide recommends images before text; each image keeps its label right before it.
    """
    check_options(cfg, model)
    check_images(prompt, cfg)
    blocks: list[dict[str, Any]] = []
    lead: list[dict[str, Any]] = []
    for part in prompt.parts:
        if isinstance(part, Image):
            blocks.append({"type": "text", "text": f"[{part.label}]"})
            source = {"type": "base64", "media_type": part.mime, "data": _b64(part.data)}
            blocks.append({"type": "image", "source": source})
        elif part:  # Anthropic rejects empty text blocks
            (blocks if blocks else lead).append({"type": "text", "text": part})
    if lead and blocks:
        last_image = max(i for i, b in enumerate(blocks) if b["type"] == "image")
        blocks = blocks[: last_image + 1] + lead + blocks[last_image + 1 :]
    elif lead:
        blocks = lead
    body: dict[str, Any] = {
        "model": model,
        "max_tokens": cfg.max_tokens,
        "system": _with_schema(prompt),
        "messages": [{"role": "user", "content": blocks}],
    }
    body.update(sampling(prompt, cfg))  # the preflight refused it for models that do not take it
    return {**body, **cfg.extra_body}


@dataclass(frozen=True)
class Envelope:
    """What a 2xx reply says, read before its content is judged: the bill comes first."""

    usage: Usage | None
    """Tokens billed, ``None`` when the reply carries no usage object."""
    text: str = ""
    refusal: str = ""
    """The provider's refusal or content-filter reason: deterministic, so never retried."""
    truncated: bool = False
    """Cut off at the output limit (``finish_reason: length``, ``stop_reason: max_tokens``)."""
    problem: str = ""
    """Why the text cannot be used; empty when it can."""


def read_openai(data: Any) -> Envelope:
    """A Chat Completions reply: usage, then the first choice's text, refusal or cut-off."""
    usage = _usage(data, "prompt_tokens", "completion_tokens")
    try:
        choice = data["choices"][0]
        message = choice["message"]
    except (KeyError, IndexError, TypeError):
        return Envelope(usage, problem=f"reply has no choices[0].message.content: {_short(data)}")
    reason = choice.get("finish_reason") if isinstance(choice, dict) else None
    refusal = message.get("refusal") if isinstance(message, dict) else None
    if isinstance(refusal, str) and refusal.strip():
        return Envelope(usage, refusal=f"message.refusal: {_short(refusal)}")
    if reason == "content_filter":
        return Envelope(
            usage, refusal="finish_reason 'content_filter': the provider's content filter withheld the reply"
        )
    text = message.get("content") if isinstance(message, dict) else None
    if reason == "length":
        return Envelope(
            usage,
            truncated=True,
            problem="cut off at the output limit (finish_reason 'length': raise provider.max_tokens)",
        )
    if not isinstance(text, str) or not text.strip():
        return Envelope(usage, problem=f"reply has no message content: {_short(data)}")
    return Envelope(usage, text)


def read_anthropic(data: Any) -> Envelope:
    """A Messages reply: usage, then its text blocks (thinking and tool-use blocks are not text)."""
    usage = _usage(data, "input_tokens", "output_tokens")
    try:
        blocks = data["content"]
        text = "".join(b.get("text", "") for b in blocks if b.get("type") == "text")
    except (KeyError, TypeError, AttributeError):
        return Envelope(usage, problem=f"reply has no content blocks: {_short(data)}")
    stop = data.get("stop_reason")
    if stop == "refusal":
        said = f": {_short(text.strip())}" if text.strip() else ""
        return Envelope(usage, refusal=f"stop_reason 'refusal'{said}")
    if stop == "max_tokens":
        return Envelope(
            usage,
            truncated=True,
            problem="cut off at the output limit (stop_reason 'max_tokens': raise provider.max_tokens)",
        )
    if not text.strip():
        kinds = sorted({str(b.get("type")) for b in blocks if isinstance(b, dict)})
        return Envelope(usage, problem=f"reply has no text content (blocks: {kinds}): {_short(data)}")
    return Envelope(usage, text)


def _usage(data: Any, inp: str, out: str) -> Usage | None:
    usage = data.get("usage") if isinstance(data, dict) else None
    if not isinstance(usage, dict):
        return None
    try:
        return Usage(int(usage.get(inp, 0) or 0), int(usage.get(out, 0) or 0))
    except (TypeError, ValueError):
        return None


def extract_json(text: str) -> Any:
    """The JSON object in a reply: the whole text, a fenced block, or the first balanced {...}."""
    candidates = [text.strip()]
    candidates += re.findall(r"```(?:json)?\s*(.*?)```", text, flags=re.S)
    start = text.find("{")
    while start >= 0:
        depth = 0
        in_string = escaped = False
        for i in range(start, len(text)):
            ch = text[i]
            if in_string:
                if escaped:
                    escaped = False
                elif ch == "\\":
                    escaped = True
                elif ch == '"':
                    in_string = False
                continue
            if ch == '"':
                in_string = True
            elif ch == "{":
                depth += 1
            elif ch == "}":
                depth -= 1
                if depth == 0:
                    candidates.append(text[start : i + 1])
                    break
        start = text.find("{", start + 1)
    for candidate in candidates:
        try:
            value = json.loads(candidate)
        except (json.JSONDecodeError, ValueError):
            continue
        if isinstance(value, dict):
            return value
    raise VLMResponseError(f"no JSON object in the reply: {text[:200]!r}")


def _short(data: Any) -> str:
    return json.dumps(data)[:200] if not isinstance(data, str) else data[:200]
