"""``pw-ray bench``: suites x variants on one cluster, resumable, with progress anywhere.

Which rows a resumed run keeps and which it runs again is :mod:`pw_ray.bench.identity`'s rule;
the progress display is :mod:`pw_ray.bench.progress`.

A question that raises does not stop the run: it becomes a ``failed`` row (error type, one-line
message, the step it reached) while the other questions go on, and the next run retries it.
``max_failures`` stops a run that is failing everywhere: no new question starts once that many
have failed, the questions in flight finish and are recorded, and the outcome says why it stopped.
"""

from __future__ import annotations

import asyncio
import contextlib
import functools
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from pw_ray.agents.backends import check_backends, provider_for
from pw_ray.agents.vlm import Ledger
from pw_ray.bench import identity
from pw_ray.bench.log import RESULTS, Row, RowError, RunFolder, RunMeta, RunSession, TraceTask, now
from pw_ray.bench.progress import BenchProgress
from pw_ray.bench.report.tree import route_ids
from pw_ray.client import ParallelWorld, SolveProgress
from pw_ray.config import RunConfig, ScheduleConfig, SearchConfig, VariantConfig
from pw_ray.errors import BenchError, ConfigError, Interrupted, one_line
from pw_ray.methods import method_named
from pw_ray.search.result import SolveResult
from pw_ray.tasks.loader import load_tasks
from pw_ray.tasks.records import TaskRecord
from pw_ray.world.imaging import decode_image, encode_thumbnail

#: What a bench trace keeps where the config leaves ``search.route_images`` and
#: ``search.thumbnails`` unset: the route's images, and a thumbnail of this size of every candidate.
BENCH_THUMBNAILS = 96

#: The longest side of a route image in a ``bench.trace: route`` trace: what the question page shows.
ROUTE_SIDE = 240


@functools.cache
def load_profile(path: str) -> RunConfig:
    """A variant's profile (``bench.variants.*.profile``), loaded once per run."""
    if not Path(path).is_file():
        raise ConfigError(
            f"bench.variants.*.profile: {path!r} is not a file (a config YAML, from the current directory)"
        )
    return RunConfig.from_yaml(path)


def variant_config(config: RunConfig, variant: VariantConfig) -> RunConfig:
    """``config`` as the variant runs it: its profile's search and active sections, its fixed K,
    and what its traces keep."""
    if variant.profile is not None:
        profile = load_profile(variant.profile)
        if profile.method != variant.method:
            raise ConfigError(
                f"bench variant {variant.name!r}: profile {variant.profile} is for method {profile.method!r}, "
                f"the variant's is {variant.method!r}"
            )
        config = config.model_copy(update={"search": profile.search, "active": profile.active})
    return config.model_copy(update={"search": _traced(config, variant)})


def variant_search(config: RunConfig, variant: VariantConfig) -> SearchConfig:
    """The variant's search settings (:func:`variant_config`)."""
    return variant_config(config, variant).search


def _traced(config: RunConfig, variant: VariantConfig) -> SearchConfig:
    """``config.search`` with the variant's fixed K, and what its traces keep (``bench.trace``:
    no images for ``none``, candidates at the render size for ``full``)."""
    search, given, level = config.search, config.search.model_fields_set, config.bench.trace
    images = (search.route_images if "route_images" in given else True) and level != "none"
    size = max(config.world.render.width, config.world.render.height) if level == "full" else BENCH_THUMBNAILS
    thumbnails = (search.thumbnails if "thumbnails" in given else size) if images else 0
    search = search.model_copy(update={"route_images": images, "thumbnails": thumbnails})
    if variant.fixed_k is not None:
        search = search.model_copy(update={"schedule": ScheduleConfig(kind="fixed", fixed_k=variant.fixed_k)})
    return search


def _identity(
    variant: VariantConfig, task: TaskRecord, agents: str, search: SearchConfig | None = None
) -> dict[str, Any]:
    return {
        "variant": variant.name,
        "method": variant.method,
        "agents": agents,
        "width": method_named(variant.method).width(variant.fixed_k, search),
        "task_id": task.id,
        "category": task.big_task,
        "subcategory": task.small_task,
    }


def row_of(
    variant: VariantConfig, task: TaskRecord, result: SolveResult, agents: str = "", search: SearchConfig | None = None
) -> Row:
    """The row of a solved question; ``search`` (the variant's) names its width."""
    s = result.stats
    return Row(
        **_identity(variant, task, agents, search),
        status="ok",
        answer=result.answer,
        parsed=list(result.parsed) if isinstance(result.parsed, tuple) else result.parsed,
        correct=result.correct,
        forced=result.forced,
        confidence=result.confidence,
        steps=s.steps,
        stop_reason=s.stop_reason,
        wall_s=round(s.wall_s, 4),
        busy_s=s.busy_s,
        sim_s=s.sim_s,
        agent_s=s.agent_s,
        limiter_wait_s=s.limiter_wait_s,
        agent_calls=s.agent_calls,
        model_calls=s.model_calls,
        input_tokens=s.input_tokens,
        output_tokens=s.output_tokens,
        rate_limited=s.rate_limited,
        unusable_replies=s.unusable_replies,
        refusals=s.refusals,
        cost=s.cost,
        renders=s.renders,
        candidates=s.candidates,
        duplicates_pruned=s.duplicates_pruned,
        **({"forced_reasoning": result.reasoning} if result.forced else {}),
    )


def failed_row(
    variant: VariantConfig,
    task: TaskRecord,
    exc: BaseException,
    step: int | None,
    wall_s: float,
    agents: str = "",
    spent: Ledger | None = None,
    search: SearchConfig | None = None,
) -> Row:
    """The row of a question that raised: the error, no verdict, and what it spent on model
    calls before it failed (``spent``; zero for offline agents).

    Counts are present so that every row has the same columns; tables must leave failed rows out
    of accuracy and means, and say how many they left out.
    """
    return Row(
        **_identity(variant, task, agents, search),
        status="failed",
        error=RowError(type=type(exc).__name__, message=one_line(exc), step=step),
        answer=None,
        parsed=None,
        correct=None,
        confidence=None,
        forced=False,
        steps=0,
        stop_reason="failed",
        wall_s=round(wall_s, 4),
        agent_calls=0,
        model_calls=spent.calls if spent else 0,
        input_tokens=spent.input_tokens if spent else 0,
        output_tokens=spent.output_tokens if spent else 0,
        rate_limited=spent.rate_limited if spent else 0,
        unusable_replies=spent.unusable_replies if spent else 0,
        refusals=spent.refusals if spent else 0,
        cost=spent.cost if spent else 0.0,
        renders=0,
        candidates=0,
        duplicates_pruned=0,
    )


@dataclass
class BenchOutcome:
    out: Path
    ran: int
    """Rows written by this run (ok and failed)."""
    skipped: int
    """Questions already done (``ok`` rows) when the run began."""
    rows: list[dict[str, Any]]
    """Every row of results.jsonl after the run, as written."""
    errors: list[str]
    failed: int = 0
    """Questions of this run that failed (their rows say why; the next run retries them)."""
    retried: int = 0
    """Failed rows of earlier runs taken out to run again."""
    stopped: str | None = None
    """Why the run stopped before starting every question (``max_failures``), else ``None``."""
    rerun: int = 0
    """Rows whose identity changed since they were written: run again (old rows in superseded.jsonl)."""
    reasons: list[str] = field(default_factory=list)
    """What changed for the rerun rows: settings keys, tasks, code version."""


def load_suites(suites: Sequence[str], *, skip_bad: bool, limit: int | None) -> tuple[list[TaskRecord], list[str]]:
    """The tasks of every suite (``limit`` per suite); a task id in two suites is an error naming both."""
    tasks: list[TaskRecord] = []
    errors: list[str] = []
    origin: dict[str, str] = {}
    for suite in suites:
        loaded = load_tasks(suite, skip_bad=skip_bad)
        errors += loaded.errors
        for task in loaded:
            where = f"suite {suite!r}" + (f" ({task.source})" if task.source and task.source != suite else "")
            if task.id in origin:
                raise BenchError(
                    f"task id {task.id!r} is in {origin[task.id]} and in {where}: a row is named by its variant "
                    "and task id, so task ids must be unique across bench.suites"
                )
            origin[task.id] = where
        tasks += list(loaded)[:limit] if limit else list(loaded)
    return tasks, errors


def run_bench(
    config: RunConfig,
    out: Path,
    *,
    source: str = "",
    progress: bool | None = None,
    max_failures: int | None = None,
    client: ParallelWorld | None = None,
) -> BenchOutcome:
    """Run (or resume) the benchmark described by ``config.bench`` into ``out``.

    Holds ``out``'s lock throughout (a second run on it fails at once). Failed rows of earlier
    runs are run again. With ``max_failures``, no new question starts once that many have failed
    in this run; ``BenchOutcome.stopped`` then says so. ``client``: run on this ParallelWorld
    (made from the same config, left open) instead of starting one.
    """
    if max_failures is not None and max_failures < 1:
        raise ConfigError(f"--max-failures must be at least 1, got {max_failures}")
    if client is not None and client.config != config:
        raise ConfigError("run_bench(client=...): the client was made from another config than the run's")
    with RunFolder(out).locked() as folder:
        return _run_locked(config, folder, source, progress, max_failures, client)


def _run_locked(
    config: RunConfig,
    folder: RunFolder,
    source: str,
    progress: bool | None,
    max_failures: int | None,
    client: ParallelWorld | None,
) -> BenchOutcome:
    bench = config.bench
    # before run.json records this run: a misspelt preset is the run's error, not a failure of
    # every question
    check_backends(config, keys=False)
    tasks, errors = load_suites(bench.suites, skip_bad=bench.skip_bad, limit=bench.limit)
    out = folder.root
    plan, variants = plan_bench(config, folder, tasks, repair=True)
    # the retry rule: failed rows of this run's scope run again (others, e.g. of variants left
    # out with --variants, stay as they are)
    retried = folder.take_failed({r.key for r in plan.failed})
    meta = _begin_session(folder, config, source, variants, plan)
    folder.supersede(plan.stale)
    todo = plan.todo
    counts = {v.name: sum(1 for w, _ in todo if w is v) for v in bench.variants}
    mode = bench.progress if progress is None else ("auto" if progress else "off")
    notes = [
        f"{out}: {plan.kept} rows kept, {len(plan.stale)} to rerun, {len(plan.failed)} failed to retry, {plan.new} new"
    ]
    notes += [f"rerun because {reason}" for reason in plan.reasons]
    models = any(provider_for(name, config) is not None for name in config.agent_backends())
    bar = BenchProgress(counts, config.concurrency, mode, bench.progress_every_s, notes=notes, models=models)
    bar.seed([r.data() for r in folder.rows()])  # kept rows: each variant's time per question, for the ETA
    written: list[Row] = []
    failures: list[RowError] = []  # of this run's failed questions

    def record(row: Row) -> None:
        row = row.model_copy(update=plan.stamps[row.key])
        folder.record(row)  # after its trace: a row means its trace is complete
        if row.error is not None:
            failures.append(row.error)
        written.append(row)
        bar.update(row.data())

    async def run_all(pw: ParallelWorld) -> None:
        gate = asyncio.Semaphore(config.concurrency)
        configs = {v.name: variant_config(config, v) for v in bench.variants}

        async def one(variant: VariantConfig, task: TaskRecord) -> None:
            async with gate:
                if max_failures is not None and len(failures) >= max_failures:
                    return  # stopping: start nothing new
                agents = variant.agents or config.agents
                ours = configs[variant.name]
                reached = SolveProgress()
                started = time.perf_counter()
                try:
                    result = await pw.solve_async(
                        task,
                        variant.method,
                        ours.search,
                        variant.agents,
                        progress=reached,
                        active=ours.active,
                    )
                    if bench.trace != "none":
                        _write_trace(folder, variant, task, result, bench.trace)
                    row = row_of(variant, task, result, agents, ours.search)
                except Exception as exc:  # one question's failure is its own row, not the run's end
                    took = time.perf_counter() - started
                    row = failed_row(variant, task, exc, reached.step, took, agents, reached.ledger, ours.search)
                record(row)

        await asyncio.gather(*(one(v, t) for v, t in todo))

    interrupted = True
    try:
        if todo:
            with contextlib.nullcontext(client) if client is not None else ParallelWorld(config) as pw, bar:
                asyncio.run(run_all(pw))
        interrupted = False
    except KeyboardInterrupt:
        raise Interrupted(
            f"interrupted; the {len(written)} rows finished in this run are kept in {out / RESULTS} "
            "(rerun the same command to resume)"
        ) from None
    finally:
        folder.end(meta, len(written), interrupted)
    stopped = None
    if max_failures is not None and len(failures) >= max_failures and len(written) < len(todo):
        last = failures[-1]
        stopped = (
            f"stopped after {len(failures)} failed questions (--max-failures {max_failures}); "
            f"{len(todo) - len(written)} not started. Last error: {last.type}: {last.message}. "
            f"Rerun to retry the failed ones."
        )
    return BenchOutcome(
        out,
        ran=len(written),
        skipped=plan.kept,
        rows=[r.data() for r in folder.rows()],
        errors=errors,
        failed=len(failures),
        retried=len(retried),
        stopped=stopped,
        rerun=len(plan.stale),
        reasons=plan.reasons,
    )


def plan_bench(
    config: RunConfig, folder: RunFolder, tasks: Sequence[TaskRecord], *, repair: bool = False
) -> tuple[identity.Plan, list[tuple[VariantConfig, dict[str, Any]]]]:
    """Which rows of ``folder`` the run keeps and what it runs; ``repair`` cuts off a partial last row."""
    variants = [
        (v, identity.variant_settings(variant_config(config, v), v, variant_search(config, v)))
        for v in config.bench.variants
    ]
    known = folder.meta().settings
    return identity.plan_run(folder.rows(repair=repair), variants, tasks, known), variants


def _begin_session(
    folder: RunFolder,
    config: RunConfig,
    source: str,
    variants: Sequence[tuple[VariantConfig, dict[str, Any]]],
    plan: identity.Plan,
) -> RunMeta:
    """Record this run in ``run.json``: versions, task files, the settings of every variant, the plan."""
    session = RunSession(
        started=now(),
        ended=None,
        config_source=source,
        **identity.versions(),
        code_version=identity.code_version(),
        task_files=identity.suite_hashes(config.bench.suites),
        planned={"kept": plan.kept, "rerun": len(plan.stale), "new": plan.new},
        rerun_reasons=plan.reasons,
    )
    hashes = {v.name: identity.settings_hash(s) for v, s in variants}
    settings = {hashes[v.name]: s for v, s in variants}
    return folder.begin(session, hashes, settings, config.model_dump(mode="json"))


def _write_trace(folder: RunFolder, variant: VariantConfig, task: TaskRecord, result: SolveResult, level: str) -> None:
    about = TraceTask(
        id=task.id,
        category=task.big_task,
        subcategory=task.small_task,
        question=task.question,
        options=task.options,
        answer=task.answer,
    )
    route, thumbnails = result.route_images, result.thumbnails
    if level == "route":  # the size the question page shows them at; full keeps them as rendered
        route = [encode_thumbnail(decode_image(image), ROUTE_SIDE) for image in route]
        thumbnails = shown_thumbnails(result, route)
    folder.write_trace(variant.name, about, result.to_dict(), route, thumbnails)


def shown_thumbnails(result: SolveResult, route: Sequence[bytes]) -> dict[int, bytes]:
    """The node images a ``route`` trace keeps: what the question page shows as pictures.

    A node kept at its step keeps its thumbnail; a node of the final route shows its route image
    instead (the same view, larger, stored anyway, so it costs no file). A candidate that was not
    kept keeps none: nine in ten candidates are not, and their thumbnails were most of a run's
    bytes; the trace and the tree still hold their action, rank and parent.
    """
    nodes, steps = result.nodes, result.steps
    top = steps[-1].kept[0] if steps and steps[-1].kept else None
    chain = route_ids(nodes, top)
    # route_images holds one image per node of the final route, root first; a route whose images
    # do not match its nodes one to one (a method that records none) keeps its thumbnails
    pictures = dict(zip(chain, route, strict=True)) if len(chain) == len(route) else {}
    kept = {n["id"] for n in nodes if n["kept"]}
    return {i: pictures.get(i, jpeg) for i, jpeg in result.thumbnails.items() if i in kept}
