"""The simulator pool on the 2-CPU Ray fixture: end to end, identical to in-process, failover."""

from __future__ import annotations

import asyncio

import pytest

from pw_ray import ParallelWorld, load_tasks
from pw_ray.config import RunConfig
from pw_ray.search.result import SolveResult

pytestmark = pytest.mark.ray

MINI = load_tasks("builtin:mini")
#: One question of every subcategory: every method on every kind of scene, in a third of the time.
ONE_EACH = [t for t in MINI if t.id.endswith("-000")]
#: Small renders: the pool's behaviour, not pictures, is under test.
WORLD = {"render": {"width": 96, "height": 72}}
#: Short budgets: two of the schedule's wide steps and two narrow ones, so every method still
#: expands, prunes and replays on every scene, and the measurements that run to the budget stop
#: at four steps instead of fifteen.
BUDGETS = {"search": {"max_steps": 4}, "active": {"max_steps": 4}}


@pytest.fixture(scope="module")
def pw(ray_cluster: object):  # type: ignore[no-untyped-def]
    with ParallelWorld(world=WORLD, **BUDGETS) as client:
        yield client


def test_solve_many_completes_for_every_method(pw: ParallelWorld) -> None:
    for method in ("passive", "active", "parallelworld"):
        results = pw.solve_many(ONE_EACH, method=method)
        assert [r.task_id for r in results] == [t.id for t in ONE_EACH]
        assert all(r.method == method and r.correct is not None for r in results)
        assert all(r.stats.renders >= 1 for r in results)
    # the search explores: many candidates rendered, some duplicate worlds pruned
    assert sum(r.stats.duplicates_pruned for r in results) > 0


def test_ray_pool_decides_exactly_like_one_process(pw: ParallelWorld) -> None:
    local = ParallelWorld(RunConfig.from_dict({"pool": {"backend": "local"}, "world": WORLD, **BUDGETS}))
    for task in (MINI.by_id("occlusion-000"), MINI.by_id("slope-000")):
        assert pw.solve(task).decisions() == local.solve(task).decisions()


def test_killing_an_actor_mid_expansion_changes_nothing(pw: ParallelWorld) -> None:
    import ray

    task = MINI.by_id("counting-000")
    clean = pw.solve(task)
    pool = pw.session.ensure_pool()
    before = pool.replaced

    async def with_fault() -> SolveResult:
        run = asyncio.ensure_future(pw.solve_async(task))
        start = pool.calls_started
        while pool.calls_started < start + 12 and not run.done():  # well inside the search
            await asyncio.sleep(0.005)
        ray.kill(pool.handles[0], no_restart=True)
        return await run

    faulty = asyncio.run(with_fault())
    assert pool.replaced == before + 1
    assert faulty.decisions() == clean.decisions()
    assert len(pool.handles) == 2
