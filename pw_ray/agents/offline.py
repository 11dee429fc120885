"""Offline perception agents: verifier, answer agent and Active policy without any model call.

They stand in for the VLMs so that everything runs with no network. They see what a VLM would
see (question, options, target names, images with depth and segmentation) and measure it with
:mod:`pw_ray.agents.perception`. They are generic over question types (identify, count,
contact, distance, size, containment, stacking, sliding), not tuned to particular instances,
and their confidence grows with the evidence: how well the deciding objects were seen, from
how many views and angles, and by how wide a margin.
"""

from __future__ import annotations

import asyncio
import itertools
import math
import re
from collections.abc import Mapping, Sequence

import numpy as np

from pw_ray.agents.base import ActiveReply, AnswerReply, Candidate, Question, View
from pw_ray.agents.perception import Percept, merge, min_gap, observed_voxels, perceive
from pw_ray.tasks.answers import normalize
from pw_ray.world.actions import camera_actions
from pw_ray.world.render import Observation

UNKNOWN = "unknown"
#: pixels at which an object counts as well seen (at 320x240; scaled with the image area)
WELL_SEEN_PIXELS = 150
TOUCH_GAP = 0.012
WALL_ALLOWANCE = 0.035
#: metres between viewpoints that must all agree on a count before it is trusted
COUNT_SPREAD = 0.6
#: share of the supporting surface that must have been seen before a count is trusted
FULL_COVERAGE = 0.95
#: questions about what objects do, which only interaction shows
PHYSICAL_WORDS = {"slide", "slides", "roll", "rolls", "fall", "falls", "fit", "push", "tip", "tips"}
#: newly observed surface voxels that count as a full unit of exploration gain
COVERAGE_UNIT = 150
CAMERA_ACTIONS = {a.name for a in camera_actions()}


def _well_seen(p: Percept | None, obs_area: int) -> float:
    if p is None:
        return 0.0
    return min(1.0, p.pixels / (WELL_SEEN_PIXELS * obs_area / (320 * 240)))


def _by_display(percepts: Mapping[str, Percept], text: str) -> Percept | None:
    key = normalize(text)
    for p in percepts.values():
        if normalize(p.display_name) == key or normalize(p.category) == key:
            return p
    return None


def _mentioned_reference(question: Question, percepts: Mapping[str, Percept]) -> Percept | None:
    """A seen object named in the question text that is not one of the options."""
    text = normalize(question.text)
    options = {normalize(o) for o in question.option_texts}
    for p in sorted(percepts.values(), key=lambda p: -len(p.display_name)):
        name = normalize(p.display_name)
        if name not in options and re.search(rf"\b{re.escape(name)}\b", text):
            return p
    return None


def _singular(word: str) -> str:
    return word[:-1] if word.endswith("s") and not word.endswith("ss") else word


class OfflineAnswerer:
    """Answers only from the observations it is handed."""

    async def answer(self, question: Question, route: Sequence[View], *, force: bool = False) -> AnswerReply:
        # CPU work in a thread, so the search's simulator calls overlap with it
        return await asyncio.to_thread(self.answer_sync, question, route, force=force)

    def answer_sync(self, question: Question, route: Sequence[View], *, force: bool = False) -> AnswerReply:
        reply = self._answer(question, route)
        if force and reply.answer == UNKNOWN:
            guess = _guess(question)
            return AnswerReply(guess, 0.0, f"forced choice without evidence: {guess} ({reply.reasoning})")
        return reply

    def _answer(self, question: Question, route: Sequence[View]) -> AnswerReply:
        views = [perceive(v.observation) for v in route]
        seen = merge(views)
        area = route[-1].observation.rgb.shape[0] * route[-1].observation.rgb.shape[1] if route else 320 * 240
        text = normalize(question.text)
        options = question.option_texts
        if question.answer_type == "count" or (options and all(o.strip().isdigit() for o in options)):
            return self._count(question, route, views)
        if question.answer_type == "sequence":
            return self._stack(options, views, area)
        if {normalize(o) for o in options} == {"yes", "no"} and ("touch" in text or "contact" in text):
            return self._contact(question, route, views, area)
        if any(w in text.split() for w in ("closer", "nearer", "farther", "further")):
            return self._distance(question, seen, area)
        if any(w in text.split() for w in ("taller", "shorter", "higher", "lower")):
            return self._height(question, seen, area)
        if "fit" in text.split():
            return self._containment(question, route, seen, area)
        if any(w in text for w in ("slide", "slides", "roll", "rolls")):
            return self._sliding(question, route)
        return self._identify(question, seen, area)

    # -- question types ------------------------------------------------------------------

    def _identify(self, question: Question, seen: Mapping[str, Percept], area: int) -> AnswerReply:
        options = {normalize(o): o for o in question.option_texts}
        best: tuple[float, str] | None = None
        for name in question.targets:
            p = seen.get(name)
            if p is None:
                continue
            option = options.get(normalize(p.category)) or options.get(normalize(p.display_name))
            if option is not None:
                quality = _well_seen(p, area)
                if best is None or quality > best[0]:
                    best = (quality, option)
        if best is None:
            return AnswerReply(UNKNOWN, 0.0, "the object in question has not been seen yet")
        quality, option = best
        return AnswerReply(option, round(0.55 + 0.42 * quality, 4), f"seen the target; it is a {option}")

    def _count(self, question: Question, route: Sequence[View], views: list[dict[str, Percept]]) -> AnswerReply:
        match = re.search(r"how many (.+?)(?: are| is| can| do| in| on| did|\?|$)", question.text.lower())
        phrase = normalize(match.group(1)) if match else ""
        phrase = " ".join(_singular(w) for w in phrase.replace("objects of category", "").split())
        counted: set[str] = set()
        last_increase = 0
        for index, view in enumerate(views):
            before = len(counted)
            for name, p in view.items():
                cat = " ".join(_singular(w) for w in normalize(p.category).split())
                if phrase and cat == phrase:
                    counted.add(name)
            if len(counted) > before:
                last_increase = index
        if not counted:
            return AnswerReply(UNKNOWN, 0.0, f"no {phrase or 'matching object'} seen yet")
        # Confidence grows with how far apart the viewpoints are that found nothing more:
        # looking from one spot again says little about what an occluder hides.
        since = [np.asarray(v.observation.camera.pos) for v in route[last_increase:]]
        spread = max((float(np.linalg.norm(a - b)) for a in since for b in since), default=0.0)
        coverage = support_coverage(views)
        confidence = (0.45 + 0.5 * min(1.0, spread / COUNT_SPREAD)) * (1.0 if coverage >= FULL_COVERAGE else 0.75)
        return AnswerReply(
            str(len(counted)),
            round(confidence, 4),
            f"{len(counted)} seen; views {spread:.2f} m apart found no more; {coverage:.0%} of the surface seen",
        )

    def _contact(
        self, question: Question, route: Sequence[View], views: list[dict[str, Percept]], area: int
    ) -> AnswerReply:
        pair = [t for t in question.targets][:2]
        best: tuple[float, float] | None = None  # (quality, gap)
        for view, percepts in zip(route, views, strict=True):
            if len(pair) < 2 or pair[0] not in percepts or pair[1] not in percepts:
                continue
            a, b = percepts[pair[0]], percepts[pair[1]]
            axis = b.centroid - a.centroid
            ray = (a.centroid + b.centroid) / 2 - np.asarray(view.observation.camera.pos)
            cos = abs(float(axis @ ray)) / (float(np.linalg.norm(axis) * np.linalg.norm(ray)) + 1e-9)
            quality = math.sqrt(max(0.0, 1 - cos * cos)) * min(_well_seen(a, area), _well_seen(b, area))
            if best is None or quality > best[0]:
                best = (quality, min_gap(a, b))
        if best is None:
            return AnswerReply(UNKNOWN, 0.0, "the two objects have not been seen together")
        quality, gap = best
        answer = "yes" if gap < TOUCH_GAP else "no"
        confidence = 0.5 + 0.47 * min(1.0, quality / 0.5)
        return AnswerReply(
            answer, round(confidence, 4), f"closest surfaces {gap * 100:.1f} cm apart (view quality {quality:.2f})"
        )

    def _distance(self, question: Question, seen: Mapping[str, Percept], area: int) -> AnswerReply:
        ref = _mentioned_reference(question, seen)
        cands = [(o, _by_display(seen, o)) for o in question.option_texts]
        if ref is None or any(p is None for _, p in cands):
            return AnswerReply(UNKNOWN, 0.0, "the reference or an option has not been seen")
        dists = {o: float(np.linalg.norm((p.centroid - ref.centroid)[:2])) for o, p in cands if p is not None}
        near = min(dists, key=dists.__getitem__)
        ordered = sorted(dists.values())
        margin = (ordered[1] - ordered[0]) / max(ordered[1], 1e-6)
        quality = min(_well_seen(ref, area), *(_well_seen(p, area) for _, p in cands))
        confidence = 0.5 + 0.47 * min(1.0, margin / 0.12) * quality
        return AnswerReply(near, round(confidence, 4), f"distances to the {ref.display_name}: {dists}")

    def _height(self, question: Question, seen: Mapping[str, Percept], area: int) -> AnswerReply:
        cands = [(o, _by_display(seen, o)) for o in question.option_texts]
        if any(p is None for _, p in cands):
            return AnswerReply(UNKNOWN, 0.0, "not every option has been seen")
        tops = {o: float(p.hi[2]) for o, p in cands if p is not None}
        want_max = not any(w in normalize(question.text).split() for w in ("shorter", "lower"))
        pick = (max if want_max else min)(tops, key=tops.__getitem__)
        base = min(float(p.lo[2]) for _, p in cands if p is not None)
        heights = sorted(t - base for t in tops.values())
        margin = (heights[-1] - heights[0]) / max(heights[-1], 1e-6)
        quality = min(_well_seen(p, area) for _, p in cands)
        confidence = 0.5 + 0.47 * min(1.0, margin / 0.2) * quality
        return AnswerReply(pick, round(confidence, 4), f"top heights: {tops}")

    def _containment(
        self, question: Question, route: Sequence[View], seen: Mapping[str, Percept], area: int
    ) -> AnswerReply:
        item = _mentioned_reference(question, seen)
        boxes = [(o, _by_display(seen, o)) for o in question.option_texts]
        # first-hand evidence: an object put inside a box and settling below its rim
        for view in route:
            action = view.last_action or ""
            m = re.fullmatch(r"put (\S+) inside (\S+)", action)
            if m:
                now = perceive(view.observation)
                obj, box = now.get(m.group(1)), now.get(m.group(2))
                if obj is not None and box is not None and float(obj.lo[2]) < float(box.hi[2]) - 0.02:
                    for option, p in boxes:
                        if p is not None and p.name == box.name:
                            smaller = [q for _, q in boxes if q is not None and q is not p and _inner(q) < _inner(p)]
                            if not smaller:
                                return AnswerReply(option, 0.95, f"it went inside the {option}, the smallest box")
        if item is None or any(p is None for _, p in boxes):
            return AnswerReply(UNKNOWN, 0.0, "the object or a box has not been seen")
        need = float(np.max((item.hi - item.lo)[:2]))
        fitting = {o: _inner(p) for o, p in boxes if p is not None and _inner(p) > need}
        if not fitting:
            return AnswerReply(UNKNOWN, 0.1, "no box looks large enough")
        best = min(fitting, key=fitting.__getitem__)
        margin = (fitting[best] - need) / need
        quality = min(_well_seen(item, area), *(_well_seen(p, area) for _, p in boxes))
        confidence = 0.5 + 0.45 * min(1.0, margin / 0.15) * quality
        return AnswerReply(best, round(confidence, 4), f"object {need * 100:.1f} cm wide; boxes inside {fitting}")

    def _sliding(self, question: Question, route: Sequence[View]) -> AnswerReply:
        options = question.option_texts
        tried: dict[str, bool] = {}
        for view in route:
            m = re.fullmatch(r"put (\S+) on slope", view.last_action or "")
            if not m:
                continue
            now = perceive(view.observation)
            obj = now.get(m.group(1))
            ramp = next((p for p in now.values() if normalize(p.category) in ("ramp", "slope")), None)
            if obj is None or ramp is None:
                continue
            option = next((o for o in options if normalize(o) == normalize(obj.display_name)), None)
            if option is not None:
                tried[option] = float(obj.lo[2]) < float(ramp.lo[2]) + 0.03
        slid = [o for o, s in tried.items() if s]
        if slid:
            return AnswerReply(slid[0], 0.93, f"the {slid[0]} slid down when placed on the ramp")
        stayed = [o for o, s in tried.items() if not s]
        rest = [o for o in options if o not in stayed]
        if stayed and len(rest) == 1:
            return AnswerReply(rest[0], 0.82, f"the {', '.join(stayed)} stayed put, so it must be the {rest[0]}")
        return AnswerReply(UNKNOWN, 0.0, "no block has been tried on the ramp yet")

    def _stack(self, options: list[str], views: list[dict[str, Percept]], area: int) -> AnswerReply:
        sizes = _footprints(options, views)
        if sizes is None:
            return AnswerReply(UNKNOWN, 0.0, "not every item has been seen")
        order = sorted(sizes, key=lambda o: -sizes[o])
        ratios = [sizes[a] / max(sizes[b], 1e-9) for a, b in itertools.pairwise(order)]
        quality = min(_well_seen(_by_display(merge(views), o), area) for o in options)
        # A partly hidden item looks smaller than it is: trust the sizes once a further view
        # no longer makes any of them grow.
        earlier = _footprints(options, views[:-1]) if len(views) > 1 else None
        settled = earlier is not None and all(sizes[o] <= 1.15 * earlier[o] for o in options)
        confidence = 0.5 + (0.47 if settled else 0.2) * min(1.0, (min(ratios) - 1) / 0.6) * quality
        return AnswerReply(", ".join(order), round(confidence, 4), f"footprints {sizes}; largest at the bottom")


def support_coverage(views: Sequence[Mapping[str, Percept]], cell: float = 0.04) -> float:
    """Share of the supporting surface (the widest flat seen object, e.g. a table top) that has
    been seen, either itself or covered by an object standing on it. Unseen parts (behind an
    occluder) may hide more objects."""
    merged = merge(views)
    tops: dict[str, np.ndarray] = {}
    for name, p in merged.items():
        if len(p.points) < 20:
            continue
        level = float(np.percentile(p.points[:, 2], 90))
        top = p.points[p.points[:, 2] > level - 0.01]
        if len(top) >= 0.5 * len(p.points):  # mostly one horizontal surface (legs aside)
            tops[name] = top
    if not tops:
        return 0.0
    name = max(tops, key=lambda n: float(np.prod(np.ptp(tops[n][:, :2], axis=0))))
    support, surface = merged[name], tops[name]
    lo, hi = np.percentile(surface[:, :2], 1, axis=0), np.percentile(surface[:, :2], 99, axis=0)
    level = float(np.median(surface[:, 2]))
    shape = np.maximum(1, np.ceil((hi - lo) / cell).astype(int))
    seen = np.zeros(shape, dtype=bool)
    for p in merged.values():
        pts = surface if p is support else p.points[p.points[:, 2] > level - 0.01]
        idx = np.floor((pts[:, :2] - lo) / cell).astype(int)
        ok = np.all((idx >= 0) & (idx < shape), axis=1)
        seen[idx[ok, 0], idx[ok, 1]] = True
    return float(seen.mean())


def _footprints(options: list[str], views: Sequence[Mapping[str, Percept]]) -> dict[str, float] | None:
    """Each option's footprint, the largest any single image shows (objects may move between images)."""
    sizes: dict[str, float] = {}
    for view in views:
        for option in options:
            p = _by_display(view, option)
            if p is not None:
                sizes[option] = max(sizes.get(option, 0.0), float(np.prod((p.hi - p.lo)[:2])))
    return sizes if options and set(sizes) == set(options) else None


def _guess(question: Question) -> str:
    """A forced answer with no evidence: the first option (a count of 1 when there are none)."""
    options = question.option_texts
    if question.answer_type == "sequence":
        return ", ".join(options)
    return options[0] if options else "1"


def _inner(box: Percept) -> float:
    return float(np.min((box.hi - box.lo)[:2])) - WALL_ALLOWANCE


class OfflineVerifier:
    """Ranks candidates by evidence gain: newly visible target pixels, novel views, motion."""

    async def rank(self, question: Question, history: Sequence[View], candidates: Sequence[Candidate]) -> list[str]:
        return await asyncio.to_thread(self.rank_sync, question, history, candidates)

    def rank_sync(self, question: Question, history: Sequence[View], candidates: Sequence[Candidate]) -> list[str]:
        before: dict[str, int] = {}
        for view in history:
            for name, px in view.observation.visible_pixels().items():
                before[name] = max(before.get(name, 0), px)
        poses = [v.observation.camera for v in history]
        targets = question.targets or tuple(before)
        physical = bool(PHYSICAL_WORDS & set(normalize(question.text).split()))
        covered: set[tuple[int, int, int]] = set()
        for view in history:
            covered |= observed_voxels(view.observation)
        scored = []
        for index, cand in enumerate(candidates):
            obs = cand.view.observation
            now = obs.visible_pixels() if obs.segmentation is not None else {}
            gain = 0.0
            for t in targets:
                px, old = now.get(t, 0), before.get(t, 0)
                if px > old:
                    gain += (px - old) / max(px, 1) if old else 1.0 + min(1.0, px / WELL_SEEN_PIXELS)
            novelty = min(
                (_pose_distance(obs.camera, p) for p in poses),
                default=1.0,
            )
            motion = _moved(history[-1].observation, cand.view, targets) if history and physical else 0.0
            # frontier exploration: surfaces never seen before (e.g. behind an occluder)
            coverage = min(1.0, len(observed_voxels(obs) - covered) / COVERAGE_UNIT)
            score = gain + 0.6 * coverage + 0.15 * min(novelty, 1.0) + 0.8 * motion
            scored.append((-score, index, cand.id))
        return [cid for _, _, cid in sorted(scored)]


def _pose_distance(a: object, b: object) -> float:
    pa, pb = np.asarray(a.pos), np.asarray(b.pos)  # type: ignore[attr-defined]
    dyaw = abs((a.yaw - b.yaw + 180) % 360 - 180) / 90  # type: ignore[attr-defined]
    dpitch = abs(a.pitch - b.pitch) / 90  # type: ignore[attr-defined]
    return float(np.linalg.norm(pa - pb) + dyaw + dpitch)


def _moved(parent: Observation, view: View, targets: Sequence[str]) -> float:
    """1 when a physical action visibly moved a target in the world (or took it out of view)."""
    action = view.last_action or ""
    if not action or action.split()[0] in CAMERA_ACTIONS:
        return 0.0
    before = perceive(parent)
    after = perceive(view.observation)  # frames carry no depth: compare the final image
    for t in targets:
        if (t in before) != (t in after):  # picked up, or put down where it can be seen
            return 1.0
        if t in before and t in after and float(np.linalg.norm(before[t].centroid - after[t].centroid)) > 0.02:
            return 1.0
    return 0.0


class OfflineActivePolicy:
    """Active Exploration without a model: one action at a time from the history only."""

    ORBIT = ("move_left", "turn_right")

    def __init__(self) -> None:
        self._answerer = OfflineAnswerer()

    async def act(self, question: Question, history: Sequence[View], actions: Sequence[str]) -> ActiveReply:
        return await asyncio.to_thread(self.act_sync, question, history, actions)

    def act_sync(self, question: Question, history: Sequence[View], actions: Sequence[str]) -> ActiveReply:
        reply = self._answerer.answer_sync(question, history)
        done = [v.last_action for v in history if v.last_action is not None]
        action = self._interaction(question, done, actions) or self._orbit(done, actions)
        return ActiveReply(action=action, reasoning=reply.reasoning, answer=reply.answer, confidence=reply.confidence)

    def _interaction(self, question: Question, done: Sequence[str], actions: Sequence[str]) -> str | None:
        """For a question about sliding: put each target on the slope in turn (pick up, then place)."""
        if not any(w in normalize(question.text).split() for w in ("slide", "slides", "roll", "rolls")):
            return None
        onto_slope = [a for a in actions if a.endswith(" on slope")]
        if onto_slope:
            return onto_slope[0]
        for target in question.targets:
            if f"pick_up {target}" in actions and f"put {target} on slope" not in done:
                return f"pick_up {target}"
        return None

    def _orbit(self, done: Sequence[str], actions: Sequence[str]) -> str:
        camera_done = [a for a in done if a in ("move_left", "turn_right", "move_right", "turn_left")]
        pattern = self.ORBIT if "move_left" in actions or not camera_done else ("move_right", "turn_left")
        want = pattern[len(camera_done) % 2]
        if want in actions:
            return want
        for fallback in ("move_right", "turn_left", "turn_right", "move_backward", "move_up"):
            if fallback in actions:
                return fallback
        return "stop"
