"""The results folder of ``pw-ray bench``: its schema, and the one module that reads and writes it.

The folder's *log* is what :class:`RunFolder` owns: ``run.json`` (:class:`RunMeta`),
``results.jsonl`` (the latest :class:`Row` per (variant, question)), ``failures.jsonl`` (every
failed attempt), ``superseded.jsonl`` (rows whose identity changed), ``traces/`` (a
:class:`Trace` per row, and ``traces/images/``: each question's images, once) and
``bench.lock``. ``pw-ray report``'s outputs (``summary.md``, ``summary.json``, ``results.csv``,
``report/``) are not the log: they are derived from it and rewritten whole by each report.
Nothing else in pw_ray writes either (a test checks).

Durability: a row is appended whole (one write on an ``O_APPEND`` descriptor, then fsync), so a
kill leaves at most a partial last line, which the next run cuts off. Every rewrite (``run.json``,
a trace, taking rows out of ``results.jsonl``) goes through a temporary file, fsync, an atomic
rename and an fsync of the folder. One process writes a folder at a time: writes need the lock
(:meth:`RunFolder.locked`), an exclusive ``flock`` that the kernel releases when its holder dies.
The report's outputs are written here as well (:meth:`RunFolder.write_outputs`, no lock needed),
so that this module is the only writer of the folder.

Folders of older pw_ray releases load: fields added since then take the defaults below, and a
row read from an old folder is written back with the fields it had. A folder of a newer log
format, or a line that is not a row, is a :class:`~pw_ray.errors.BenchError` that says why.
"""

from __future__ import annotations

import contextlib
import datetime as dt
import fcntl
import gzip
import hashlib
import json
import os
import re
import shutil
from collections.abc import Collection, Iterable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, ValidationError

from pw_ray.errors import BenchError, RunLockedError

RESULTS = "results.jsonl"
FAILURES = "failures.jsonl"
SUPERSEDED = "superseded.jsonl"
RUN_META = "run.json"
TRACES = "traces"
TRACE = "trace.json"
TRACE_GZ = "trace.json.gz"
LOCK = "bench.lock"
IMAGES = "images"
"""``traces/images/<question>/<sha256>.jpg``: every image of a question's traces, stored once."""

LOG_NAMES = (RUN_META, RESULTS, FAILURES, SUPERSEDED, TRACES, TRACE, TRACE_GZ, LOCK)
"""Every name of the log; no module but this one writes a file by these names."""

REPORT = "report"
OUTPUT_NAMES = ("summary.md", "summary.json", "results.csv", REPORT)
"""What ``pw-ray report`` derives from the log (:meth:`RunFolder.write_outputs`); written here too."""

LOG_FORMAT = 2
"""The layout this module writes and reads: 1 is every folder written by pw_ray 0.1 (rows
before statuses and identities included; images in each trace's folder); 2 stores images once
per question in ``traces/images/`` and gzips large traces, which pw_ray 0.1 would report without
them, so it refuses the folder instead. Both read here. Raise it, and teach :meth:`RunFolder.meta`
the old one, when a change would make an older pw_ray misread a folder."""


class RowError(BaseModel):
    """Why a question failed: the error's class, its message on one line, the step it reached."""

    type: str
    message: str
    step: int | None = None


class Row(BaseModel):
    """One (variant, question) of ``results.jsonl``: the one place the row schema is written.

    A row is written with the fields it was given (``exclude_unset``), so a row of an older
    format is written back as it was; missing fields read as the defaults. The report's leading
    columns are these fields in this order, up to ``error`` (flattened to ``error_type`` ...).
    """

    model_config = ConfigDict(extra="allow")  # fields of another pw_ray are kept, not dropped

    variant: str
    method: str | None = None
    agents: str | None = None
    width: str | None = None
    """``schedule``, ``K=<k>`` or ``-``."""
    task_id: str
    category: str | None = None
    subcategory: str | None = None
    status: Literal["ok", "failed"] = "ok"
    """Rows written before statuses existed are ``ok``."""
    forced: bool = False
    correct: bool | None = None
    answer: Any = None
    parsed: Any = None
    confidence: float | None = None
    steps: int | None = None
    stop_reason: str | None = None
    """A ``StopReason`` or ``failed``; older rows may hold free text (``invalid action 'fly'``)."""
    wall_s: float | None = None
    busy_s: float | None = None
    agent_calls: int | None = None
    model_calls: int | None = None
    input_tokens: int | None = None
    output_tokens: int | None = None
    rate_limited: int | None = None
    unusable_replies: int = 0
    """Replies (billed where the provider said so) whose content could not be used; 0 on rows
    written before they were counted."""
    refusals: int = 0
    """Calls the model refused, or a content filter withheld; 0 on rows written before they were counted."""
    cost: float | None = None
    """Dollars; ``None`` when a model has no price."""
    renders: int | None = None
    candidates: int | None = None
    duplicates_pruned: int | None = None
    error: RowError | None = None
    """A failed row's error."""
    sim_s: float | None = None
    agent_s: float | None = None
    limiter_wait_s: float | None = None
    settings_hash: str | None = None
    """The identity stamps (see :mod:`pw_ray.bench.identity`); ``None`` on rows written before them."""
    task_hash: str | None = None
    code_version: str | None = None
    forced_reasoning: str | None = None
    """On a forced row, the answer agent's reasoning for its forced choice: why it could not
    decide (an offline agent names what it had not seen, or that it has no measure for what
    was asked). Absent on other rows and on rows written before it was kept."""

    @property
    def key(self) -> tuple[str, str]:
        return (self.variant, self.task_id)

    @property
    def failed(self) -> bool:
        return self.status == "failed"

    def data(self) -> dict[str, Any]:
        """The row as its JSON line holds it."""
        return self.model_dump(mode="json", exclude_unset=True)


#: Row fields the report lists after its leading columns, sorted with any other field.
DETAIL_FIELDS = ("sim_s", "agent_s", "limiter_wait_s", "settings_hash", "task_hash", "code_version")


class TraceTask(BaseModel):
    """The question a trace is of, as the question page shows it."""

    model_config = ConfigDict(extra="allow")

    id: str
    category: str | None = None
    subcategory: str | None = None
    question: str | None = None
    options: Any = None
    answer: Any = None


class Trace(BaseModel):
    """``traces/<variant>/<task>/trace.json``: the search's record of one row, for the report.

    ``result`` is :meth:`~pw_ray.search.result.SolveResult.to_dict`; the image fields name files
    relative to the trace's folder: ``../../images/<question>/<hash>.jpg``, shared by every
    variant of the question (folders of pw_ray 0.1 name files in the trace's folder itself).
    """

    model_config = ConfigDict(extra="allow")

    variant: str
    task: TraceTask
    result: dict[str, Any] = {}
    route_images: list[str] = []
    thumbnails: dict[str, str] = {}
    """Node id (as text) -> file name."""


class Headline(BaseModel):
    """What ``run.json`` shows at its top of the latest session: when, from which config, on which versions."""

    model_config = ConfigDict(extra="allow")  # fields of another pw_ray are kept, not dropped

    started: str | None = None
    ended: str | None = None
    config_source: str | None = None
    pw_ray: str | None = None
    mujoco: str | None = None
    ray: str | None = None
    python: str | None = None
    git_commit: str | None = None
    git_dirty: bool | None = None
    code_version: str | None = None
    task_files: dict[str, str] = {}
    """Suite -> hash of its files (see :func:`pw_ray.bench.identity.suite_hashes`)."""


class RunSession(Headline):
    """One ``pw-ray bench`` run into the folder: its headline, what it planned and how it ended."""

    planned: dict[str, int] = {}
    rerun_reasons: list[str] = []
    ran: int | None = None
    interrupted: bool | None = None


class RunMeta(Headline):
    """``run.json``: the latest session's headline, the current variants' settings hashes, the
    config, every settings hash ever used in the folder (so that a changed key can be named
    whichever run wrote the old row) and every session."""

    variants: dict[str, str] = {}
    config: dict[str, Any] = {}
    settings: dict[str, dict[str, Any]] = {}
    sessions: list[RunSession] = []
    log_format: int = 1
    """Format 1's run.json has no ``log_format``; :meth:`RunFolder.begin` writes the current one."""

    def data(self) -> dict[str, Any]:
        """run.json as it reads: the fields it was given (those of an older format as they were)."""
        return self.model_dump(mode="json", exclude_unset=True)


def now() -> str:
    """A session timestamp: UTC, to the second."""
    return dt.datetime.now(dt.timezone.utc).isoformat(timespec="seconds")


def safe_name(text: str) -> str:
    """A file name for ``text`` that no other text gets, and that never leaves its folder.

    A readable slug (``[A-Za-z0-9_.-]``, no leading dot) plus a short hash of the raw text: ``q 1``
    and ``q_1`` share a slug but not a hash; ``.`` and ``..`` become ``x-<hash>``.
    """
    slug = re.sub(r"[^A-Za-z0-9_.-]+", "_", text).strip("._")[:60] or "x"
    return f"{slug}-{hashlib.sha256(text.encode()).hexdigest()[:10]}"


#: A trace larger than this (bytes of JSON) is written gzipped, as ``trace.json.gz``: a search's
#: nodes repeat their keys and action names, so gzip keeps about a tenth; a trace smaller than a
#: file system block (a Passive row's) stays plain, to read as it is.
GZIP_OVER = 4 * 1024

#: The first bytes of every JPEG file (its SOI marker).
JPEG_MAGIC = b"\xff\xd8"


class RunFolder:
    """A results folder: reads anywhere, writes only while :meth:`locked` is held."""

    def __init__(self, root: str | Path) -> None:
        self.root = Path(root)
        self._locked = False

    def __repr__(self) -> str:
        return f"RunFolder({str(self.root)!r})"

    # -- the lock --------------------------------------------------------------------------------

    @contextlib.contextmanager
    def locked(self) -> Iterator[RunFolder]:
        """Hold the folder's lock (creating the folder); a second holder fails at once, naming the first's pid."""
        self.root.mkdir(parents=True, exist_ok=True)
        path = self.root / LOCK
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                holder = os.pread(fd, 32, 0).decode(errors="replace").strip()
                pid = int(holder) if holder.isdigit() else None
                raise RunLockedError(
                    f"{self.root} is in use by another pw-ray bench (pid {pid if pid is not None else 'unknown'}, "
                    f"lock {path}): wait for it to finish, stop it, or pass another --out folder",
                    pid=pid,
                ) from None
            os.ftruncate(fd, 0)
            os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
            self._locked = True
            try:
                yield self
            finally:
                self._locked = False
                os.ftruncate(fd, 0)  # the pid of a process that no longer holds the lock would mislead
        finally:
            os.close(fd)  # closing releases the flock

    def _writing(self) -> None:
        if not self._locked:
            raise BenchError(f"{self.root}: the results folder is written only while its lock is held")

    # -- rows ------------------------------------------------------------------------------------

    def has_results(self) -> bool:
        return (self.root / RESULTS).is_file()

    def rows(self, *, repair: bool = False) -> list[Row]:
        """The rows of ``results.jsonl``; with ``repair`` (and the lock) a partial last line is cut off."""
        if repair:
            self._writing()
        return _read_rows(self.root / RESULTS, repair=repair)

    def failures(self) -> list[Row]:
        return _read_rows(self.root / FAILURES)

    def superseded(self) -> list[Row]:
        return _read_rows(self.root / SUPERSEDED)

    def record(self, row: Row) -> None:
        """Append a finished question's row; a failed one also to the history of attempts.

        Call it after the row's trace is written: a row in ``results.jsonl`` means its trace is complete.
        """
        self._writing()
        if row.failed:
            _append(self.root / FAILURES, row)
        _append(self.root / RESULTS, row)

    def take_failed(self, keys: Collection[tuple[str, str]]) -> list[Row]:
        """Take the failed rows of ``keys`` ((variant, task id) pairs) out of ``results.jsonl`` so
        that they run again (they stay in ``failures.jsonl``); return them."""
        self._writing()
        rows = self.rows(repair=True)
        taken = [r for r in rows if r.failed and r.key in keys]
        if taken:
            _rewrite_rows(self.root / RESULTS, [r for r in rows if not (r.failed and r.key in keys)])
        return taken

    def supersede(self, stale: Sequence[Row]) -> None:
        """Move ``stale`` rows from ``results.jsonl`` to ``superseded.jsonl``: nothing paid for is deleted."""
        if not stale:
            return
        self._writing()
        for row in stale:
            _append(self.root / SUPERSEDED, row)
        gone = {r.key for r in stale}
        _rewrite_rows(self.root / RESULTS, [r for r in self.rows() if r.key not in gone])

    # -- run.json --------------------------------------------------------------------------------

    def meta(self) -> RunMeta:
        """``run.json``, or an empty one for a new folder."""
        path = self.root / RUN_META
        if not path.is_file():
            return RunMeta()
        try:
            meta = RunMeta.model_validate_json(path.read_bytes())
        except ValidationError as exc:
            raise BenchError(f"{path}: not a run.json of pw_ray: {_reason(exc)}") from exc
        if meta.log_format > LOG_FORMAT:
            raise BenchError(
                f"{path}: written by a newer pw_ray (log format {meta.log_format}; this one reads "
                f"format {LOG_FORMAT} and older): upgrade pw_ray or use another --out folder"
            )
        return meta

    def begin(
        self,
        session: RunSession,
        variants: Mapping[str, str],
        settings: Mapping[str, Mapping[str, Any]],
        config: Mapping[str, Any],
    ) -> RunMeta:
        """Record a new session in ``run.json`` and return the metadata to :meth:`end` it with.

        ``variants``: variant name -> settings hash; ``settings``: settings hash -> settings.
        """
        self._writing()
        data = self.meta().data()
        data.pop("config_hash", None)  # written by pw_ray before row identities; never checked again
        data.update(session.model_dump(mode="json", include=set(Headline.model_fields), exclude_unset=True))
        data["variants"] = dict(variants)
        data["config"] = dict(config)
        data["settings"] = {**data.get("settings", {}), **settings}
        data["sessions"] = [*data.get("sessions", []), session.model_dump(mode="json", exclude_unset=True)]
        data["log_format"] = LOG_FORMAT
        meta = RunMeta.model_validate(data)
        self._write_meta(meta)
        return meta

    def end(self, meta: RunMeta, ran: int, interrupted: bool) -> None:
        """Stamp the session's end (and how it ended) in ``run.json``."""
        self._writing()
        ended = now()
        meta.ended = ended
        last = meta.sessions[-1]
        last.ended, last.ran, last.interrupted = ended, ran, interrupted
        self._write_meta(meta)

    def _write_meta(self, meta: RunMeta) -> None:
        _replace(self.root / RUN_META, json.dumps(meta.data(), indent=2).encode())

    # -- traces ----------------------------------------------------------------------------------

    def trace_dir(self, variant: str, task_id: str) -> Path:
        return self.root / TRACES / safe_name(variant) / safe_name(task_id)

    def write_trace(
        self,
        variant: str,
        task: TraceTask,
        result: Mapping[str, Any],
        route_images: Sequence[bytes],
        thumbnails: Mapping[int, bytes],
    ) -> None:
        """Write a row's trace: its images, then the trace (atomically, last: it names them).

        Images are stored once per question by the hash of their bytes (a start view or a
        candidate that several variants or steps render is one file), as the actors encoded them
        (JPEG, or PNG where the provider asked for it). They are not fsynced: a crash may lose
        one, which the report then leaves out, and a file of the wrong size is written again.
        The trace is gzipped above :data:`GZIP_OVER` bytes.
        """
        self._writing()
        folder = self.trace_dir(variant, task.id)
        folder.mkdir(parents=True, exist_ok=True)
        store = self.root / TRACES / IMAGES / safe_name(task.id)
        names = [self._store_image(store, folder, data) for data in route_images]
        thumbs = {str(node_id): self._store_image(store, folder, jpeg) for node_id, jpeg in thumbnails.items()}
        trace = Trace(variant=variant, task=task, result=dict(result), route_images=names, thumbnails=thumbs)
        data = json.dumps(trace.model_dump(mode="json"), separators=(",", ":")).encode()
        if len(data) > GZIP_OVER:
            _replace(folder / TRACE_GZ, gzip.compress(data, mtime=0))
            (folder / TRACE).unlink(missing_ok=True)  # a rerun's smaller trace must not be shadowed
        else:
            _replace(folder / TRACE, data)
            (folder / TRACE_GZ).unlink(missing_ok=True)

    @staticmethod
    def _store_image(store: Path, trace_folder: Path, data: bytes) -> str:
        path = store / f"{hashlib.sha256(data).hexdigest()[:24]}.{'jpg' if data.startswith(JPEG_MAGIC) else 'png'}"
        if not (path.is_file() and path.stat().st_size == len(data)):
            store.mkdir(parents=True, exist_ok=True)
            tmp = path.with_name(path.name + ".tmp")
            tmp.write_bytes(data)
            os.replace(tmp, path)  # a reader never sees half an image under its hash
        return os.path.relpath(path, trace_folder)

    def trace_file(self, trace_folder: Path, name: str) -> Path | None:
        """The file an image name of a trace in ``trace_folder`` points to, or ``None`` when it is
        missing or would lie outside ``traces/`` (a name never leads elsewhere)."""
        traces = (self.root / TRACES).resolve()
        path = (trace_folder / name).resolve()
        return path if path.is_relative_to(traces) and path.is_file() else None

    # -- the report's outputs --------------------------------------------------------------------

    def write_outputs(self, files: Mapping[str, bytes]) -> None:
        """Replace the report's outputs with ``files`` (paths relative to the folder, under one of
        :data:`OUTPUT_NAMES`). ``report/`` is built beside the old one and swapped in whole, so a
        reader never sees half a report, nor a page of a question no longer in the results.
        Needs no lock: the outputs are derived, and a report may be written while a bench runs."""
        report = [(rel, data) for rel, data in files.items() if rel.split("/")[0] == REPORT]
        for rel in files:
            parts = rel.split("/")
            if parts[0] not in OUTPUT_NAMES or ".." in parts or (parts[0] != REPORT and len(parts) > 1):
                raise BenchError(f"{self.root}: {rel!r} is not an output of the report")
        for rel, data in files.items():
            if rel.split("/")[0] != REPORT:
                _replace(self.root / rel, data)
        if not report:
            return
        staging = self.root / f"{REPORT}.tmp-{os.getpid()}"
        if staging.exists():
            shutil.rmtree(staging)
        for rel, data in report:
            path = staging / rel.split("/", 1)[1]
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_bytes(data)
        old = self.root / f"{REPORT}.old-{os.getpid()}"
        if (self.root / REPORT).exists():
            os.replace(self.root / REPORT, old)
        os.replace(staging, self.root / REPORT)
        if old.exists():
            shutil.rmtree(old)

    def traces(self) -> Iterator[tuple[Path, Trace]]:
        """Every trace with its folder; a trace that is not one (of a foreign or broken writer) is skipped."""
        paths = [*(self.root / TRACES).glob(f"*/*/{TRACE}"), *(self.root / TRACES).glob(f"*/*/{TRACE_GZ}")]
        for path in sorted(paths):
            try:
                data = path.read_bytes()
                yield path.parent, Trace.model_validate_json(gzip.decompress(data) if path.name == TRACE_GZ else data)
            except (ValidationError, OSError, EOFError):  # gzip's errors for a broken file
                continue


def read_rows(path: str | Path) -> list[dict[str, Any]]:
    """The complete rows of one of a folder's ``.jsonl`` files, as written (for scripts and tests)."""
    return [r.data() for r in _read_rows(Path(path))]


def _read_rows(path: Path, repair: bool = False) -> list[Row]:
    if not path.exists():
        return []
    data = path.read_bytes()
    if data and not data.endswith(b"\n"):  # a run killed in the middle of a write
        end = data.rfind(b"\n") + 1
        if repair:
            with path.open("r+b") as f:
                f.truncate(end)
        data = data[:end]
    rows = []
    for lineno, line in enumerate(data.splitlines(), start=1):
        if not line.strip():
            continue
        try:
            rows.append(Row.model_validate_json(line))
        except ValidationError as exc:
            raise BenchError(f"{path}:{lineno}: not a result row: {_reason(exc)}") from exc
    return rows


def _reason(exc: ValidationError) -> str:
    return "; ".join(f"{'.'.join(map(str, e['loc'])) or 'line'}: {e['msg']}" for e in exc.errors())


def _line(row: Row) -> bytes:
    return (json.dumps(row.data(), sort_keys=True) + "\n").encode()


def _append(path: Path, row: Row) -> None:
    """One row, whole: one write call on an O_APPEND descriptor, then fsync."""
    fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
    try:
        os.write(fd, _line(row))
        os.fsync(fd)
    finally:
        os.close(fd)


def _rewrite_rows(path: Path, rows: Iterable[Row]) -> None:
    _replace(path, b"".join(_line(r) for r in rows))


def _replace(path: Path, data: bytes) -> None:
    """Replace ``path`` with ``data`` atomically and durably: a kill leaves the old file or the new one."""
    tmp = path.with_name(path.name + ".tmp")
    with tmp.open("wb") as f:
        f.write(data)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)
    dir_fd = os.open(path.parent, os.O_RDONLY)  # make the rename itself durable
    try:
        os.fsync(dir_fd)
    finally:
        os.close(dir_fd)
