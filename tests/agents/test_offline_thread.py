"""Where the offline agents compute: one long-lived thread, whatever loop or concurrency calls them.

A fresh default executor per ``asyncio.run`` (one per ``solve_many``) spread the agents' NumPy
work over new threads each time, and with them over glibc malloc arenas that keep freed pages,
so the driver's resident set grew with the number of questions solved."""

from __future__ import annotations

import asyncio
import threading
from collections.abc import Sequence

from pw_ray.agents import (
    ActiveReply,
    AnswerReply,
    Candidate,
    OfflineActivePolicy,
    OfflineAnswerer,
    OfflineVerifier,
    Question,
    View,
)
from pw_ray.agents.base import counting_queued
from pw_ray.world.actions import Action

QUESTION = Question("q", "Is there a mug?", ["yes", "no"], "multiple_choice", "c", "s")
threads: list[int] = []


class Verifier(OfflineVerifier):
    def rank_sync(self, question: Question, history: Sequence[View], candidates: Sequence[Candidate]) -> list[str]:
        threads.append(threading.get_ident())
        return []


class Answerer(OfflineAnswerer):
    def answer_sync(self, question: Question, route: Sequence[View], *, force: bool = False) -> AnswerReply:
        threads.append(threading.get_ident())
        return AnswerReply("yes", 1.0, "spy")


class Policy(OfflineActivePolicy):
    def act_sync(self, question: Question, history: Sequence[View], actions: Sequence[Action]) -> ActiveReply:
        threads.append(threading.get_ident())
        return ActiveReply(action=None, reasoning="spy", answer="yes", confidence=1.0, stop=True)


async def _solve_like() -> None:
    """Several questions' agent calls at once, as ``solve_many`` makes them."""
    verifier, answerer, policy = Verifier(), Answerer(), Policy()
    calls = [verifier.rank(QUESTION, [], []), answerer.answer(QUESTION, []), policy.act(QUESTION, [], [])]
    await asyncio.gather(*calls, *(Answerer().answer(QUESTION, []) for _ in range(8)))


def test_offline_agents_compute_on_one_thread_across_event_loops() -> None:
    threads.clear()
    asyncio.run(_solve_like())
    asyncio.run(_solve_like())  # a second solve_many: a new event loop
    assert len(threads) == 2 * 11
    assert len(set(threads)) == 1, f"agents ran on {len(set(threads))} threads"
    assert threads[0] != threading.main_thread().ident  # still off the event loop


HELD_S = 0.2


class Holding(OfflineAnswerer):
    """An answer agent that keeps the shared thread until it is released."""

    def __init__(self, holding: threading.Event, release: threading.Event) -> None:
        super().__init__()
        self.holding, self.release = holding, release

    def answer_sync(self, question: Question, route: Sequence[View], *, force: bool = False) -> AnswerReply:
        self.holding.set()
        self.release.wait(timeout=30)
        return AnswerReply("yes", 1.0, "held")


def test_a_call_queued_behind_another_questions_reports_its_wait_as_queued() -> None:
    async def two_questions() -> tuple[float, float]:
        holding, release = threading.Event(), threading.Event()

        async def first() -> float:
            with counting_queued() as queued:
                await Holding(holding, release).answer(QUESTION, [])
            return queued.seconds

        async def second() -> float:
            await asyncio.to_thread(holding.wait, 30)  # the first question holds the thread
            with counting_queued() as queued:
                call = asyncio.ensure_future(Answerer().answer(QUESTION, []))
                await asyncio.sleep(0)  # the call is submitted, behind the first
                await asyncio.sleep(HELD_S)
                release.set()
                await call
            return queued.seconds

        a, b = await asyncio.gather(first(), second())
        return a, b

    first, second = asyncio.run(two_questions())
    # the second waited at least HELD_S for the first; the first's own work is not queued time
    # and neither question sees the other's count
    assert second >= HELD_S
    assert first < second
    with counting_queued() as outside:
        pass
    assert outside.seconds == 0.0
