"""Busy time of one question, measured around the two interfaces the search uses.

A question's wall time depends on what else shares the simulators and the model API (two
identical runs can differ several-fold per question). What it *used* does not: :class:`TimedWorld` adds up
the simulator seconds the simulators measured themselves (``Transition.seconds`` of every
probe and expansion: the work, not the queue in front of it), and :func:`timed_agents` the seconds
spent inside agent calls, less what the agents report as queued
(:func:`~pw_ray.agents.base.counting_queued`) or as waiting for the rate limiter. The search drivers need no change: they see the same interfaces.

Simulator work whose reply never arrives (a speculative step cancelled because the search
stopped) is not counted: its seconds are not known here. An agent call counts until it returns
or is cancelled.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass

from pw_ray.agents.base import ActiveReply, Agents, AnswerReply, Candidate, Earlier, Question, Selection, View
from pw_ray.search.interfaces import Pair, TaskWorld, Transition
from pw_ray.search.result import Stats
from pw_ray.world.actions import Action


@dataclass
class Clock:
    """Seconds one question used, by kind."""

    sim_s: float = 0.0
    agent_s: float = 0.0

    def fill(self, stats: Stats, limiter_wait_s: float | None, queued_s: float = 0.0) -> None:
        """Write the busy-time fields of ``stats``.

        ``limiter_wait_s`` is the part of the agent seconds spent waiting for the rate limiter
        (0 for agents without one, ``None`` when not measured), ``queued_s`` the part spent
        queued behind other questions' agent work (the offline agents' one thread); neither is
        busy time.
        """
        agent = self.agent_s - (limiter_wait_s or 0.0) - queued_s
        stats.sim_s = round(self.sim_s, 4)
        stats.agent_s = round(max(0.0, agent), 4)
        stats.limiter_wait_s = None if limiter_wait_s is None else round(limiter_wait_s, 4)
        stats.busy_s = round(stats.sim_s + stats.agent_s, 4)


class TimedWorld:
    """A :class:`TaskWorld` that adds the simulators' own seconds to a :class:`Clock`."""

    def __init__(self, world: TaskWorld, clock: Clock) -> None:
        self.world = world
        self.clock = clock

    @property
    def renders(self) -> int:
        return self.world.renders

    async def reset(self) -> Transition:
        root = await self.world.reset()
        self.clock.sim_s += root.seconds
        return root

    async def probe(self, pairs: Sequence[Pair]) -> list[Transition]:
        out = await self.world.probe(pairs)
        self.clock.sim_s += sum(p.seconds for p in out)
        return out

    async def expand(self, pairs: Sequence[Pair]) -> list[Transition]:
        out = await self.world.expand(pairs)
        self.clock.sim_s += sum(e.seconds for e in out)
        return out

    async def close(self) -> None:
        await self.world.close()


class _Verifier:
    def __init__(self, inner: Agents, clock: Clock) -> None:
        self.inner, self.clock = inner, clock

    async def rank(self, question: Question, history: Sequence[View], candidates: Sequence[Candidate]) -> list[str]:
        started = time.perf_counter()
        try:
            return await self.inner.verifier.rank(question, history, candidates)
        finally:
            self.clock.agent_s += time.perf_counter() - started

    async def select(
        self, question: Question, history: Sequence[View], candidates: Sequence[Candidate], *, keep: int | None
    ) -> Selection:
        started = time.perf_counter()
        try:
            return await self.inner.verifier.select(question, history, candidates, keep=keep)
        finally:
            self.clock.agent_s += time.perf_counter() - started


class _Answerer:
    def __init__(self, inner: Agents, clock: Clock) -> None:
        self.inner, self.clock = inner, clock

    async def answer(
        self,
        question: Question,
        route: Sequence[View],
        *,
        force: bool = False,
        frames: bool = False,
        earlier: Sequence[Earlier] = (),
    ) -> AnswerReply:
        started = time.perf_counter()
        try:
            return await self.inner.answerer.answer(question, route, force=force, frames=frames, earlier=earlier)
        finally:
            self.clock.agent_s += time.perf_counter() - started


class _Policy:
    def __init__(self, inner: Agents, clock: Clock) -> None:
        self.inner, self.clock = inner, clock

    async def act(
        self, question: Question, history: Sequence[View], actions: Sequence[Action], *, earlier: Sequence[Earlier] = ()
    ) -> ActiveReply:
        started = time.perf_counter()
        try:
            return await self.inner.policy.act(question, history, actions, earlier=earlier)
        finally:
            self.clock.agent_s += time.perf_counter() - started


def timed_agents(agents: Agents, clock: Clock) -> Agents:
    """The same agents, adding the seconds of every call (cancelled ones included) to ``clock``."""
    return Agents(_Verifier(agents, clock), _Answerer(agents, clock), _Policy(agents, clock), needs=agents.needs)
