"""Achieved request rate under the cluster-wide limit, against a loopback server.

Several VLM worker actors send as fast as they can to a local server with a fixed latency; the
shared limiter allows R requests per window. Printed: the achieved rate as a fraction of R per
window (steady state, from the server's own arrival log) and the largest number of arrivals in
any window (must not exceed R).

    python benchmarks/vlm_bench.py [--limit 100] [--window 10] [--latency 0.05] [--windows 3]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import ray

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # the tests' loopback server

from pw_ray.config import ProviderConfig
from pw_ray.vlm.messages import Prompt
from pw_ray.vlm.worker import start_workers
from tests.vlm.server import LoopbackServer


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--limit", type=int, default=100, help="R: requests per window")
    parser.add_argument("--window", type=float, default=10.0, help="window length, seconds")
    parser.add_argument("--latency", type=float, default=0.05, help="server latency, seconds")
    parser.add_argument("--windows", type=int, default=3, help="how many windows of requests")
    parser.add_argument("--workers", type=int, default=4)
    args = parser.parse_args()
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    with LoopbackServer(latency=args.latency) as server:
        cfg = ProviderConfig(
            name="bench",
            base_url=server.url,
            api_key_env="",
            requests_per_minute=args.limit,
            window_s=args.window,
            max_concurrency=1000,
        )
        workers = start_workers(cfg, ["m"], args.workers)
        total = args.limit * args.windows
        started = time.perf_counter()
        ray.get(
            [workers[i % len(workers)].complete.remote(Prompt("s", ("x",)), "m") for i in range(total)], timeout=600
        )
        took = time.perf_counter() - started
        times = sorted(a.time for a in server.arrivals)
    ray.shutdown()
    worst = max(sum(1 for u in times if t <= u < t + args.window) for t in times)
    # steady state: from the first arrival of the first window to the first of the last
    span = times[(args.windows - 1) * args.limit] - times[0]
    achieved = (args.windows - 1) * args.limit / span
    target = args.limit / args.window
    print(
        f"R = {args.limit} per {args.window:g} s window, server latency {args.latency * 1000:.0f} ms, {args.workers} workers"
    )
    print(
        f"{total} requests in {took:.1f} s; achieved {achieved:.2f} req/s of {target:.2f} = {achieved / target:.3f} of R"
    )
    print(
        f"most arrivals in any {args.window:g} s window: {worst} (limit {args.limit}); over the limit: {max(0, worst - args.limit)}"
    )


if __name__ == "__main__":
    main()
