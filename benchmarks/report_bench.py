"""Results folder sizes and the report index at scale, measured side by side in one run.

``sizes``: a demo-like slice (configs/bench/mini.yaml's six variants on the first ``--limit``
questions of builtin:mini, offline agents, default 320x240; ``--limit 0``: all 38) is run into a
fresh folder by this checkout and, with ``--baseline DIR``, by the checkout in DIR (another
pw_ray, e.g. main), each in its own process; then the bytes of the files per row: the traces,
the report, and the whole folder, and the largest question page. ``--demo`` runs what ``make
demo`` runs instead: configs/bench/first-look.yaml, then all of mini.yaml, into one folder (228
rows; about 11 minutes per checkout on 2 idle cores). ``--folder DIR`` measures a results folder
that is already there (e.g. one a fresh clone's ``make demo`` wrote) and runs nothing.
Goals (issue 31): at most 50 KB per row at the default trace level, every question page under 1 MB.

``index``: a synthetic run of ``--rows`` rows (default 20,000: 7 variants x 2,858 questions,
no traces) gets its report; the bytes of the index page, the question browser and its JSON
index, and, in headless Chromium (Debian's chromium and chromium-driver), the time from
navigation to the index loaded and to the browser's first page of questions drawn, best of
``--loads``. Goal: under 2 s.

    python benchmarks/report_bench.py sizes [--limit 2] [--demo] [--baseline /path/to/other/checkout] [--levels none,route,full]
    python benchmarks/report_bench.py sizes --folder runs/mini [--folder /other/runs/mini]
    python benchmarks/report_bench.py index [--rows 20000] [--loads 3] [--baseline /path/to/other/checkout]
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

RUN = """
import sys
from pathlib import Path
from pw_ray import RunConfig
from pw_ray.bench import run_bench, write_report
config = RunConfig.from_yaml(sys.argv[1])
bench = {"limit": int(sys.argv[3]) or None, **({"trace": sys.argv[4]} if len(sys.argv) > 4 else {})}
config = config.model_copy(update={"bench": config.bench.model_copy(update=bench)})
run_bench(config, Path(sys.argv[2]), progress=False)
write_report(Path(sys.argv[2]))
"""


def _bytes(path: Path) -> int:
    return sum(p.stat().st_size for p in path.rglob("*") if p.is_file()) if path.exists() else 0


def _apparent(path: Path) -> int:
    """What ``du -sb`` counts: the files and the folders themselves (a folder entry is 4 KB or more)."""
    return path.stat().st_size + sum(p.stat().st_size for p in path.rglob("*"))


def _files(path: Path) -> int:
    return sum(1 for p in path.rglob("*") if p.is_file()) if path.exists() else 0


def run_slice(checkout: Path, out: Path, limit: int, level: str | None = None, demo: bool = False) -> dict[str, float]:
    """Run the slice (or, with ``demo``, make demo's two configs) with the pw_ray of ``checkout``
    into ``out``, at trace ``level`` where it has the setting; its sizes."""
    env = {**os.environ, "PYTHONPATH": str(checkout), "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    configs = [("first-look.yaml", 0), ("mini.yaml", 0)] if demo else [("mini.yaml", limit)]
    started = time.perf_counter()
    for name, questions in configs:
        command = [sys.executable, "-c", RUN, str(checkout / "configs/bench" / name), str(out), str(questions)]
        subprocess.run([*command, *([level] if level else [])], env=env, check=True, cwd=checkout)
    return {**measure(out), "seconds": time.perf_counter() - started}


def measure(out: Path) -> dict[str, float]:
    """The bytes of a results folder's files per row (and with its folders, as ``du -sb`` counts);
    the largest question page."""
    rows = sum(1 for line in (out / "results.jsonl").read_text().splitlines() if line.strip())
    total = _bytes(out)
    pages = sorted((p.stat().st_size, p.name) for p in (out / "report" / "q").glob("*.html"))
    if pages:
        print(f"{out}: largest question page {pages[-1][1]}")
    return {
        "rows": rows,
        "traces_kb_per_row": _bytes(out / "traces") / rows / 1024,
        "images_kb_per_row": _bytes(out / "traces" / "images") / rows / 1024,
        "report_kb_per_row": _bytes(out / "report") / rows / 1024,
        "total_kb_per_row": total / rows / 1024,
        "total_mb": total / 2**20,
        "du_sb_kb_per_row": _apparent(out) / rows / 1024,
        "files": _files(out),
        "largest_page_kb": pages[-1][0] / 1024 if pages else 0,
        "pages_over_1mb": sum(1 for size, _ in pages if size >= 1_000_000),
    }


def sizes(args: argparse.Namespace) -> None:
    results = {}
    if args.folder:
        for i, folder in enumerate(args.folder):
            results[f"folder {i + 1}"] = {**measure(Path(folder)), "seconds": 0.0}
    else:
        runs: dict[str, tuple[Path, str | None]] = {}
        if args.baseline:
            runs["baseline"] = (Path(args.baseline).resolve(), None)
        for level in args.levels.split(","):
            runs["this" if level == "route" else level] = (ROOT, level)
        with tempfile.TemporaryDirectory() as tmp:
            for name, (checkout, level) in runs.items():
                results[name] = run_slice(checkout, Path(tmp) / name, args.limit, level, args.demo)
    keys = [
        "rows",
        "traces_kb_per_row",
        "images_kb_per_row",
        "report_kb_per_row",
        "total_kb_per_row",
        "total_mb",
        "du_sb_kb_per_row",
        "files",
        "largest_page_kb",
        "pages_over_1mb",
        "seconds",
    ]
    print(f"{'':20s}" + "".join(f"{n:>12s}" for n in results))
    for key in keys:
        print(f"{key:20s}" + "".join(f"{results[n][key]:12.1f}" for n in results))
    if "baseline" in results:
        ratio = results["this"]["total_kb_per_row"] / results["baseline"]["total_kb_per_row"]
        print(f"bytes per row, this / baseline: {ratio:.3f}")
    if "this" in results:
        this = results["this"]
        print(f"goal: total_kb_per_row <= 50 at the default trace level: {this['total_kb_per_row'] <= 50}")
        print(f"goal: every question page under 1 MB: {this['pages_over_1mb'] == 0}")
    print(json.dumps(results))


def index(args: argparse.Namespace) -> None:
    sys.path.insert(0, str(ROOT))
    from pw_ray.bench import write_report
    from tests.bench.report_runs import big_run

    with tempfile.TemporaryDirectory() as tmp:
        run = big_run(Path(tmp) / "big", args.rows)
        started = time.perf_counter()
        paths = write_report(run)
        built = time.perf_counter() - started
        report = paths.html.parent
        print(f"rows: {args.rows}; report built in {built:.1f} s")
        print(f"index.html: {paths.html.stat().st_size / 1024:.1f} KB")
        print(f"questions.html: {(report / 'questions.html').stat().st_size / 1024:.1f} KB")
        print(f"questions.js (the JSON index): {(report / 'questions.js').stat().st_size / 1024:.1f} KB")
        biggest = max((p.stat().st_size for p in (report / "q").glob("*.html")), default=0)
        print(f"largest question page: {biggest / 1024:.1f} KB")
        for name, ready in (
            ("index.html", "return document.readyState === 'complete'"),
            ("questions.html", "return document.getElementById('qlist')?.dataset.ready === '1'"),
        ):
            times = load_times(report / name, ready, args.loads)
            print(f"{name}: navigation to drawn, best of {len(times)}: {min(times):.3f} s (all: {times})")
            print(f"  goal under 2 s: {min(times) < 2}")
        if args.baseline:  # the same rows reported by another checkout, loaded the same way
            other = Path(tmp) / "baseline"
            shutil.copytree(run, other, ignore=shutil.ignore_patterns("report*", "summary*", "results.csv"))
            env = {**os.environ, "PYTHONPATH": str(Path(args.baseline).resolve())}
            code = "import sys; from pw_ray.bench import write_report; write_report(sys.argv[1])"
            subprocess.run([sys.executable, "-c", code, str(other)], env=env, check=True, cwd=args.baseline)
            html = other / "report" / "index.html"
            times = load_times(html, "return document.readyState === 'complete'", args.loads)
            print(
                f"baseline index.html: {html.stat().st_size / 1024:.1f} KB, loaded in {min(times):.3f} s (all: {times})"
            )


def load_times(html: Path, ready: str, loads: int) -> list[float]:
    """Seconds from navigation until ``ready`` (a script) holds, per load, in headless Chromium."""
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    for flag in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage"):
        options.add_argument(flag)
    driver = webdriver.Chrome(service=Service("/usr/bin/chromedriver"), options=options)
    try:
        times = []
        for _ in range(loads):
            driver.get("about:blank")
            started = time.perf_counter()
            driver.get(html.as_uri())  # returns once the page has loaded, its scripts run
            for _ in range(2000):
                if driver.execute_script(ready):
                    break
                time.sleep(0.005)
            else:
                raise RuntimeError(f"{html.name} never became ready")
            times.append(round(time.perf_counter() - started, 3))
        return times
    finally:
        driver.quit()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="mode", required=True)
    s = sub.add_parser("sizes")
    s.add_argument("--limit", type=int, default=2, help="questions of builtin:mini (default 2: 12 rows; 0: all 38)")
    s.add_argument("--demo", action="store_true", help="run make demo's first-look.yaml, then all of mini.yaml")
    s.add_argument("--folder", action="append", help="measure this results folder instead of running (repeatable)")
    s.add_argument("--baseline", help="another checkout to run the same slice with (e.g. /work/main)")
    s.add_argument(
        "--levels", default="route", help="bench.trace levels of this checkout to run (e.g. none,route,full)"
    )
    s.set_defaults(func=sizes)
    i = sub.add_parser("index")
    i.add_argument("--rows", type=int, default=20_000)
    i.add_argument("--loads", type=int, default=3)
    i.add_argument("--baseline", help="another checkout whose report of the same rows to load too")
    i.set_defaults(func=index)
    args = parser.parse_args()
    args.func(args)


if __name__ == "__main__":
    main()
