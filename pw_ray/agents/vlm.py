"""The agents over vision-language models: prompts, response schemas and total parsing.

Parsing never crashes a run: the verifier's ranking is made total (unknown ids dropped,
repeats removed, missing ids appended in candidate order); an out-of-range confidence is
clamped and flagged; a malformed reply is retried once with a repair instruction and then
counted as an invalid answer (an abstention) or the candidates' own order.

Actions reach these agents as :class:`~pw_ray.world.actions.Action` objects: they become text
only in a prompt (their names), and the Active policy's reply is read back with
:meth:`Action.parse`; a reply naming an action it was not offered is an invalid reply.
"""

from __future__ import annotations

import asyncio
import contextvars
import json
import math
from collections.abc import Awaitable, Callable, Sequence
from contextlib import AbstractContextManager
from dataclasses import dataclass, field, replace
from typing import Any

from pw_ray.agents.base import ActiveReply, Agents, AnswerReply, Candidate, Earlier, Question, Selection, View, scoped
from pw_ray.config import ProviderConfig
from pw_ray.errors import ActionParseError, VLMRefusal, VLMResponseError
from pw_ray.vlm.messages import Image, Prompt, Reply, extract_json
from pw_ray.world.actions import Action
from pw_ray.world.imaging import encode_jpeg, encode_png
from pw_ray.world.observation import Needs, Observation

Complete = Callable[[Prompt, str], Awaitable[Reply]]

RANKING_SCHEMA = {
    "type": "object",
    "properties": {"ranking": {"type": "array", "items": {"type": "string"}}, "reasoning": {"type": "string"}},
    "required": ["ranking", "reasoning"],
    "additionalProperties": False,
}
SELECTION_SCHEMA = {
    "type": "object",
    "properties": {"selected": {"type": "array", "items": {"type": "string"}}, "reasoning": {"type": "string"}},
    "required": ["selected", "reasoning"],
    "additionalProperties": False,
}
ANSWER_SCHEMA = {
    "type": "object",
    "properties": {"answer": {"type": "string"}, "confidence": {"type": "number"}, "reasoning": {"type": "string"}},
    "required": ["answer", "confidence", "reasoning"],
    "additionalProperties": False,
}
ACTIVE_SCHEMA = {
    "type": "object",
    "properties": {
        "action": {"type": "string"},
        "reasoning": {"type": "string"},
        "answer": {"type": "string"},
        "confidence": {"type": "number"},
    },
    "required": ["action", "reasoning", "answer", "confidence"],
    "additionalProperties": False,
}

VERIFIER_SYSTEM = (
    "You are the verifier in a search over simulated worlds. Each candidate is a branch reached by "
    "acting in an exact copy of the scene. Rank the candidates by how much new, decisive evidence "
    "their images give for answering the question, most informative first."
)
SELECT_SYSTEM = (
    "You are the verifier in a search over simulated worlds. Each candidate is a branch reached by "
    "acting in an exact copy of the scene. Do not answer the question: choose which candidates are "
    "worth exploring further, those whose images add decisive evidence the others do not, best first."
)
ANSWER_SYSTEM = (
    "You answer questions about a 3-D scene from the images of one exploration route (one image after "
    "each action). Answer with one of the options when options are given. Give a calibrated confidence "
    "between 0 and 1; say 'unknown' with low confidence when the images do not show the answer."
)
ACTIVE_SYSTEM = (
    "You explore a 3-D scene to answer a question. Each turn choose one next action from the list "
    "(or 'stop'), and give your current answer and a calibrated confidence between 0 and 1."
)
STOP = "stop"
"""What the Active policy's reply names to end its exploration (offered after the actions)."""
REPAIR = "Your previous reply could not be read. Reply again with only one JSON object matching the schema: "


@dataclass
class Ledger:
    """Totals of the model calls of one solve."""

    calls: int = 0
    input_tokens: int = 0
    output_tokens: int = 0
    images: int = 0
    retries: int = 0
    rate_limited: int = 0
    cost: float | None = 0.0
    """Dollars; ``None`` once any call had no price (the total is then unknown, not smaller)."""
    invalid_replies: int = 0
    unusable_replies: int = 0
    """Provider replies (billed where they said so) whose content could not be used: unreadable,
    cut off or refused; their tokens and cost are in the totals above."""
    refusals: int = 0
    """Calls the model refused, or a content filter withheld (each an abstention)."""
    limiter_wait_s: float = 0.0
    latencies: list[float] = field(default_factory=list)

    def add(self, reply: Reply) -> None:
        self.input_tokens += reply.usage.input_tokens
        self.output_tokens += reply.usage.output_tokens
        self.images += reply.images
        self.retries += reply.retries
        self.rate_limited += reply.rate_limited
        self.cost = None if self.cost is None or reply.cost is None else self.cost + reply.cost
        self.limiter_wait_s += reply.limiter_wait_s
        self.unusable_replies += reply.unusable
        self.latencies.append(reply.latency_s)


#: The ledger of the solve running in this asyncio context (see :meth:`VLMBackend.account`).
#: Tasks the search spawns (speculative calls) copy the context, so they charge the same solve.
_SOLVE_LEDGER: contextvars.ContextVar[Ledger | None] = contextvars.ContextVar("pw_ray_solve_ledger", default=None)


class VLMBackend:
    """Encodes images, sends prompts, keeps the ledgers of the model calls.

    Inside :meth:`account` every call is charged to that solve's own ledger, so two concurrent
    solves of the same task id keep separate accounts. Calls made outside any solve (agents
    used directly) are charged to a ledger per question id, read with :meth:`take`.
    """

    def __init__(self, config: ProviderConfig, complete: Complete) -> None:
        self.config = config
        self.complete = complete
        self.ledgers: dict[str, Ledger] = {}

    def image(self, label: str, obs: Observation) -> Image:
        media_type = f"image/{self.config.image_format}"
        if obs.image is not None and obs.image.media_type == media_type:
            return Image(label, obs.image.data, media_type)  # encoded once, where it was rendered
        if self.config.image_format == "jpeg":
            return Image(label, encode_jpeg(obs.rgb, self.config.jpeg_quality), media_type)
        return Image(label, encode_png(obs.rgb), media_type)

    def account(self) -> AbstractContextManager[Ledger]:
        """A fresh ledger charged with every call made in this context until the block ends."""
        return scoped(_SOLVE_LEDGER, Ledger())

    def _ledger(self, qid: str) -> Ledger:
        solve = _SOLVE_LEDGER.get()
        return solve if solve is not None else self.ledgers.setdefault(qid, Ledger())

    async def ask(self, qid: str, prompt: Prompt, model: str) -> dict[str, Any] | None:
        """The reply's JSON object, after at most one repair; ``None`` when it stays unreadable."""
        ledger = self._ledger(qid)
        current = prompt
        for attempt in range(2):
            # counted when sent: a call cancelled by the search (speculation) still reached the API
            ledger.calls += 1
            try:
                reply = await self.complete(current, model)
            except asyncio.CancelledError:
                ledger.input_tokens += current.estimated_tokens(0)
                raise
            except VLMRefusal as refused:  # deterministic: asking again would be refused again
                if isinstance(refused.reply, Reply):
                    ledger.add(refused.reply)
                ledger.refusals += 1
                return None  # an abstention, counted as a refusal, not as an invalid reply
            ledger.add(reply)
            if reply.unreadable:  # the client already retried the envelope: an abstention
                break
            try:
                return extract_json(reply.text)
            except VLMResponseError:
                if attempt == 0:
                    hint = REPAIR + json.dumps(prompt.schema or {})
                    current = replace(prompt, parts=(*prompt.parts, hint))
        ledger.invalid_replies += 1
        return None

    def take(self, qid: str) -> Ledger:
        """The ledger of calls about ``qid`` made outside any :meth:`account` (and forget it)."""
        return self.ledgers.pop(qid, Ledger())


def _question_text(q: Question) -> str:
    """The question and its options, nothing else: never the scene author's object names or
    counts (a camera did not see them)."""
    lines = [f"Question: {q.text}"]
    if q.option_texts:
        lines.append("Options: " + "; ".join(q.option_texts))
    return "\n".join(lines)


def _question_parts(q: Question) -> list[str | Image]:
    """The question's text, then its reference images as the task stores them (PNG or JPEG,
    both accepted by every provider, so never re-encoded)."""
    parts: list[str | Image] = [_question_text(q)]
    parts += [Image(f"reference {i + 1}", ref.data, ref.media_type) for i, ref in enumerate(q.reference_images)]
    return parts


def _confidence(value: Any) -> tuple[float, bool]:
    """Confidence clamped into [0, 1]; the flag says it had to be."""
    try:
        c = float(value)
    except (TypeError, ValueError):
        return 0.0, True
    if math.isnan(c):
        return 0.0, True
    clamped = min(1.0, max(0.0, c))
    return clamped, clamped != c


def total_ranking(raw: Any, ids: Sequence[str]) -> list[str]:
    """A complete order of ``ids`` from whatever the model returned."""
    known = list(ids)
    seen: set[str] = set()
    out: list[str] = []
    for item in raw if isinstance(raw, list) else []:
        cid = str(item).strip()
        if cid in known and cid not in seen:
            seen.add(cid)
            out.append(cid)
    return out + [cid for cid in known if cid not in seen]


class VLMVerifier:
    def __init__(self, backend: VLMBackend) -> None:
        self.backend = backend

    async def _rank_once(self, q: Question, history: Sequence[View], candidates: Sequence[Candidate]) -> list[str]:
        ids = [c.id for c in candidates]
        prompt = verifier_prompt(self.backend, q, history, candidates)
        reply = await self.backend.ask(q.id, prompt, self.backend.config.verifier_model)
        return total_ranking((reply or {}).get("ranking"), ids)

    async def rank(self, question: Question, history: Sequence[View], candidates: Sequence[Candidate]) -> list[str]:
        chunks = self._chunks(question, history, candidates)
        if len(chunks) == 1:
            return await self._rank_once(question, history, candidates)
        # too many images for one request: rank chunks concurrently, then the chunk winners
        budget = max(2, self.backend.config.max_images_per_request - len(history) - len(question.reference_images))
        orders = await asyncio.gather(*(self._rank_once(question, history, chunk) for chunk in chunks))
        winners_per_chunk = max(1, budget // (2 * len(chunks)))
        by_id = {c.id: c for c in candidates}
        winners = [cid for order in orders for cid in order[:winners_per_chunk]]
        final = await self.rank(question, history, [by_id[w] for w in winners])
        rest = [
            cid
            for depth in range(max(map(len, orders)))
            for order in orders
            for cid in order[depth : depth + 1]
            if cid not in winners
        ]
        return total_ranking(final + rest, [c.id for c in candidates])

    async def select(
        self, question: Question, history: Sequence[View], candidates: Sequence[Candidate], *, keep: int | None
    ) -> Selection:
        # one request when the images fit; else chunks, each choosing among its own. Untold, their
        # choices are joined in chunk order (each chunk's keepers add what its others do not);
        # told K, the chunks' choices compete in one more round, as rank's chunk winners do, so
        # that the first chunk does not win by its place. Chunks that could not be read choose
        # nothing; only when none could is the reply unreadable.
        chunks = self._chunks(question, history, candidates)
        replies = await asyncio.gather(*(self._select_once(question, history, chunk, keep) for chunk in chunks))
        readable = [r for r in replies if r is not None]
        if not readable:
            return Selection((), readable=False)
        picked = tuple(cid for ids in readable for cid in ids)
        if keep is None or len(chunks) == 1:
            return Selection(picked)
        by_id = {c.id: c for c in candidates}
        finalists = [by_id[cid] for cid in dict.fromkeys(picked) if cid in by_id]
        if len(finalists) <= keep or len(finalists) >= len(candidates):
            return Selection(tuple(c.id for c in finalists))
        return await self.select(question, history, finalists, keep=keep)

    async def _select_once(
        self, q: Question, history: Sequence[View], candidates: Sequence[Candidate], keep: int | None
    ) -> tuple[str, ...] | None:
        prompt = verifier_prompt(self.backend, q, history, candidates, select=True, keep=keep)
        reply = await self.backend.ask(q.id, prompt, self.backend.config.verifier_model)
        if reply is None:
            return None
        raw = reply.get("selected")
        return tuple(str(item).strip() for item in raw) if isinstance(raw, list) else ()

    def _chunks(
        self, question: Question, history: Sequence[View], candidates: Sequence[Candidate]
    ) -> list[list[Candidate]]:
        """``candidates`` split so that each request's images stay within the provider's limit."""
        limit = self.backend.config.max_images_per_request
        per = [1 + max(0, len(c.view.frames) - 1) for c in candidates]
        fixed = len(history) + len(question.reference_images)
        if fixed + sum(per) <= limit or len(candidates) <= 2:
            return [list(candidates)]
        budget = max(2, limit - fixed)
        chunks: list[list[Candidate]] = [[]]
        used = 0
        for c, n in zip(candidates, per, strict=True):
            if chunks[-1] and used + n > budget:
                chunks.append([])
                used = 0
            chunks[-1].append(c)
            used += n
        return chunks


# -- prompt builders: the question, its options, the images and executable action names only --


def verifier_prompt(
    backend: VLMBackend,
    q: Question,
    history: Sequence[View],
    candidates: Sequence[Candidate],
    *,
    select: bool = False,
    keep: int | None = None,
) -> Prompt:
    """The verifier's prompt: the history route, then each candidate's actions, frames and image;
    it asks for a ranking of every candidate or, with ``select``, for the subset to keep (``keep``
    of them when told)."""
    b = backend
    parts = _question_parts(q)
    for i, view in enumerate(history):
        parts.append(f"History step {i}: after actions {_names(view.actions) or ['(start)']}")
        parts.append(b.image(f"history {i}", view.observation))
    for c in candidates:
        parts.append(f"Candidate {c.id}: actions {_names(c.view.actions)}")
        for j, frame in enumerate(c.view.frames[:-1]):
            parts.append(b.image(f"candidate {c.id} frame {j + 1}", frame))
        parts.append(b.image(f"candidate {c.id}", c.view.observation))
    if not select:
        parts.append('Return {"ranking": [candidate ids, most informative first], "reasoning": "..."}.')
        return Prompt(VERIFIER_SYSTEM, tuple(parts), RANKING_SCHEMA, "ranking")
    how_many = (
        f"exactly {keep} of them (every one if fewer are offered)"
        if keep is not None
        else "at least one and as many as add evidence the others do not"
    )
    parts.append(f'Return {{"selected": [ids of the candidates to keep, best first: {how_many}], "reasoning": "..."}}.')
    return Prompt(SELECT_SYSTEM, tuple(parts), SELECTION_SCHEMA, "selection")


def answer_prompt(
    backend: VLMBackend,
    question: Question,
    route: Sequence[View],
    *,
    force: bool = False,
    frames: bool = False,
    earlier: Sequence[Earlier] = (),
) -> Prompt:
    """The answer agent's prompt: reference images, then one image per step of the route; with
    ``frames``, each view's action frames before its image (views labelled by their actions,
    as they need not form one route); ``earlier`` checkpoints as text first."""
    parts = [*_question_parts(question), *_earlier_parts(earlier)]
    if frames:
        for i, view in enumerate(route):
            parts.append(f"Evidence {i + 1}: after actions {_names(view.actions) or ['(start)']}")
            for j, frame in enumerate(view.frames[:-1]):
                parts.append(backend.image(f"evidence {i + 1} frame {j + 1}", frame))
            parts.append(backend.image(f"evidence {i + 1}", view.observation))
    else:
        parts += _route_parts(backend, route)
    ask = 'Return {"answer": "...", "confidence": 0.0-1.0, "reasoning": "..."}.'
    if force:
        ask += " You must choose one of the options now, even if unsure."
    parts.append(ask)
    return Prompt(ANSWER_SYSTEM, tuple(parts), ANSWER_SCHEMA, "answer")


def active_prompt(
    backend: VLMBackend,
    question: Question,
    history: Sequence[View],
    actions: Sequence[Action],
    earlier: Sequence[Earlier] = (),
) -> Prompt:
    """The Active policy's prompt: its earlier replies as text (when told), its history and the
    actions executable now."""
    parts = [*_question_parts(question), *_earlier_parts(earlier), *_route_parts(backend, history)]
    parts.append("Executable actions: " + "; ".join(_names(actions)) + f"; {STOP}")
    parts.append('Return {"action": "...", "reasoning": "...", "answer": "...", "confidence": 0.0-1.0}.')
    return Prompt(ACTIVE_SYSTEM, tuple(parts), ACTIVE_SCHEMA, "step", policy=True)


def _earlier_parts(earlier: Sequence[Earlier]) -> list[str | Image]:
    """Earlier checkpoints as one text part (none when there are none)."""
    if not earlier:
        return []
    lines = [
        f"step {e.step}: answer {e.answer!r}, confidence {e.confidence:.2f}, conclusive {'yes' if e.conclusive else 'no'}"
        for e in earlier
    ]
    return ["Earlier answers:\n" + "\n".join(lines)]


def _route_parts(backend: VLMBackend, views: Sequence[View]) -> list[str | Image]:
    """Each view of a route or history: its action sequence, then its image."""
    parts: list[str | Image] = []
    for i, view in enumerate(views):
        parts.append(f"Step {i}: after actions {_names(view.actions) or ['(start)']}")
        parts.append(backend.image(f"step {i}", view.observation))
    return parts


def _names(actions: Sequence[Action]) -> list[str]:
    """The actions' names: the only text form of an action a prompt holds."""
    return [a.name for a in actions]


def offered_action(text: str, actions: Sequence[Action]) -> tuple[Action | None, str]:
    """The action a reply names, if it is one of ``actions``; else ``None`` and why not."""
    try:
        action = Action.parse(text)
    except ActionParseError:
        return None, f"invalid reply: {text!r} is not an action name"
    if action not in actions:
        return None, f"invalid reply: {action.name!r} is not one of the executable actions"
    return action, ""


class VLMAnswerer:
    def __init__(self, backend: VLMBackend) -> None:
        self.backend = backend

    async def answer(
        self,
        question: Question,
        route: Sequence[View],
        *,
        force: bool = False,
        frames: bool = False,
        earlier: Sequence[Earlier] = (),
    ) -> AnswerReply:
        b = self.backend
        prompt = answer_prompt(b, question, route, force=force, frames=frames, earlier=earlier)
        reply = await b.ask(question.id, prompt, b.config.answer_model)
        if reply is None:
            return AnswerReply("", 0.0, "the model's reply could not be read (counted as an abstention)")
        confidence, clamped = _confidence(reply.get("confidence"))
        reasoning = str(reply.get("reasoning", ""))
        if clamped:
            reasoning += f" [confidence {reply.get('confidence')!r} clamped to {confidence}]"
        return AnswerReply(str(reply.get("answer", "")), confidence, reasoning)


class VLMActivePolicy:
    def __init__(self, backend: VLMBackend) -> None:
        self.backend = backend

    async def act(
        self, question: Question, history: Sequence[View], actions: Sequence[Action], *, earlier: Sequence[Earlier] = ()
    ) -> ActiveReply:
        b = self.backend
        reply = await b.ask(question.id, active_prompt(b, question, history, actions, earlier), b.config.answer_model)
        if reply is None:
            return ActiveReply(None, "the model's reply could not be read", "", 0.0, stop=True)
        confidence, clamped = _confidence(reply.get("confidence"))
        reasoning = str(reply.get("reasoning", "")) + (" [confidence clamped]" if clamped else "")
        answer = str(reply.get("answer", ""))
        named = " ".join(str(reply.get("action", STOP)).split())
        if named == STOP:
            return ActiveReply(None, reasoning, answer, confidence, stop=True)
        action, invalid = offered_action(named, actions)
        return ActiveReply(action, reasoning + (f" [{invalid}]" if invalid else ""), answer, confidence)


def vlm_agents(backend: VLMBackend) -> Agents:
    """The three roles over ``backend``'s model calls (its ledgers account for them)."""
    config = backend.config
    # a model sees only the rgb: the actors encode it once and ship nothing else
    needs = Needs(channels=(), image=config.image_format, quality=config.jpeg_quality, frames=True)
    return Agents(VLMVerifier(backend), VLMAnswerer(backend), VLMActivePolicy(backend), needs=needs)
