"""Benchmark runs: suites x variants into resumable results, tables, plots and an HTML report."""

from pw_ray.bench.identity import variant_settings
from pw_ray.bench.log import Row, RunFolder, RunMeta, Trace, read_rows
from pw_ray.bench.report import COLUMNS, ReportPaths, load_results, summarize, to_csv, to_markdown, write_report
from pw_ray.bench.runner import BenchOutcome, run_bench
from pw_ray.errors import BenchError

__all__ = [
    "COLUMNS",
    "BenchError",
    "BenchOutcome",
    "ReportPaths",
    "Row",
    "RunFolder",
    "RunMeta",
    "Trace",
    "load_results",
    "read_rows",
    "run_bench",
    "summarize",
    "to_csv",
    "to_markdown",
    "variant_settings",
    "write_report",
]
