"""The ParallelWorld search driver (docs/search.md, "The algorithm in the code"), free of Ray and MuJoCo.

At step t every retained branch is expanded with every executable action; the verifier orders
the candidates; the first K_t are kept, replayed from their parents' snapshots, and the answer
agent answers over the route to the current top leaf (rebuilt through parent links). The search
stops at the first checkpoint whose answer is valid with confidence above gamma, or at L.
A search that ends without such an answer (at L, or earlier when no branch has a new world to
offer) asks the answer agent for a forced final choice over the top route, as the baselines do.

Two speed-ups keep the semantics: duplicate worlds (same world as a sibling or an ancestor on
the route) are neither rendered nor ranked, and the answer call for step t runs while step t+1
is expanded and ranked; if the answer stops the search, that speculative step is cancelled and
discarded, so results are identical with speculation on or off.
"""

from __future__ import annotations

import asyncio
import contextlib
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Literal, TypeVar

import numpy as np

from pw_ray.agents.base import Candidate, Earlier, Question, Selection, View
from pw_ray.config import SearchConfig
from pw_ray.errors import ConfigError
from pw_ray.search.interfaces import Agents, Pair, TaskWorld, Transition
from pw_ray.search.result import Checkpoint, Fault, SolveResult, Stats, StepTrace
from pw_ray.search.schedule import width
from pw_ray.search.tree import Node, route_views
from pw_ray.tasks.answers import parse_answer
from pw_ray.tasks.families import forced_every_checkpoint
from pw_ray.tasks.records import TaskRecord
from pw_ray.world.actions import Action
from pw_ray.world.observation import EncodedImage, Observation


@dataclass
class _Draft:
    """One step's work before it is committed (a speculative draft may be discarded)."""

    step: int
    width: int
    candidates: list[Node]
    kept: list[Node]
    rendered: int
    duplicates: int
    faults: list[Fault] = field(default_factory=list)
    seconds: dict[str, float] = field(default_factory=dict)
    fallback: Fallback | None = None
    """Why the kept set is not the verifier's choice, for ``schedule.kind: verifier``."""
    shown: int = 0
    """Images the verifier was shown (:attr:`Stats.verifier_images`)."""


def ordered_ids(order: Sequence[str], ids: Sequence[str]) -> list[str]:
    """The verifier's order made total: unknown ids dropped, repeats removed, missing appended."""
    known = set(ids)
    seen: set[str] = set()
    out = []
    for cid in order:
        if cid in known and cid not in seen:
            seen.add(cid)
            out.append(cid)
    return out + [cid for cid in ids if cid not in seen]


T = TypeVar("T")

Fallback = Literal["unreadable", "empty"]
"""Why a verifier-selected step kept a fallback set: its reply could not be read, or named no
candidate on offer."""


def selected_ids(
    selection: Selection, ids: Sequence[str], told: int | None, cap: int | None
) -> tuple[list[str], Fallback | None]:
    """The candidates a verifier-selected step keeps, and the fallback that chose them, if any.

    Every id the reply names that is on offer is kept, in the reply's order (repeats once), cut
    to ``told`` (the K the verifier was told) and to ``cap``. The released code's fallbacks: an
    unreadable reply keeps the first ``told`` candidates offered, or the first one; a reply that
    names none on offer keeps the first ``told``, or every candidate.
    """
    fallback: Fallback | None = None
    if not selection.readable:
        kept, fallback = list(ids[: told or 1]), "unreadable"
    else:
        offered = set(ids)
        kept = [cid for cid in dict.fromkeys(selection.ids) if cid in offered]
        if not kept:
            kept, fallback = list(ids[:told] if told else ids), "empty"
    return kept[:told][:cap], fallback


def even_sample(items: Sequence[T], n: int) -> list[T]:
    """At most ``n`` of ``items``, spread evenly: indices round(i (N-1) / (n-1)) for i < n
    (repeats once), the last alone for ``n == 1``; all of them when ``n`` is 0 or covers them
    (the released code's rule for the verifier's and the answer's image caps)."""
    if n <= 0 or len(items) <= n:
        return list(items)
    if n == 1:
        return [items[-1]]
    last = len(items) - 1
    picked = dict.fromkeys(round(i * last / (n - 1)) for i in range(n))
    return [items[i] for i in picked]


#: The released code's ``all`` answer evidence: once the kept nodes carry this many action
#: frames in all, over more than this many steps, only the last steps' nodes are shown
#: (``HEAVY_ACTION_FRAME_THRESHOLD`` and ``HEAVY_ACTION_FRAME_STEP_WINDOW``).
HEAVY_FRAMES, HEAVY_WINDOW = 8, 2


def all_evidence(groups: Sequence[Sequence[Node]], cap: int) -> list[Node]:
    """The ``all`` answer evidence: every step's kept nodes, the last :data:`HEAVY_WINDOW`
    steps' alone when they carry :data:`HEAVY_FRAMES` frames or more, then at most ``cap`` nodes
    (0: no cap), each step given an even share of what is left and sampled evenly within it."""
    # a node's frames end with its own post-action image; the released count is of the others
    frames = sum(max(0, len(n.frames) - 1) for group in groups for n in group)
    if frames >= HEAVY_FRAMES and len(groups) > HEAVY_WINDOW:
        groups = groups[-HEAVY_WINDOW:]
    if cap <= 0 or sum(len(g) for g in groups) <= cap:
        return [n for group in groups for n in group]
    out: list[Node] = []
    left = cap
    for i, group in enumerate(groups):
        share = min(max(1, left // (len(groups) - i)), len(group))
        picked = even_sample(group, share)
        out += picked
        left -= len(picked)
    return out


class ParallelWorldSearch:
    """Runs the search for one question on a :class:`TaskWorld` with the given agents."""

    def __init__(self, config: SearchConfig, agents: Agents) -> None:
        self.config = config
        self.agents = agents

    async def solve(self, task: TaskRecord, world: TaskWorld, references: Sequence[EncodedImage] = ()) -> SolveResult:
        """Search ``world`` for ``task``'s answer; ``references`` are its reference images."""
        started = time.perf_counter()
        blind = task.without_answer()
        question = Question.from_task(blind, references)
        stats = Stats()
        start = await world.reset()
        assert start.observation is not None, "reset renders the start view"
        self._check_images(start)
        root = Node(0, None, None, 0, start.state, start.key, start.observation, kept=True, actions=start.actions)
        self._thumbnail(root)
        nodes: list[Node] = [root]
        retained, top = [root], root
        checkpoints: list[Checkpoint] = []
        traces: list[StepTrace] = []
        faults: list[Fault] = []
        final: Checkpoint | None = None
        final_forced = False
        """Whether the final answer's call was a forced choice."""
        always_forced = self.config.forced_checkpoints == "declared" and forced_every_checkpoint(task)
        groups: list[list[Node]] = []
        """Each step's kept nodes, best first (the ``all`` answer evidence)."""

        draft = await self._draft(1, retained, top, question, world)
        t = 1
        while True:
            if not draft.kept:
                # nothing to explore: the route so far is all the evidence there will be
                no_action = not any(n.actions for n in retained)
                stats.stop_reason = "no executable action" if no_action else "only duplicate worlds"
                break
            groups.append(draft.kept)
            retained, top = self._commit(draft, nodes, retained, groups, stats, traces, faults)
            stats.steps = t
            views, frames, earlier = self._evidence(top, groups, checkpoints)
            last = t >= self.config.max_steps
            force = always_forced or (last and self.config.final_choice == "last checkpoint")
            answer_call = asyncio.ensure_future(
                self.agents.answerer.answer(question, views, force=force, frames=frames, earlier=earlier)
            )
            ahead: asyncio.Future[_Draft] | None = None
            if self.config.speculate and t < self.config.max_steps:
                ahead = asyncio.ensure_future(self._draft(t + 1, retained, top, question, world))
            try:
                reply = await answer_call
            except BaseException:
                await _cancel(ahead)
                raise
            stats.answer_calls += 1
            parsed = parse_answer(blind, reply.answer)
            final = Checkpoint(t, reply.answer, float(reply.confidence), parsed is not None, reply.reasoning)
            checkpoints.append(final)
            final_forced = force
            if parsed is not None and reply.confidence > self.config.gamma:
                stats.stop_reason = "confident"
                if ahead is not None:
                    await _cancel(ahead)
                    stats.speculative_cancelled += 1
                break
            if last:
                stats.stop_reason = "budget"
                break
            draft = await ahead if ahead is not None else await self._draft(t + 1, retained, top, question, world)
            t += 1

        # the released code's last checkpoint is its forced choice: no call after it
        answered = stats.stop_reason == "confident" or (
            stats.stop_reason == "budget" and self.config.final_choice == "last checkpoint"
        )
        if not answered:
            # one final-answer rule for every method: a forced choice over the top route
            views, frames, earlier = self._evidence(top, groups, checkpoints)
            reply = await self.agents.answerer.answer(question, views, force=True, frames=frames, earlier=earlier)
            stats.answer_calls += 1
            valid = parse_answer(blind, reply.answer) is not None
            final = Checkpoint(stats.steps, reply.answer, float(reply.confidence), valid, reply.reasoning)
            checkpoints.append(final)
            final_forced = True
        assert final is not None
        stats.renders = world.renders
        stats.wall_s = time.perf_counter() - started
        parsed = parse_answer(blind, final.answer)
        return SolveResult(
            task_id=task.id,
            method="parallelworld",
            answer=final.answer,
            parsed=parsed,
            confidence=final.confidence,
            reasoning=final.reasoning,
            correct=None,  # graded by the caller, which holds the ground truth
            route=list(top.action_path()),
            stats=stats,
            checkpoints=checkpoints,
            steps=traces,
            nodes=[n.to_dict() for n in nodes],
            replay_faults=faults,
            # encoded where they were rendered (see _check_images)
            route_images=[n.observation.image.data for n in top.route() if n.observation and n.observation.image]
            if self.config.route_images
            else [],
            thumbnails={n.id: n.thumbnail for n in nodes if n.thumbnail},
            forced=final_forced,
        )

    def _check_images(self, root: Transition) -> None:
        """Route images and thumbnails are encoded by the world, not here: the world must ship them."""
        obs = root.observation
        assert obs is not None
        if self.config.route_images and obs.image is None:
            raise ConfigError("search.route_images needs a world that encodes its images (Needs.image 'png' or 'jpeg')")
        if self.config.thumbnails and not obs.thumbnail:
            raise ConfigError(
                f"search.thumbnails={self.config.thumbnails} needs a world that encodes thumbnails (Needs.thumbnail)"
            )

    def _evidence(
        self, top: Node, groups: Sequence[Sequence[Node]], checkpoints: Sequence[Checkpoint]
    ) -> tuple[list[View], bool, tuple[Earlier, ...]]:
        """What the answer agent answers from (``search.answer_evidence``): the views, whether
        their frames are evidence, and the earlier checkpoints it is told."""
        mode = self.config.answer_evidence
        if mode == "route":
            return route_views(top), False, ()
        earlier = tuple(Earlier(c.step, c.answer, c.confidence, c.valid) for c in checkpoints)
        if mode == "top1-route":
            # the start view only while nothing else is on the route (a root with no action)
            route = [n for n in top.route() if n.depth >= 1] or [top]
            return [n.view() for n in route], True, earlier
        return [n.view() for n in all_evidence(groups, self.config.answer_images) or [top]], True, earlier

    def _thumbnail(self, node: Node) -> None:
        if self.config.thumbnails and node.observation is not None:
            node.thumbnail = node.observation.thumbnail

    # -- one step ------------------------------------------------------------------------------

    async def _draft(self, t: int, retained: Sequence[Node], top: Node, question: Question, world: TaskWorld) -> _Draft:
        clock = time.perf_counter()
        seconds: dict[str, float] = {}
        pairs: list[tuple[Node, Action]] = [(node, a) for node in retained for a in node.actions]
        k = width(t, question.category, self.config.schedule)
        if not pairs:
            return _Draft(t, k, [], [], 0, 0)
        raw: list[Pair] = [(node.state, a) for node, a in pairs]
        children: list[Node] = []
        to_render: list[int] = []
        if self.config.dedupe:
            probes = await world.probe(raw)
            seconds["probe"] = time.perf_counter() - clock
            sibling_keys: dict[tuple[int, str], Node] = {}
            for i, ((parent, action), probe) in enumerate(zip(pairs, probes, strict=True)):
                child = Node(-1, parent, action, parent.depth + 1, probe.state, probe.key)
                twin = next((n for n in parent.route() if n.key == probe.key), None) or sibling_keys.get(
                    (id(parent), probe.key)
                )
                if twin is not None:
                    child.pruned, child.twin = "duplicate", twin
                else:
                    sibling_keys[(id(parent), probe.key)] = child
                    to_render.append(i)
                children.append(child)
        else:
            children = [Node(-1, parent, action, parent.depth + 1, b"", "") for parent, action in pairs]
            to_render = list(range(len(pairs)))
        clock2 = time.perf_counter()
        expansions = await world.expand([raw[i] for i in to_render])
        seconds["expand"] = time.perf_counter() - clock2
        faults: list[Fault] = []
        for i, exp in zip(to_render, expansions, strict=True):
            child = children[i]
            if child.state and child.state != exp.state:
                faults.append(Fault("probe mismatch", t, _name(child)))
            _take(child, exp)
        live = [children[i] for i in to_render]
        # the candidates offered (all, or an even sample), under their index among ``live``
        ids = even_sample([str(i) for i in range(len(live))], self.config.verifier_candidates)
        offered = [live[int(cid)] for cid in ids]
        # ``candidates`` evidence shows the verifier no route history; each candidate still carries
        # its own parent chain, which the offline verifier measures a view's gain against (the VLM
        # prompt shows a candidate's actions, not its ancestors' images)
        history = [] if self.config.verifier_evidence == "candidates" else route_views(top)
        routes = {id(n.parent): tuple(route_views(n.parent)) for n in offered if n.parent is not None}
        candidates = [
            Candidate(cid, n.view(), routes.get(id(n.parent), ())) for cid, n in zip(ids, offered, strict=True)
        ]
        clock3 = time.perf_counter()
        schedule = self.config.schedule
        fallback: Fallback | None = None
        if schedule.kind == "verifier":
            told = schedule.verifier_k
            selection = await self.agents.verifier.select(question, history, candidates, keep=told)
            order, fallback = selected_ids(selection, ids, told, schedule.max_keep)
            k = len(order)
        else:
            order = ordered_ids(await self.agents.verifier.rank(question, history, candidates), ids)
        seconds["verify"] = time.perf_counter() - clock3
        for rank, cid in enumerate(order):
            live[int(cid)].rank = rank
        kept = [live[int(cid)] for cid in order[:k]]
        clock4 = time.perf_counter()
        if self.config.replay != "trust" and kept:
            # the paper's replay: the kept actions again from their parents' snapshots
            replays = await world.expand([(n.parent.state, n.action) for n in kept if n.parent and n.action])
            for node, again in zip(kept, replays, strict=True):
                if self.config.replay == "verify":
                    faults += _compare(t, node, again)
                _take(node, again)
        seconds["replay"] = time.perf_counter() - clock4
        for node in kept:
            node.kept = True
        seconds["total"] = time.perf_counter() - clock
        shown = len(history) + sum(1 + max(0, len(c.view.frames) - 1) for c in candidates)
        return _Draft(
            t, k, children, kept, len(to_render), len(children) - len(to_render), faults, seconds, fallback, shown
        )

    def _commit(
        self,
        draft: _Draft,
        nodes: list[Node],
        previous: Sequence[Node],
        groups: Sequence[Sequence[Node]],
        stats: Stats,
        traces: list[StepTrace],
        faults: list[Fault],
    ) -> tuple[list[Node], Node]:
        for child in draft.candidates:
            child.id = len(nodes)
            nodes.append(child)
            self._thumbnail(child)  # before its images are released below
        stats.candidates += len(draft.candidates)
        stats.duplicates_pruned += draft.duplicates
        stats.verifier_calls += 1
        stats.verifier_images += draft.shown
        if draft.fallback == "unreadable":
            stats.selection_unreadable += 1
        elif draft.fallback == "empty":
            stats.selection_empty += 1
        stats.replay_mismatches += len(draft.faults)  # every kind is a world that differed
        faults += draft.faults
        traces.append(
            StepTrace(
                draft.step,
                draft.width,
                len(draft.candidates),
                draft.rendered,
                draft.duplicates,
                [n.id for n in draft.kept],
                draft.seconds,
            )
        )
        # the driver keeps images only along the retained routes, and every kept node's for the
        # ``all`` answer evidence; frames only where the answer evidence shows them
        keep = {id(n) for leaf in draft.kept for n in leaf.route()}
        if self.config.answer_evidence == "all":
            keep |= {id(n) for group in groups for n in group}
        for node in (*draft.candidates, *previous):
            if self.config.answer_evidence == "route" or id(node) not in keep:
                node.frames = ()
            if id(node) not in keep:
                node.release()
        return list(draft.kept), draft.kept[0]


def _take(node: Node, child: Transition) -> None:
    """``node`` becomes the world of ``child``: state, key, images and executable actions."""
    node.state, node.key, node.observation, node.frames, node.actions = (
        child.state,
        child.key,
        child.observation,
        child.frames,
        child.actions,
    )


def _same_image(a: Observation, b: Observation) -> bool:
    """Same rgb: the encoded bytes when both were encoded (deterministic encoders), else the arrays."""
    if a.image is not None and b.image is not None:
        return a.image == b.image
    return np.array_equal(a.rgb, b.rgb)


def _compare(t: int, node: Node, again: Transition) -> list[Fault]:
    problems = []
    if again.state != node.state:
        problems.append(Fault("replay state mismatch", t, _name(node)))
    elif (
        node.observation is not None
        and again.observation is not None
        and not _same_image(again.observation, node.observation)
    ):
        problems.append(Fault("replay image mismatch", t, _name(node)))
    return problems


def _name(child: Node) -> str:
    assert child.action is not None, "only a child is simulated again"
    return child.action.name


async def _cancel(future: asyncio.Future[_Draft] | None) -> None:
    if future is None:
        return
    future.cancel()
    with contextlib.suppress(asyncio.CancelledError, Exception):
        await future
