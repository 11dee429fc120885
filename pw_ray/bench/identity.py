"""Row identity: which rows of a results folder a run may keep, and which it must run again.

A row is identified by its (variant, task id) and stamped with three hashes:

- ``settings_hash``: the variant's settings that change results (its method, width and agents
  backend, the world, the search for ParallelWorld, the Active settings for Active, the model
  settings of a model backend). Settings that only change how fast or where a run goes
  (concurrency, limit, progress, output, pool size, timeouts, rate limits, retries, prices) are
  not part of it, so changing them never blocks a resume.
- ``task_hash``: the task record's content, and the content of the MJCF and reference image files
  it names.
- ``code_version``: the pw_ray release and the MuJoCo version (physics is exact only within one
  MuJoCo build). The git commit is recorded too (``git_commit``), but is not identity: commits
  within one release keep their rows.

A resumed run keeps a row whose three hashes match the current ones and runs again the rows
whose identity changed. Their old rows move to ``superseded.jsonl`` (nothing paid for is
deleted), and the run says which settings keys and which tasks changed. Rows of variants or
tasks the current run does not include stay untouched.

The hashes and the plan are functions of the config, the tasks and the rows they are given;
the folder they come from and go to (rows, ``run.json`` with the settings of every hash ever
used, ``superseded.jsonl``) is :mod:`pw_ray.bench.log`'s.
"""

from __future__ import annotations

import hashlib
import json
import platform
import subprocess
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from importlib import metadata
from pathlib import Path
from typing import Any

from pw_ray.agents.backends import provider_for
from pw_ray.bench.log import RUN_META, Row
from pw_ray.config import RunConfig, SearchConfig, VariantConfig
from pw_ray.methods import flatten, method_named, without_added_defaults
from pw_ray.tasks.records import BUILTIN_SCENE_PREFIX, TaskRecord

#: Settings that never change a row's result (dotted prefixes, within the sections below).
NON_RESULT_KEYS = (
    "search.speculate",  # results are identical with speculation on or off (tested)
    "search.route_images",  # outputs only
    "search.thumbnails",
    "provider.name",  # names the shared rate limit; the model is provider.verifier_model and answer_model
    "provider.api_key_env",
    "provider.timeout_s",
    "provider.max_retries",
    "provider.max_server_delay_s",
    "provider.requests_per_minute",
    "provider.tokens_per_minute",
    "provider.max_concurrency",
    "provider.window_s",
    "provider.workers",
    "provider.prices",  # changes the cost estimate, not the answers
)


#: Provider settings added after rows were written, at the values that send what those rows sent
#: (so that the rows keep their identity until one is set).
PROVIDER_ADDED = {"provider.policy_temperature": None, "provider.policy_top_p": None}


def _digest(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()[:16]


def variant_settings(config: RunConfig, variant: VariantConfig, search: SearchConfig) -> dict[str, Any]:
    """Every setting that changes the variant's results, as ``{dotted key: value}``.

    ``search`` is the variant's effective search config (its fixed K applied).
    """
    agents = variant.agents or config.agents
    out: dict[str, Any] = {"variant.method": variant.method, "variant.agents": agents}
    out.update(flatten("world", config.world.model_dump(mode="json")))
    out.update(method_named(variant.method).settings(config.model_copy(update={"search": search})))
    provider = provider_for(agents, config)
    if provider is not None:
        out.update(without_added_defaults(flatten("provider", provider.model_dump(mode="json")), PROVIDER_ADDED))
    return {k: v for k, v in sorted(out.items()) if not _under(k, NON_RESULT_KEYS)}


def _under(key: str, prefixes: Iterable[str]) -> bool:
    return any(key == p or key.startswith(p + ".") for p in prefixes)


def settings_hash(settings: Mapping[str, Any]) -> str:
    return _digest(json.dumps(settings, sort_keys=True).encode())


def task_hash(task: TaskRecord) -> str:
    """The record's content plus the content of the files it names (its MJCF, reference images)."""
    h = hashlib.sha256(task.model_dump_json().encode())
    spec = task.mujoco
    if spec is not None and task.source:
        base = Path(task.source).parent
        named = [spec.scene] if spec.scene and not spec.scene.startswith(BUILTIN_SCENE_PREFIX) else []
        for name in [*named, *spec.reference_images]:
            path = base / name
            h.update(name.encode() + b"\0" + (path.read_bytes() if path.is_file() else b"<missing>"))
    return h.hexdigest()[:16]


def code_version() -> str:
    from pw_ray import __version__

    return f"pw_ray {__version__}; mujoco {_version('mujoco')}"


def _version(dist: str) -> str | None:
    try:
        return metadata.version(dist)
    except metadata.PackageNotFoundError:
        return None


def git_commit() -> tuple[str | None, bool | None]:
    """The commit of the pw_ray checkout and whether it has uncommitted changes; ``None`` outside git."""
    package = Path(__file__).resolve().parents[1]
    try:
        top, sha = subprocess.run(
            ["git", "rev-parse", "--show-toplevel", "HEAD"],
            cwd=package,
            capture_output=True,
            text=True,
            timeout=10,
            check=True,
        ).stdout.split()
        if Path(top).resolve() != package.parent:  # an installed copy inside some other repository
            return None, None
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"],
            cwd=package,
            capture_output=True,
            text=True,
            timeout=10,
            check=True,
        ).stdout.strip()
    except (OSError, subprocess.SubprocessError, ValueError):
        return None, None
    return sha or None, bool(dirty)


def suite_hashes(suites: Iterable[str]) -> dict[str, str]:
    """The hash of each task source: a file's or folder's bytes; for the built-in suites, the records."""
    from pw_ray.tasks.loader import load_tasks

    out = {}
    for suite in suites:
        path = Path(suite)
        if suite == "builtin" or suite.startswith("builtin:"):
            out[suite] = _digest("\n".join(t.model_dump_json() for t in load_tasks(suite)).encode())
        elif path.is_dir():
            files = sorted(p for p in path.iterdir() if p.suffix in (".json", ".jsonl"))
            out[suite] = _digest(b"".join(p.name.encode() + b"\0" + p.read_bytes() for p in files))
        elif path.is_file():
            out[suite] = _digest(path.read_bytes())
    return out


# -- planning a run ----------------------------------------------------------------------------


@dataclass
class Plan:
    """What a run does with each (variant, task) of its scope."""

    todo: list[tuple[VariantConfig, TaskRecord]]
    """To run, in order: one question of every variant before the next question (so every
    variant's time per question is known early, for the ETA)."""
    kept: int
    """Rows whose identity matches: not run again."""
    stale: list[Row]
    """Rows whose identity changed: they are run again."""
    reasons: list[str] = field(default_factory=list)
    """Why the stale rows changed: settings keys (old -> new), tasks and code versions."""
    stamps: dict[tuple[str, str], dict[str, str]] = field(default_factory=dict)
    """The identity fields of every row in scope."""
    failed: list[Row] = field(default_factory=list)
    """Failed rows in scope: the retry rule runs them again (rows out of scope stay as they are)."""

    @property
    def new(self) -> int:
        return len(self.todo) - len(self.stale) - len(self.failed)


def plan_run(
    rows: Sequence[Row],
    variants: Sequence[tuple[VariantConfig, dict[str, Any]]],
    tasks: Sequence[TaskRecord],
    known_settings: Mapping[str, Mapping[str, Any]],
) -> Plan:
    """Compare the rows of a folder with the identity each would have now.

    ``variants`` pairs each variant with its :func:`variant_settings`; ``known_settings`` maps
    old settings hashes to their settings (from ``run.json``), to name the keys that changed.
    """
    code = code_version()
    task_hashes = {t.id: task_hash(t) for t in tasks}
    by_key = {r.key: r for r in rows}
    todo: list[tuple[VariantConfig, TaskRecord]] = []
    stale: list[Row] = []
    failed: list[Row] = []
    stamps: dict[tuple[str, str], dict[str, str]] = {}
    kept = 0
    changed_keys: dict[str, dict[str, tuple[Any, Any]]] = {}
    changed_tasks: dict[str, int] = {}
    changed_code: dict[str, int] = {}
    unstamped = unknown_settings = 0
    hashes = {v.name: settings_hash(s) for v, s in variants}
    for task in tasks:
        for variant, settings in variants:
            stamp = {"settings_hash": hashes[variant.name], "task_hash": task_hashes[task.id], "code_version": code}
            stamps[(variant.name, task.id)] = stamp
            row = by_key.get((variant.name, task.id))
            if row is None:
                todo.append((variant, task))
                continue
            if row.failed:
                failed.append(row)
                todo.append((variant, task))
                continue
            if (row.settings_hash, row.task_hash, row.code_version) == (
                stamp["settings_hash"],
                stamp["task_hash"],
                stamp["code_version"],
            ):
                kept += 1
                continue
            stale.append(row)
            todo.append((variant, task))
            if row.settings_hash is None or row.task_hash is None or row.code_version is None:
                unstamped += 1
                continue
            if row.settings_hash != stamp["settings_hash"]:
                old = known_settings.get(row.settings_hash)
                if old is None:
                    unknown_settings += 1
                else:
                    diff = changed_keys.setdefault(variant.name, {})
                    for key in sorted(set(old) | set(settings)):
                        if old.get(key) != settings.get(key):
                            diff[key] = (old.get(key), settings.get(key))
            if row.task_hash != stamp["task_hash"]:
                changed_tasks[task.id] = changed_tasks.get(task.id, 0) + 1
            if row.code_version != code:
                changed_code[row.code_version] = changed_code.get(row.code_version, 0) + 1
    reasons = [
        f"variant {name}: " + ", ".join(f"{k} {_short(a)} -> {_short(b)}" for k, (a, b) in diff.items())
        for name, diff in changed_keys.items()
    ]
    if changed_tasks:
        ids = sorted(changed_tasks)
        more = f" and {len(ids) - 10} more" if len(ids) > 10 else ""
        reasons.append(f"task contents changed: {', '.join(ids[:10])}{more}")
    reasons += [f"code version {old} -> {code} ({n} rows)" for old, n in changed_code.items()]
    if unknown_settings:
        reasons.append(f"{unknown_settings} rows were made with settings not recorded in {RUN_META}")
    if unstamped:
        reasons.append(f"{unstamped} rows were written before pw_ray recorded row identities")
    return Plan(todo, kept, stale, reasons, stamps, failed)


def _short(value: Any) -> str:
    text = json.dumps(value)
    return text if len(text) <= 40 else text[:37] + "..."


def versions() -> dict[str, Any]:
    """The versions a run records: pw_ray, mujoco, ray, python and the git commit."""
    commit, dirty = git_commit()
    from pw_ray import __version__

    return {
        "pw_ray": __version__,
        "mujoco": _version("mujoco"),
        "ray": _version("ray"),
        "python": platform.python_version(),
        "git_commit": commit,
        "git_dirty": dirty,
    }
