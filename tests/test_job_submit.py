"""The cluster path for real: `ray start --head` with token auth, `ray job submit`, results checked."""

from __future__ import annotations

import json
import os
import secrets
import signal
import socket
import subprocess
import sys
import time
import urllib.error
import urllib.request
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@pytest.mark.slow
def test_ray_job_submit_runs_a_benchmark(tmp_path: Path) -> None:
    # a token of this test's own, for the head and the submit alike: nothing is read from or
    # written to the user's ~/.ray (Ray >= 2.61 refuses to start a head in token mode without one)
    token = secrets.token_hex(32)
    env = {
        **os.environ,
        "RAY_AUTH_MODE": "token",
        "RAY_AUTH_TOKEN": token,
        "PATH": f"{BIN}{os.pathsep}{os.environ['PATH']}",
    }
    env.pop("RAY_ADDRESS", None)
    gcs, dashboard = _free_port(), _free_port()
    # every port of our own: another Ray on this machine (the test session's) holds the defaults
    own_ports = []
    for flag in (
        "--dashboard-agent-listen-port",
        "--dashboard-agent-grpc-port",
        "--runtime-env-agent-port",
        "--metrics-export-port",
        "--ray-client-server-port",
        "--node-manager-port",
        "--object-manager-port",
    ):
        own_ports += [flag, str(_free_port())]
    temp = Path("/tmp") / f"pwjob-{os.getpid()}"  # Ray's socket paths must stay short
    # --block keeps `ray start` in the foreground; terminating it stops every process it started
    head = subprocess.Popen(
        [
            str(BIN / "ray"),
            "start",
            "--head",
            "--block",
            "--num-cpus",
            "2",
            "--port",
            str(gcs),
            "--dashboard-port",
            str(dashboard),
            "--dashboard-host",
            "127.0.0.1",
            "--include-dashboard",
            "true",
            "--disable-usage-stats",
            "--temp-dir",
            str(temp),
            *own_ports,
        ],
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    address = f"http://127.0.0.1:{dashboard}"
    out = tmp_path / "job-run"
    try:
        deadline = time.time() + 120
        while True:
            try:
                urllib.request.urlopen(f"{address}/api/version", timeout=2)
                break
            except urllib.error.HTTPError:  # 401 without the token: it is up
                break
            except OSError:
                if time.time() > deadline or head.poll() is not None:
                    pytest.fail("the Ray head node did not come up")
                time.sleep(1)
        done = subprocess.run(
            [
                str(BIN / "ray"),
                "job",
                "submit",
                "--address",
                address,
                "--working-dir",
                str(ROOT),
                "--",
                "python",
                "-m",
                "pw_ray",
                "bench",
                "--config",
                "configs/bench/smoke.yaml",
                "--out",
                str(out),
                "--quiet",
            ],
            env=env,
            capture_output=True,
            text=True,
            timeout=600,
            cwd=ROOT,
        )
        assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
        assert "succeeded" in done.stdout + done.stderr
        rows = [json.loads(line) for line in (out / "results.jsonl").read_text().splitlines()]
        assert sorted((r["variant"], r["task_id"]) for r in rows) == sorted(
            (v, t) for v in ("Passive", "Active") for t in {r["task_id"] for r in rows}
        )
        assert len(rows) == 4 and (out / "report" / "index.html").is_file()
    finally:
        os.killpg(head.pid, signal.SIGTERM)
        head.wait(timeout=120)
    # nothing of that cluster is left behind
    time.sleep(1)
    left = subprocess.run(["pgrep", "-f", str(temp)], capture_output=True, text=True)
    assert left.stdout.strip() == "", f"processes of the test's head node survived: {left.stdout}"
