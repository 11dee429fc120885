"""benchmarks/offline_accuracy.py: the sign test, and reports over rows merged from several runs."""

from __future__ import annotations

import importlib.util
import json
import math
import sys
from pathlib import Path
from types import ModuleType
from typing import Any

import pytest


def _load() -> ModuleType:
    path = Path(__file__).resolve().parents[1] / "benchmarks" / "offline_accuracy.py"
    spec = importlib.util.spec_from_file_location("offline_accuracy", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules["offline_accuracy"] = module  # dataclasses resolve their module by name
    spec.loader.exec_module(module)
    return module


bench = _load()


def _row(variant: str, task: str, sub: str, correct: bool, wall_s: float = 1.0) -> dict[str, Any]:
    stats = {"renders": 3, "verifier_calls": 1, "answer_calls": 2, "policy_calls": 0, "wall_s": wall_s, "steps": 2}
    return {"variant": variant, "task": task, "subcategory": sub, "correct": correct, "stats": stats}


def _write(path: Path, rows: list[dict[str, Any]]) -> str:
    path.write_text(json.dumps(rows), encoding="utf-8")
    return str(path)


def test_sign_test_is_the_exact_two_sided_binomial() -> None:
    assert bench.sign_test(0, 0) == 1.0
    assert bench.sign_test(5, 5) == 1.0
    assert bench.sign_test(8, 0) == pytest.approx(2 / 2**8)
    # 15 wins, 3 losses: 2 * P(X <= 3) for X ~ Binomial(18, 1/2)
    assert bench.sign_test(15, 3) == pytest.approx(2 * sum(math.comb(18, i) for i in range(4)) / 2**18)
    assert bench.sign_test(3, 15) == bench.sign_test(15, 3)


def test_rows_of_two_runs_merge_per_variant_in_first_seen_order(tmp_path: Path) -> None:
    first = _write(
        tmp_path / "a.json",
        [_row(v, t, "A", v == "Active") for v in ("Passive", "Active") for t in ("a-0", "a-1")],
    )
    second = _write(tmp_path / "b.json", [_row(v, "b-0", "B", True, 5.0) for v in ("Active", "Passive")])
    questions, results = bench.load_rows([first, second], None)
    assert questions == [("a-0", "A"), ("a-1", "A"), ("b-0", "B")]
    assert list(results) == ["Passive", "Active"]  # the benchmark's own order, not the files'
    assert [r.correct for r in results["Passive"]] == [False, False, True]
    assert [r.seconds for r in results["Active"]] == [1.0, 1.0, 5.0]
    assert results["Active"][0].agent_calls == 3
    only, picked = bench.load_rows([first, second], ["Active"])
    assert list(picked) == ["Active"] and len(only) == 3


def test_a_question_answered_twice_or_not_at_all_is_refused_by_name(tmp_path: Path) -> None:
    first = _write(tmp_path / "a.json", [_row("Active", "a-0", "A", True)])
    again = _write(tmp_path / "again.json", [_row("Active", "a-0", "A", False)])
    with pytest.raises(SystemExit, match=r"Active answered a-0 in both .*a\.json and .*again\.json"):
        bench.load_rows([first, again], None)
    partial = _write(tmp_path / "partial.json", [_row("Passive", "b-0", "B", True)])
    with pytest.raises(SystemExit, match=r"Active has no row for 1 questions, e\.g\. \['b-0'\]"):
        bench.load_rows([first, partial], None)
    broken = _write(tmp_path / "broken.json", [{"variant": "Active"}])
    with pytest.raises(SystemExit, match=r"broken\.json: row 0 is not a row this benchmark wrote"):
        bench.load_rows([broken], None)


def test_report_prints_the_goals_from_merged_rows(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rows = []
    for i in range(6):
        task = f"q-{i}"
        rows += [
            _row("Passive", task, "S", False),
            _row("Active", task, "S", i < 3),
            _row("PW schedule", task, "S", True, 2.0),
            _row("PW K=2", task, "S", True, 1.0),
        ]
    questions, results = bench.load_rows([_write(tmp_path / "r.json", rows)], None)
    bench.report(questions, results)
    out = capsys.readouterr().out
    assert "FAIL: PW schedule above Active overall with p < 0.05 (p = 0.2500)" in out  # 3 wins, 0 losses
    assert "PASS: PW schedule > Active > Passive on 1/1 subcategories" in out
    assert "PASS: Active no longer above 90% overall (50.0%)" in out
    assert "FAIL: PW schedule accuracy per second 0.5000 at or above the best fixed K (PW K=2: 1.0000)" in out


def test_report_prints_the_conclusive_share_and_accuracy_and_the_verifier_images(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    rows = [{**_row("PW released", f"q-{i}", "S", i == 0), "parsed": None if i == 3 else "x"} for i in range(4)]
    rows[0]["stats"] = {**rows[0]["stats"], "verifier_images": 8}
    questions, results = bench.load_rows([_write(tmp_path / "r.json", rows)], None)
    assert [r.conclusive for r in results["PW released"]] == [True, True, True, False]
    bench.report(questions, results)
    out = capsys.readouterr().out
    assert "conclusive share" in out and "75.0%" in out  # 3 of 4 valid
    assert "accuracy over conclusive" in out and "33.3%" in out  # 1 of those 3 right
    assert "verifier images" in out and "2.00" in out  # (8 + 0 + 0 + 0) / 4
