"""Faults during a benchmark run: failing questions, SIGKILLs, a second bench, colliding names.

Every test ends by asserting what was recorded: each (variant, task) of the run exactly once in
results.jsonl, ok or failed, and nothing lost.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import pytest

from pw_ray import ParallelWorld
from pw_ray.bench import read_rows, run_bench
from pw_ray.bench.log import FAILURES, LOCK, RESULTS
from pw_ray.cli import main
from pw_ray.client import Session
from pw_ray.config import RunConfig
from pw_ray.errors import BenchError, RenderError, RunLockedError
from pw_ray.overrides import select_variants
from pw_ray.search.interfaces import Pair, TaskWorld, Transition
from pw_ray.tasks import load_tasks
from pw_ray.tasks.records import TaskRecord
from pw_ray.world.observation import Needs
from tests.faults.helpers import break_scene, config, export, keys, write_config

IDS = ("occlusion-000", "occlusion-001", "counting-000")


class _FailsDeep:
    """A TaskWorld that raises once the search asks for worlds ``depth`` actions deep."""

    def __init__(self, world: TaskWorld, depth: int) -> None:
        self._world, self._depth = world, depth
        self._deep: dict[bytes, int] = {}

    @property
    def renders(self) -> int:
        return self._world.renders

    async def reset(self) -> Transition:
        root = await self._world.reset()
        self._deep[root.state] = 0
        return root

    async def probe(self, pairs: Sequence[Pair]) -> list[Transition]:
        return await self._world.probe(pairs)

    async def expand(self, pairs: Sequence[Pair]) -> list[Transition]:
        if max(self._deep.get(s, 0) for s, _ in pairs) + 1 >= self._depth:
            raise RenderError(f"injected fault at depth {self._depth}\n\x1b[31msecond line\x1b[0m")
        out = await self._world.expand(pairs)
        for (state, _), exp in zip(pairs, out, strict=True):
            self._deep.setdefault(exp.state, self._deep.get(state, 0) + 1)
        return out

    async def close(self) -> None:
        await self._world.close()


class _FaultySession(Session):
    """A Session whose worlds of one task fail two actions deep (the seam is ``Session.world``)."""

    def __init__(self, cfg: RunConfig, task_id: str) -> None:
        super().__init__(cfg)
        self.task_id = task_id

    def world(self, task: TaskRecord, needs: Needs) -> TaskWorld:
        world = super().world(task, needs)
        return _FailsDeep(world, 2) if task.id == self.task_id else world


class _FaultyClient(ParallelWorld):
    """ParallelWorld on a :class:`_FaultySession`."""

    def __init__(self, cfg: RunConfig, task_id: str) -> None:
        super().__init__(cfg)
        self.session = _FaultySession(self.config, task_id)


def test_failing_questions_become_rows_and_are_retried(tmp_path: Path) -> None:
    suite = export(tmp_path / "suite", IDS)
    good = break_scene(tmp_path / "suite", "occlusion-001")  # the middle task's scene fails to compile
    cfg = config([suite])
    out = tmp_path / "run"
    first = run_bench(cfg, out, progress=False, client=_FaultyClient(cfg, "counting-000"))
    rows = {(r["variant"], r["task_id"]): r for r in first.rows}
    assert keys(first.rows) == {(v, t): 1 for v in ("Passive", "K=2") for t in IDS}
    failed = {k for k, r in rows.items() if r["status"] == "failed"}
    # the broken scene fails both variants; the injected fault only the search, which goes 2 deep
    assert failed == {("Passive", "occlusion-001"), ("K=2", "occlusion-001"), ("K=2", "counting-000")}
    assert first.failed == 3 and first.stopped is None
    broken = rows[("K=2", "occlusion-001")]
    assert broken["correct"] is None and broken["error"]["type"] == "MJCFError"
    assert broken["error"]["step"] is None  # it never had a start view
    assert "invalid MJCF" in broken["error"]["message"]
    deep = rows[("K=2", "counting-000")]["error"]
    assert deep == {"type": "RenderError", "message": "injected fault at depth 2 | second line", "step": 2}
    assert all(r["status"] == "ok" and r["correct"] is not None for k, r in rows.items() if k not in failed)
    assert len(read_rows(out / FAILURES)) == 3

    # a run of one variant retries only its own failed rows: K=2's stay as they are
    passive = run_bench(select_variants(cfg, ["Passive"]), out, progress=False)
    assert (passive.retried, passive.ran, passive.failed) == (1, 1, 1)
    assert {k for k, r in keys_and_rows(read_rows(out / RESULTS)) if r["status"] == "failed"} == failed

    # the scene is repaired: the next run retries exactly the failed rows, and keeps one row per key
    (tmp_path / "suite" / "scenes" / "occlusion-001.xml").write_text(good)
    second = run_bench(cfg, out, progress=False)
    assert (second.retried, second.ran, second.skipped, second.failed) == (3, 3, 3, 0)
    assert keys(second.rows) == keys(first.rows)
    assert all(r["status"] == "ok" for r in second.rows)
    assert len(read_rows(out / FAILURES)) == 4  # the history of attempts is kept
    assert run_bench(cfg, out, progress=False).ran == 0


def keys_and_rows(rows: list[dict[str, Any]]) -> list[tuple[tuple[str, str], dict[str, Any]]]:
    return [((r["variant"], r["task_id"]), r) for r in rows]


def test_max_failures_stops_a_run_that_fails_everywhere(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    suite = export(tmp_path / "suite", IDS, broken=IDS)
    path = write_config(tmp_path / "bench.json", config([suite], concurrency=1))
    out = tmp_path / "run"
    assert main(["bench", "--config", str(path), "--out", str(out), "--quiet", "--max-failures", "2"]) == 2
    err = capsys.readouterr().err
    assert "stopped after 2 failed questions (--max-failures 2); 4 not started" in err
    assert "Last error: MJCFError" in err
    rows = read_rows(out / RESULTS)
    assert len(rows) == 2 and all(r["status"] == "failed" for r in rows) and len(keys(rows)) == 2
    with pytest.raises(SystemExit):
        main(["bench", "--out", str(out), "--max-failures", "0"])
    assert "expected a whole number of at least 1" in capsys.readouterr().err


def _bench(config_path: Path, out: Path) -> subprocess.Popen[bytes]:
    return subprocess.Popen(
        [sys.executable, "-m", "pw_ray", "bench", "--config", str(config_path), "--out", str(out), "--quiet"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        env={**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)},
    )


def _wait(proc: subprocess.Popen[bytes], ready: object, timeout: float = 240) -> None:
    deadline = time.time() + timeout
    while time.time() < deadline and proc.poll() is None and not ready():  # type: ignore[operator]
        time.sleep(0.02)


def test_sigkill_at_several_points_then_resume(tmp_path: Path) -> None:
    suite = export(tmp_path / "suite", IDS, broken=["occlusion-001"])
    cfg = config([suite], concurrency=1)
    path = write_config(tmp_path / "bench.json", cfg)
    out = tmp_path / "run"
    results = out / RESULTS
    expected = {(v, t): 1 for v in ("Passive", "K=2") for t in IDS}
    killed_with_work_left = 0
    for point in (0, 2, 4):  # rows in results.jsonl when the bench is killed
        proc = _bench(path, out)

        def ready(point: int = point, proc: subprocess.Popen[bytes] = proc) -> bool:
            locked = (out / LOCK).is_file() and (out / LOCK).read_text().strip() == str(proc.pid)
            return locked and len(read_rows(results)) >= point

        _wait(proc, ready)
        assert proc.poll() is None, "the bench ended before it could be killed"
        if point == 0:  # a second bench on the same folder is refused at once, naming the holder
            with pytest.raises(RunLockedError, match=rf"in use by another pw-ray bench \(pid {proc.pid}") as info:
                run_bench(cfg, out, progress=False)
            assert info.value.pid == proc.pid
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
        rows = read_rows(results)
        assert all(n == 1 for n in keys(rows).values())  # never a key twice, whatever the moment
        killed_with_work_left += sum(r["status"] == "ok" for r in rows) < 4
    assert killed_with_work_left >= 1
    with results.open("ab") as f:
        f.write(b'{"variant": "K=2", "task_id": "half a li')  # as if killed in the middle of a write
    final = run_bench(cfg, out, progress=False)
    assert keys(final.rows) == expected
    failed = {(r["variant"], r["task_id"]) for r in final.rows if r["status"] == "failed"}
    assert failed == {("Passive", "occlusion-001"), ("K=2", "occlusion-001")}
    attempts = read_rows(out / FAILURES)
    assert all(r["task_id"] == "occlusion-001" for r in attempts) and len(attempts) >= 2


def test_row_identity_names_cannot_collide_or_escape(tmp_path: Path) -> None:
    suite = export(tmp_path / "a", ["occlusion-000", "occlusion-001", "counting-000"])
    records = [json.loads(line) for line in suite.read_text().splitlines()]
    for record, new_id in zip(records, ["q 1", "q_1", ".."], strict=True):
        record["id"] = new_id
    suite.write_text("".join(json.dumps(r) + "\n" for r in records))
    cfg = config([suite], variants=[{"name": "..", "method": "passive"}, {"name": ".", "method": "passive"}])
    out = tmp_path / "run"
    done = run_bench(cfg, out, progress=False)
    assert keys(done.rows) == {(v, t): 1 for v in ("..", ".") for t in ("q 1", "q_1", "..")}
    traces = sorted((out / "traces").glob("*/*/trace.json"))
    assert len(traces) == 6  # six folders: none overwrote another
    for trace in traces:
        assert trace.resolve().is_relative_to((out / "traces").resolve())
        data = json.loads(trace.read_text())
        assert (data["variant"], data["task"]["id"]) in keys(done.rows)

    # the same ids in a second suite: refused before anything runs, naming both files
    other = export(tmp_path / "b", ["counting-000"])
    twice = config([export(tmp_path / "c", ["counting-000"]), other])
    with pytest.raises(
        BenchError, match=r"task id 'counting-000' is in suite '.*c/tasks\.jsonl'.* and in suite '.*b/tasks\.jsonl'"
    ):
        run_bench(twice, tmp_path / "run2", progress=False)
    assert not (tmp_path / "run2" / RESULTS).exists() and not (tmp_path / "run2" / "run.json").exists()


def test_a_failed_row_keeps_what_the_question_spent_on_models() -> None:
    from pw_ray.agents.vlm import Ledger
    from pw_ray.bench.runner import failed_row
    from pw_ray.config import VariantConfig
    from pw_ray.vlm.messages import Reply, Usage

    spent = Ledger(calls=3)
    spent.add(Reply("x", Usage(100, 20), "m", cost=0.01))
    task = load_tasks("builtin:mini")[0]
    row = failed_row(VariantConfig(name="A", method="active"), task, RenderError("boom"), 2, 1.0, "vlm", spent)
    assert (row.model_calls, row.input_tokens, row.output_tokens, row.cost) == (3, 100, 20, 0.01)
    offline = failed_row(VariantConfig(name="A", method="active"), task, RenderError("boom"), 2, 1.0)
    assert (offline.model_calls, offline.cost) == (0, 0.0)
