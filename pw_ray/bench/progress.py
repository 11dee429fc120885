"""Progress of a benchmark run, wherever its output goes.

On a terminal a live bar (rich) redraws in place. Anywhere else (a log file, ``ray job logs``, a
pipe) a bar would be noise, so one plain line is printed, and flushed, every
``bench.progress_every_s`` seconds, plus one at the start and one at the end.

Both show rows done of the rows to run, accuracy so far, agent calls, tokens, cost (``unknown``
as soon as one row's cost is unknown, never a made-up $0; tokens and cost read ``–`` when no
variant's agents call a model, since nothing is counted there) and an ETA from the remaining work of
each variant: for every variant, the mean wall time of its finished questions (this run's, and
the rows a resumed run keeps) times its questions still to run, summed and divided by the
questions run at once. A variant with no finished question yet has no estimate, and neither has
the run (``ETA ?``): cheap variants finishing first must not make the rest look cheap.
"""

from __future__ import annotations

import sys
import threading
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Literal, TextIO

Mode = Literal["auto", "bar", "lines", "off"]


@dataclass
class _Variant:
    total: int
    done: int = 0
    timed: int = 0
    """Questions whose wall time is known (this run's and, from :meth:`BenchProgress.seed`, earlier ones)."""
    seconds: float = 0.0

    @property
    def remaining(self) -> int:
        return max(0, self.total - self.done)


@dataclass
class Snapshot:
    """The totals a progress line shows."""

    done: int
    total: int
    correct: int
    scored: int
    failed: int
    calls: int
    tokens: int
    cost: float | None
    """Dollars so far; ``None`` when some row's cost is unknown."""
    models: bool
    """Whether any variant's agents call a model; without one, tokens and cost read ``–``."""
    elapsed_s: float
    eta_s: float | None
    """Seconds left, ``None`` while some variant with work left has no finished question."""

    def fields(self) -> str:
        acc = f"{self.correct / self.scored:.1%} ({self.correct}/{self.scored})" if self.scored else "-"
        cost = "–" if not self.models else "unknown" if self.cost is None else f"${self.cost:.2f}"
        tokens = str(self.tokens) if self.models else "–"
        eta = "?" if self.eta_s is None else duration(self.eta_s)
        failed = f" | failed {self.failed}" if self.failed else ""
        return (
            f"accuracy {acc}{failed} | calls {self.calls} | tokens {tokens} | cost {cost} | "
            f"elapsed {duration(self.elapsed_s)} | ETA {eta}"
        )

    def line(self) -> str:
        share = f" ({self.done / self.total:.0%})" if self.total else ""
        return f"[{self.done}/{self.total}{share}] {self.fields()}"


def duration(seconds: float) -> str:
    """``45s``, ``3m05s``, ``2h03m``."""
    s = round(seconds)
    h, rest = divmod(s, 3600)
    m, s = divmod(rest, 60)
    if h:
        return f"{h}h{m:02d}m"
    return f"{m}m{s:02d}s" if m else f"{s}s"


@dataclass
class BenchProgress:
    """Counts finished rows and shows them; thread-safe (the line printer runs on its own thread).

    ``plan`` maps each variant to its number of questions to run; ``concurrency`` is how many
    questions run at once. ``mode`` ``auto`` picks the bar when ``stream`` is a terminal.
    """

    plan: Mapping[str, int]
    concurrency: int = 1
    mode: Mode = "auto"
    every_s: float = 30.0
    stream: TextIO = field(default_factory=lambda: sys.stdout)
    clock: Callable[[], float] = time.monotonic
    label: str = "pw-ray bench"
    notes: Sequence[str] = ()
    """Lines printed once at the start (e.g. which rows a resumed run keeps and why it reruns some)."""
    models: bool = True
    """Whether any variant's agents call a model (False for an offline run: no tokens, no cost)."""

    def __post_init__(self) -> None:
        self._variants = {name: _Variant(n) for name, n in self.plan.items()}
        self._lock = threading.Lock()
        self._started = self.clock()
        self._done = self._correct = self._scored = self._failed = self._calls = self._tokens = 0
        self._cost: float | None = 0.0
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._bar: Any = None
        if self.mode == "auto":
            isatty = getattr(self.stream, "isatty", None)
            self.mode = "bar" if isatty is not None and isatty() else "lines"

    # -- counting ----------------------------------------------------------------------------

    def update(self, row: Mapping[str, Any]) -> None:
        """Count one finished row (a result row as written to ``results.jsonl``)."""
        with self._lock:
            v = self._variants.setdefault(str(row.get("variant")), _Variant(0))
            v.done += 1
            v.timed += 1
            v.seconds += float(row.get("wall_s") or 0.0)
            self._done += 1
            if row.get("status", "ok") != "ok":
                self._failed += 1
            elif row.get("correct") is not None:
                self._scored += 1
                self._correct += bool(row["correct"])
            self._calls += int(row.get("agent_calls") or 0)
            self._tokens += int(row.get("input_tokens") or 0) + int(row.get("output_tokens") or 0)
            cost = row.get("cost", 0.0)
            self._cost = None if self._cost is None or cost is None else self._cost + float(cost)
        if self._bar is not None:
            self._bar.advance(self._task, 1)

    def seed(self, rows: Iterable[Mapping[str, Any]]) -> None:
        """Learn each variant's time per question from rows of earlier runs (not counted as done)."""
        with self._lock:
            for row in rows:
                v = self._variants.get(str(row.get("variant")))
                if v is not None and isinstance(row.get("wall_s"), int | float):
                    v.timed += 1
                    v.seconds += float(row["wall_s"])

    def snapshot(self) -> Snapshot:
        with self._lock:
            eta: float | None = 0.0
            remaining = 0
            for v in self._variants.values():
                if not v.remaining:
                    continue
                remaining += v.remaining
                if not v.timed:
                    eta = None
                elif eta is not None:
                    eta += v.seconds / v.timed * v.remaining
            if eta is not None and remaining:
                eta /= min(max(1, self.concurrency), remaining)
            return Snapshot(
                done=self._done,
                total=sum(v.total for v in self._variants.values()),
                correct=self._correct,
                scored=self._scored,
                failed=self._failed,
                calls=self._calls,
                tokens=self._tokens,
                cost=self._cost,
                models=self.models,
                elapsed_s=self.clock() - self._started,
                eta_s=eta,
            )

    # -- showing -----------------------------------------------------------------------------

    def print_line(self) -> None:
        """Write one plain progress line (and flush: a log reader sees it at once)."""
        self.stream.write(f"{self.label}: {self.snapshot().line()}\n")
        self.stream.flush()

    def start(self) -> BenchProgress:
        if self.mode != "off" and self.notes:
            self.stream.write("".join(f"{self.label}: {note}\n" for note in self.notes))
            self.stream.flush()
        if self.mode == "bar":
            self._start_bar()
        elif self.mode == "lines":
            self.print_line()
            self._thread = threading.Thread(target=self._tick, name="pw-ray-progress", daemon=True)
            self._thread.start()
        return self

    def _tick(self) -> None:
        while not self._stop.wait(self.every_s):
            self.print_line()

    def _start_bar(self) -> None:
        from rich.console import Console
        from rich.progress import BarColumn, MofNCompleteColumn, Progress, ProgressColumn, TextColumn
        from rich.text import Text

        progress = self

        class _Fields(ProgressColumn):
            max_refresh = 0.5

            def render(self, task: Any) -> Text:
                return Text(progress.snapshot().fields())

        self._bar = Progress(
            TextColumn(self.label),
            BarColumn(bar_width=20),  # room for the fields on an 80-column terminal
            MofNCompleteColumn(),
            _Fields(),
            console=Console(file=self.stream),
            refresh_per_second=4,
        )
        self._task = self._bar.add_task(self.label, total=sum(self.plan.values()))
        self._bar.start()

    def close(self) -> None:
        """Stop showing; the lines mode ends with a final line."""
        if self._thread is not None:
            self._stop.set()
            self._thread.join(timeout=5)
            self._thread = None
            self.print_line()
        if self._bar is not None:
            self._bar.stop()
            self._bar = None

    def __enter__(self) -> BenchProgress:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.close()
