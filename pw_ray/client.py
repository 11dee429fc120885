"""The Python client: ``pw_ray.ParallelWorld``.

pw = pw_ray.ParallelWorld()                    # paper defaults, offline agents, local Ray
pw = pw_ray.ParallelWorld("configs/run.yaml", method="active")
result = pw.solve(task)
results = pw.solve_many(tasks)                 # many questions at once on one pool
"""

from __future__ import annotations

import asyncio
import os
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from pw_ray._calls import check_options, check_task, check_tasks, run_sync
from pw_ray._memory import release_freed_heap
from pw_ray.agents.backends import AgentBackend, Workers, open_backend
from pw_ray.agents.base import counting_queued
from pw_ray.agents.vlm import Ledger
from pw_ray.config import ActiveConfig, ProviderConfig, RunConfig, ScheduleConfig, SearchConfig, validate
from pw_ray.errors import ConfigError
from pw_ray.methods import Method, method_named
from pw_ray.search.interfaces import Pair, TaskWorld, Transition
from pw_ray.search.result import SolveResult
from pw_ray.search.timing import Clock, TimedWorld, timed_agents
from pw_ray.tasks.answers import score
from pw_ray.tasks.records import TaskRecord
from pw_ray.tasks.references import load_reference_images
from pw_ray.world.observation import Needs

if TYPE_CHECKING:
    from pw_ray.cluster.pool import SimulatorPool  # imports Ray: only where a pool is started


def _schedule(value: Any) -> ScheduleConfig:
    """``"alternating"``, ``"fixed"``, ``"verifier"``, an int K (fixed), or a ScheduleConfig / dict."""
    if isinstance(value, ScheduleConfig):
        return value
    where = "ParallelWorld(schedule=...)"
    if isinstance(value, int) and not isinstance(value, bool):
        return validate(ScheduleConfig, {"kind": "fixed", "fixed_k": value}, where)  # an int K is fixed_k
    if value in ("alternating", "fixed", "verifier"):
        return ScheduleConfig(kind=value)
    if isinstance(value, dict):
        return validate(ScheduleConfig, value, where)
    raise ConfigError(f"schedule must be 'alternating', 'fixed', 'verifier', an int K or a mapping, got {value!r}")


def _account(result: SolveResult, ledger: Ledger) -> None:
    s = result.stats
    s.model_calls, s.input_tokens, s.output_tokens = ledger.calls, ledger.input_tokens, ledger.output_tokens
    s.images_sent, s.model_retries, s.rate_limited = ledger.images, ledger.retries, ledger.rate_limited
    s.invalid_replies, s.cost = ledger.invalid_replies, ledger.cost
    s.unusable_replies, s.refusals = ledger.unusable_replies, ledger.refusals


@dataclass
class SolveProgress:
    """How far one solve got, kept up to date while it runs so that it can be read after a failure."""

    step: int | None = None
    """Depth of the deepest world the method asked for: ``0`` once the start view is rendered,
    ``t`` once it expands or probes worlds ``t`` actions deep (ParallelWorld's step ``t``);
    ``None`` while not even the start view exists (e.g. the scene did not compile)."""
    ledger: Ledger | None = None
    """The model calls this solve has made so far (zero for offline agents; ``None`` before the
    solve began), so that a failed question still shows what it spent."""


class _Tracked:
    """A TaskWorld that records in a :class:`SolveProgress` how deep the method has gone."""

    def __init__(self, world: TaskWorld, progress: SolveProgress) -> None:
        self._world = world
        self._progress = progress
        self._depth: dict[bytes, int] = {}  # depth of every state seen, from the root's 0

    @property
    def renders(self) -> int:
        return self._world.renders

    def _reach(self, pairs: Sequence[Pair]) -> list[int]:
        depths = [self._depth.get(state, 0) + 1 for state, _ in pairs]
        if depths:
            self._progress.step = max(self._progress.step or 0, *depths)
        return depths

    def _note(self, states: Iterable[bytes], depths: Sequence[int]) -> None:
        for state, depth in zip(states, depths, strict=True):
            self._depth.setdefault(state, depth)

    async def reset(self) -> Transition:
        root = await self._world.reset()
        self._note([root.state], [0])
        if self._progress.step is None:
            self._progress.step = 0
        return root

    async def probe(self, pairs: Sequence[Pair]) -> list[Transition]:
        depths = self._reach(pairs)
        out = await self._world.probe(pairs)
        self._note((p.state for p in out), depths)
        return out

    async def expand(self, pairs: Sequence[Pair]) -> list[Transition]:
        depths = self._reach(pairs)
        out = await self._world.expand(pairs)
        self._note((e.state for e in out), depths)
        return out

    async def close(self) -> None:
        await self._world.close()


def resolve_config(config: RunConfig | str | Path | None = None, **overrides: Any) -> RunConfig:
    """A RunConfig from a config (or YAML path) plus keyword overrides of top-level fields."""
    if config is None:
        cfg = RunConfig()
    elif isinstance(config, RunConfig):
        cfg = config
    elif isinstance(config, (str, Path)):
        cfg = RunConfig.from_yaml(config)
    else:
        raise ConfigError(f"config must be a RunConfig or a YAML path, got {type(config).__name__}")
    if "schedule" in overrides:
        schedule = _schedule(overrides.pop("schedule"))
        cfg = cfg.model_copy(update={"search": cfg.search.model_copy(update={"schedule": schedule})})
    unknown = sorted(set(overrides) - set(RunConfig.model_fields))
    if unknown:
        raise ConfigError(
            f"unknown ParallelWorld option(s) {unknown} (known: schedule, {', '.join(RunConfig.model_fields)})"
        )
    if overrides:
        # only the keys set explicitly, so that provider keys still merge over a preset
        merged = cfg.model_dump(exclude_unset=True)
        for key, value in overrides.items():
            merged[key] = value.model_dump(exclude_unset=True) if hasattr(value, "model_dump") else value
        cfg = RunConfig.from_dict(merged, source="ParallelWorld(...)")
    return cfg


class Session:
    """What a client holds from first use to :meth:`close`: Ray (started when something needs
    it), the simulator pool and the agent backends; and how one question runs on them."""

    def __init__(self, config: RunConfig) -> None:
        self.config = config
        self.pool: SimulatorPool | None = None
        """The simulator actors, once started (never for ``pool.backend: local``)."""
        self._backends: dict[str, AgentBackend] = {}

    def backend(self, name: str) -> AgentBackend:
        """The agents backend ``name``, opened on first use and kept until :meth:`close`."""
        if name not in self._backends:
            self._backends[name] = open_backend(name, self.config, self._start_workers)
        return self._backends[name]

    def start(self, agents: str) -> None:
        """Start Ray and the pool here, in the caller's thread, as far as a solve with backend
        ``agents`` needs them: Ray sets its signal handlers only from the main thread, and the sync
        calls may run their coroutine on a helper thread."""
        if self.config.pool.backend != "local":
            self.ensure_pool()
        elif self.backend(agents).uses_ray:
            self.ensure_ray()

    def ensure_ray(self) -> None:
        import ray

        if not ray.is_initialized():
            gl = os.environ.get("MUJOCO_GL", "egl")
            ray.init(
                address=os.environ.get("RAY_ADDRESS") or None,
                include_dashboard=False,
                log_to_driver=False,
                runtime_env={"env_vars": {"MUJOCO_GL": gl, "PYOPENGL_PLATFORM": gl}},
            )

    def ensure_pool(self) -> SimulatorPool | None:
        """The simulator pool, started on first use; ``None`` for ``pool.backend: local``."""
        if self.config.pool.backend == "local" or self.pool is not None:
            return self.pool
        from pw_ray.cluster.pool import SimulatorPool

        self.ensure_ray()
        self.pool = SimulatorPool(self.config.pool, self.config.world)
        return self.pool

    def _start_workers(self, provider: ProviderConfig) -> Workers:
        self.ensure_ray()
        from pw_ray.vlm.worker import VLMWorkerPool

        return VLMWorkerPool(provider, [provider.verifier_model, provider.answer_model], provider.workers)

    def world(self, task: TaskRecord, needs: Needs) -> TaskWorld:
        """One question's world: on the pool, or in this process for ``pool.backend: local``."""
        pool = self.ensure_pool()
        if pool is None:
            from pw_ray.cluster.local import LocalWorld  # MuJoCo in this process only when asked for

            return LocalWorld(task, self.config.world, needs)
        from pw_ray.cluster.world import RayWorld

        return RayWorld(pool, task, needs)

    async def solve(
        self,
        task: TaskRecord,
        method: Method,
        backend: AgentBackend,
        config: RunConfig,
        progress: SolveProgress | None = None,
    ) -> SolveResult:
        """Solve ``task`` with ``method`` and ``backend``'s agents under ``config``, and grade it."""
        refs = load_reference_images(task)
        backend.check(task, refs)  # before any simulator work
        world = self.world(task, method.needs(backend.needs, config.search))
        if progress is not None:
            world = _Tracked(world, progress)
        clock = Clock()  # busy time: the simulators' own seconds and the agents' calls
        timed, roles = TimedWorld(world, clock), timed_agents(backend.agents, clock)
        try:
            # one ledger per solve: concurrent solves of the same task id keep separate accounts
            with backend.usage() as spent, counting_queued() as queued:
                if progress is not None:
                    progress.ledger = spent
                blind = task.without_answer()  # the search never holds the ground truth
                result = await method.solve(blind, timed, roles, refs, config)
            result.correct = score(task, result.parsed) if task.answer is not None else None
            _account(result, spent)
            clock.fill(result.stats, limiter_wait_s=spent.limiter_wait_s, queued_s=queued.seconds)
            return result
        finally:
            await world.close()

    def close(self) -> None:
        """Shut the pool down and close the backends (their workers); Ray itself stays, for the
        other clients that may share it."""
        if self.pool is not None:
            self.pool.shutdown()
            self.pool = None
        for backend in self._backends.values():
            backend.close()


class ParallelWorld:
    """Solve questions with ParallelWorld search or a baseline, on a Ray pool of simulators.

    With no arguments: the paper's search defaults, the offline agents and a local Ray cluster
    (started if none is running; ``RAY_ADDRESS`` is respected). Use as a context manager, or
    call :meth:`close`, to release the simulator actors.
    """

    def __init__(self, config: RunConfig | str | Path | None = None, **overrides: Any) -> None:
        self.config = resolve_config(config, **overrides)
        self.session = Session(self.config)
        self.agents = self.session.backend(self.config.agents).agents  # a bad backend fails here

    def close(self) -> None:
        self.session.close()

    def __enter__(self) -> ParallelWorld:
        return self

    def __repr__(self) -> str:
        c = self.config
        kind = c.search.schedule.kind
        schedule = f"K={c.search.schedule.fixed_k}" if kind == "fixed" else kind
        pool = "local" if c.pool.backend == "local" else f"ray x{c.pool.actors}"
        return (
            f"ParallelWorld(method={c.method!r}, agents={c.agents!r}, schedule={schedule}, "
            f"max_steps={c.search.max_steps}, pool={pool}, concurrency={c.concurrency})"
        )

    def __exit__(self, *exc: object) -> None:
        self.close()

    async def solve_async(
        self,
        task: TaskRecord,
        method: str | None = None,
        search: SearchConfig | None = None,
        agents: str | None = None,
        *,
        progress: SolveProgress | None = None,
        active: ActiveConfig | None = None,
    ) -> SolveResult:
        """Solve one question (inside a running event loop).

        ``search`` overrides ``config.search`` and ``active`` ``config.active``; ``agents`` names another agents backend
        (``offline``, ``vlm`` or a provider preset) for this call; ``progress``, if given, is kept
        up to date while the question runs (how far it got, also when it fails).
        """
        try:
            task = check_task(task, "solve()")
            check_options(method, search, agents, "solve()")
            if active is not None and not isinstance(active, ActiveConfig):
                raise ConfigError(f"solve(): active must be a pw_ray.config.ActiveConfig, got {type(active).__name__}")
            backend = self.session.backend(agents or self.config.agents)
            chosen = method_named(method or self.config.method)
            config = self.config if search is None else self.config.model_copy(update={"search": search})
            config = config if active is None else config.model_copy(update={"active": active})
            return await self.session.solve(task, chosen, backend, config, progress)
        finally:
            # the question's search tree is garbage now; without this the driver stays at the
            # heaviest question's high-water mark (pw_ray/_memory.py)
            release_freed_heap()

    def solve(
        self,
        task: TaskRecord,
        method: str | None = None,
        search: SearchConfig | None = None,
        agents: str | None = None,
        *,
        progress: SolveProgress | None = None,
    ) -> SolveResult:
        """Solve one question (also inside a running event loop, e.g. Jupyter); see :meth:`solve_async`."""
        self.session.start(agents if isinstance(agents, str) and agents else self.config.agents)
        return run_sync(self.solve_async(task, method, search, agents, progress=progress))

    async def solve_many_async(
        self,
        tasks: Iterable[TaskRecord],
        method: str | None = None,
        on_result: Callable[[SolveResult], None] | None = None,
        search: SearchConfig | None = None,
        agents: str | None = None,
    ) -> list[SolveResult]:
        """Solve many questions concurrently (at most ``config.concurrency`` at once), in input order."""
        todo: Sequence[TaskRecord] = check_tasks(tasks, "solve_many()")
        check_options(method, search, agents, "solve_many()")
        if on_result is not None and not callable(on_result):
            raise ConfigError(f"solve_many(): on_result must be callable, got {type(on_result).__name__}")
        gate = asyncio.Semaphore(self.config.concurrency)

        async def one(task: TaskRecord) -> SolveResult:
            async with gate:
                result = await self.solve_async(task, method, search, agents)
            if on_result is not None:
                on_result(result)
            return result

        return list(await asyncio.gather(*(one(t) for t in todo)))

    def solve_many(
        self,
        tasks: Iterable[TaskRecord],
        method: str | None = None,
        on_result: Callable[[SolveResult], None] | None = None,
        search: SearchConfig | None = None,
        agents: str | None = None,
    ) -> list[SolveResult]:
        """Solve many questions concurrently on one pool; ``on_result`` is called as each finishes.

        Works inside a running event loop too (e.g. Jupyter); see :meth:`solve_many_async`."""
        self.session.start(agents if isinstance(agents, str) and agents else self.config.agents)
        return run_sync(self.solve_many_async(tasks, method, on_result, search, agents))
