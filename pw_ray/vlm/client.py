"""Async HTTP clients for OpenAI-compatible Chat Completions and Anthropic Messages.

One :class:`VLMClient` per provider and process. It waits on the rate limiter before every
attempt, retries transient failures the way the official SDKs do, pauses every worker after a
429 that names a delay, and fails fast with a message that says what to fix when retrying cannot
help. The API key is read from the environment variable the config names, and never appears in
messages, reprs or logs. ``transport`` is the test seam (``httpx.MockTransport``).
"""

from __future__ import annotations

import asyncio
import json
import os
import random
import time
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from typing import Protocol

import httpx

from pw_ray.config import ProviderConfig
from pw_ray.errors import VLMError, VLMRefusal, VLMRequestError, VLMRetryError
from pw_ray.vlm import retry
from pw_ray.vlm.dialects import LIMITS
from pw_ray.vlm.messages import Envelope, Prompt, Reply, Usage, anthropic_body, openai_body, read_anthropic, read_openai

#: Added to a prompt whose reply was cut off at the output limit, for its one retry.
TRUNCATED_HINT = (
    "Your previous reply was cut off at the output limit. Reply again with only the JSON object, "
    "and keep the reasoning to one short sentence."
)


class Limiter(Protocol):
    async def acquire(self, tokens: int) -> int: ...

    async def release(
        self, gid: int, used_tokens: int | None = None, headers: Mapping[str, str] | None = None
    ) -> None: ...

    async def pause(self, seconds: float) -> None: ...


FAIL_FAST = {
    400: "the request was rejected as malformed; check the model supports images and the request options",
    401: "the API key was rejected; check the environment variable named by provider.api_key_env",
    403: "the API key may not use this model or endpoint; check the key's permissions",
    404: "the endpoint or model was not found; check provider.base_url and the model names",
}


@dataclass
class _Bill:
    """What one call's attempts cost so far."""

    usage: Usage = field(default_factory=Usage)
    unmetered: int = 0
    """2xx replies without a usage object (billed or not: the provider did not say)."""
    unusable: int = 0
    rate_limited: int = 0

    def add(self, usage: Usage | None) -> None:
        if usage is None:
            self.unmetered += 1
        else:
            self.usage = self.usage + usage


class VLMClient:
    """Sends prompts to one provider."""

    def __init__(
        self,
        config: ProviderConfig,
        limiters: Mapping[str, Limiter] | None = None,
        transport: httpx.AsyncBaseTransport | None = None,
        rng: random.Random | None = None,
    ) -> None:
        self.config = config
        self.limiters = dict(limiters or {})
        self._transport = transport
        self._rng = rng or random.Random()
        self._http: httpx.AsyncClient | None = None

    def __repr__(self) -> str:  # no key, ever
        return f"VLMClient(name={self.config.name!r}, api={self.config.api!r}, base_url={self.config.base_url!r})"

    def _client(self) -> httpx.AsyncClient:
        if self._http is None or self._http.is_closed:
            self._http = httpx.AsyncClient(transport=self._transport, timeout=httpx.Timeout(self.config.timeout_s))
        return self._http

    async def aclose(self) -> None:
        if self._http is not None:
            await self._http.aclose()

    def _headers(self) -> dict[str, str]:
        headers = {"content-type": "application/json"}
        key = self._key()
        if self.config.api_key_env and not key:
            raise VLMRequestError(
                f"provider {self.config.name!r}: environment variable {self.config.api_key_env} is not set "
                "(on a cluster it must be set where Ray starts: workers read it from their own environment)"
            )
        if self.config.api == "anthropic":
            headers["anthropic-version"] = self.config.anthropic_version
            if key:
                headers["x-api-key"] = key
        elif key:
            headers["authorization"] = f"Bearer {key}"
        return headers

    def _url(self) -> str:
        base = self.config.base_url.rstrip("/")
        return f"{base}/messages" if self.config.api == "anthropic" else f"{base}/chat/completions"

    def _key(self) -> str:
        return os.environ.get(self.config.api_key_env, "") if self.config.api_key_env else ""

    def _redact(self, text: str) -> str:
        """Server text without the configured key (a proxy or a 401 may echo it)."""
        key = self._key()
        return text.replace(key, "[redacted]") if len(key) >= 4 else text

    async def complete(self, prompt: Prompt, model: str) -> Reply:
        """One call, retried on transient failure. Raises a :class:`VLMError` subclass.

        Every 2xx reply's usage is read before its content is judged, and charged to the reply,
        the limiter and the cost whether or not the content can be used. A reply that cannot be
        read (not JSON, no text) is retried like a 5xx; one cut off at the output limit is
        retried once with :data:`TRUNCATED_HINT`; a refusal or content filter raises
        :class:`VLMRefusal` at once, carrying the billed reply. When no attempt gave usable text,
        the result is an empty :class:`Reply` whose ``unreadable`` says why (an abstention).
        """
        cfg = self.config
        payload = self._payload(prompt, model)
        headers = self._headers()
        limiter = self.limiters.get(model)
        estimate = prompt.estimated_tokens(cfg.max_tokens)
        started = time.perf_counter()
        bill = _Bill()
        last: str = ""
        waited = 0.0
        unreadable = ""
        truncated = False
        for attempt in range(cfg.max_retries + 1):
            gid = None
            if limiter is not None:
                queued = time.perf_counter()
                gid = await limiter.acquire(estimate)
                waited += time.perf_counter() - queued
            response_headers: Mapping[str, str] = {}
            used: int | None = None
            unreadable = ""
            delay = 0.0
            try:
                try:
                    # the whole attempt, not each read: a trickled reply cannot outlast timeout_s
                    response = await asyncio.wait_for(
                        self._client().post(self._url(), content=payload, headers=headers), cfg.timeout_s
                    )
                except (httpx.TimeoutException, asyncio.TimeoutError):
                    last = f"timed out after {cfg.timeout_s:g} s"
                    delay = retry.backoff(attempt, self._rng)
                except httpx.TransportError as exc:
                    last = f"connection failed ({type(exc).__name__})"
                    delay = retry.backoff(attempt, self._rng)
                else:
                    response_headers = response.headers
                    status = response.status_code
                    if status < 300:
                        envelope = self._read(response)
                        bill.add(envelope.usage)
                        if envelope.usage is not None:
                            used = envelope.usage.input_tokens + envelope.usage.output_tokens or None
                        if envelope.refusal:
                            bill.unusable += 1
                            reply = self._reply(prompt, model, bill, started, waited, attempt)
                            raise VLMRefusal(
                                f"provider {cfg.name!r}: model {model!r} refused the request: "
                                f"{self._redact(envelope.refusal)}",
                                status=status,
                                reply=replace(reply, unreadable=envelope.refusal),
                            )
                        if not envelope.problem:
                            return replace(
                                self._reply(prompt, model, bill, started, waited, attempt), text=envelope.text
                            )
                        bill.unusable += 1
                        unreadable = last = self._redact(envelope.problem)
                        if envelope.truncated:
                            if truncated:  # cut off twice: more of the same request cannot help
                                break
                            truncated = True
                            payload = self._payload(replace(prompt, parts=(*prompt.parts, TRUNCATED_HINT)), model)
                        else:
                            delay = retry.backoff(attempt, self._rng)
                    else:
                        delay = await self._failed(response, attempt, limiter)
                        if status == 429:
                            bill.rate_limited += 1
                        last = f"HTTP {status}: {self._redact(_error_info(response)[1])}"
            finally:
                if limiter is not None and gid is not None:
                    await limiter.release(gid, used, response_headers)
            if attempt == cfg.max_retries:
                break
            await asyncio.sleep(delay)
        if unreadable:
            return replace(self._reply(prompt, model, bill, started, waited, cfg.max_retries), unreadable=unreadable)
        raise VLMRetryError(f"provider {cfg.name!r}: gave up after {cfg.max_retries + 1} attempts; last: {last}")

    def _payload(self, prompt: Prompt, model: str) -> bytes:
        """The request body, refused before sending when it breaks the service's size limit."""
        cfg = self.config
        body = anthropic_body(prompt, model, cfg) if cfg.api == "anthropic" else openai_body(prompt, model, cfg)
        payload = json.dumps(body).encode()
        limit = LIMITS[cfg.effective_dialect].max_request_bytes
        if limit is not None and len(payload) > limit:
            raise VLMRequestError(
                f"provider {cfg.name!r}: the request is {len(payload)} bytes; {cfg.effective_dialect} accepts at "
                f"most {limit} bytes per request (send fewer or smaller images: provider.max_images_per_request, "
                "provider.image_format, world.render size)"
            )
        return payload

    def _reply(self, prompt: Prompt, model: str, bill: _Bill, started: float, waited: float, retries: int) -> Reply:
        usage = bill.usage
        return Reply(
            text="",
            usage=usage,
            model=model,
            latency_s=time.perf_counter() - started,
            limiter_wait_s=waited,
            retries=retries,
            rate_limited=bill.rate_limited,
            images=prompt.images,
            # a 2xx without a usage object may have been billed: then the cost is unknown, not 0
            cost=None if bill.unmetered else self.cost(model, usage.input_tokens, usage.output_tokens),
            unusable=bill.unusable,
        )

    async def _failed(self, response: httpx.Response, attempt: int, limiter: Limiter | None) -> float:
        """The delay before retrying an error response, or the error to raise when retrying cannot help."""
        cfg = self.config
        status = response.status_code
        code, message = _error_info(response)
        message = self._redact(message)
        if status == 429 and code == "insufficient_quota":
            raise VLMRequestError(
                f"provider {cfg.name!r}: the account's quota is exhausted (insufficient_quota); "
                "add credit or raise the quota, then rerun",
                status=status,
            )
        if status in FAIL_FAST and not retry.should_retry(status, response.headers):
            raise VLMRequestError(
                f"provider {cfg.name!r}: HTTP {status}: {FAIL_FAST[status]} ({message})", status=status
            )
        if not retry.should_retry(status, response.headers):
            raise VLMRequestError(f"provider {cfg.name!r}: HTTP {status}: {message}", status=status)
        asked = retry.server_delay(response.headers)
        if asked is not None and asked > cfg.max_server_delay_s:
            raise VLMRetryError(
                f"provider {cfg.name!r}: HTTP {status}: the server asked to retry after {asked:.0f} s, "
                f"longer than provider.max_server_delay_s = {cfg.max_server_delay_s:.0f} s",
                status=status,
            )
        if status == 429 and asked is not None and limiter is not None:
            await limiter.pause(asked)  # every worker waits, not only this one
        return asked if asked is not None else retry.backoff(attempt, self._rng)

    def _read(self, response: httpx.Response) -> Envelope:
        try:
            data = response.json()
        except (json.JSONDecodeError, ValueError):
            return Envelope(
                None, problem=f"provider {self.config.name!r}: the reply is not JSON: {response.text[:200]!r}"
            )
        envelope = read_anthropic(data) if self.config.api == "anthropic" else read_openai(data)
        if envelope.problem:
            return replace(envelope, problem=f"provider {self.config.name!r}: {envelope.problem}")
        return envelope

    def cost(self, model: str, input_tokens: int, output_tokens: int) -> float | None:
        """Dollars for the tokens, or ``None`` when ``model`` has no price (unknown, not free)."""
        price = self.config.prices.get(model)
        if price is None:
            return None
        return (input_tokens * price.input + output_tokens * price.output) / 1_000_000


def _error_info(response: httpx.Response) -> tuple[str, str]:
    """(error code, message) from an error reply: OpenAI and Anthropic put an ``error`` object at
    the top level, vLLM a flat one, Gemini's OpenAI endpoint wraps it in a one-element list."""
    try:
        data = response.json()
    except (json.JSONDecodeError, ValueError):
        return "", response.text[:200]
    if isinstance(data, list) and len(data) == 1:
        data = data[0]
    err = data.get("error") if isinstance(data, dict) else None
    if err is None and isinstance(data, dict) and "message" in data:  # vLLM's flat ErrorResponse
        err = data
    if isinstance(err, dict):
        return str(err.get("code") or err.get("type") or ""), str(err.get("message") or "")[:300]
    return "", json.dumps(data)[:200]


__all__ = ["Limiter", "VLMClient", "VLMError"]
