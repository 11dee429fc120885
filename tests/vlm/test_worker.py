"""VLM workers and the shared limiter survive: kills, shared models, clients that close."""

from __future__ import annotations

import asyncio
import json
import re
from collections.abc import Iterator
from typing import Any

import pytest

from pw_ray import ParallelWorld, load_tasks
from pw_ray.config import ProviderConfig, WorldConfig
from pw_ray.errors import PwRayError, VLMRequestError, VLMWorkerError
from pw_ray.vlm.messages import Prompt
from pw_ray.vlm.ratelimit import existing_limiter, limiter_actor
from pw_ray.vlm.worker import VLMWorkerPool, limits_of

from .server import LoopbackServer, Scripted

pytestmark = pytest.mark.ray


def _strings(value: Any) -> Iterator[str]:
    if isinstance(value, str):
        yield value
    elif isinstance(value, dict):
        for v in value.values():
            yield from _strings(v)
    elif isinstance(value, list):
        for v in value:
            yield from _strings(v)


def responder(body: Any) -> str:
    """A confident model: ranks candidates as listed, answers with the first option."""
    text = "\n".join(_strings(body))
    ids = re.findall(r"^Candidate (\S+): actions", text, flags=re.M)
    if ids:
        return json.dumps({"ranking": ids, "reasoning": "as listed"})
    options = re.search(r"^Options: (.+)$", text, flags=re.M)
    answer = options.group(1).split("; ")[0] if options else "unknown"
    actions = re.search(r"^Executable actions: (.+)$", text, flags=re.M)
    action = actions.group(1).split("; ")[0] if actions else "stop"
    return json.dumps({"answer": answer, "confidence": 0.95, "reasoning": "seen", "action": action})


def provider(server: LoopbackServer, name: str, **kw: Any) -> ProviderConfig:
    return ProviderConfig.model_validate(
        {"name": name, "base_url": server.url, "api_key_env": "", "verifier_model": "m", "answer_model": "m", **kw}
    )


def actor_id(handle: Any) -> str:
    return str(handle._actor_id.hex())


async def gather_calls(pool: VLMWorkerPool, n: int, model: str = "m") -> list[Any]:
    return list(await asyncio.gather(*(pool.complete(Prompt("s", (f"call {i}",)), model) for i in range(n))))


def test_one_model_for_both_roles(ray_cluster: object, world_config: WorldConfig) -> None:
    with LoopbackServer(responder=responder) as server:
        cfg = provider(server, "same-model")
        task = load_tasks("builtin:mini").by_id("occlusion-000")
        with ParallelWorld(agents="vlm", provider=cfg, world=world_config, pool={"backend": "local"}) as pw:
            result = pw.solve(task, method="passive")
        assert result.parsed in ("ball", "cylinder") and result.stats.model_calls == 1
    assert existing_limiter("same-model", "m") is None  # the last client out killed it


def test_the_limiter_killed_mid_run(ray_cluster: object) -> None:
    import ray

    with LoopbackServer(latency=0.02) as server:
        # 4 requests per 0.5 s: most of the 12 calls are queued on the limiter when it dies
        pool = VLMWorkerPool(provider(server, "kill-limiter", requests_per_minute=4, window_s=0.5), ["m"], 2)

        async def run() -> tuple[list[Any], Any]:
            calls = asyncio.ensure_future(gather_calls(pool, 12))
            while len(server.arrivals) < 2:
                await asyncio.sleep(0.01)
            first = existing_limiter("kill-limiter", "m")
            ray.kill(first, no_restart=True)
            return await asyncio.wait_for(calls, 60), first

        try:
            replies, first = asyncio.run(run())
            assert len(replies) == 12 and all(r.text for r in replies)
            again = existing_limiter("kill-limiter", "m")
            assert again is not None and actor_id(again) != actor_id(first)  # recreated, and used
            assert pool.replaced == 0  # the workers outlived the limiter
            assert asyncio.run(gather_calls(pool, 1))[0].text  # and later calls still go
        finally:
            pool.close()
    assert existing_limiter("kill-limiter", "m") is None


@pytest.mark.parametrize("workers", [1, 2])
def test_a_worker_killed_mid_run(ray_cluster: object, workers: int) -> None:
    import ray

    # slow replies: every call has reached the server, and none has its reply, at the kill
    with LoopbackServer(latency=2.0) as server:
        pool = VLMWorkerPool(provider(server, f"kill-worker-{workers}"), ["m"], workers)

        limiters: list[str] = []

        async def run() -> list[Any]:
            calls = asyncio.ensure_future(gather_calls(pool, 6))
            while len(server.arrivals) < 6:
                await asyncio.sleep(0.01)
            limiters.append(actor_id(existing_limiter(f"kill-worker-{workers}", "m")))
            ray.kill(pool.handles[0], no_restart=True)  # with one worker, the limiter's creator
            return await asyncio.wait_for(calls, 60)

        try:
            replies = asyncio.run(run())
            limiters.append(actor_id(existing_limiter(f"kill-worker-{workers}", "m")))
            assert limiters[0] == limiters[1]  # the limiter did not die with a worker
            assert len(replies) == 6 and all(r.text for r in replies)
            assert pool.replaced == 1  # one replacement, however many of its calls noticed
            assert len(server.arrivals) > 6  # the dead worker's calls were sent again
            stats = ray.get(existing_limiter(f"kill-worker-{workers}", "m").stats.remote())
            assert stats["in_flight"] == 0  # the dead worker's grants do not hold the concurrency cap
        finally:
            pool.close()


def test_a_wedged_worker_is_replaced(ray_cluster: object) -> None:
    import os
    import signal

    import ray

    with LoopbackServer() as server:
        # call timeout (max_retries + 1) x timeout_s = 2 s, limiter time not counted
        pool = VLMWorkerPool(provider(server, "wedged", timeout_s=2.0, max_retries=0), ["m"], 2)
        try:
            pids = [ray.get(w.__ray_call__.remote(lambda _: os.getpid()), timeout=60) for w in pool.handles]
            os.kill(pids[0], signal.SIGSTOP)  # alive to Ray, answering nothing: the first call's worker
            replies = asyncio.run(gather_calls(pool, 1))
            assert replies[0].text  # answered by the other worker
            assert pool.replaced == 1 and len(server.arrivals) == 1
        finally:
            pool.close()  # kills the stopped worker too
    assert existing_limiter("wedged", "m") is None


def test_a_slow_limiter_is_not_a_failed_worker(ray_cluster: object) -> None:
    import ray

    with LoopbackServer() as server:
        # the call may take 2 s of its own (a loopback call took over 0.5 s on a loaded CI machine);
        # the limiter holds it 5 s (a 429's named delay), well past that timeout
        cfg = provider(server, "slow-limiter", window_s=0.2, timeout_s=2.0, max_server_delay_s=0.0, max_retries=0)
        pool = VLMWorkerPool(cfg, ["m"], 1)
        try:
            ray.get(pool.handles[0].__ray_ready__.remote(), timeout=60)
            limiter = limiter_actor("slow-limiter", "m", limits_of(cfg))
            ray.get(limiter.pause.remote(5.0), timeout=30)
            replies = asyncio.run(gather_calls(pool, 2))
            assert all(r.text for r in replies)
            assert all(r.limiter_wait_s > 2.0 for r in replies)  # they did wait for the limiter
            assert pool.replaced == 0 and len(server.arrivals) == 2
        finally:
            pool.close()
    assert existing_limiter("slow-limiter", "m") is None


def test_a_wait_on_the_limiter_past_its_bound_fails_the_call_and_replaces_nobody(ray_cluster: object) -> None:
    import ray

    with LoopbackServer() as server:
        cfg = provider(server, "stuck-limiter", window_s=0.2, timeout_s=5.0, max_server_delay_s=0.0, max_retries=0)
        cfg = cfg.model_copy(update={"max_limiter_wait_s": 0.5})
        pool = VLMWorkerPool(cfg, ["m"], 1)
        try:
            ray.get(pool.handles[0].__ray_ready__.remote(), timeout=60)
            limiter = limiter_actor("stuck-limiter", "m", limits_of(cfg))
            ray.get(limiter.pause.remote(30.0), timeout=30)
            with pytest.raises(VLMWorkerError, match="max_limiter_wait_s"):
                asyncio.run(gather_calls(pool, 1))
            assert pool.replaced == 0 and server.arrivals == []
        finally:
            pool.close()
    assert existing_limiter("stuck-limiter", "m") is None


def test_closing_one_of_two_clients_sharing_a_provider(ray_cluster: object) -> None:
    with LoopbackServer() as server:
        cfg = provider(server, "shared")
        a, b = VLMWorkerPool(cfg, ["m"], 1), VLMWorkerPool(cfg, ["m"], 1)
        try:
            asyncio.run(gather_calls(a, 1))
            asyncio.run(gather_calls(b, 1))
            limiter = existing_limiter("shared", "m")
            a.close()
            assert asyncio.run(gather_calls(b, 2))[1].text
            still = existing_limiter("shared", "m")
            assert still is not None and actor_id(still) == actor_id(limiter)  # b kept it alive
            with pytest.raises(PwRayError, match="pool is closed"):
                asyncio.run(gather_calls(a, 1))
        finally:
            a.close()
            b.close()
    assert existing_limiter("shared", "m") is None


def test_a_limiter_takes_the_limits_of_the_newest_client(ray_cluster: object) -> None:
    # a limiter left behind (say by a run that was killed and never detached) must not hold a
    # later run to its old limits
    import ray

    with LoopbackServer() as server:
        old = VLMWorkerPool(provider(server, "relimit", requests_per_minute=10), ["m"], 1)
        new = VLMWorkerPool(provider(server, "relimit", requests_per_minute=500), ["m"], 1)
        try:
            asyncio.run(gather_calls(old, 1))
            limiter = existing_limiter("relimit", "m")
            assert ray.get(limiter.stats.remote(), timeout=30)["requests_limit"] == 10
            asyncio.run(gather_calls(new, 1))
            assert ray.get(limiter.stats.remote(), timeout=30)["requests_limit"] == 500
        finally:
            old.close()
            new.close()


def test_errors_name_provider_model_and_reason_in_one_line(ray_cluster: object) -> None:
    with LoopbackServer() as server:
        pool = VLMWorkerPool(provider(server, "errors", verifier_model="v"), ["v", "m"], 1)
        server.script(Scripted(401, {"error": {"message": "bad key\nsecond line", "type": "authentication_error"}}))
        try:
            with pytest.raises(VLMRequestError) as caught:
                asyncio.run(gather_calls(pool, 1, model="v"))
        finally:
            pool.close()
    message = str(caught.value)
    assert message.startswith("provider 'errors' model 'v': HTTP 401")
    assert "\n" not in message and "\x1b" not in message and caught.value.status == 401
