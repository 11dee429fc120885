"""RunFolder, the one owner of the results folder: what it reads, how it writes, when it may.

``fixtures/run-0.1.0`` is a folder as pw_ray 0.1.0 wrote it (two sessions, a failed row per
variant, a superseded row, traces): every reader here is checked against it, so that results
written before bench/log.py still load as they were.
"""

from __future__ import annotations

import json
import os
import re
import shutil
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from pw_ray import load_tasks
from pw_ray.agents.vlm import Ledger
from pw_ray.bench import COLUMNS, load_results
from pw_ray.bench.log import (
    FAILURES,
    GZIP_OVER,
    LOG_FORMAT,
    RESULTS,
    RUN_META,
    SUPERSEDED,
    TRACE,
    TRACE_GZ,
    Row,
    RowError,
    RunFolder,
    RunMeta,
    RunSession,
    TraceTask,
)
from pw_ray.bench.runner import failed_row
from pw_ray.cli import main
from pw_ray.config import VariantConfig
from pw_ray.errors import BenchError, RenderError, RunLockedError

from .report_runs import page_trees

FIXTURE = Path(__file__).parent / "fixtures" / "run-0.1.0"
PASSIVE_FAILED = ("Passive", "occlusion-001")
K2_OK = ("K=2", "occlusion-000")


@pytest.fixture
def old_run(tmp_path: Path) -> Path:
    """A copy of the 0.1.0 folder (the tests write to it)."""
    return Path(shutil.copytree(FIXTURE, tmp_path / "run"))


def _row(variant: str = "A", task_id: str = "t1", **fields: object) -> Row:
    return Row.model_validate({"variant": variant, "task_id": task_id, "status": "ok", "correct": True, **fields})


def _failed(variant: str = "A", task_id: str = "t2") -> Row:
    return _row(variant, task_id, status="failed", correct=None, error={"type": "RenderError", "message": "boom"})


def _snapshot(root: Path) -> dict[str, bytes]:
    return {p.relative_to(root).as_posix(): p.read_bytes() for p in sorted(root.rglob("*")) if p.is_file()}


def _fd_path(fd: int) -> str:
    return os.readlink(f"/proc/self/fd/{fd}")


def _spy(monkeypatch: pytest.MonkeyPatch, name: str, seen: Callable[..., object]) -> None:
    """Call ``seen`` with the arguments of every ``os.<name>`` call, then the real one."""
    real = getattr(os, name)

    def spy(*args: Any) -> Any:
        seen(*args)
        return real(*args)

    monkeypatch.setattr(os, name, spy)


# -- reading a 0.1.0 folder ------------------------------------------------------------------


def test_a_0_1_0_folder_reads_as_it_was_written(old_run: Path) -> None:
    folder = RunFolder(old_run)
    rows = folder.rows()
    assert [r.key for r in rows] == [("Passive", "occlusion-000"), PASSIVE_FAILED, ("K=2", "occlusion-001"), K2_OK]
    assert [r.status for r in rows] == ["ok", "failed", "failed", "ok"]
    assert rows[1].error is not None and rows[1].error.type == "MJCFError" and rows[1].correct is None
    assert all(r.settings_hash and r.task_hash and r.code_version == "pw_ray 0.1.0; mujoco 4.2.0" for r in rows)
    # typed, yet every field as written: nothing dropped, nothing added
    lines = (old_run / RESULTS).read_text().splitlines()
    assert [r.data() for r in rows] == [json.loads(line) for line in lines]
    assert len(folder.failures()) == 4 and all(r.failed for r in folder.failures())
    assert [r.key for r in folder.superseded()] == [K2_OK]

    meta = folder.meta()
    assert meta.log_format == 1 and LOG_FORMAT == 2  # a 0.1.0 run.json has no log_format: it is format 1
    assert meta.variants == {"Passive": "1a2e1c8fbd8b3254", "K=2": "6ca71eeb756157f8"}
    assert set(meta.variants.values()) | {"cbcc5328896b5c41"} <= set(meta.settings)  # the superseded row's too
    assert [s.ran for s in meta.sessions] == [4, 3] and meta.sessions[0].planned["new"] == 4
    assert meta.data() == json.loads((old_run / RUN_META).read_text())

    traces = dict(((t.variant, t.task.id), (path, t)) for path, t in folder.traces())
    assert set(traces) == {("Passive", "occlusion-000"), K2_OK}
    path, trace = traces[K2_OK]
    assert trace.route_images == ["route_00.jpg", "route_01.jpg", "route_02.jpg"] and len(trace.thumbnails) == 26
    assert all((path / name).is_file() for name in [*trace.route_images, *trace.thumbnails.values()])
    assert trace.model_dump(mode="json") == json.loads((path / TRACE).read_text())


def test_a_0_1_0_folder_reports(old_run: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rows = load_results(old_run)
    assert [(r["variant"], r["status"], r["counted"]) for r in rows] == [
        ("Passive", "ok", True),
        ("Passive", "failed", False),
        ("K=2", "failed", False),
        ("K=2", "ok", True),
    ]
    assert rows[1]["error_type"] == "MJCFError"
    assert main(["report", str(old_run)]) == 0
    assert "Passive" in capsys.readouterr().out and (old_run / "report" / "index.html").is_file()
    # its images stay where 0.1.0 wrote them, in the trace folders, and the pages show them there
    (page,) = [p for p in (old_run / "report" / "q").glob("*.html") if "occlusion-000" in p.name]
    text = page.read_text()
    srcs = re.findall(r"<img src='([^']+)'", text)
    assert len(srcs) == 3 + 1  # K=2's route, Passive's start; the tree's images are in its data
    (nodes,) = page_trees(text).values()
    thumbs = [n["image"] for n in nodes if n["image"] and n["depth"] > 0]  # the candidates' cards
    assert len(thumbs) == 26 + 1  # 0.1.0 kept a thumbnail of every candidate; a duplicate shows its twin's
    srcs += thumbs
    assert all(
        (page.parent / s).resolve().is_file() and "/traces/" in (page.parent / s).resolve().as_posix() for s in srcs
    )


def test_images_are_stored_once_per_question_by_their_hash(tmp_path: Path) -> None:
    start, other = b"\xff\xd8start", b"\xff\xd8other"
    folder = RunFolder(tmp_path)
    with folder.locked():
        folder.write_trace("A", TraceTask(id="q 1"), {}, [start, other], {0: start, 1: other})
        folder.write_trace("B", TraceTask(id="q 1"), {}, [start], {0: start})
        folder.write_trace("A", TraceTask(id="q2"), {}, [start], {})
    stored = sorted((tmp_path / "traces" / "images").rglob("*"))
    files = [p for p in stored if p.is_file()]
    assert len(files) == 3  # q 1: start and other, shared by A and B; q2: its own start
    traces = {(t.variant, t.task.id): (path, t) for path, t in folder.traces()}
    path, a = traces[("A", "q 1")]
    assert a.thumbnails["0"] == a.route_images[0] and (path / a.route_images[1]).read_bytes() == other
    assert folder.trace_file(path, a.route_images[0]) == (path / a.route_images[0]).resolve()
    assert folder.trace_file(path, "../../../run.json") is None  # nothing outside traces/


def test_a_large_trace_is_gzipped_and_reads_the_same(tmp_path: Path) -> None:
    folder = RunFolder(tmp_path)
    big = {"reasoning": "x" * (GZIP_OVER + 1)}
    with folder.locked():
        folder.write_trace("A", TraceTask(id="t1"), big, [], {})
        folder.write_trace("A", TraceTask(id="t2"), {"reasoning": "short"}, [], {})
    assert (folder.trace_dir("A", "t1") / TRACE_GZ).stat().st_size < GZIP_OVER / 10
    assert not (folder.trace_dir("A", "t1") / TRACE).exists() and (folder.trace_dir("A", "t2") / TRACE).is_file()
    assert {t.task.id: t.result for _, t in folder.traces()} == {"t1": big, "t2": {"reasoning": "short"}}
    with folder.locked():  # a rerun whose trace is small again leaves no stale gzipped one behind
        folder.write_trace("A", TraceTask(id="t1"), {"reasoning": "short"}, [], {})
    assert [t.result for _, t in folder.traces() if t.task.id == "t1"] == [{"reasoning": "short"}]


def test_the_report_outputs_are_written_through_the_folder_and_nothing_else(tmp_path: Path) -> None:
    folder = RunFolder(tmp_path)
    folder.write_outputs({"summary.md": b"# one", "report/index.html": b"a", "report/q/x.html": b"b"})
    folder.write_outputs({"summary.md": b"# two", "report/index.html": b"c"})
    assert (tmp_path / "summary.md").read_bytes() == b"# two"
    assert sorted(p.relative_to(tmp_path).as_posix() for p in tmp_path.rglob("*") if p.is_file()) == [
        "report/index.html",
        "summary.md",
    ]  # the old report is replaced whole: no stale page, no staging folder left
    for bad in ("results.jsonl", "report/../run.json", "summary.md/x", "traces/images/a.jpg"):
        with pytest.raises(BenchError, match="is not an output of the report"):
            folder.write_outputs({bad: b""})


def test_a_run_json_of_the_first_release_is_carried_on(tmp_path: Path) -> None:
    """run.json before row identities: a config hash, no sessions. The next session drops the hash."""
    (tmp_path / RUN_META).write_text(json.dumps({"config_hash": "abc", "config_source": "x.yaml", "pw_ray": "0.0.9"}))
    folder = RunFolder(tmp_path)
    assert folder.meta().sessions == [] and folder.meta().pw_ray == "0.0.9"
    with folder.locked():
        meta = folder.begin(RunSession(started="then", pw_ray="0.1.0"), {"A": "h1"}, {"h1": {"k": 1}}, {"c": 1})
        folder.end(meta, 3, False)
    data = json.loads((tmp_path / RUN_META).read_text())
    assert "config_hash" not in data and data["log_format"] == LOG_FORMAT and data["pw_ray"] == "0.1.0"
    assert data["settings"] == {"h1": {"k": 1}} and data["variants"] == {"A": "h1"}
    assert [(s["started"], s["ran"], s["interrupted"]) for s in data["sessions"]] == [("then", 3, False)]
    assert data["ended"] == data["sessions"][0]["ended"] is not None


def test_a_new_session_keeps_every_settings_hash_ever_used(old_run: Path) -> None:
    folder = RunFolder(old_run)
    before = folder.meta()
    with folder.locked():
        folder.end(folder.begin(RunSession(started="now"), {"A": "new"}, {"new": {"k": 2}}, {}), 0, True)
    after = folder.meta()
    assert set(after.settings) == set(before.settings) | {"new"} and after.variants == {"A": "new"}
    assert after.sessions[:2] == before.sessions and after.sessions[2].interrupted is True


# -- what is not a row, or not of this format ------------------------------------------------


@pytest.mark.parametrize(
    "line",
    [
        "not json",
        json.dumps({"variant": 3}),  # wrong type, and no task_id
        json.dumps([1, 2]),
        json.dumps({"variant": "A", "task_id": "t", "status": "maybe"}),
        json.dumps({"variant": "A", "task_id": "t", "status": "failed", "error": "boom"}),
    ],
    ids=["not-json", "wrong-shape", "a-list", "unknown-status", "error-not-an-object"],
)
def test_a_line_that_is_not_a_row_is_a_bench_error_naming_file_and_line(tmp_path: Path, line: str) -> None:
    good = json.dumps(_row().data())
    (tmp_path / RESULTS).write_text(f"{good}\n{line}\n{good}\n")
    with pytest.raises(BenchError, match=rf"^{re.escape(str(tmp_path / RESULTS))}:2: not a result row: "):
        RunFolder(tmp_path).rows()
    with pytest.raises(BenchError, match=r"results.jsonl:2: not a result row"):
        load_results(tmp_path)


def test_a_report_over_rows_of_the_wrong_shape_is_an_error_not_a_traceback(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / RESULTS).write_text(json.dumps({"variant": 3}) + "\n")
    assert main(["report", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("pw-ray: error: ") and "results.jsonl:1: not a result row" in err, err


def test_a_run_json_of_a_newer_format_or_another_shape_says_why(old_run: Path) -> None:
    meta = json.loads((old_run / RUN_META).read_text())
    (old_run / RUN_META).write_text(json.dumps({**meta, "log_format": LOG_FORMAT + 1}))
    newer = r"run.json: written by a newer pw_ray \(log format 3; this one reads format 2 and older\): upgrade"
    with pytest.raises(BenchError, match=newer):
        RunFolder(old_run).meta()
    (old_run / RUN_META).write_text(json.dumps({"sessions": "yesterday"}))
    with pytest.raises(BenchError, match=r"run.json: not a run.json of pw_ray: sessions: "):
        RunFolder(old_run).meta()


# -- appending -------------------------------------------------------------------------------


def test_a_row_is_appended_whole_and_fsynced(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    folder = RunFolder(tmp_path / "run")
    writes: list[tuple[str, bytes]] = []
    synced: list[str] = []
    _spy(monkeypatch, "write", lambda fd, data: writes.append((_fd_path(fd), bytes(data))))
    _spy(monkeypatch, "fsync", lambda fd: synced.append(_fd_path(fd)))
    ok, failed = _row(), _failed()
    with folder.locked():
        folder.record(ok)
        folder.record(failed)  # the history of attempts too
    monkeypatch.undo()
    results, failures = str((tmp_path / "run" / RESULTS).resolve()), str((tmp_path / "run" / FAILURES).resolve())
    assert [path for path, _ in writes] == [results, failures, results] and synced == [results, failures, results]
    assert all(data.endswith(b"\n") and data.count(b"\n") == 1 for _, data in writes)  # one write, one whole row
    assert [r.data() for r in folder.rows()] == [ok.data(), failed.data()]
    assert [r.data() for r in folder.failures()] == [failed.data()]


def test_a_partial_last_line_is_left_out_and_cut_off_under_the_lock(tmp_path: Path) -> None:
    path = tmp_path / RESULTS
    whole = json.dumps(_row().data()).encode() + b"\n"
    path.write_bytes(whole + b'{"variant": "A", "task_')  # a run killed in the middle of a write
    folder = RunFolder(tmp_path)
    assert [r.key for r in folder.rows()] == [("A", "t1")] and path.read_bytes() != whole  # reading changes nothing
    with folder.locked():
        assert [r.key for r in folder.rows(repair=True)] == [("A", "t1")]
        assert path.read_bytes() == whole
        folder.record(_row(task_id="t2"))
    assert [r.key for r in folder.rows()] == [("A", "t1"), ("A", "t2")]


# -- rewriting -------------------------------------------------------------------------------


def _take_failed(folder: RunFolder) -> Path:
    folder.take_failed({PASSIVE_FAILED})
    return folder.root / RESULTS


def _begin(folder: RunFolder) -> Path:
    folder.begin(RunSession(started="now"), {}, {}, {})
    return folder.root / RUN_META


def _trace(folder: RunFolder) -> Path:
    folder.write_trace("A", TraceTask(id="t1"), {"answer": "x"}, [], {})
    return folder.trace_dir("A", "t1") / TRACE


REWRITES: dict[str, Callable[[RunFolder], Path]] = {"results": _take_failed, "run.json": _begin, "trace": _trace}


@pytest.mark.parametrize("rewrite", REWRITES.values(), ids=REWRITES.keys())
def test_a_rewrite_is_fsynced_renamed_and_its_folder_fsynced(
    old_run: Path, monkeypatch: pytest.MonkeyPatch, rewrite: Callable[[RunFolder], Path]
) -> None:
    events: list[tuple[str, ...]] = []
    _spy(monkeypatch, "fsync", lambda fd: events.append(("fsync", _fd_path(fd))))
    _spy(monkeypatch, "replace", lambda a, b: events.append(("replace", str(a), str(b))))
    with RunFolder(old_run).locked() as folder:
        path = rewrite(folder)
    monkeypatch.undo()
    path = path.resolve()
    tmp = f"{path}.tmp"
    # the new content is on disk before the rename, and the rename is on disk before the call returns
    assert events == [("fsync", tmp), ("replace", tmp, str(path)), ("fsync", str(path.parent))]
    assert not Path(tmp).exists()


def test_a_rewrite_killed_before_its_rename_leaves_the_old_file(old_run: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    before = _snapshot(old_run)

    def killed(a: object, b: object) -> None:
        raise OSError("killed")

    monkeypatch.setattr(os, "replace", killed)
    with RunFolder(old_run).locked() as folder, pytest.raises(OSError, match="killed"):
        folder.take_failed({PASSIVE_FAILED})
    monkeypatch.undo()
    after = _snapshot(old_run)
    assert after.pop(f"{RESULTS}.tmp") and after == before  # the old results.jsonl, whole
    assert PASSIVE_FAILED in [r.key for r in RunFolder(old_run).rows()]


def test_take_failed_takes_only_failed_rows_of_the_keys(old_run: Path) -> None:
    lines = (old_run / RESULTS).read_bytes().splitlines(keepends=True)
    failures = (old_run / FAILURES).read_bytes()
    with RunFolder(old_run).locked() as folder:
        taken = folder.take_failed({PASSIVE_FAILED, K2_OK})  # K2_OK is an ok row: it stays
    assert [r.key for r in taken] == [PASSIVE_FAILED]
    assert (old_run / RESULTS).read_bytes() == lines[0] + lines[2] + lines[3]  # the others byte for byte
    assert (old_run / FAILURES).read_bytes() == failures  # every attempt stays in the history


# -- superseding -----------------------------------------------------------------------------


def test_supersede_moves_stale_rows_and_leaves_the_others_byte_for_byte(old_run: Path) -> None:
    lines = (old_run / RESULTS).read_bytes().splitlines(keepends=True)
    superseded = (old_run / SUPERSEDED).read_bytes()
    folder = RunFolder(old_run)
    stale = [r for r in folder.rows() if r.key == K2_OK]
    with folder.locked():
        folder.supersede(stale)
    assert (old_run / RESULTS).read_bytes() == b"".join(lines[:3])
    assert (old_run / SUPERSEDED).read_bytes() == superseded + lines[3]  # nothing paid for is deleted
    before = _snapshot(old_run)
    with folder.locked():
        folder.supersede([])
    assert _snapshot(old_run) == before


# -- the lock --------------------------------------------------------------------------------

WRITES: dict[str, Callable[[RunFolder], object]] = {
    "record": lambda f: f.record(_row()),
    "take_failed": lambda f: f.take_failed({PASSIVE_FAILED}),
    "supersede": lambda f: f.supersede(f.rows()[:1]),
    "begin": lambda f: f.begin(RunSession(), {}, {}, {}),
    "end": lambda f: f.end(RunMeta(sessions=[RunSession()]), 0, False),
    "write_trace": lambda f: f.write_trace("A", TraceTask(id="t1"), {}, [b"\xff\xd8"], {0: b"\xff\xd8"}),
    "repair": lambda f: f.rows(repair=True),
}


@pytest.mark.parametrize("write", WRITES.values(), ids=WRITES.keys())
def test_every_write_needs_the_lock(old_run: Path, write: Callable[[RunFolder], object]) -> None:
    (old_run / RESULTS).write_bytes((old_run / RESULTS).read_bytes() + b'{"partial')
    before = _snapshot(old_run)
    with pytest.raises(BenchError, match="written only while its lock is held"):
        write(RunFolder(old_run))
    holder = RunFolder(old_run)
    with holder.locked(), pytest.raises(BenchError, match="written only while its lock is held"):
        write(RunFolder(old_run))  # another RunFolder of the same folder does not hold it
    assert _snapshot(old_run) == before  # nothing written, the partial line not cut off
    with pytest.raises(BenchError, match="written only while its lock is held"):
        write(holder)  # nor does the holder once it let go


def test_a_second_holder_fails_at_once_naming_the_first(tmp_path: Path) -> None:
    with RunFolder(tmp_path / "run").locked() as folder:
        assert (tmp_path / "run" / "bench.lock").read_text() == f"{os.getpid()}\n"
        busy = rf"in use by another pw-ray bench \(pid {os.getpid()},"
        with pytest.raises(RunLockedError, match=busy) as caught, RunFolder(tmp_path / "run").locked():
            pass
        assert caught.value.pid == os.getpid()
        folder.record(_row())  # the first holder still writes
    with RunFolder(tmp_path / "run").locked():  # and after it let go, another may
        pass


def test_rows_take_the_defaults_of_fields_they_were_written_without() -> None:
    row = Row.model_validate_json(json.dumps({"variant": "A", "task_id": "t"}))  # before statuses and stamps
    assert (row.status, row.failed, row.forced, row.settings_hash) == ("ok", False, False, None)
    assert row.data() == {"variant": "A", "task_id": "t"}  # written back as it was
    assert Row.model_validate({"variant": "A", "task_id": "t", "later": 1}).data()["later"] == 1  # kept, not dropped
    assert _failed().error == RowError(type="RenderError", message="boom", step=None)


def test_replies_that_could_not_be_used_and_refusals_are_row_fields_and_columns(tmp_path: Path, old_run: Path) -> None:
    assert COLUMNS[COLUMNS.index("rate_limited") :][:3] == ("rate_limited", "unusable_replies", "refusals")
    rows = RunFolder(old_run).rows()
    assert all((r.unusable_replies, r.refusals) == (0, 0) for r in rows)  # 0.1.0 did not count them
    assert all("refusals" not in r.data() for r in rows)  # and its rows are written back without them
    spent = Ledger(calls=3, unusable_replies=2, refusals=1)
    task = load_tasks("builtin:mini")[0]
    row = failed_row(VariantConfig(name="A", method="active"), task, RenderError("boom"), 2, 1.0, "vlm", spent)
    with RunFolder(tmp_path / "new").locked() as folder:
        folder.record(row)
    (loaded,) = load_results(tmp_path / "new")
    assert (loaded["unusable_replies"], loaded["refusals"]) == (2, 1)
