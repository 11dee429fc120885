"""The rate limit: exact window logic, and one limit for several Ray workers at once."""

from __future__ import annotations

import time

import pytest

from pw_ray.config import ProviderConfig
from pw_ray.vlm.messages import Prompt
from pw_ray.vlm.ratelimit import Limits, RateLimiter, parse_reset

from .server import Arrival, LoopbackServer, Scripted


class Clock:
    def __init__(self) -> None:
        self.now = 100.0

    def __call__(self) -> float:
        return self.now


def drive(limiter: RateLimiter, clock: Clock, calls: int, tokens: int = 10) -> list[float]:
    times = []
    for _ in range(calls):
        wait = limiter.wait_time(tokens)
        clock.now += wait
        assert limiter.wait_time(tokens) == 0
        gid = limiter.grant(tokens)
        limiter.release(gid)
        times.append(clock.now)
    return times


def max_in_window(times: list[float], window: float) -> int:
    return max(sum(1 for u in times if t <= u < t + window) for t in times)


def test_requests_per_window_are_never_exceeded() -> None:
    clock = Clock()
    limiter = RateLimiter(Limits(requests=5, tokens=10**9, concurrency=100, window_s=1.0), clock)
    times = drive(limiter, clock, 23)
    assert max_in_window(times, 1.0) == 5
    assert times[-1] - times[0] == pytest.approx(4.0)  # instant replies: full rate


def test_a_call_counts_until_a_window_after_its_reply() -> None:
    clock = Clock()
    limiter = RateLimiter(Limits(requests=2, tokens=10**9, concurrency=100, window_s=1.0), clock)
    a, b = limiter.grant(1), limiter.grant(1)
    clock.now += 5.0  # slow calls: both still in flight
    assert limiter.wait_time(1) > 0
    limiter.release(a)
    assert limiter.wait_time(1) == pytest.approx(1.0)  # a may have arrived just now
    clock.now += 1.0
    assert limiter.wait_time(1) == 0
    limiter.release(b)


def test_tokens_are_estimated_then_reconciled() -> None:
    clock = Clock()
    limiter = RateLimiter(Limits(requests=100, tokens=1000, concurrency=100, window_s=1.0), clock)
    gid = limiter.grant(900)  # estimate
    assert limiter.wait_time(200) > 0
    limiter.release(gid, used_tokens=300)  # the reply reported fewer
    assert limiter.wait_time(200) == 0


def test_concurrency_cap_and_pause() -> None:
    clock = Clock()
    limiter = RateLimiter(Limits(requests=100, tokens=10**9, concurrency=2, window_s=1.0), clock)
    a, _ = limiter.grant(1), limiter.grant(1)
    assert limiter.wait_time(1) > 0
    limiter.release(a)
    assert limiter.wait_time(1) == 0
    limiter.pause(3.0)
    assert limiter.wait_time(1) == pytest.approx(3.0)
    fresh = RateLimiter(Limits(requests=100, tokens=10**9, concurrency=2, window_s=1.0), clock)
    fresh.observe_headers({"x-ratelimit-remaining-requests": "0", "x-ratelimit-reset-requests": "6m0s"})
    assert fresh.wait_time(1) == pytest.approx(1.0)  # capped at one window
    fresh.observe_headers({"anthropic-ratelimit-tokens-remaining": "5", "anthropic-ratelimit-tokens-reset": "9s"})
    assert fresh.wait_time(1) == pytest.approx(1.0)  # budget left: no new pause


def test_a_dead_workers_grants_are_released_at_once_but_still_count() -> None:
    clock = Clock()
    limiter = RateLimiter(Limits(requests=3, tokens=10**9, concurrency=2, window_s=1.0), clock)
    limiter.grant(1, holder="dead")
    limiter.grant(1, holder="dead")
    assert limiter.wait_time(1) > 0  # the concurrency cap is full
    assert limiter.release_holder("dead") == 2 and limiter.in_flight() == 0
    assert limiter.wait_time(1) == 0
    limiter.grant(1, holder="alive")
    assert limiter.wait_time(1) == pytest.approx(1.0)  # the dead calls may have arrived: 3 in the window
    assert limiter.release_holder("dead") == 0


@pytest.mark.parametrize(
    ("text", "seconds"), [("1s", 1.0), ("6m0s", 360.0), ("250ms", 0.25), ("1h2m3.5s", 3723.5), ("12", 12.0)]
)
def test_reset_header_formats(text: str, seconds: float) -> None:
    assert parse_reset(text) == pytest.approx(seconds)


def _arrivals_per_window(arrivals: list[Arrival], window: float) -> int:
    return max_in_window([a.time for a in arrivals], window)


@pytest.mark.ray
def test_several_workers_share_one_limit(ray_cluster: object) -> None:
    import ray

    from pw_ray.vlm.worker import VLMWorkerPool

    with LoopbackServer(latency=0.01) as server:
        cfg = ProviderConfig(
            name="loop-rpm", base_url=server.url, api_key_env="", requests_per_minute=6, window_s=1.0, max_retries=2
        )
        pool = VLMWorkerPool(cfg, ["m1"], 3)
        prompt = Prompt("s", ("hi",))
        refs = [w.complete.remote(prompt, "m1") for w in pool.handles for _ in range(8)]
        ray.get(refs, timeout=60)
        pool.close()
        assert len(server.arrivals) == 24
        # the server's own clock: never more than 6 in any 1 s window
        assert _arrivals_per_window(server.arrivals, 1.0) <= 6


@pytest.mark.ray
def test_a_429_pauses_every_worker(ray_cluster: object) -> None:
    import ray

    from pw_ray.vlm.worker import VLMWorkerPool

    with LoopbackServer(latency=0.01) as server:
        cfg = ProviderConfig(
            name="loop-429",
            base_url=server.url,
            api_key_env="",
            requests_per_minute=1000,
            window_s=60.0,
            max_concurrency=3,
        )
        pool = VLMWorkerPool(cfg, ["m1"], 3)
        workers = pool.handles
        ray.get([w.complete.remote(Prompt("s", ("warm",)), "m1") for w in workers], timeout=30)
        server.script(Scripted(429, {"error": {"message": "slow down"}}, {"retry-after-ms": "2000"}))
        start = len(server.arrivals)
        refs = [w.complete.remote(Prompt("s", ("go",)), "m1") for w in workers for _ in range(5)]
        ray.get(refs, timeout=60)
        later = server.arrivals[start:]
        t429 = later[0].time
        # requests granted before the pause reached the limiter may still land after the 429 (by
        # up to 0.1 s on a loaded 2-core machine, seen in CI); the 0.5 s grace is five times that,
        # and the 2 s delay leaves 1.5 s in which nobody may send
        early = [a.time - t429 for a in later[1:] if 0.5 < a.time - t429 < 2.0]
        assert early == [], early
        assert len(later) == 16 and time.time() - t429 >= 2.0
        pool.close()
