"""Fakes for the search's two interfaces: a scripted world and scripted agents."""

from __future__ import annotations

import asyncio
import hashlib
from collections.abc import Callable, Sequence

import numpy as np

from pw_ray.agents.base import ActiveReply, AnswerReply, Candidate, Earlier, Question, Selection, View
from pw_ray.search.interfaces import Agents, Pair, Transition
from pw_ray.world.actions import Action
from pw_ray.world.camera import CameraPose
from pw_ray.world.imaging import encode_thumbnail
from pw_ray.world.observation import Observation

A, B, C = "move_down", "move_forward", "move_up"
"""Three action names in name order (the default verifier ranks paths in name order)."""
X, Y = "move_left", "move_right"
L, R = "turn_left", "turn_right"
"""Two actions that cancel out: the world after L then R is the world before them."""
CANCELS = {(L, R), (R, L)}


def path_of(state: bytes) -> tuple[str, ...]:
    text = state.decode()
    return tuple(text.split("/")[1:]) if "/" in text else ()


def canonical(path: tuple[str, ...]) -> tuple[str, ...]:
    """World identity: an L followed by an R (or back) cancels out."""
    out: list[str] = []
    for a in path:
        if out and (out[-1], a) in CANCELS:
            out.pop()
        else:
            out.append(a)
    return tuple(out)


def image(path: tuple[str, ...], thumbnail: int = 0) -> Observation:
    """A 2x2 image of the path; with a thumbnail of it, as an actor encodes one, when asked."""
    value = int(hashlib.sha256("/".join(path).encode()).hexdigest()[:2], 16)
    rgb = np.full((2, 2, 3), value, np.uint8)
    thumb = encode_thumbnail(rgb, thumbnail) if thumbnail else b""
    return Observation(rgb=rgb, camera=CameraPose((0.0, 0.0, 0.0)), labels=("",), thumbnail=thumb)


class FakeWorld:
    """States are 'root/a/b' paths of action names; ``actions_of`` scripts A(ξ) by name."""

    def __init__(
        self,
        actions_of: Callable[[tuple[str, ...]], list[str]] | None = None,
        delay: float = 0.0,
        thumbnail: int = 0,
        frames: dict[str, int] | None = None,
    ) -> None:
        self.actions_of = actions_of or (lambda path: [A, B, C])
        self.frames = frames or {}
        """Action name -> how many frames its children carry (the last is the observation), as a
        physical action's do."""
        self.delay = delay
        self.thumbnail = thumbnail
        self.expand_calls: list[list[Pair]] = []
        self.plant_on_replay: tuple[str, ...] | None = None
        self.plant_on_render: tuple[str, ...] | None = None
        """A path whose first rendering differs from its probe."""
        self._renders = 0

    @property
    def renders(self) -> int:
        return self._renders

    def _actions(self, state: bytes) -> tuple[Action, ...]:
        return tuple(Action.parse(name) for name in self.actions_of(path_of(state)))

    async def reset(self) -> Transition:
        self._renders += 1
        return Transition(b"root", "", self._actions(b"root"), image((), self.thumbnail))

    def _child(self, state: bytes, action: Action) -> bytes:
        assert isinstance(action, Action), action
        return state + b"/" + action.name.encode()

    async def probe(self, pairs: Sequence[Pair]) -> list[Transition]:
        out = []
        for s, a in pairs:
            child = self._child(s, a)
            out.append(Transition(child, "/".join(canonical(path_of(child))), self._actions(child)))
        return out

    async def expand(self, pairs: Sequence[Pair]) -> list[Transition]:
        if self.delay:
            await asyncio.sleep(self.delay)
        self.expand_calls.append(list(pairs))
        out = []
        for s, a in pairs:
            child = self._child(s, a)
            path = path_of(child)
            times = sum(p == (s, a) for call in self.expand_calls for p in call)
            if self.plant_on_replay == path and times == 2:
                child = child + b"!"  # the replay differs from the candidate
            if self.plant_on_render == path and times == 1:
                child = child + b"?"  # the rendered child differs from its probe
            self._renders += 1
            seen = image(path, self.thumbnail)
            frames = tuple(image((*path, f"frame {i}")) for i in range(self.frames.get(a.name, 0) - 1))
            out.append(
                Transition(
                    child,
                    "/".join(canonical(path)),
                    self._actions(child),
                    seen,
                    action=a,
                    frames=(*frames, seen) if a.name in self.frames else (),
                )
            )
        return out

    async def close(self) -> None:
        """Nothing to release (a TaskWorld's owner calls it at the end)."""


def names(view: View) -> tuple[str, ...]:
    """The names of a view's actions, which agents are handed as :class:`Action` objects."""
    assert all(isinstance(a, Action) for a in view.actions), view.actions
    return tuple(a.name for a in view.actions)


class ScriptedVerifier:
    """Orders candidates by ``key(action names)`` (ascending); records what it saw.

    ``pick`` scripts a selection (``schedule.kind: verifier``): given the candidates' action
    names by id and the K it was told, the reply. Without it a selection is the ranking's first
    ``keep``, or its first one.
    """

    def __init__(
        self,
        key: Callable[[tuple[str, ...]], object] | None = None,
        pick: Callable[[dict[str, tuple[str, ...]], int | None], Selection] | None = None,
    ) -> None:
        self.key = key or (lambda path: path)
        self.pick = pick
        self.calls: list[list[tuple[str, ...]]] = []
        self.told: list[int | None] = []
        """The ``keep`` of each selection, in order."""

    async def select(
        self, question: Question, history: Sequence[View], candidates: Sequence[Candidate], *, keep: int | None
    ) -> Selection:
        self.told.append(keep)
        order = await self.rank(question, history, candidates)
        if self.pick is None:
            return Selection(tuple(order[: keep or 1]))
        return self.pick({c.id: names(c.view) for c in candidates}, keep)

    async def rank(self, question: Question, history: Sequence[View], candidates: Sequence[Candidate]) -> list[str]:
        self.calls.append([names(c.view) for c in candidates])
        return [c.id for c in sorted(candidates, key=lambda c: self.key(names(c.view)))]  # type: ignore[arg-type, return-value]


class ScriptedAnswerer:
    """Replies from a script of (answer, confidence) per call; records each route it was shown."""

    def __init__(self, script: Sequence[tuple[str, float]], delay: float = 0.0) -> None:
        self.script = list(script)
        self.delay = delay
        self.routes: list[list[tuple[str, ...]]] = []
        self.forces: list[bool] = []
        """``force`` of each call, in order."""
        self.frames: list[bool] = []
        self.earlier: list[list[Earlier]] = []
        self.references: list[int] = []
        """``frames``, ``earlier`` and the question's reference images (how many) of each call."""

    async def answer(
        self,
        question: Question,
        route: Sequence[View],
        *,
        force: bool = False,
        frames: bool = False,
        earlier: Sequence[Earlier] = (),
    ) -> AnswerReply:
        if self.delay:
            await asyncio.sleep(self.delay)
        self.routes.append([names(v) for v in route])
        self.forces.append(force)
        self.frames.append(frames)
        self.earlier.append(list(earlier))
        self.references.append(len(question.reference_images))
        answer, confidence = self.script[min(len(self.routes), len(self.script)) - 1]
        return AnswerReply(answer, confidence, "scripted")


class ScriptedPolicy:
    """Replies from a script; records the actions it was offered, by name."""

    def __init__(self, moves: Sequence[ActiveReply]) -> None:
        self.moves = list(moves)
        self.calls = 0
        self.offered: list[list[str]] = []
        self.histories: list[list[tuple[str, ...]]] = []
        self.earlier: list[list[Earlier]] = []
        """The views (by action names) and earlier replies of each call."""

    async def act(
        self, question: Question, history: Sequence[View], actions: Sequence[Action], *, earlier: Sequence[Earlier] = ()
    ) -> ActiveReply:
        self.calls += 1
        assert all(isinstance(a, Action) for a in actions), actions
        self.offered.append([a.name for a in actions])
        self.histories.append([names(v) for v in history])
        self.earlier.append(list(earlier))
        return self.moves[min(self.calls, len(self.moves)) - 1]


def agents(verifier: object, answerer: object, policy: object | None = None) -> Agents:
    stop = ActiveReply(None, "", "x", 0.0, stop=True)
    return Agents(verifier, answerer, policy or ScriptedPolicy([stop]))  # type: ignore[arg-type]
