"""One rate limit per (provider, model), shared by every worker of the cluster.

:class:`RateLimiter` is the logic, plain and clock-injectable: a sliding-window log of grants
enforcing requests and tokens per window, a concurrency cap, and a pause that every caller
honours (set after a 429 with a retry delay, or when the provider's headers say a budget is
spent). :class:`RateLimiterActor` wraps it as a named, detached async Ray actor so that every
worker on every node waits on the same one, and :class:`ClusterLimiter` is a worker's handle on
it that re-fetches (or recreates) the actor when it dies.
"""

from __future__ import annotations

import asyncio
import contextlib
import email.utils
import re
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from pw_ray._actors import actor_failures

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
    holder: str = ""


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

    def grant(self, tokens: int, holder: str = "") -> int:
        """Record a call going now; returns its id (for :meth:`release`).

        ``holder`` names the worker that sends it, so that its grants can be released at once
        when it dies (:meth:`release_holder`).
        """
        gid = self._next_id
        self._next_id += 1
        # an over-sized call goes alone
        self._grants[gid] = _Grant(self.clock(), min(tokens, self.limits.tokens), holder=holder)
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

    def release_holder(self, holder: str) -> int:
        """Release every unreleased grant of ``holder`` (its worker died); returns how many.

        They still count against the window for ``window_s``: their requests may have arrived.
        """
        now = self.clock()
        count = 0
        for grant in self._grants.values():
            if grant.holder == holder and grant.released is None:
                grant.released = now
                count += 1
        return count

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

    async def acquire(self, tokens: int, holder: str = "") -> int:
        cond = self._cond()
        async with cond:
            while True:
                wait = self.core.wait_time(tokens)
                if wait <= 0:
                    return self.core.grant(tokens, holder)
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

    async def release_holder(self, holder: str) -> int:
        cond = self._cond()
        async with cond:
            count = self.core.release_holder(holder)
            cond.notify_all()
        return count

    async def stats(self) -> dict[str, float]:
        return {
            "granted": self.core.granted,
            "pauses": self.core.pauses,
            "paused_until": self.core.paused_until,
            "in_flight": self.core.in_flight(),
            "requests_limit": self.core.limits.requests,
        }


class RateLimiterActor(AsyncLimiter):
    """The cluster-wide limiter: one named, detached async actor per (provider, model).

    Its lifetime hangs on no worker or client. It keeps the ids of the clients whose workers use
    it (:meth:`attach`), so that the last client to close can kill it (:meth:`detach`).
    """

    def __init__(self, limits: Limits) -> None:
        super().__init__(limits)
        self.users: set[str] = set()

    async def attach(self, user: str, limits: Limits | None = None) -> None:
        """Count ``user`` in; its ``limits``, when given, replace the current ones: the newest
        client's settings hold (a limiter left by an earlier run, even one that was killed and
        never detached, must not keep that run's limits)."""
        self.users.add(user)
        if limits is not None:
            cond = self._cond()
            async with cond:
                self.core.limits = limits
                cond.notify_all()

    async def detach(self, user: str) -> int:
        """Forget ``user``; returns how many users are left."""
        self.users.discard(user)
        return len(self.users)


#: Ray namespace of the limiter actors: named actors are only found within their namespace, and
#: drivers run in anonymous namespaces unless told otherwise.
NAMESPACE = "pw_ray"

#: Limiter incarnations tried per call before it fails. Recreating takes two GCS round trips; a
#: name can still point at a limiter that is dying, so the first re-fetch may find it once more.
LIMITER_ATTEMPTS = 4

#: Bound on the limiter's bookkeeping calls (release, pause, attach), which never wait on the
#: rate itself and answer in milliseconds unless the actor is gone or its node is unreachable.
BOOKKEEPING_TIMEOUT_S = 30.0


def limiter_name(provider: str, model: str) -> str:
    return f"pw_ray.ratelimit:{provider}:{model}"


def limiter_actor(provider: str, model: str, limits: Limits) -> Any:
    """Get (or create) the named, detached limiter actor for ``provider``/``model``.

    A limiter that already exists is shared as it is; :meth:`RateLimiterActor.attach` gives it
    the attaching client's limits.
    """
    import ray

    remote = ray.remote(RateLimiterActor).options(
        name=limiter_name(provider, model),
        namespace=NAMESPACE,
        get_if_exists=True,
        lifetime="detached",
        max_concurrency=1000,
        num_cpus=0,
    )
    return remote.remote(limits)


def existing_limiter(provider: str, model: str) -> Any | None:
    """The live limiter actor of ``provider``/``model``, or ``None``."""
    import ray

    try:
        return ray.get_actor(limiter_name(provider, model), namespace=NAMESPACE)
    except ValueError:  # no actor of that name
        return None


class ClusterLimiter:
    """A worker's view of the shared limiter of one (provider, model), surviving its death.

    The actor is fetched on first use (created if absent). When it dies, the call that noticed
    re-fetches it (creating a new one) and asks again for its grant. A new limiter starts with an
    empty window: for up to one window after a death the cluster may exceed the limit by the
    calls that were in flight, which the provider answers with 429s that are retried.
    """

    def __init__(self, provider: str, model: str, limits: Limits, user: str, holder: str = "") -> None:
        self.provider, self.model, self.limits, self.user, self.holder = provider, model, limits, user, holder
        self._handle: Any = None
        self._generation = 0
        self._grants: dict[int, tuple[int, int]] = {}  # local id -> (generation, the limiter's id)
        self._next_id = 0
        self.recreated = 0

    async def _current(self) -> tuple[Any, int]:
        if self._handle is None:
            handle = limiter_actor(self.provider, self.model, self.limits)
            await _wait(handle.attach.remote(self.user, self.limits), BOOKKEEPING_TIMEOUT_S)
            self._handle = handle
        return self._handle, self._generation

    def _lost(self, generation: int) -> None:
        if generation == self._generation:  # not already replaced by a concurrent call
            self._handle = None
            self._generation += 1
            self.recreated += 1

    async def acquire(self, tokens: int) -> int:
        from pw_ray.errors import VLMWorkerError

        last: BaseException | None = None
        for attempt in range(LIMITER_ATTEMPTS):
            handle, generation = await self._current()
            try:
                remote_id = int(await _wait(handle.acquire.remote(tokens, self.holder), None))
            except actor_failures() as exc:
                last = exc
                self._lost(generation)
                await asyncio.sleep(POLL_S * 2**attempt)
                continue
            local = self._next_id
            self._next_id += 1
            self._grants[local] = (generation, remote_id)
            return local
        raise VLMWorkerError(
            f"provider {self.provider!r} model {self.model!r}: the shared rate limiter died "
            f"{LIMITER_ATTEMPTS} times in a row and could not be recreated ({type(last).__name__})"
        )

    async def release(self, gid: int, used_tokens: int | None = None, headers: Mapping[str, str] | None = None) -> None:
        generation, remote_id = self._grants.pop(gid, (-1, -1))
        if generation != self._generation or self._handle is None:
            return  # granted by a limiter that has since died: the grant died with it
        await self._quietly(self._handle.release.remote(remote_id, used_tokens, dict(headers or {})), generation)

    async def pause(self, seconds: float) -> None:
        handle, generation = await self._current()
        await self._quietly(handle.pause.remote(seconds), generation)

    async def _quietly(self, ref: Any, generation: int) -> None:
        """Bookkeeping is best effort: a limiter lost meanwhile is re-fetched by the next grant."""
        try:
            await _wait(ref, BOOKKEEPING_TIMEOUT_S)
        except actor_failures():
            self._lost(generation)


async def _wait(ref: Any, timeout: float | None) -> Any:
    # a grant has no timeout of its own: waiting is the limiter's job, and a dead limiter fails
    # the wait at once; the worker pool bounds the wait (provider.max_limiter_wait_s)
    return await asyncio.wait_for(asyncio.wrap_future(ref.future()), timeout)


def release_holder(provider: str, model: str, holder: str) -> None:
    """Free the grants a dead worker held, without waiting (they would block the concurrency cap
    until :data:`STALE_AFTER_S`). Best effort: a limiter that is gone holds nothing."""
    handle = existing_limiter(provider, model)
    if handle is not None:
        handle.release_holder.remote(holder)


def detach_limiter(provider: str, model: str, user: str) -> None:
    """``user`` no longer uses the limiter of ``provider``/``model``; the last user kills it."""
    import ray

    handle = existing_limiter(provider, model)
    if handle is None:
        return
    try:
        left = ray.get(handle.detach.remote(user), timeout=BOOKKEEPING_TIMEOUT_S)
    except actor_failures():
        return  # dead or unreachable: nothing to clean up, or nothing we can
    if left == 0:
        ray.kill(handle, no_restart=True)
