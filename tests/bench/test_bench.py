"""Benchmark runs: resumable and duplicate-free, tables from results.jsonl alone, safe HTML."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from pw_ray import RunConfig
from pw_ray.bench import read_rows, run_bench, summarize
from pw_ray.errors import ConfigError

LOCAL_BENCH = """
agents: offline
concurrency: 2
pool: {backend: local}
world: {render: {width: 160, height: 120}}
search: {max_steps: 4, route_images: false}
active: {max_steps: 4}
bench:
  suites: [builtin:mini]
  limit: 3
  variants:
    - {name: Passive, method: passive}
    - {name: Active, method: active}
    - {name: ParallelWorld, method: parallelworld}
    - {name: K=2, method: parallelworld, fixed_k: 2}
"""


def _config(tmp_path: Path) -> Path:
    path = tmp_path / "bench.yaml"
    path.write_text(LOCAL_BENCH)
    return path


def _decisions(summary: object) -> object:
    """The summary without timings (``time_s`` and the ``mean_*_s`` columns, at any depth)."""
    if isinstance(summary, dict):
        return {
            k: _decisions(v)
            for k, v in summary.items()
            if k != "time_s" and not (k.startswith("mean_") and k.endswith("_s"))
        }
    if isinstance(summary, list):
        return [_decisions(v) for v in summary]
    return summary


def _bench(config: Path, out: Path) -> subprocess.Popen[bytes]:
    return subprocess.Popen(
        [sys.executable, "-m", "pw_ray", "bench", "--config", str(config), "--out", str(out), "--quiet"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
    )


def test_a_killed_run_resumes_to_the_same_results(tmp_path: Path) -> None:
    config = _config(tmp_path)
    clean = run_bench(RunConfig.from_yaml(config), tmp_path / "clean", progress=False)
    assert clean.ran == 12 and len(clean.rows) == 12
    # a second run in a fresh folder, killed with SIGKILL once a few rows are in
    out = tmp_path / "killed"
    proc = _bench(config, out)
    deadline = time.time() + 240
    while time.time() < deadline and len(read_rows(out / "results.jsonl")) < 3 and proc.poll() is None:
        time.sleep(0.05)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    before = read_rows(out / "results.jsonl")
    assert 3 <= len(before) < 12, "the run finished before it could be killed"
    with (out / "results.jsonl").open("ab") as f:
        f.write(b'{"variant": "Active", "task_id": "half a li')  # as if killed mid-write
    resumed = run_bench(RunConfig.from_yaml(config), out, progress=False)
    assert resumed.skipped == len(before) and resumed.ran == 12 - len(before)
    rows = read_rows(out / "results.jsonl")
    keys = [(r["variant"], r["task_id"]) for r in rows]
    assert len(keys) == len(set(keys)) == 12
    assert _decisions(summarize(rows)) == _decisions(summarize(clean.rows))
    again = run_bench(RunConfig.from_yaml(config), out, progress=False)  # nothing left to do
    assert again.ran == 0 and len(read_rows(out / "results.jsonl")) == 12


def test_bad_bench_config_names_file_key_and_allowed_values(tmp_path: Path) -> None:
    path = tmp_path / "bad.yaml"
    path.write_text("bench:\n  variants:\n    - {name: X, method: magic}\n")
    with pytest.raises(
        ConfigError, match=r"bad\.yaml: bench\.variants\.0\.method: .*'parallelworld', 'active' or 'passive'"
    ):
        RunConfig.from_yaml(path)


PROGRESS_EVERY = ("--set", "bench.progress_every_s=0.2")


def test_ctrl_c_stops_with_one_line_and_keeps_every_row(tmp_path: Path) -> None:
    config = _config(tmp_path)
    out = tmp_path / "run"
    proc = subprocess.Popen(
        [sys.executable, "-m", "pw_ray", "bench", "--config", str(config), "--out", str(out), *PROGRESS_EVERY],
        stdout=subprocess.PIPE,  # not a terminal: plain progress lines
        stderr=subprocess.PIPE,
        start_new_session=True,  # its own process group, as a terminal's Ctrl-C reaches it
    )
    deadline = time.time() + 240
    while time.time() < deadline and len(read_rows(out / "results.jsonl")) < 2 and proc.poll() is None:
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=120)
    rows = read_rows(out / "results.jsonl")
    assert proc.returncode == 130, stderr.decode()
    assert 2 <= len(rows) < 12, "the run finished before it could be interrupted"
    lines = stderr.decode().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"pw-ray: interrupted; the {len(rows)} rows finished"), lines
    assert (out / "results.jsonl").read_bytes().endswith(b"\n")  # no partial row
    progress = [line for line in stdout.decode().splitlines() if line.startswith("pw-ray bench: [")]
    assert progress and progress[-1].startswith(f"pw-ray bench: [{len(rows)}/12")
    meta = json.loads((out / "run.json").read_text())
    assert meta["sessions"][-1]["interrupted"] is True and meta["sessions"][-1]["ran"] == len(rows)
