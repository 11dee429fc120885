"""The ``pw-ray`` command (also ``python -m pw_ray``)."""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from collections.abc import Sequence
from pathlib import Path

from pw_ray.config import RenderConfig, RunConfig, validate
from pw_ray.errors import PwRayError

DESCRIPTION = "The pw-ray command (also python -m pw_ray): ParallelWorld benchmarks on a Ray pool of MuJoCo simulators."
"""``pw-ray --help``'s text: plain words, since argparse prints the module docstring's markup as it is."""


def _load_config(path: str | None) -> RunConfig:
    return RunConfig.from_yaml(path) if path else RunConfig()


def cmd_render(args: argparse.Namespace) -> int:
    """Render a scene's start view and one child per executable action into PNG files."""
    from pw_ray.world import Simulator

    config = _load_config(args.config)
    if args.width or args.height:
        render = config.world.render.model_copy(
            update={
                "width": args.width or config.world.render.width,
                "height": args.height or config.world.render.height,
            }
        )
        validate(RenderConfig, render.model_dump(), "pw-ray render --width/--height")
        config = config.model_copy(update={"world": config.world.model_copy(update={"render": render})})
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    started = time.perf_counter()
    scene: str | Path = Path(args.scene) if args.scene.endswith(".xml") else args.scene
    with Simulator.for_scene(scene, config=config) as sim:
        root = sim.reset()
        assert root.observation is not None  # reset and step render
        (out / "start.png").write_bytes(root.observation.png())
        index: list[dict[str, object]] = [
            {"action": None, "image": "start.png", "visible": root.observation.visible_pixels()}
        ]
        actions = root.actions
        for i, action in enumerate(actions, start=1):
            child = sim.step(root.state, action)
            view = child.observation
            assert view is not None
            stem = f"{i:02d}_{action.name.replace(' ', '_')}"
            (out / f"{stem}.png").write_bytes(view.png())
            frames = []
            for j, frame in enumerate(child.frames[:-1], start=1):
                name = f"{stem}_frame{j}.png"
                (out / name).write_bytes(frame.png())
                frames.append(name)
            index.append(
                {
                    "action": action.name,
                    "image": f"{stem}.png",
                    "frames": frames,
                    "settle_steps": child.info.settle_steps,
                    "at_rest": child.info.at_rest,
                    "visible": view.visible_pixels(),
                }
            )
            if not args.quiet:
                print(f"  [{i:2d}/{len(actions)}] {action.name:34s} -> {stem}.png", file=sys.stderr)
    (out / "index.json").write_text(json.dumps(index, indent=2))
    took = time.perf_counter() - started
    print(f"Rendered the start view of scene {args.scene!r} and {len(actions)} children in {took:.1f} s.")
    print(f"Images: {out.resolve()}  (index: {(out / 'index.json').resolve()})")
    return 0


def cmd_scenes(args: argparse.Namespace) -> int:
    """List the built-in scenes."""
    from pw_ray.world import BUILTIN_SCENES

    for scene_id, make in sorted(BUILTIN_SCENES.items()):
        scene = make()
        print(f"{scene_id:12s} {len(scene.registry):2d} objects  {scene.description}")
    return 0


def cmd_tasks_list(args: argparse.Namespace) -> int:
    """List task records: one line each, then the count per category and subcategory."""
    from collections import Counter

    from pw_ray.tasks import load_tasks

    tasks = load_tasks(args.source, skip_bad=args.skip_bad)
    if not args.summary:
        for t in tasks:
            print(f"{t.id:18s} {t.big_task:24s} {t.small_task:24s} {t.question}")
        print()
    counts = Counter((t.big_task, t.small_task) for t in tasks)
    for (big, small), n in sorted(counts.items()):
        print(f"{n:5d}  {big} / {small}")
    print(f"{len(tasks):5d}  tasks in {len(counts)} subcategories of {len({b for b, _ in counts})} categories")
    for problem in tasks.errors:
        print(f"skipped: {problem}", file=sys.stderr)
    return 0


def cmd_tasks_check(args: argparse.Namespace) -> int:
    """Check a task file: read every record and build its world as a run would; list every problem."""
    from pw_ray.tasks.check import check_tasks

    config = _load_config(args.config)
    tasks, problems = check_tasks(args.source, config.world)
    for problem in problems:
        print(problem)
    if problems:
        print(f"{len(problems)} problems in {args.source} ({len(tasks)} records read)", file=sys.stderr)
        return 1
    print(f"{len(tasks)} records in {args.source}: every world builds")
    return 0


def cmd_tasks_export(args: argparse.Namespace) -> int:
    """Write task records (tasks.jsonl) and their MJCF scenes (scenes/) to a folder."""
    from pw_ray.tasks import load_tasks
    from pw_ray.tasks.export import export_tasks

    tasks = load_tasks(args.source, skip_bad=args.skip_bad)
    path = export_tasks(tasks, args.out)
    print(f"Wrote {len(tasks)} tasks to {path.resolve()} and their scenes to {(path.parent / 'scenes').resolve()}")
    print(f"Load them with: pw_ray.load_tasks({str(path)!r})")
    return 0


def cmd_bench(args: argparse.Namespace) -> int:
    """Run (or resume) a benchmark: suites x methods into a results folder, then the report."""
    from pw_ray.agents.backends import check_backends

    config = _bench_options(_load_config(args.config), args)
    out = Path(args.out)
    if args.dry_run:  # an estimate needs no API key
        from pw_ray.bench.estimate import dry_run

        print(dry_run(config, out))
        return 0
    check_backends(config)  # keys, URLs and presets, before Ray or the bench modules load
    from pw_ray.bench import run_bench, write_report

    progress = False if args.quiet else None
    outcome = run_bench(config, out, source=args.config or "", progress=progress, max_failures=args.max_failures)
    for problem in outcome.errors:
        print(f"skipped a bad task record: {problem}", file=sys.stderr)
    paths = write_report(out)
    retried = f", {outcome.retried} of them failed before and were retried" if outcome.retried else ""
    rerun = f", {outcome.rerun} rerun because their identity changed" if outcome.rerun else ""
    print(f"{outcome.ran} results run now{retried}{rerun}; {outcome.skipped} kept in {out / 'results.jsonl'}.")
    if outcome.failed:
        print(
            f"{outcome.failed} questions failed (rows with status 'failed'; every attempt is in "
            f"{out / 'failures.jsonl'}); rerun the same command to retry them."
        )
    print(paths.summary_md.read_text(encoding="utf-8"))
    print(f"Report: {paths.html.resolve()}")
    if outcome.stopped:
        print(f"pw-ray: error: {outcome.stopped}", file=sys.stderr)
        return 2
    return 0


def _bench_options(config: RunConfig, args: argparse.Namespace) -> RunConfig:
    """``--set``, then ``--variants`` and ``--limit`` (they win over the config and ``--set``)."""
    from pw_ray import overrides

    config = overrides.apply_sets(config, args.set or [])
    if args.variants:
        config = overrides.select_variants(config, args.variants)
    if args.limit is not None:
        config = overrides.set_limit(config, args.limit)
    if args.trace is not None:
        config = overrides.apply_sets(config, [f"bench.trace={args.trace}"])
    return config


def cmd_report(args: argparse.Namespace) -> int:
    """Write summary.md, summary.json and report/index.html from a results folder."""
    from pw_ray.bench import write_report
    from pw_ray.bench.log import RESULTS
    from pw_ray.errors import BenchError

    run = Path(args.run)
    if not (run / RESULTS).is_file():
        raise BenchError(f"{run} has no {RESULTS}: run `pw-ray bench --out {run}` first")
    paths = write_report(run)
    if args.csv == "-":
        sys.stdout.write(paths.csv.read_text(encoding="utf-8"))  # only the CSV, for pipes
        return 0
    print(paths.summary_md.read_text(encoding="utf-8"))
    if args.csv:
        Path(args.csv).write_text(paths.csv.read_text(encoding="utf-8"), encoding="utf-8")
        print(f"CSV: {Path(args.csv).resolve()}")
    print(f"Report: {paths.html.resolve()}")
    return 0


def cmd_config_reference(args: argparse.Namespace) -> int:
    """Print the configuration reference (Markdown) generated from the config models."""
    from pw_ray.config_reference import reference_markdown

    sys.stdout.write(reference_markdown())
    return 0


def cmd_providers_check(args: argparse.Namespace) -> int:
    """Send one minimal request per model of a preset (default: every shipped preset) and say
    whether the provider accepts it; run it before a paid benchmark."""
    from pw_ray.vlm import check

    config = RunConfig.from_yaml(args.config) if args.config else None
    return check.run(args.preset, config, args.base_url, echo=lambda line: print(line, flush=True))


def cmd_providers_list(args: argparse.Namespace) -> int:
    """List the shipped provider presets: dialect, models, URL and whether the key variable is set."""
    from pw_ray.vlm import check
    from pw_ray.vlm.presets import preset_names

    for name in preset_names():
        print(check.describe(name))
    return 0


def _positive(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a whole number of at least 1, got {text!r}")
    return value


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="pw-ray", description=DESCRIPTION)
    parser.add_argument("--version", action=_Version)
    sub = parser.add_subparsers(dest="command", required=True)

    render = sub.add_parser("render", help=cmd_render.__doc__)
    render.add_argument("--scene", default="tabletop", help="built-in scene id or an MJCF file (default: tabletop)")
    render.add_argument("--out", default="runs/render", help="output folder (default: runs/render)")
    render.add_argument("--config", help="RunConfig YAML file")
    render.add_argument("--width", type=int, help="override world.render.width")
    render.add_argument("--height", type=int, help="override world.render.height")
    render.add_argument("--quiet", action="store_true", help="no per-action progress lines")
    render.set_defaults(func=cmd_render)

    scenes = sub.add_parser("scenes", help=cmd_scenes.__doc__)
    scenes.set_defaults(func=cmd_scenes)

    bench = sub.add_parser(
        "bench",
        help=cmd_bench.__doc__,
        description=cmd_bench.__doc__,
        epilog="A question that raises becomes a row with status 'failed' and the run goes on; rerunning "
        "the same command resumes, and retries the failed rows (every attempt stays in failures.jsonl). "
        "One bench at a time may use an --out folder.",
    )
    bench.add_argument("--config", help="RunConfig YAML with a bench section (e.g. configs/bench/mini.yaml)")
    bench.add_argument(
        "--out", required=True, help="results folder; rerun the same command to resume and retry failed rows"
    )
    bench.add_argument("--quiet", action="store_true", help="no progress display")
    bench.add_argument(
        "--trace",
        choices=("none", "route", "full"),
        help="what each row keeps for the report (same as --set bench.trace=...): none; route, the default: "
        "tree, route images, thumbnails of the kept nodes; full: every candidate's image at the render size",
    )
    bench.add_argument("--limit", type=int, metavar="N", help="at most N tasks per suite (same as --set bench.limit=N)")
    bench.add_argument(
        "--variants", action="append", metavar="A,B", help="run only these variants of the config (by name)"
    )
    bench.add_argument(
        "--set",
        action="append",
        metavar="KEY=VALUE",
        help="change a config value, e.g. --set search.max_steps=6 (dotted key, YAML value; repeatable)",
    )
    bench.add_argument(
        "--dry-run",
        action="store_true",
        help="say what would run (rows kept, rerun and why, new) and estimate calls, images, tokens and cost",
    )
    bench.add_argument(
        "--max-failures",
        type=_positive,
        metavar="N",
        help="start no new question once N questions of this run have failed (the ones in flight finish); "
        "exit code 2. Default: no limit",
    )
    bench.set_defaults(func=cmd_bench)

    report = sub.add_parser("report", help=cmd_report.__doc__)
    report.add_argument("run", help="a results folder written by pw-ray bench")
    report.add_argument(
        "--csv",
        nargs="?",
        const="-",
        metavar="PATH",
        help="the result rows as CSV (also written to <run>/results.csv): to PATH, or alone to stdout without PATH",
    )
    report.set_defaults(func=cmd_report)

    ref = sub.add_parser("config-reference", help=cmd_config_reference.__doc__)
    ref.set_defaults(func=cmd_config_reference)

    providers = sub.add_parser("providers", help="list the provider presets, or check that a provider accepts requests")
    providers_sub = providers.add_subparsers(dest="providers_command", required=True)
    check = providers_sub.add_parser(
        "check",
        help=cmd_providers_check.__doc__,
        description=cmd_providers_check.__doc__,
        epilog="Exit status: 0 every request accepted (HTTP 2xx); 1 a provider refused a request or never "
        "answered; 2 a preset could not be checked (its preflight failed: e.g. the key variable is unset) or "
        "none was. Without PRESET and --config, a preset whose key variable is unset is skipped.",
    )
    check.add_argument(
        "preset",
        nargs="?",
        help="a shipped preset name or a preset .yaml path (default: every shipped preset, "
        "or with --config the model backends the config runs)",
    )
    check.add_argument("--config", help="RunConfig YAML whose provider section is merged over the preset")
    check.add_argument("--base-url", help="send to this API root instead (a proxy, a self-hosted server)")
    check.set_defaults(func=cmd_providers_check)
    plist = providers_sub.add_parser("list", help=cmd_providers_list.__doc__)
    plist.set_defaults(func=cmd_providers_list)

    tasks = sub.add_parser("tasks", help="list, check or export task records")
    tasks_sub = tasks.add_subparsers(dest="tasks_command", required=True)
    check_cmd = tasks_sub.add_parser(
        "check",
        help=cmd_tasks_check.__doc__,
        description=cmd_tasks_check.__doc__,
        epilog="Each problem names the file, the line, the record and the field. Exit status: 0 every record "
        "is good, 1 some record has a problem.",
    )
    check_cmd.add_argument("source", help="a .jsonl/.json task file, a folder of them, or builtin:<tier>")
    check_cmd.add_argument("--config", help="RunConfig YAML whose world settings to build with (camera, bounds)")
    check_cmd.set_defaults(func=cmd_tasks_check)
    for name, func in (("list", cmd_tasks_list), ("export", cmd_tasks_export)):
        p = tasks_sub.add_parser(name, help=func.__doc__)
        p.add_argument(
            "--source",
            default="builtin",
            help="builtin, builtin:mini, builtin:sample, builtin:standard, builtin:hard, a .jsonl/.json file or a folder",
        )
        p.add_argument("--skip-bad", action="store_true", help="leave out bad records instead of stopping")
        p.set_defaults(func=func)
        if name == "list":
            p.add_argument("--summary", action="store_true", help="only the counts per subcategory")
        else:
            p.add_argument("--out", required=True, help="folder to write tasks.jsonl and scenes/ into")
    return parser


class _Version(argparse.Action):
    """``--version``: pw-ray's version and those of what it runs on (looked up only when asked)."""

    def __init__(self, option_strings: Sequence[str], dest: str, **kwargs: object) -> None:
        super().__init__(option_strings, dest, nargs=0, help="print the versions of pw-ray, MuJoCo, Ray and Python")

    def __call__(self, parser: argparse.ArgumentParser, *args: object) -> None:
        import platform
        from importlib import metadata

        from pw_ray import __version__

        def version(dist: str) -> str:
            try:
                return metadata.version(dist)
            except metadata.PackageNotFoundError:
                return "not installed"

        print(
            f"pw-ray {__version__} (mujoco {version('mujoco')}, ray {version('ray')}, python {platform.python_version()})"
        )
        parser.exit()


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args))
    except PwRayError as exc:
        print(f"pw-ray: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as exc:  # Ctrl-C: one line, no traceback; what was written stays
        print(f"pw-ray: {exc or 'interrupted'}", file=sys.stderr)
        return 130
    except BrokenPipeError:  # the reader went away (`pw-ray tasks list | head`): nothing to say
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())  # so that the final flush at exit cannot fail again
        return 141
    except OSError as exc:  # an output path that cannot be written (--out names a file, a full disk)
        print(f"pw-ray: error: {exc}", file=sys.stderr)
        return 2
