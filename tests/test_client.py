"""ParallelWorld's configuration surface (in-process pool: no Ray needed here)."""

from __future__ import annotations

import asyncio
import signal
import threading
import time
from collections.abc import Callable, Coroutine
from pathlib import Path
from typing import Any

import pytest

from pw_ray import ParallelWorld, RunConfig, load_tasks
from pw_ray._calls import run_sync
from pw_ray.errors import ConfigError

ROOT = Path(__file__).resolve().parents[1]


def test_defaults_are_the_paper_and_offline() -> None:
    pw = ParallelWorld()
    assert pw.config.method == "parallelworld" and pw.config.agents == "offline"
    assert (pw.config.search.max_steps, pw.config.search.gamma) == (15, 0.8)
    assert pw.config.search.schedule.kind == "alternating"


def test_keyword_overrides_and_yaml_paths() -> None:
    pw = ParallelWorld(ROOT / "configs" / "search" / "fixed_k3.yaml", method="active", concurrency=2)
    assert (pw.config.method, pw.config.concurrency, pw.config.search.schedule.fixed_k) == ("active", 2, 3)
    assert ParallelWorld(schedule=4).config.search.schedule.fixed_k == 4
    assert ParallelWorld(schedule="fixed").config.search.schedule.kind == "fixed"
    with pytest.raises(ConfigError, match=r"unknown ParallelWorld option\(s\) \['colour'\]"):
        ParallelWorld(colour="red")
    with pytest.raises(ConfigError, match="method"):
        ParallelWorld(method="magic")
    with pytest.raises(ConfigError, match="unknown agents backend or provider preset 'gpt'.*offline, vlm, anthropic"):
        ParallelWorld(agents="gpt")


def test_solve_in_process() -> None:
    task = load_tasks("builtin:mini").by_id("contact-001")
    pw = ParallelWorld(RunConfig(pool={"backend": "local"}))  # type: ignore[arg-type]
    result = pw.solve(task)
    assert result.method == "parallelworld" and result.correct is not None
    assert result.route and len(result.checkpoints) == result.stats.steps
    assert {n["id"] for n in result.nodes} >= {0}
    with pytest.raises(ConfigError, match="unknown method"):
        pw.solve(task, method="magic")


def test_per_call_agents_backend() -> None:
    import asyncio

    task = load_tasks("builtin:mini").by_id("contact-001")
    pw = ParallelWorld(RunConfig(pool={"backend": "local"}))  # type: ignore[arg-type]
    result = asyncio.run(pw.solve_async(task, "passive", agents="offline"))
    assert result.method == "passive"
    with pytest.raises(ConfigError, match="unknown agents backend or provider preset 'nope'"):
        asyncio.run(pw.solve_async(task, "passive", agents="nope"))


def test_solve_works_inside_a_running_event_loop_and_checks_its_arguments() -> None:
    import asyncio

    from pw_ray.errors import TaskError

    task = load_tasks("builtin:mini").by_id("contact-001")
    pw = ParallelWorld(RunConfig(pool={"backend": "local"}, world={"render": {"width": 96, "height": 72}}))  # type: ignore[arg-type]

    async def notebook_cell() -> list[str]:  # Jupyter runs cells inside a running loop
        one = pw.solve(task, "passive", None, "offline")
        many = pw.solve_many([task], "passive", None, None, "offline")
        return [one.method, *(r.method for r in many)]

    assert asyncio.run(notebook_cell()) == ["passive", "passive"]
    with pytest.raises(TaskError, match=r"solve\(\) takes a TaskRecord .*got dict .*TaskRecord\.from_record"):
        pw.solve({"id": "contact-001"})  # type: ignore[arg-type]
    with pytest.raises(TaskError, match="got one TaskRecord"):
        pw.solve_many(task)  # type: ignore[arg-type]
    with pytest.raises(TaskError, match=r"solve_many\(\) item 1 takes a TaskRecord .*got str"):
        pw.solve_many([task, "contact-001"])  # type: ignore[list-item]
    with pytest.raises(ConfigError, match="method must be a string"):
        pw.solve(task, 3)  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match="search must be a pw_ray.config.SearchConfig, got dict"):
        pw.solve(task, "parallelworld", {"max_steps": 2})  # type: ignore[arg-type]


def test_short_reprs_and_busy_time() -> None:
    task = load_tasks("builtin:mini").by_id("contact-001")
    pw = ParallelWorld(RunConfig(pool={"backend": "local"}, world={"render": {"width": 96, "height": 72}}), schedule=2)  # type: ignore[arg-type]
    assert repr(pw) == (
        "ParallelWorld(method='parallelworld', agents='offline', schedule=K=2, max_steps=15, pool=local, concurrency=4)"
    )
    result = pw.solve(task)
    text = repr(result)
    assert len(text) < 300 and text.startswith("SolveResult(task_id='contact-001', method='parallelworld', answer=")
    assert f"correct={result.correct}, steps={result.stats.steps})" in text
    s = result.stats
    assert s.sim_s is not None and s.sim_s > 0 and s.agent_s is not None and s.agent_s > 0
    assert s.busy_s == pytest.approx(s.sim_s + s.agent_s, abs=1e-3) and s.limiter_wait_s == 0.0


def test_bad_arguments_are_our_errors() -> None:
    from pw_ray.errors import TaskError

    pw = ParallelWorld(RunConfig(pool={"backend": "local"}))  # type: ignore[arg-type]
    with pytest.raises(TaskError, match=r"solve\(\) takes a TaskRecord .*got str 'occlusion-000'"):
        pw.solve("occlusion-000")  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match=r"ParallelWorld\(schedule=...\): fixed_k"):
        ParallelWorld(schedule=99)
    with pytest.raises(ConfigError, match=r"ParallelWorld\(schedule=...\): kind"):
        ParallelWorld(schedule={"kind": "wide"})


def test_progress_says_how_deep_a_solve_got() -> None:
    import asyncio

    from pw_ray.client import SolveProgress

    task = load_tasks("builtin:mini").by_id("contact-001")
    # without speculation the search asks for worlds t deep only at step t
    search = {"max_steps": 2, "speculate": False}
    pw = ParallelWorld(RunConfig(pool={"backend": "local"}, search=search))  # type: ignore[arg-type]
    passive, searched = SolveProgress(), SolveProgress()
    asyncio.run(pw.solve_async(task, "passive", progress=passive))
    result = asyncio.run(pw.solve_async(task, "parallelworld", progress=searched))
    assert passive.step == 0  # the start view only
    assert searched.step == result.stats.steps >= 1


def _interrupt_main_when(ready: Callable[[], bool]) -> threading.Thread:
    """Jupyter's "interrupt kernel": SIGINT to the main thread, once ``ready()`` holds."""

    def send() -> None:
        deadline = time.monotonic() + 120
        while not ready() and time.monotonic() < deadline:
            time.sleep(0.01)
        signal.pthread_kill(threading.main_thread().ident or 0, signal.SIGINT)

    sender = threading.Thread(target=send, daemon=True)
    sender.start()
    return sender


def _in_a_notebook_loop(cell: Callable[[], Coroutine[Any, Any, None]]) -> None:
    # a plain loop, as ipykernel's: asyncio.run would turn SIGINT into a cancellation itself
    loop = asyncio.new_event_loop()
    try:
        loop.run_until_complete(cell())
    finally:
        loop.close()


def test_an_interrupt_cancels_the_coroutine_on_the_helper_thread() -> None:
    started, cancelled = threading.Event(), threading.Event()

    async def work() -> None:
        started.set()
        try:
            await asyncio.sleep(120)
        except asyncio.CancelledError:
            cancelled.set()
            raise

    async def cell() -> None:
        sender = _interrupt_main_when(started.is_set)
        with pytest.raises(KeyboardInterrupt):
            run_sync(work())
        sender.join()

    _in_a_notebook_loop(cell)
    assert cancelled.is_set()  # cancelled, and its cleanup done, before the interrupt reached us
    assert not any(t.name == "pw-ray-solve" for t in threading.enumerate())


def test_a_second_interrupt_before_the_helper_loop_runs_still_cancels(monkeypatch: pytest.MonkeyPatch) -> None:
    """Both interrupts land while the helper thread has not reached its loop: the caller stops
    waiting at the second, and the coroutine still never runs behind its back."""
    gate, ran = threading.Event(), threading.Event()
    real_run = asyncio.run

    def slow_start(main: Coroutine[Any, Any, Any], **kw: Any) -> Any:
        gate.wait(60)  # the helper's loop starts only once both interrupts are in
        return real_run(main, **kw)

    async def work() -> None:
        ran.set()
        await asyncio.sleep(120)

    def interrupt_twice() -> None:
        main = threading.main_thread().ident or 0
        for _ in range(2):
            time.sleep(0.3)
            signal.pthread_kill(main, signal.SIGINT)
        time.sleep(0.3)
        gate.set()

    async def cell() -> None:
        sender = threading.Thread(target=interrupt_twice, daemon=True)
        sender.start()
        monkeypatch.setattr(asyncio, "run", slow_start)
        with pytest.raises(KeyboardInterrupt):
            run_sync(work())
        sender.join()

    _in_a_notebook_loop(cell)
    deadline = time.monotonic() + 30
    while any(t.name == "pw-ray-solve" for t in threading.enumerate()) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not any(t.name == "pw-ray-solve" for t in threading.enumerate())
    assert not ran.is_set()


def test_interrupting_solve_in_a_notebook_stops_the_search() -> None:
    from pw_ray.client import SolveProgress

    task = load_tasks("builtin:mini").by_id("contact-001")
    search = {"max_steps": 6, "speculate": False, "gamma": 1.0}  # gamma 1: no early stop
    pw = ParallelWorld(
        RunConfig(pool={"backend": "local"}, search=search, world={"render": {"width": 96, "height": 72}})
    )  # type: ignore[arg-type]
    progress = SolveProgress()

    async def cell() -> None:
        sender = _interrupt_main_when(lambda: (progress.step or 0) >= 1)
        with pytest.raises(KeyboardInterrupt):
            pw.solve(task, progress=progress)
        sender.join()

    _in_a_notebook_loop(cell)
    assert not any(t.name == "pw-ray-solve" for t in threading.enumerate())  # nothing runs on
    assert 1 <= (progress.step or 0) < 6


def test_what_a_solve_renders_follows_its_agents_and_method() -> None:
    """Raw-array agents get JPEG route images (not a PNG of every candidate); frames only where
    ParallelWorld's verifier reads them."""
    from pw_ray.config import SearchConfig
    from pw_ray.methods import METHODS
    from pw_ray.world.observation import Needs

    def _needs(agents: Needs, search: SearchConfig, method: str) -> Needs:
        return METHODS[method].needs(agents, search)

    offline = Needs(frames=False)
    traced = SearchConfig(route_images=True, thumbnails=64)
    assert _needs(offline, traced, "parallelworld") == Needs(image="jpeg", thumbnail=64, frames=False)
    assert _needs(offline, SearchConfig(), "active").image == "none"
    vlm = Needs(channels=(), image="png", frames=True)
    assert _needs(vlm, traced, "parallelworld").image == "png" and _needs(vlm, traced, "parallelworld").frames
    assert not _needs(vlm, traced, "active").frames and not _needs(vlm, traced, "passive").frames
