"""The pw-ray command: render a scene into PNGs; errors are one clear line, exit code 2."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

from pw_ray.cli import main
from pw_ray.world import decode_image


def test_render_writes_start_view_and_one_child_per_action(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "demo"
    assert main(["render", "--out", str(out), "--width", "96", "--height", "72", "--quiet"]) == 0
    index = json.loads((out / "index.json").read_text())
    assert index[0]["action"] is None and (out / "start.png").is_file()
    assert len(index) > 20
    for row in index:
        assert decode_image((out / row["image"]).read_bytes()).shape == (72, 96, 3)
        for frame in row.get("frames", []):
            assert (out / frame).is_file()
    assert str(out.resolve()) in capsys.readouterr().out


def test_errors_are_reported_not_raised(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["render", "--scene", "moon", "--out", str(tmp_path)]) == 2
    assert "unknown built-in scene 'moon'" in capsys.readouterr().err
    bad = tmp_path / "bad.yaml"
    bad.write_text("world: {colour: red}\n")
    assert main(["render", "--config", str(bad), "--out", str(tmp_path)]) == 2
    assert "unknown key 'world.colour'" in capsys.readouterr().err


def test_version_names_what_it_runs_on(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exit_info:
        main(["--version"])
    assert exit_info.value.code == 0
    assert re.fullmatch(r"pw-ray \S+ \(mujoco \S+, ray \S+, python \S+\)\n", capsys.readouterr().out)


def test_a_closed_pipe_ends_the_listing_quietly() -> None:
    proc = subprocess.Popen(
        [sys.executable, "-m", "pw_ray", "tasks", "list"], stdout=subprocess.PIPE, stderr=subprocess.PIPE
    )
    assert proc.stdout is not None and proc.stderr is not None
    proc.stdout.close()  # the reader is gone before the first line (like `| head -0`), so writing fails
    err = proc.stderr.read()
    assert proc.wait(timeout=120) == 141 and err == b""


DRY = """
agents: vlm
provider:
  verifier_model: v
  answer_model: a
  max_tokens: 100
  prices: {v: {input: 1.0, output: 2.0}}
search: {max_steps: 1}
active: {max_steps: 2}
bench:
  suites: [builtin:mini]
  limit: 1
  variants:
    - {name: Passive, method: passive}
    - {name: Active, method: active}
    - {name: ParallelWorld, method: parallelworld}
"""


def test_dry_run_estimates_and_writes_nothing(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    config = tmp_path / "dry.yaml"
    config.write_text(DRY)
    out = tmp_path / "run"
    base = ["bench", "--config", str(config), "--out", str(out), "--dry-run"]
    assert main(base) == 0
    text = capsys.readouterr().out
    assert not out.exists()
    assert "0 rows kept, 0 rerun, 0 failed to retry, 3 new." in text
    rows = {line.split()[0]: line.split() for line in text.splitlines()[5:]}
    # Passive: one answer call, one image; Active with L = 2: 3 policy calls (1 + 2 + 3 images)
    # and a forced answer (3 images); answer_model has no price, so the cost is unknown
    assert rows["Passive"][3:6] == ["1", "1", "1"] and rows["Passive"][-1] == "unknown"
    assert rows["Active"][4:6] == ["4", "9"] and rows["Active"][7] == "400"
    assert rows["ParallelWorld"][4] == "2"  # L = 1: one verifier and one answer call
    priced = [*base, "--set", "provider.prices={v: {input: 1, output: 2}, a: {input: 1, output: 2}}"]
    assert main([*priced, "--variants", "Passive"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith("Dry run: nothing is run or written. 1 tasks x 1 variants")
    assert lines[-1].split()[0] == "Passive" and lines[-1].split()[-1].startswith("$")


def test_bench_flags_name_what_is_wrong(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = str(tmp_path / "run")
    assert main(["bench", "--out", out, "--dry-run", "--set", "search.max_stepz=3"]) == 2
    assert "--set search.max_stepz=3: unknown key 'search.max_stepz'" in capsys.readouterr().err
    assert main(["bench", "--out", out, "--dry-run", "--variants", "Passive,Nope"]) == 2
    assert "unknown variant(s) ['Nope']" in capsys.readouterr().err
    assert main(["bench", "--out", out, "--dry-run", "--limit", "0"]) == 2
    assert "bench.limit" in capsys.readouterr().err


def test_a_second_bench_on_one_folder_fails_at_once(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    import os

    from pw_ray.bench.log import RunFolder

    with RunFolder(tmp_path).locked():  # as if another bench were running
        assert main(["bench", "--out", str(tmp_path), "--quiet"]) == 2
    assert f"in use by another pw-ray bench (pid {os.getpid()}" in capsys.readouterr().err
    assert not (tmp_path / "results.jsonl").exists() and not (tmp_path / "run.json").exists()


def test_help_texts_are_plain_words_without_docstring_markup(capsys: pytest.CaptureFixture[str]) -> None:
    import argparse

    from pw_ray.cli import build_parser

    def parsers(parser: argparse.ArgumentParser) -> list[argparse.ArgumentParser]:
        subs = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
        return [parser, *(p for s in subs for child in s.choices.values() for p in parsers(child))]

    every = parsers(build_parser())
    assert len(every) > 10
    for parser in every:
        text = parser.format_help()
        assert "``" not in text and ":class:" not in text and ":func:" not in text, parser.prog


def test_the_trace_flag_sets_the_trace_level() -> None:
    from pw_ray import RunConfig
    from pw_ray.cli import _bench_options, build_parser

    args = build_parser().parse_args(["bench", "--out", "x", "--trace", "none"])
    assert _bench_options(RunConfig(), args).bench.trace == "none"
    assert _bench_options(RunConfig(), build_parser().parse_args(["bench", "--out", "x"])).bench.trace == "route"
    with pytest.raises(SystemExit):
        build_parser().parse_args(["bench", "--out", "x", "--trace", "all"])
