"""``pw-ray providers check``: one minimal request per model of a preset, before a paid run.

Each distinct model of a preset (verifier, answer) is sent one request through the real client
(:class:`~pw_ray.vlm.client.VLMClient`, so with the preset's own request options and headers):
an 8x8 image in the preset's image format, a one-line question, a small strict JSON schema
(``response_format`` where the preset uses structured output, as the run's requests do) and a
1-token output limit. **Accepted** means an HTTP 2xx reply of the API's shape: the request,
shaped as the run shapes it, passed the provider's checks. A 1-token reply is usually cut short
(OpenAI reasoning models spend it on reasoning and return no text with ``finish_reason:
length``); that is still accepted, and the line shows the finish reason. Nothing is retried
except one 429, after the delay the server asks for: a check must not pay twice.
"""

from __future__ import annotations

import asyncio
import os
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Literal

import httpx
import numpy as np

from pw_ray.config import OFFLINE, ProviderConfig, RunConfig, validate
from pw_ray.errors import ConfigError, PwRayError, VLMRetryError, one_line
from pw_ray.vlm import retry
from pw_ray.vlm.client import VLMClient
from pw_ray.vlm.messages import Image, Prompt
from pw_ray.vlm.presets import load_preset, preflight, preset_names, resolve_provider
from pw_ray.world.imaging import encode_jpeg, encode_png

#: Every dialect accepts an output limit of 1 (OpenAI, Anthropic, Gemini and vLLM document >= 1).
MAX_TOKENS = 1
#: The longest 429 delay the check waits out (once) before it reports the 429 instead.
MAX_WAIT_S = 20.0
QUESTION = "What colour is this image? Answer in one word."
#: A strict schema, so that the request carries ``response_format`` as the run's requests do.
SCHEMA: dict[str, Any] = {
    "type": "object",
    "properties": {"answer": {"type": "string"}},
    "required": ["answer"],
    "additionalProperties": False,
}

Verdict = Literal["accepted", "rejected", "failed", "skipped", "not checked"]


@dataclass(frozen=True)
class Outcome:
    """One line of the check: a model's verdict, or a preset's when none of its models was sent anything."""

    preset: str
    verdict: Verdict
    detail: str
    model: str = ""
    roles: str = ""

    def line(self) -> str:
        who = f"{self.preset} {self.model} ({self.roles})" if self.model else self.preset
        return f"{who}: {self.verdict}: {self.detail}"


def exit_status(outcomes: list[Outcome]) -> int:
    """1 when a provider refused a request or never answered; else 2 when a preset could not be
    checked (a config error) or none was; else 0. Presets skipped for an unset key fail nothing."""
    verdicts = {o.verdict for o in outcomes}
    if verdicts & {"rejected", "failed"}:
        return 1
    if "not checked" in verdicts or "accepted" not in verdicts:
        return 2
    return 0


def targets(preset: str | None, config: RunConfig | None) -> list[str]:
    """What to check: the preset named, else the model backends ``config`` runs, else every shipped preset."""
    if preset:
        return [preset]
    if config is None:
        return preset_names()
    found = [name for name in config.agent_backends() if name != OFFLINE]
    if not found:
        raise ConfigError("the run config uses only offline agents, which send no requests: name a PRESET to check")
    return found


def run(preset: str | None, config: RunConfig | None, base_url: str | None, echo: Callable[[str], None]) -> int:
    """Check, ``echo`` one line per model as each preset finishes, return the exit status."""
    # checking every shipped preset: one without its key is not the user's, not a failure
    skip_unset_key = preset is None and config is None
    outcomes: list[Outcome] = []
    for name in targets(preset, config):
        for outcome in check_preset(name, config, base_url, skip_unset_key):
            echo(outcome.line())
            outcomes.append(outcome)
    return exit_status(outcomes)


def check_preset(
    name: str, config: RunConfig | None = None, base_url: str | None = None, skip_unset_key: bool = False
) -> list[Outcome]:
    """The preflight, then (when it passes) one request per distinct model of preset ``name``."""
    try:
        provider = resolve_provider(config or RunConfig(), name)
        if base_url:
            provider = validate(ProviderConfig, {**provider.model_dump(), "base_url": base_url}, "--base-url")
    except ConfigError as exc:
        return [Outcome(name, "not checked", one_line(exc))]
    try:
        preflight(provider, name)
    except ConfigError as exc:
        env = provider.api_key_env
        unset = bool(env) and not os.environ.get(env)
        return [Outcome(name, "skipped" if skip_unset_key and unset else "not checked", one_line(exc))]
    return asyncio.run(_check_provider(name, provider))


def describe(name: str) -> str:
    """One line about a shipped preset: dialect, models, URL, and whether its key is set (never the key)."""
    p = load_preset(name)
    models = (
        p.verifier_model
        if p.verifier_model == p.answer_model
        else f"{p.verifier_model} (verifier), {p.answer_model} (answer)"
    )
    key = f"${p.api_key_env} {'set' if os.environ.get(p.api_key_env) else 'unset'}" if p.api_key_env else "no key"
    return f"{name}: {p.effective_dialect}, {models}, {p.base_url}, {key}"


class _Unsent(Exception):
    """The client tried to send a request the check does not allow (a retry)."""


class _Guard(httpx.AsyncBaseTransport):
    """Sends at most ``allowed`` requests and keeps the last response and its round-trip time.

    It sends through a default ``httpx.AsyncClient``, so proxies from the environment apply as
    they do to the client's own transport.
    """

    def __init__(self) -> None:
        self._http = httpx.AsyncClient()
        self.allowed = 0
        self.response: httpx.Response | None = None
        self.latency_s = 0.0

    async def handle_async_request(self, request: httpx.Request) -> httpx.Response:
        if self.allowed < 1:
            raise _Unsent
        self.allowed -= 1
        started = time.perf_counter()
        response = await self._http.send(request)  # the request keeps the client's timeout
        self.latency_s = time.perf_counter() - started
        self.response = response
        return response

    async def aclose(self) -> None:
        await self._http.aclose()


async def _check_provider(name: str, provider: ProviderConfig) -> list[Outcome]:
    # no client retries: a 4xx is final, and a reply the client cannot use was still accepted
    cfg = provider.model_copy(update={"max_tokens": MAX_TOKENS, "max_retries": 0})
    roles: dict[str, list[str]] = {}
    for role, model in (("verifier", cfg.verifier_model), ("answer", cfg.answer_model)):
        roles.setdefault(model, []).append(role)
    guard = _Guard()
    client = VLMClient(cfg, transport=guard)
    try:
        outcomes = []
        for model, used_as in roles.items():
            verdict, detail = await _check_model(client, guard, cfg, model)
            outcomes.append(Outcome(name, verdict, detail, model, ", ".join(used_as)))
        return outcomes
    finally:
        await client.aclose()
        await guard.aclose()


def _prompt(cfg: ProviderConfig) -> Prompt:
    rgb = np.full((8, 8, 3), (200, 40, 40), dtype=np.uint8)
    data = encode_jpeg(rgb, cfg.jpeg_quality) if cfg.image_format == "jpeg" else encode_png(rgb)
    image = Image("image", data, f"image/{cfg.image_format}")
    return Prompt("You answer questions about images.", (image, QUESTION), SCHEMA, "check")


async def _check_model(client: VLMClient, guard: _Guard, cfg: ProviderConfig, model: str) -> tuple[Verdict, str]:
    prompt = _prompt(cfg)
    verdict, detail, wait = await _send(client, guard, cfg, prompt, model)
    if wait is not None:
        await asyncio.sleep(wait)
        verdict, detail, _ = await _send(client, guard, cfg, prompt, model)
        detail += " (after one 429)"
    return verdict, detail


async def _send(
    client: VLMClient, guard: _Guard, cfg: ProviderConfig, prompt: Prompt, model: str
) -> tuple[Verdict, str, float | None]:
    """One request: its verdict, its line, and the wait before one retry when it was a plain 429."""
    guard.allowed, guard.response = 1, None
    error: PwRayError | None = None
    try:
        await client.complete(prompt, model)
    except _Unsent:
        pass  # the first response decides; whatever the client wanted to retry is not sent
    except PwRayError as exc:  # a reply the client refuses to use (a refusal, no text) may follow a 2xx
        error = exc
    message = _strip(one_line(error), cfg) if error else ""
    response = guard.response
    if response is None:  # the client's "gave up after 1 attempts; last: <why>" without its preamble
        return "failed", f"no response from {cfg.base_url}: {message.split('; last: ', 1)[-1]}", None
    status = response.status_code
    if response.is_success:
        return (*_accepted(response, guard.latency_s, cfg), None)
    wait = None
    # a plain 429 (out of quota is a VLMRequestError) is waited out once, as the server asks
    if status == 429 and isinstance(error, VLMRetryError):
        asked = retry.server_delay(response.headers)
        wait = retry.backoff(0) if asked is None else asked
        wait = wait if wait <= min(cfg.max_server_delay_s, MAX_WAIT_S) else None
    provider_says = message.split(f"HTTP {status}: ", 1)[-1]
    return "rejected", f"HTTP {status}: {provider_says}" if provider_says else f"HTTP {status}", wait


def _strip(text: str, cfg: ProviderConfig) -> str:
    """The client's message without its ``provider 'name': `` prefix (the line names the preset)."""
    return text.removeprefix(f"provider {cfg.name!r}: ")


def _accepted(response: httpx.Response, latency_s: float, cfg: ProviderConfig) -> tuple[Verdict, str]:
    """For a reply of the API's shape: latency, the tokens the provider reported, why it ended."""
    try:
        body = response.json()
    except ValueError:
        body = None
    data: dict[str, Any] = body if isinstance(body, dict) else {}
    anthropic = cfg.api == "anthropic"
    # a 2xx that is not an API reply (a web page, a login portal) accepted nothing
    if not isinstance(data.get("content" if anthropic else "choices"), list):
        kind = "Messages" if anthropic else "Chat Completions"
        return "failed", f"HTTP {response.status_code}, but not a {kind} reply: is {cfg.base_url} the API root?"
    usage: dict[str, Any] = data["usage"] if isinstance(data.get("usage"), dict) else {}
    if anthropic:
        tokens = (usage.get("input_tokens"), usage.get("output_tokens"))
        end = f"stop_reason {data.get('stop_reason')}"
    else:
        tokens = (usage.get("prompt_tokens"), usage.get("completion_tokens"))
        choices = data["choices"]
        first = choices[0] if choices and isinstance(choices[0], dict) else {}
        end = f"finish_reason {first.get('finish_reason')}"
    counted = f"{tokens[0]} input + {tokens[1]} output tokens" if None not in tokens else "no token usage reported"
    return "accepted", f"{latency_s * 1000:.0f} ms, {counted}, {end}"
