"""The offline answer agent: classify the question once, then its kind's handler measures."""

from __future__ import annotations

from collections.abc import Sequence

from pw_ray.agents.base import AnswerReply, Earlier, Question, View
from pw_ray.agents.offline._thread import measure
from pw_ray.agents.offline.calibration import CALIBRATION, Calibration
from pw_ray.agents.offline.handlers import HANDLERS, UNKNOWN, Evidence, guess
from pw_ray.agents.offline.kinds import classify


class OfflineAnswerer:
    """Answers only from the observations it is handed."""

    def __init__(self, calibration: Calibration = CALIBRATION) -> None:
        self.calibration = calibration

    async def answer(
        self,
        question: Question,
        route: Sequence[View],
        *,
        force: bool = False,
        frames: bool = False,
        earlier: Sequence[Earlier] = (),
    ) -> AnswerReply:
        # it measures images only: frames are never rendered for it (Needs.frames is off), and
        # earlier checkpoints are a model's text, which perception does not read
        # CPU work in a thread, so the search's simulator calls overlap with it
        return await measure(self.answer_sync, question, route, force=force)

    def answer_sync(self, question: Question, route: Sequence[View], *, force: bool = False) -> AnswerReply:
        reply = HANDLERS[classify(question)](Evidence(question, route, self.calibration)) if route else None
        if reply is None:
            reply = AnswerReply(UNKNOWN, 0.0, "no image yet")
        if force and reply.answer == UNKNOWN:
            choice = guess(question)
            return AnswerReply(choice, 0.0, f"forced choice without evidence: {choice} ({reply.reasoning})")
        return reply
