"""One rate limit per (provider, model), shared by every worker of the cluster.

:class:`RateLimiter` is the logic, plain and clock-injectable: a sliding-window log of grants
enforcing requests and tokens per window, a concurrency cap, and a pause that every caller
honours (set after a 429 with a retry delay, or when the provider's headers say a budget is
spent). :class:`RateLimiterActor` wraps it as a named async Ray actor so that every worker on
every node waits on the same one.
"""

from __future__ import annotations

import asyncio
import contextlib
import email.utils
import re
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass

#: A grant never released (its worker died) stops counting as in flight after this long.
STALE_AFTER_S = 600.0


@dataclass(frozen=True)
class Limits:
    requests: int
    tokens: int
    concurrency: int
    window_s: float = 60.0


@dataclass
class _Grant:
    at: float
    tokens: int
    released: float | None = None


class RateLimiter:
    """Decides when the next call may go.

    A call's arrival at the server lies somewhere between its grant and its release (the reply
    comes after the request arrived), so a call counts against the window from its grant until
    ``window_s`` after its release. A new call goes only while fewer than ``requests`` calls (and
    fewer than ``tokens`` tokens) count; then no window of the server's clock can see more than
    the limit, whatever the network delays.
    """

    def __init__(self, limits: Limits, clock: Callable[[], float] = time.monotonic) -> None:
        self.limits = limits
        self.clock = clock
        self._grants: dict[int, _Grant] = {}
        self._next_id = 0
        self.paused_until = 0.0
        self.granted = 0
        self.pauses = 0

    def _counting(self, now: float) -> list[_Grant]:
        horizon = now - self.limits.window_s
        for gid in [g for g, grant in self._grants.items() if _end(grant) <= horizon]:
            del self._grants[gid]
        return list(self._grants.values())

    def in_flight(self) -> int:
        now = self.clock()
        return sum(1 for g in self._grants.values() if g.released is None and now - g.at < STALE_AFTER_S)

    def wait_time(self, tokens: int) -> float:
        """Seconds until a call of ``tokens`` may go (0 when it may go now; a short poll when
        only a release can free the limit)."""
        now = self.clock()
        counting = self._counting(now)
        waits = [self.paused_until - now]
        released = sorted(_end(g) for g in counting if g.released is not None)
        unreleased = len(counting) - len(released)
        excess = len(counting) - self.limits.requests + 1
        if excess > 0:
            waits.append(released[excess - 1] + self.limits.window_s - now if excess <= len(released) else POLL_S)
        used = sum(g.tokens for g in counting)
        if counting and used + min(tokens, self.limits.tokens) > self.limits.tokens:
            freed, wait = used, POLL_S
            for g in sorted((g for g in counting if g.released is not None), key=_end):
                freed -= g.tokens
                if freed + tokens <= self.limits.tokens:
                    wait = _end(g) + self.limits.window_s - now
                    break
            waits.append(wait)
        if self.in_flight() >= self.limits.concurrency or (unreleased and unreleased >= self.limits.requests):
            waits.append(POLL_S)
        return max(0.0, *waits)

    def grant(self, tokens: int) -> int:
        """Record a call going now; returns its id (for :meth:`release`)."""
        gid = self._next_id
        self._next_id += 1
        self._grants[gid] = _Grant(self.clock(), min(tokens, self.limits.tokens))  # an over-sized call goes alone
        self.granted += 1
        return gid

    def release(self, gid: int, used_tokens: int | None = None) -> None:
        """A call finished; reconcile its token estimate with the reported usage."""
        grant = self._grants.get(gid)
        if grant is None:
            return
        grant.released = self.clock()
        if used_tokens is not None:
            grant.tokens = used_tokens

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


#: How often a waiter re-checks when only a release (which also wakes it) can free the limit.
POLL_S = 0.05


def _end(grant: _Grant) -> float:
    """When a grant stops being able to arrive: its release, or in flight (counts as now)."""
    if grant.released is not None:
        return grant.released
    return grant.at + STALE_AFTER_S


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
