"""Benchmark runs: suites x variants into resumable results, tables and an HTML report."""

from pw_ray.bench.report import summarize, to_markdown, write_report
from pw_ray.bench.results import BenchError, config_hash, read_rows
from pw_ray.bench.runner import BenchOutcome, run_bench

__all__ = [
    "BenchError",
    "BenchOutcome",
    "config_hash",
    "read_rows",
    "run_bench",
    "summarize",
    "to_markdown",
    "write_report",
]
