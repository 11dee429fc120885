"""Progress: an ETA from each variant's own pace, unknown cost said so, lines wherever output goes."""

from __future__ import annotations

import io
import threading
import time
from typing import Any

from pw_ray.bench.progress import BenchProgress, duration


class FakeClock:
    def __init__(self) -> None:
        self.now = 100.0

    def __call__(self) -> float:
        return self.now


def _row(variant: str, wall: float, correct: bool | None = True, cost: float | None = 0.0) -> dict[str, Any]:
    return {
        "variant": variant,
        "wall_s": wall,
        "correct": correct,
        "agent_calls": 3,
        "input_tokens": 100,
        "output_tokens": 20,
        "cost": cost,
    }


def test_eta_comes_from_the_remaining_work_of_each_variant() -> None:
    clock = FakeClock()
    p = BenchProgress({"cheap": 4, "dear": 4}, concurrency=1, mode="off", clock=clock)
    p.update(_row("cheap", 1.0))
    assert p.snapshot().eta_s is None  # nothing is known about "dear" yet: no made-up estimate
    p.update(_row("dear", 10.0, correct=False))
    p.update(_row("cheap", 1.0))
    p.update(_row("cheap", 1.0))
    p.update(_row("cheap", 1.0))
    snap = p.snapshot()
    assert snap.eta_s == 30.0  # 3 dear left at 10 s; the mean of all rows done would say 3 x 2.8 s
    clock.now += 65
    assert (snap.done, snap.total, snap.correct, snap.scored) == (5, 8, 4, 5)
    line = p.snapshot().line()
    assert line.startswith("[5/8 (62%)] accuracy 80.0% (4/5) | calls 15 | tokens 600 | cost $0.00 | elapsed 1m05s")
    assert line.endswith("ETA 30s")
    two = BenchProgress({"a": 4}, concurrency=2, mode="off", clock=clock)
    two.update(_row("a", 8.0))
    assert two.snapshot().eta_s == 12.0  # 3 left at 8 s, two at a time


def test_kept_rows_of_a_resumed_run_give_the_pace_without_counting_as_done() -> None:
    p = BenchProgress({"a": 2, "b": 2}, mode="off", clock=FakeClock())
    p.seed([_row("a", 2.0), _row("b", 4.0), _row("gone", 99.0)])
    snap = p.snapshot()
    assert snap.done == 0 and snap.eta_s == 2 * 2.0 + 2 * 4.0


def test_a_run_without_models_shows_no_tokens_or_cost_not_zero() -> None:
    p = BenchProgress({"a": 2}, mode="off", clock=FakeClock(), models=False)
    assert "| tokens – | cost – |" in p.snapshot().line()
    p.update({**_row("a", 1.0), "input_tokens": 0, "output_tokens": 0})
    assert "| tokens – | cost – |" in p.snapshot().line()


def test_unknown_cost_is_unknown_never_zero() -> None:
    p = BenchProgress({"a": 3}, mode="off", clock=FakeClock())
    p.update(_row("a", 1.0, cost=0.25))
    assert "cost $0.25" in p.snapshot().line()
    p.update(_row("a", 1.0, cost=None))
    p.update(_row("a", 1.0, cost=0.25))
    assert p.snapshot().cost is None and "cost unknown" in p.snapshot().line()


def test_failed_rows_are_counted_apart_from_accuracy() -> None:
    p = BenchProgress({"a": 3}, mode="off", clock=FakeClock())
    p.update(_row("a", 1.0))
    p.update({**_row("a", 1.0, correct=None), "status": "failed"})
    p.update(_row("a", 1.0, correct=None))  # no ground truth: not scored
    assert "accuracy 100.0% (1/1) | failed 1 |" in p.snapshot().line()


class _Pipe(io.StringIO):
    """A stream that is not a terminal, counting its flushes."""

    def __init__(self) -> None:
        super().__init__()
        self.flushes = 0
        self.changed = threading.Event()

    def flush(self) -> None:
        self.flushes += 1
        self.changed.set()


def test_outside_a_terminal_plain_lines_come_on_their_own_and_are_flushed() -> None:
    out = _Pipe()
    p = BenchProgress({"a": 2}, mode="auto", every_s=0.01, stream=out, notes=["resuming: 3 rows kept"])
    assert p.mode == "lines"
    with p:
        deadline = time.monotonic() + 30
        while out.getvalue().count("\n") < 4 and time.monotonic() < deadline:  # lines without any row done
            out.changed.wait(1)
            out.changed.clear()
        p.update(_row("a", 1.0))
    lines = out.getvalue().splitlines()
    assert lines[0] == "pw-ray bench: resuming: 3 rows kept"
    assert len(lines) >= 4 and all(line.startswith("pw-ray bench: [") for line in lines[1:])
    assert lines[-1].startswith("pw-ray bench: [1/2 (50%)]")  # the last line is the final state
    assert out.flushes >= len(lines) - 1
    assert "\r" not in out.getvalue()


def test_on_a_terminal_a_bar_redraws_the_same_fields() -> None:
    out = io.StringIO()
    p = BenchProgress({"a": 2}, mode="bar", stream=out)
    with p:
        p.update(_row("a", 1.0))
        p.update(_row("a", 1.0, correct=False))
    text = out.getvalue()
    assert "2/2" in text and "accuracy 50.0% (1/2)" in text


def test_durations_read_well() -> None:
    assert [duration(s) for s in (4.4, 65, 3725)] == ["4s", "1m05s", "1h02m"]
