"""A simulator actor killed during a benchmark on the Ray pool, with one actor and with two.

The pool replaces the actor and resubmits its batch (with one actor, to the replacement): every
(variant, task) is recorded exactly once, with the decisions of an undisturbed in-process run.
An error raised inside an actor (a scene that does not compile) reaches the row as its own class
and one-line message, without Ray's remote traceback.
"""

from __future__ import annotations

import threading
import time
from pathlib import Path

import pytest

from pw_ray import ParallelWorld, load_tasks
from pw_ray.bench import BenchOutcome, run_bench
from pw_ray.errors import MJCFError
from tests.faults.helpers import config, export, keys

pytestmark = pytest.mark.ray

IDS = ("counting-000", "occlusion-000", "occlusion-001")
BROKEN = "occlusion-001"
DECISION = ("answer", "parsed", "correct", "steps", "candidates", "duplicates_pruned")


@pytest.fixture(scope="module")
def suite(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return export(tmp_path_factory.mktemp("suite"), IDS, broken=[BROKEN])


@pytest.fixture(scope="module")
def undisturbed(suite: Path, tmp_path_factory: pytest.TempPathFactory) -> dict[tuple[str, str], tuple[object, ...]]:
    clean = run_bench(config([suite]), tmp_path_factory.mktemp("clean"), progress=False)
    return {(r["variant"], r["task_id"]): tuple(r[k] for k in DECISION) for r in clean.rows if r["status"] == "ok"}


@pytest.mark.parametrize("actors", [1, 2])
def test_killing_an_actor_during_a_bench_loses_nothing(
    ray_cluster: object,
    suite: Path,
    undisturbed: dict[tuple[str, str], tuple[object, ...]],
    tmp_path: Path,
    actors: int,
) -> None:
    import ray

    cfg = config([suite], pool={"backend": "ray", "actors": actors, "call_timeout_s": 60.0})
    outcome: list[BenchOutcome] = []
    with ParallelWorld(cfg) as client:
        runner = threading.Thread(
            target=lambda: outcome.append(run_bench(cfg, tmp_path, progress=False, client=client))
        )
        runner.start()
        deadline = time.time() + 240
        while (
            time.time() < deadline
            and runner.is_alive()
            and (client.session.pool is None or client.session.pool.calls_started < 3)
        ):
            time.sleep(0.005)
        pool = client.session.pool
        assert pool is not None and runner.is_alive(), "the bench ended before an actor could be killed"
        ray.kill(pool.handles[0], no_restart=True)
        runner.join(timeout=300)
        assert not runner.is_alive()
        assert pool.replaced >= 1 and len(pool.handles) == actors

        (result,) = outcome
        assert keys(result.rows) == {(v, t): 1 for v in ("Passive", "K=2") for t in IDS}
        ok = {(r["variant"], r["task_id"]): tuple(r[k] for k in DECISION) for r in result.rows if r["status"] == "ok"}
        assert ok == undisturbed  # the same decisions as without the fault
        failed = [r for r in result.rows if r["status"] == "failed"]
        assert {r["task_id"] for r in failed} == {BROKEN}
        for row in failed:
            assert row["error"]["type"] == "MJCFError" and row["error"]["step"] is None
            message = row["error"]["message"]
            assert message.startswith(f"task {BROKEN}: invalid MJCF")
            assert "\x1b" not in message and "Traceback" not in message and "RayTaskError" not in message

        # the same error raised directly: its own class and message, not Ray's wrapper
        with pytest.raises(MJCFError) as info:
            client.solve(load_tasks(suite).by_id(BROKEN))
        assert type(info.value) is MJCFError and "Traceback" not in str(info.value)
