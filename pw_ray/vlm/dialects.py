"""What each service accepts in a request, per model family.

Every rule here comes from the service's own reference; docs/vlm.md says which rule comes from
where. Options a model would reject are refused before the first call (a ``ConfigError`` naming
the provider key to change), images over a documented limit before the request is sent.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Any

from pw_ray.config import ANTHROPIC_API_VERSION, ProviderConfig
from pw_ray.errors import ConfigError

#: OpenAI's reasoning models: the GPT-5 family and the o-series (o1, o3, o4-mini, ...). They take
#: ``max_completion_tokens`` only, and only the default temperature.
OPENAI_REASONING = re.compile(r"^(o\d|gpt-5)")
#: ``reasoning_effort`` values Gemini's OpenAI endpoint accepts ("Valid values are: high, low,
#: medium, none"); Gemini 2.5 Pro cannot turn thinking off.
GEMINI_EFFORTS = ("none", "low", "medium", "high")
#: Gemini models that cannot turn thinking off: the Pro models and Gemini 3.8 Flash (Gemini's
#: thinking guide: no minimal level on 3.8 Flash or 3.1 Pro).
GEMINI_ALWAYS_THINKING = re.compile(r"pro|^gemini-3\.8-flash")
#: Anthropic's accepted image media types (anthropic-sdk-python, Base64ImageSourceParam).
ANTHROPIC_MEDIA_TYPES = ("image/jpeg", "image/png", "image/gif", "image/webp")


@dataclass(frozen=True)
class Limits:
    """Documented per-request limits of a service (``None``: not documented / server-set)."""

    max_images: int | None = None
    max_image_bytes: int | None = None
    """Per image, as the service measures it (Anthropic: the base64 text; others: the file)."""
    max_total_bytes: int | None = None
    """All images of one request together (file bytes)."""
    max_side_px: int | None = None
    many_images: int | None = None
    """Above this many images per request, ``many_side_px`` replaces ``max_side_px``."""
    many_side_px: int | None = None
    max_request_bytes: int | None = None
    """The whole JSON body."""


MB = 1024 * 1024
LIMITS: dict[str, Limits] = {
    # platform.openai.com/docs/guides/images-vision, "Image input requirements"
    "openai": Limits(max_images=500, max_image_bytes=20 * MB, max_total_bytes=50 * MB),
    # ai.google.dev/gemini-api/docs/image-understanding: 3,600 images a request, inline data up to
    # a 20 MB request
    "gemini": Limits(max_images=3600, max_total_bytes=20 * MB, max_request_bytes=20 * MB),
    # platform.claude.com/docs/en/build-with-claude/vision, "General limits"; the API overview,
    # "Request size limits": 32 MB for the Messages API (a 413 request_too_large from Cloudflare)
    "anthropic": Limits(
        max_images=100,
        max_image_bytes=5 * MB,
        max_side_px=8000,
        many_images=20,
        many_side_px=2000,
        max_request_bytes=32 * MB,
    ),
    # vLLM: the server's --limit-mm-per-prompt decides (deploy/vllm.md sets it)
    "openai-compatible": Limits(),
    # Zhipu's BigModel API documents no per-request image limits for GLM-4.5V
    "zhipu": Limits(),
}

#: Under the current ``anthropic-version`` no model takes ``temperature`` or ``top_p``.
ANTHROPIC_VERSION = ANTHROPIC_API_VERSION
#: The first Anthropic models that refuse sampling parameters under any API version: those after
#: Claude Opus 4.6 (Opus 4.7 and 4.8 answer 400 to ``temperature``; reports in docs/vlm.md).
ANTHROPIC_LAST_SAMPLING = (4, 6)
_CLAUDE_VERSION = re.compile(r"^claude-[a-z]+-(\d+)(?:-(\d))?(?:-\d{8})?$")

#: Provider-specific request fields a preset may add (``provider.extra_body``), per dialect, each
#: documented by its service (docs/vlm.md). Fields pw_ray itself sets are never among them.
EXTRA_FIELDS: dict[str, frozenset[str]] = {
    # openai-python completion_create_params.py: fields pw_ray does not set itself
    "openai": frozenset({"service_tier", "verbosity", "seed", "store", "metadata", "safety_identifier", "user"}),
    # ai.google.dev/gemini-api/docs/openai: Gemini's own options go in a nested extra_body
    "gemini": frozenset({"extra_body", "seed", "top_p", "stop"}),
    # docs.vllm.ai, OpenAI-Compatible Server, "Extra Parameters" (sampling and chat template)
    "openai-compatible": frozenset(
        {"top_p", "top_k", "min_p", "repetition_penalty", "seed", "min_tokens", "chat_template_kwargs"}
    ),
    # docs.bigmodel.cn, chat completions: thinking.type enabled | disabled, sampling switches
    "zhipu": frozenset({"thinking", "top_p", "do_sample", "user_id", "request_id"}),
    # anthropic-sdk-python message_create_params.py
    "anthropic": frozenset({"thinking", "service_tier", "metadata", "inference_geo"}),
}


def is_openai_reasoning(model: str) -> bool:
    return bool(OPENAI_REASONING.match(model))


def anthropic_takes_sampling(model: str, version: str) -> bool:
    """Whether an Anthropic model accepts ``temperature`` under ``anthropic-version`` ``version``:
    not under the current version, not on models after Claude 4.6, and not on ids it cannot read."""
    if version >= ANTHROPIC_VERSION:
        return False
    match = _CLAUDE_VERSION.match(model)
    if match is None:
        return False
    return (int(match.group(1)), int(match.group(2) or 0)) <= ANTHROPIC_LAST_SAMPLING


def check_options(cfg: ProviderConfig, model: str) -> None:
    """Refuse request options that the service rejects for ``model`` (before any call)."""
    dialect = cfg.effective_dialect
    where = f"provider {cfg.name!r}, model {model!r}"
    _check_sampling(cfg, model, where, "provider.temperature", cfg.temperature, None)
    if model == cfg.answer_model and (cfg.policy_temperature is not None or cfg.policy_top_p is not None):
        # the Active policy asks the answer model; its temperature falls back to the provider's
        temperature = cfg.policy_temperature if cfg.policy_temperature is not None else cfg.temperature
        name = "provider.policy_temperature" if cfg.policy_temperature is not None else "provider.temperature"
        _check_sampling(cfg, model, where, name, temperature, cfg.policy_top_p)
    if dialect == "openai":
        if not is_openai_reasoning(model) and cfg.reasoning_effort is not None:
            raise ConfigError(
                f"{where}: provider.reasoning_effort is set, but {model!r} is not a reasoning model and OpenAI "
                "rejects the argument for it; remove provider.reasoning_effort"
            )
    elif dialect == "gemini" and cfg.reasoning_effort is not None:
        if cfg.reasoning_effort not in GEMINI_EFFORTS:
            raise ConfigError(
                f"{where}: provider.reasoning_effort = {cfg.reasoning_effort!r}; Gemini's OpenAI endpoint "
                f"accepts {', '.join(GEMINI_EFFORTS)}"
            )
        if cfg.reasoning_effort == "none" and GEMINI_ALWAYS_THINKING.search(model):
            raise ConfigError(f"{where}: this Gemini model cannot turn thinking off (reasoning_effort 'none')")
    elif dialect == "anthropic" and cfg.reasoning_effort is not None:
        raise ConfigError(f"{where}: the Anthropic Messages API has no reasoning_effort; remove it")
    elif dialect == "zhipu" and cfg.reasoning_effort is not None:
        raise ConfigError(f"{where}: Zhipu's API has no reasoning_effort; use provider.extra_body.thinking")
    check_extra_body(cfg)
    limit = LIMITS[dialect].max_images
    if limit is not None and cfg.max_images_per_request > limit:
        raise ConfigError(
            f"provider {cfg.name!r}: provider.max_images_per_request = {cfg.max_images_per_request}, but "
            f"{dialect} accepts at most {limit} images per request"
        )


def _check_sampling(
    cfg: ProviderConfig, model: str, where: str, name: str, temperature: float | None, top_p: float | None
) -> None:
    """Refuse a call's sampling where ``model``'s service rejects it; ``name`` is the setting
    the temperature comes from (``provider.temperature`` or ``provider.policy_temperature``)."""
    dialect = cfg.effective_dialect
    if dialect == "openai" and is_openai_reasoning(model):
        if temperature is not None and temperature != 1.0:
            raise ConfigError(
                f"{where}: {name} = {temperature:g}, but OpenAI reasoning models (GPT-5 "
                f"family, o-series) accept only the default temperature (1); remove {name}"
            )
        if top_p is not None and top_p != 1.0:
            raise ConfigError(
                f"{where}: provider.policy_top_p = {top_p:g}, but OpenAI reasoning models (GPT-5 family, "
                "o-series) accept only the default top_p (1); remove provider.policy_top_p"
            )
    elif dialect == "anthropic":
        for setting, value in ((name, temperature), ("provider.policy_top_p", top_p)):
            if value is not None and not anthropic_takes_sampling(model, cfg.anthropic_version):
                raise ConfigError(
                    f"{where}: {setting} is set, but under anthropic-version {cfg.anthropic_version} this "
                    f"model accepts no sampling parameters (the API answers 400); remove {setting}"
                )
        if temperature is not None and temperature > 1.0:
            raise ConfigError(f"{where}: {name} = {temperature:g}; Anthropic accepts 0 to 1")
        if temperature is not None and top_p is not None:
            raise ConfigError(
                f"{where}: {name} and provider.policy_top_p are both set, but Anthropic takes one of "
                "temperature and top_p, not both; remove one"
            )
    elif dialect == "zhipu" and temperature is not None and not 0.0 < temperature <= 1.0:
        raise ConfigError(f"{where}: {name} = {temperature:g}; Zhipu accepts (0, 1]")


def check_extra_body(cfg: ProviderConfig) -> None:
    """Refuse ``provider.extra_body`` fields the dialect's service does not document."""
    dialect = cfg.effective_dialect
    known = EXTRA_FIELDS[dialect]
    for key, value in cfg.extra_body.items():
        if key not in known:
            raise ConfigError(
                f"provider {cfg.name!r}: provider.extra_body.{key} is not a documented {dialect} request field "
                f"pw_ray leaves to presets (accepted: {', '.join(sorted(known))})"
            )
        if (
            dialect == "zhipu"
            and key == "thinking"
            and (not isinstance(value, dict) or set(value) != {"type"} or value["type"] not in ("enabled", "disabled"))
        ):
            raise ConfigError(
                f"provider {cfg.name!r}: provider.extra_body.thinking must be {{type: enabled}} or {{type: disabled}}"
            )


def check_strict_schema(schema: dict[str, Any], name: str) -> None:
    """OpenAI strict structured outputs: every object forbids extra keys and requires every property."""

    def walk(node: Any, path: str) -> None:
        if not isinstance(node, dict):
            return
        if node.get("type") == "object":
            props = node.get("properties", {})
            if node.get("additionalProperties") is not False:
                raise ConfigError(
                    f"schema {name!r} at {path or '<root>'}: strict mode needs additionalProperties: false"
                )
            missing = sorted(set(props) - set(node.get("required", [])))
            if missing:
                raise ConfigError(
                    f"schema {name!r} at {path or '<root>'}: strict mode needs every property required, not {missing}"
                )
            for key, sub in props.items():
                walk(sub, f"{path}.{key}" if path else key)
        if "items" in node:
            walk(node["items"], f"{path}[]")
        for key in ("anyOf", "$defs"):
            subs = node.get(key)
            for i, sub in enumerate(subs.values() if isinstance(subs, dict) else subs or []):
                walk(sub, f"{path}.{key}[{i}]")

    if schema.get("type") != "object":
        raise ConfigError(f"schema {name!r}: the root of a strict schema must be an object")
    walk(schema, "")
