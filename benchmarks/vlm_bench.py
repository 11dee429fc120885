"""Model-API load: the cluster-wide limiter's achieved rate, and what each preset costs per question.

Part ``limiter``: several VLM worker actors send as fast as they can to a local server with a
fixed latency; the shared limiter allows R requests per window. Printed: the achieved rate as a
fraction of R per window (steady state, from the server's own arrival log) and the largest
number of arrivals in any window (must not exceed R).

Part ``presets``: every shipped preset, pointed at the strict loopback server of its service
(fixed latency, usage estimated from each request), answers the same built-in questions with
each method. Printed per preset and method, per question: requests, images, input and output
tokens, both as the server billed them (its log) and as the results counted them (the ledger),
and whether the two agree; replies billed but unusable; rejected requests (must be 0); dollars
where the models are priced (``--prices``: the shipped presets carry no prices, which change);
and the busiest window_s's share of the preset's configured request and token rates (the
limiter keeps both at most 1).

    python benchmarks/vlm_bench.py [--part all|limiter|presets] [--limit 100] [--window 10]
        [--latency 0.05] [--windows 3] [--questions 2] [--max-steps 4] [--preset-latency 0.2]
        [--prices prices.yaml]
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path
from typing import Any

os.environ.setdefault("LP_NUM_THREADS", "1")

import ray
import yaml

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # the tests' loopback server

import pw_ray
from pw_ray.config import Price, ProviderConfig
from pw_ray.methods import METHODS  # every method, in the report's order
from pw_ray.vlm.messages import Prompt
from pw_ray.vlm.presets import load_preset, preset_names
from pw_ray.vlm.worker import start_workers
from tests.vlm.server import LoopbackServer, estimate_usage, schema_reply

#: a planted key, set before Ray starts so that the worker actors inherit it (as on a cluster)
BENCH_KEY = "sk-bench-loopback-key"
QUESTIONS = ("occlusion-000", "counting-000", "contact-000", "distance-000", "slope-000", "size-000")


def limiter_part(args: argparse.Namespace) -> None:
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


def _prices(path: str | None) -> dict[str, Any]:
    """Per-model prices to add to every preset (the shipped presets carry none: prices change)."""
    if path is None:
        return {}
    data = yaml.safe_load(Path(path).read_text()) or {}
    return {model: Price.model_validate(price).model_dump() for model, price in data.items()}


def presets_part(args: argparse.Namespace) -> None:
    tasks = [pw_ray.load_tasks("builtin:mini").by_id(q) for q in QUESTIONS[: args.questions]]
    prices = _prices(args.prices)
    print(
        f"\n{len(tasks)} questions per method, server latency {args.preset_latency * 1000:.0f} ms, "
        f"search/active max_steps {args.max_steps}, renders 320x240, local simulator, usage estimated by the server"
    )
    print(
        "per question: requests, images, input and output tokens as the server billed them (its log) and as "
        "the results counted them (the ledger); 'agree' says whether the two match exactly. unusable: replies "
        "billed but not usable; $/q: where the preset (or --prices) prices its models"
    )
    header = (
        f"{'preset':10s} {'method':14s} {'req/q':>6s} {'ledger':>6s} {'img/q':>6s} {'in/q srv':>9s} {'in/q led':>9s} "
        f"{'out/q srv':>9s} {'out/q led':>9s} {'agree':>5s} {'unusable':>8s} {'rejected':>8s} {'$/q':>9s} "
        f"{'wall s':>6s} {'req peak':>8s} {'tok peak':>8s}"
    )
    print(header)
    for name in preset_names():
        preset = load_preset(name)
        keyed = bool(preset.api_key_env)
        with LoopbackServer(
            latency=args.preset_latency,
            dialect=preset.effective_dialect,
            api_key=BENCH_KEY if keyed else None,
            responder=schema_reply,
            usage=None,
        ) as server:
            provider: dict[str, Any] = {
                "base_url": server.url,
                **({"api_key_env": "PW_BENCH_API_KEY"} if keyed else {}),
                **({"prices": prices} if prices else {}),
            }
            overrides = {
                "pool": {"backend": "local"},
                "search": {"max_steps": args.max_steps},
                "active": {"max_steps": args.max_steps},
            }
            with pw_ray.ParallelWorld(agents=name, provider=provider, **overrides) as pw:
                for method in METHODS:
                    before = len(server.arrivals)
                    started = time.perf_counter()
                    results = pw.solve_many(tasks, method=method)
                    wall = time.perf_counter() - started
                    time.sleep(2 * args.preset_latency)  # cancelled speculative calls still land
                    arrivals = server.arrivals[before:]
                    n = len(tasks)
                    stats = [r.stats for r in results]
                    billed = [a.billed or (0, 0) for a in arrivals]
                    served = (len(arrivals), sum(b[0] for b in billed), sum(b[1] for b in billed))
                    counted = (
                        sum(s.model_calls for s in stats),
                        sum(s.input_tokens for s in stats),
                        sum(s.output_tokens for s in stats),
                    )
                    images = sum(s.images_sent for s in stats)
                    unusable = sum(s.unusable_replies for s in stats)
                    rejected = sum(a.rejected is not None for a in arrivals)
                    costs = [s.cost for s in stats]
                    dollars = "unpriced" if None in costs else f"{sum(c or 0.0 for c in costs) / n:9.5f}"
                    # the busiest window_s, against the preset's own limits (the limiter keeps these <= 1)
                    w = preset.window_s
                    stamps = [(a.time, sum(estimate_usage(a.body))) for a in arrivals]
                    peak_req = max(sum(1 for u, _ in stamps if t <= u < t + w) for t, _ in stamps)
                    peak_tok = max(sum(k for u, k in stamps if t <= u < t + w) for t, _ in stamps)
                    print(
                        f"{name:10s} {method:14s} {served[0] / n:6.1f} {counted[0] / n:6.1f} {images / n:6.1f} "
                        f"{served[1] / n:9.0f} {counted[1] / n:9.0f} {served[2] / n:9.0f} {counted[2] / n:9.0f} "
                        f"{'yes' if served == counted else 'NO':>5s} {unusable:8d} {rejected:8d} {dollars:>9s} "
                        f"{wall:6.1f} {peak_req / preset.requests_per_minute:8.3f} "
                        f"{peak_tok / preset.tokens_per_minute:8.4f}"
                    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--part", choices=("all", "limiter", "presets"), default="all")
    parser.add_argument("--limit", type=int, default=100, help="R: requests per window")
    parser.add_argument("--window", type=float, default=10.0, help="window length, seconds")
    parser.add_argument("--latency", type=float, default=0.05, help="server latency, seconds (limiter part)")
    parser.add_argument("--windows", type=int, default=3, help="how many windows of requests")
    parser.add_argument("--workers", type=int, default=4)
    parser.add_argument("--questions", type=int, default=2, help="questions per method (presets part)")
    parser.add_argument("--max-steps", type=int, default=4, help="search and active step budget (presets part)")
    parser.add_argument("--preset-latency", type=float, default=0.2, help="server latency, seconds (presets part)")
    parser.add_argument("--prices", help="YAML {model: {input: $/1M, output: $/1M}} added to every preset")
    args = parser.parse_args()
    os.environ["PW_BENCH_API_KEY"] = BENCH_KEY
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        if args.part in ("all", "limiter"):
            limiter_part(args)
        if args.part in ("all", "presets"):
            presets_part(args)
    finally:
        ray.shutdown()


if __name__ == "__main__":
    main()
