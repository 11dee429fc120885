"""VLM worker actors and the driver's pool of them.

Workers are stateless async actors: I/O-bound, no renderer, many calls in flight at once. Every
worker waits on the same named, detached limiter actor per (provider, model), so the whole
cluster stays under one rate limit however many workers, clients and nodes there are, and the
limit outlives any one of them.

:class:`VLMWorkerPool` follows the simulator pool's rules (``pw_ray.cluster.pool``): every call
has a timeout, a dead worker is replaced and its call retried on another worker (or on its
replacement), and what reaches the caller is a :class:`~pw_ray.errors.PwRayError` naming the
provider, the model and the reason in one line.

The timeout measures the worker's own work, not the queue: time a call spends on the shared
limiter (waiting for its grant, releasing it, pausing it) is the limiter's, whose queue may
rightly be long when many clients share one rate limit, and which replacing the worker would not
shorten. When a call outlasts its budget the pool asks the worker how long the call has been on
the limiter; a worker that answers gets that time added, one that does not is replaced.
"""

from __future__ import annotations

import asyncio
import contextlib
import contextvars
import logging
import time
import uuid
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from pw_ray._actors import Slot, Supervisor, actor_failures, remote, remote_cause, result
from pw_ray.config import ProviderConfig
from pw_ray.errors import PwRayError, VLMError, VLMWorkerError, one_line
from pw_ray.vlm import retry
from pw_ray.vlm.client import VLMClient
from pw_ray.vlm.messages import Prompt, Reply
from pw_ray.vlm.ratelimit import ClusterLimiter, Limits, detach_limiter, release_holder

if TYPE_CHECKING:
    from ray import ObjectRef

log = logging.getLogger(__name__)


def limits_of(config: ProviderConfig) -> Limits:
    return Limits(
        requests=config.requests_per_minute,
        tokens=config.tokens_per_minute,
        concurrency=config.max_concurrency,
        window_s=config.window_s,
    )


def shared_limiters(
    config: ProviderConfig, models: list[str], user: str, holder: str = ""
) -> dict[str, ClusterLimiter]:
    """The cluster-wide limiter of each distinct model (fetched, or created, on first use)."""
    return {m: ClusterLimiter(config.name, m, limits_of(config), user, holder) for m in dict.fromkeys(models)}


def call_timeout_s(config: ProviderConfig) -> float:
    """The longest a healthy worker may work on one call, its time on the limiter not counted.

    Each of the ``max_retries + 1`` attempts may take up to ``timeout_s`` for the request, and
    each retry waits before it up to the longer of the longest honoured server delay and the
    longest backoff.
    """
    delay = max(config.max_server_delay_s, retry.MAX_BACKOFF)
    return (config.max_retries + 1) * config.timeout_s + config.max_retries * delay


class _LimiterTime:
    """Seconds one call has spent on the limiter, including a wait still going on."""

    def __init__(self) -> None:
        self.total = 0.0
        self._since: list[float] = []

    def now(self) -> float:
        clock = time.monotonic()
        return self.total + sum(clock - s for s in self._since)

    @contextlib.asynccontextmanager
    async def timing(self) -> Any:
        start = time.monotonic()
        self._since.append(start)
        try:
            yield
        finally:
            self._since.remove(start)
            self.total += time.monotonic() - start


#: The limiter time of the call the current task serves (each actor call is its own task).
_CALL: contextvars.ContextVar[_LimiterTime | None] = contextvars.ContextVar("pw_ray_vlm_call", default=None)


class _TimedLimiter:
    """A limiter that books the time spent on it to the call being served."""

    def __init__(self, limiter: ClusterLimiter) -> None:
        self.limiter = limiter

    def _ledger(self) -> _LimiterTime:
        return _CALL.get() or _LimiterTime()

    async def acquire(self, tokens: int) -> int:
        async with self._ledger().timing():
            return await self.limiter.acquire(tokens)

    async def release(self, gid: int, used_tokens: int | None = None, headers: Mapping[str, str] | None = None) -> None:
        async with self._ledger().timing():
            await self.limiter.release(gid, used_tokens, headers)

    async def pause(self, seconds: float) -> None:
        async with self._ledger().timing():
            await self.limiter.pause(seconds)


class VLMWorker:
    """An async actor that sends prompts through the shared limiters.

    ``user`` names the client that owns the worker (the limiters count their users by it);
    ``holder`` names this worker (its grants are freed by it when it dies).
    """

    def __init__(self, config: ProviderConfig, models: list[str], user: str = "", holder: str = "") -> None:
        limiters = shared_limiters(config, models, user or uuid.uuid4().hex, holder or uuid.uuid4().hex)
        self.client = VLMClient(config, {m: _TimedLimiter(lim) for m, lim in limiters.items()})
        self._calls: dict[str, _LimiterTime] = {}

    async def complete(self, prompt: Prompt, model: str, call: str = "") -> Reply:
        """One call; ``call`` names it for :meth:`limiter_s`."""
        ledger = _LimiterTime()
        if call:
            self._calls[call] = ledger
        token = _CALL.set(ledger)
        try:
            return await self.client.complete(prompt, model)
        finally:
            _CALL.reset(token)
            self._calls.pop(call, None)

    async def limiter_s(self, call: str) -> float:
        """Seconds call ``call`` has spent on the limiter so far (0 for a call not started or done)."""
        ledger = self._calls.get(call)
        return ledger.now() if ledger is not None else 0.0


#: The workers' concurrency group for :meth:`VLMWorker.limiter_s`: it answers even while every
#: slot of the default group holds a call waiting on the limiter.
STATUS_GROUP = "status"


def _spawn(config: ProviderConfig, models: list[str], user: str, holder: str = "") -> Any:
    """One worker actor (no CPU reserved: it waits on the network).

    Workers read the API key from their own environment, which Ray workers inherit from the node
    (``ray start``, or the process that ran ``ray.init``). The key is never sent as an argument or
    through a runtime_env, which Ray would write to its logs.
    """
    import ray

    # Ray's type overloads omit concurrency_groups, which ray.remote takes (and .options refuses)
    remote = ray.remote(concurrency_groups={STATUS_GROUP: 1})(VLMWorker)  # type: ignore[call-overload]
    options = remote.options(num_cpus=0, max_concurrency=256, max_restarts=0)
    return options.remote(config, models, user, holder)


def start_workers(config: ProviderConfig, models: list[str], count: int, user: str = "") -> list[Any]:
    """``count`` bare worker actors (benchmarks and tests; clients use :class:`VLMWorkerPool`)."""
    owner = user or uuid.uuid4().hex
    return [_spawn(config, models, owner) for _ in range(count)]


@dataclass(eq=False)
class _Slot(Slot):
    holder: str = field(default_factory=lambda: uuid.uuid4().hex)  # its worker, to the limiters


class VLMWorkerPool:
    """The VLM workers of one client, replaced when they die.

    Calls go round robin. A call whose worker dies, or exceeds :func:`call_timeout_s`, is retried
    on the next worker; the dead worker's slot gets a fresh worker at once, so a one-worker pool
    retries on the replacement. A retried call may reach the provider twice (the first attempt
    may have been sent before its worker died).
    """

    def __init__(self, config: ProviderConfig, models: list[str], count: int) -> None:
        self.config = config
        self.models = list(dict.fromkeys(models))
        self.user = uuid.uuid4().hex  # this client, as the limiters count their users
        self.timeout_s = call_timeout_s(config)
        what = f"provider {config.name!r}: VLM worker"
        self._workers = Supervisor(what, map(_Slot, range(count)), self._new_worker, self._release_grants)
        self._next = 0

    def _new_worker(self, slot: _Slot) -> Any:
        return _spawn(self.config, self.models, self.user, slot.holder)

    def _release_grants(self, slot: _Slot) -> None:
        for model in self.models:  # a dead worker's grants in flight would hold the concurrency cap
            release_holder(self.config.name, model, slot.holder)
        slot.holder = uuid.uuid4().hex

    @property
    def handles(self) -> list[Any]:
        return self._workers.handles

    @property
    def replaced(self) -> int:
        """Workers replaced since the pool started."""
        return self._workers.replaced

    async def complete(self, prompt: Prompt, model: str) -> Reply:
        from ray.exceptions import RayTaskError

        provider = f"provider {self.config.name!r}"
        where = f"{provider} model {model!r}"
        # every original worker may die once and the call still lands on a replacement
        attempts = len(self._workers.slots) + 1
        last: BaseException | None = None
        for _ in range(attempts):
            slots = self._workers.slots
            if not slots:
                raise VLMWorkerError(f"{where}: the VLM worker pool is closed")
            slot = slots[self._next % len(slots)]
            self._next += 1
            worker, generation = slot.handle, slot.generation
            call = uuid.uuid4().hex
            ref = remote(worker, VLMWorker.complete)(prompt, model, call)
            try:
                return await self._reply(worker, ref, call)
            except asyncio.CancelledError:
                # a call the search gave up (a discarded speculative step) stops in the worker too,
                # rather than going on to reach the provider and be billed unaccounted
                import ray

                with contextlib.suppress(Exception):
                    ray.cancel(ref)
                raise
            except RayTaskError as exc:
                # the worker's own exception, not Ray's wrapper with the remote traceback
                raise _translate(remote_cause(exc), provider, model) from None
            except actor_failures() as exc:
                last = exc
                self._workers.replace(slot, generation, exc)
        reason = "timed out" if isinstance(last, asyncio.TimeoutError) else type(last).__name__
        raise VLMWorkerError(
            f"{where}: every VLM worker tried for this call failed ({attempts} attempts; last: {reason})"
        )

    async def _reply(self, worker: Any, ref: ObjectRef[Reply], call: str) -> Reply:
        """The call's reply; :class:`asyncio.TimeoutError` once its time off the limiter passes
        :attr:`timeout_s`, or when the worker cannot say within that time how long the call has
        been on the limiter (a wedged worker); :class:`VLMWorkerError` once its time on the
        limiter passes ``provider.max_limiter_wait_s``."""
        loop = asyncio.get_running_loop()
        future = asyncio.wrap_future(ref.future())
        start, wake = loop.time(), self.timeout_s
        bound = self.config.max_limiter_wait_s
        try:
            while True:
                done, _ = await asyncio.wait({future}, timeout=wake)
                if done:
                    return future.result()
                asked = remote(worker, VLMWorker.limiter_s, concurrency_group=STATUS_GROUP)(call)
                on_limiter = await result(asked, self.timeout_s)
                working = loop.time() - start - on_limiter
                if working >= self.timeout_s and not future.done():
                    raise asyncio.TimeoutError
                if on_limiter >= bound and not future.done():
                    # not the worker's fault, so no replacement: this call fails with the reason
                    import ray

                    with contextlib.suppress(Exception):
                        ray.cancel(ref)
                    raise VLMWorkerError(
                        f"provider {self.config.name!r}: a call waited {on_limiter:.0f} s on the shared rate "
                        f"limiter (provider.max_limiter_wait_s = {bound:g})"
                    )
                wake = min(self.timeout_s - working, bound - on_limiter)  # the nearer of the two bounds
        finally:
            future.cancel()

    def close(self) -> None:
        """Kill the workers; the last client to leave a limiter kills it too."""
        import ray

        self._workers.close()
        if not ray.is_initialized():  # Ray already shut down: the limiters went with it
            return
        for model in self.models:
            detach_limiter(self.config.name, model, self.user)


def _translate(cause: BaseException, provider: str, model: str) -> PwRayError:
    """An error raised inside a worker, as one line naming the provider and model."""
    where = f"{provider} model {model!r}"
    # the client's messages start with the provider: say it once, with the model
    reason = one_line(cause).removeprefix(f"{where}: ").removeprefix(f"{provider}: ")
    if isinstance(cause, VLMError):
        translated = type(cause)(f"{where}: {reason}", status=cause.status)
        translated.__dict__.update({k: v for k, v in vars(cause).items() if k != "status"})  # e.g. a refusal's bill
        return translated
    if isinstance(cause, PwRayError):
        return type(cause)(f"{where}: {reason}")
    return VLMWorkerError(f"{where}: the worker raised {type(cause).__name__}: {reason}")
