"""One rate limit per (provider, model), shared by every worker of the cluster.

:class:`RateLimiter` is the logic, plain and clock-injectable: a sliding-window log of grants
enforcing requests and tokens per window, a concurrency cap, and a pause that every caller
honours (set after a 429 with a retry delay, or when the provider's headers say a budget is
spent). :class:`RateLimiterActor` wraps it as a named async Ray actor so that every worker on
every node waits on the same one.
"""

from __future__ import annotations

import asyncio
import collections
import contextlib
import email.utils
import re
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass

#: Grants are spaced as if the window were this much longer, so that network jitter between
#: the grant and the server's arrival never makes the server see more than the limit.
JITTER_MARGIN_S = 0.05


@dataclass(frozen=True)
class Limits:
    requests: int
    tokens: int
    concurrency: int
    window_s: float = 60.0


class RateLimiter:
    """Decides when the next call may go."""

    def __init__(self, limits: Limits, clock: Callable[[], float] = time.monotonic) -> None:
        self.limits = limits
        self.clock = clock
        self._grants: collections.deque[tuple[float, int, int]] = collections.deque()  # (time, id, tokens)
        self._tokens: dict[int, int] = {}
        self._in_flight = 0
        self._next_id = 0
        self.paused_until = 0.0
        self.granted = 0
        self.pauses = 0

    def _trim(self, now: float) -> None:
        horizon = now - (self.limits.window_s + JITTER_MARGIN_S)
        while self._grants and self._grants[0][0] <= horizon:
            _, gid, _ = self._grants.popleft()
            self._tokens.pop(gid, None)

    def wait_time(self, tokens: int) -> float:
        """Seconds until a call of ``tokens`` may go (0 when it may go now)."""
        now = self.clock()
        self._trim(now)
        waits = [self.paused_until - now]
        window = self.limits.window_s + JITTER_MARGIN_S
        if len(self._grants) >= self.limits.requests:
            waits.append(self._grants[len(self._grants) - self.limits.requests][0] + window - now)
        used = sum(self._tokens.values())
        if used + tokens > self.limits.tokens and self._grants:
            # wait until enough old grants leave the window
            freed, at = used, now
            for t, gid, _ in self._grants:
                freed -= self._tokens.get(gid, 0)
                at = t + window
                if freed + tokens <= self.limits.tokens:
                    break
            waits.append(at - now)
        if self._in_flight >= self.limits.concurrency:
            waits.append(0.01)  # woken by release(); poll as a fallback
        return max(0.0, *waits)

    def grant(self, tokens: int) -> int:
        """Record a call going now; returns its id (for :meth:`release`)."""
        gid = self._next_id
        self._next_id += 1
        tokens = min(tokens, self.limits.tokens)  # one over-sized call still goes, alone
        self._grants.append((self.clock(), gid, tokens))
        self._tokens[gid] = tokens
        self._in_flight += 1
        self.granted += 1
        return gid

    def release(self, gid: int, used_tokens: int | None = None) -> None:
        """A call finished; reconcile its token estimate with the reported usage."""
        self._in_flight = max(0, self._in_flight - 1)
        if used_tokens is not None and gid in self._tokens:
            self._tokens[gid] = used_tokens

    def pause(self, seconds: float) -> None:
        """Nobody sends for ``seconds`` (e.g. after a 429 that named a delay)."""
        until = self.clock() + seconds
        if until > self.paused_until:
            self.paused_until = until
            self.pauses += 1

    def observe_headers(self, headers: Mapping[str, str]) -> None:
        """Adapt to the provider's view of the budget: pause until reset when a budget is spent."""
        lower = {k.lower(): v for k, v in headers.items()}
        for kind in ("requests", "tokens"):
            remaining = lower.get(f"x-ratelimit-remaining-{kind}") or lower.get(f"anthropic-ratelimit-{kind}-remaining")
            reset = lower.get(f"x-ratelimit-reset-{kind}") or lower.get(f"anthropic-ratelimit-{kind}-reset")
            if remaining is None or reset is None:
                continue
            try:
                left = int(float(remaining))
            except ValueError:
                continue
            if left <= 0:
                delay = parse_reset(reset)
                if delay is not None:
                    self.pause(min(delay, self.limits.window_s))


def parse_reset(value: str, now: float | None = None) -> float | None:
    """Seconds from a reset header: OpenAI durations (``1s``, ``6m0s``, ``250ms``) or an RFC 3339 time."""
    text = value.strip()
    if re.fullmatch(r"(\d+(\.\d+)?(ms|h|m|s))+", text):
        total = 0.0
        for number, unit in re.findall(r"(\d+(?:\.\d+)?)(ms|h|m|s)", text):
            total += float(number) * {"ms": 0.001, "s": 1.0, "m": 60.0, "h": 3600.0}[unit]
        return total
    try:
        return max(0.0, float(text))
    except ValueError:
        pass
    try:
        from datetime import datetime

        when = datetime.fromisoformat(text.replace("Z", "+00:00"))
        return max(0.0, when.timestamp() - (time.time() if now is None else now))
    except ValueError:
        parsed = email.utils.parsedate_to_datetime(text) if text else None
        return max(0.0, parsed.timestamp() - time.time()) if parsed else None


class AsyncLimiter:
    """Async front of a :class:`RateLimiter` in one process (the actor uses the same)."""

    def __init__(self, limits: Limits) -> None:
        self.core = RateLimiter(limits)
        self._changed: asyncio.Condition | None = None

    def _cond(self) -> asyncio.Condition:
        if self._changed is None:
            self._changed = asyncio.Condition()
        return self._changed

    async def acquire(self, tokens: int) -> int:
        cond = self._cond()
        async with cond:
            while True:
                wait = self.core.wait_time(tokens)
                if wait <= 0:
                    return self.core.grant(tokens)
                with contextlib.suppress(asyncio.TimeoutError):  # time passing may free the limit
                    await asyncio.wait_for(cond.wait(), timeout=wait)

    async def release(self, gid: int, used_tokens: int | None = None, headers: Mapping[str, str] | None = None) -> None:
        cond = self._cond()
        async with cond:
            self.core.release(gid, used_tokens)
            if headers:
                self.core.observe_headers(headers)
            cond.notify_all()

    async def pause(self, seconds: float) -> None:
        cond = self._cond()
        async with cond:
            self.core.pause(seconds)
            cond.notify_all()

    async def stats(self) -> dict[str, float]:
        return {"granted": self.core.granted, "pauses": self.core.pauses, "paused_until": self.core.paused_until}


class RateLimiterActor(AsyncLimiter):
    """The cluster-wide limiter: one named async actor per (provider, model)."""


def limiter_actor(provider: str, model: str, limits: Limits) -> object:
    """Get (or create) the named limiter actor for ``provider``/``model``."""
    import ray

    name = f"pw_ray.ratelimit:{provider}:{model}"
    remote = ray.remote(RateLimiterActor).options(
        name=name, namespace="pw_ray", get_if_exists=True, max_concurrency=1000, num_cpus=0
    )
    return remote.remote(limits)
