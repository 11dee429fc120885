"""One handler per question kind: what to measure in the route's images, and how sure to be.

Every handler answers ``unknown`` (confidence 0, which ``parse_answer`` rejects) while the
objects that decide its question have not been seen, and otherwise an option with a confidence
from :func:`~pw_ray.agents.offline.calibration.confidence`: the decision's margin against the
measurement's error, shrunk by how well the deciding objects were seen.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from pw_ray.agents.base import AnswerReply, Question, View
from pw_ray.agents.offline.calibration import CALIBRATION, Calibration, confidence
from pw_ray.agents.offline.kinds import (
    CONTACT_WORDS,
    GAP_WORDS,
    HIDDEN_WORDS,
    HOLD_WORDS,
    INSIDE_WORDS,
    ON_WORDS,
    RELATION_PHRASES,
    RELATION_WORDS,
    UNDER_WORDS,
    QuestionKind,
    Relation,
    asks_far,
    asks_low,
    asks_top_first,
    counted_phrase,
    gap_question,
    reading,
)
from pw_ray.agents.offline.memory import memory_of
from pw_ray.agents.offline.scene import (
    Region,
    Surface,
    by_option,
    mentioned,
    references,
    support_of,
    tokens,
    top_surface,
)
from pw_ray.agents.perception import COLOUR_WORDS, Percept, focal_pixels, merge, perceive, seen_past
from pw_ray.tasks.answers import normalize
from pw_ray.world.actions import Kind

UNKNOWN = "unknown"


@dataclass
class Evidence:
    """What a route shows, measured once and shared by the handlers."""

    question: Question
    route: Sequence[View]
    cal: Calibration = CALIBRATION
    views: list[dict[str, Percept]] = field(init=False)
    seen: dict[str, Percept] = field(init=False)
    focal: float = field(init=False)

    def __post_init__(self) -> None:
        self.views = [perceive(v.observation) for v in self.route]
        if any(v.last_action is not None and not v.last_action.is_camera for v in self.route):
            # objects may have moved: a point cloud pooled over images would smear them, so each
            # object is measured in the image that showed it best
            best: dict[str, Percept] = {}
            for view in self.views:
                for name, p in view.items():
                    if name not in best or p.pixels > best[name].pixels:
                        best[name] = p
            self.seen = best
        else:
            self.seen = merge(self.views)
        self.focal = focal_pixels(self.route[-1].observation) if self.route else 200.0

    def quality(self, p: Percept | None) -> float:
        """How recognisable ``p`` was at best: its visible area against that of the smallest
        object a question can be about, at the distance it was seen from."""
        if p is None:
            return 0.0
        full = (self.focal * self.cal.smallest_object / max(p.distance, 1e-6)) ** 2
        return min(1.0, p.pixels / full)

    def footprint(self, p: Percept) -> float:
        """Metres one pixel spans where ``p`` was seen best."""
        return self.cal.pixel_footprint(p.distance, self.focal)

    def option(self, text: str) -> Percept | None:
        """The seen object an option names, the best seen if several do."""
        found = by_option(self.seen, text)
        return max(found, key=lambda p: p.pixels) if found else None

    def references(self) -> list[Percept]:
        """Seen objects the question text names that no option names, in order of mention."""
        return references(self.question, self.seen)


def _unknown(why: str) -> AnswerReply:
    return AnswerReply(UNKNOWN, 0.0, why)


# -- identify ---------------------------------------------------------------------------------


def _segment_hits_box(a: np.ndarray, b: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> bool:
    """Whether the segment a -> b passes through the box before reaching b."""
    d = b - a
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / np.where(np.abs(d) < 1e-12, 1e-12, d)
        t1, t2 = (lo - a) * inv, (hi - a) * inv
    enter, leave = float(np.max(np.minimum(t1, t2))), float(np.min(np.maximum(t1, t2)))
    return enter <= leave and leave >= 0.0 and enter < 1.0


def identify(ev: Evidence) -> AnswerReply:
    """Which option the object the question describes is, where the description (hidden behind
    X, inside X, on X, holding X) holds for it in the images: its category, or its colour when
    the options are colours. The objects named after the relation word are its references."""
    text = tokens(ev.question.text)
    at = next((i for i, w in enumerate(text) if w in RELATION_WORDS), len(text))
    option_objects = {p.name for o in ev.question.option_texts for p in by_option(ev.seen, o)}
    refs = [p for p in ev.seen.values() if p.name not in option_objects and mentioned(p, text[at:])]
    words = set(text[at:])
    # the start view, where the route has it (``answer_evidence: top1-route`` leaves it out, and
    # then "hidden from it" cannot be judged and constrains nothing)
    first = ev.route[0] if ev.route and not ev.route[0].actions else None
    start_seen = ev.views[0] if first is not None else {}
    constraints: list[Callable[[Percept], bool]] = []
    if HIDDEN_WORDS & set(text):
        # hidden from the start view, and (if the question names occluders) behind one of them
        if first is not None:
            constraints.append(lambda p: ev.quality(start_seen.get(p.name)) < 1.0)
        if refs and first is not None:
            eye = np.asarray(first.observation.camera.pos)
            v = ev.cal.voxel
            constraints.append(lambda p: any(_segment_hits_box(eye, p.centroid, r.lo - v, r.hi + v) for r in refs))
    elif HOLD_WORDS & words and refs:
        constraints.append(lambda p: any(_inside(r, p) for r in refs))
    elif INSIDE_WORDS & words and refs:
        constraints.append(lambda p: any(_inside(p, r) for r in refs))
    elif UNDER_WORDS & words and refs:
        constraints.append(lambda p: any(_under(p, r, ev.cal) for r in refs))
    elif ON_WORDS & words and refs:
        constraints.append(
            lambda p: any(
                (s := support_of(p, ev.route, ev.seen, ev.cal)) is not None and s.name == r.name for r in refs
            )
        )
    options = ev.question.option_texts
    candidates: list[tuple[int, float, str, Percept]] = []
    ref_names = {r.name for r in refs}
    if options and all(normalize(o) in COLOUR_WORDS for o in options):
        # what colour is the described object: the objects named before the relation word
        by_colour = {normalize(o): o for o in options}
        for p in ev.seen.values():
            if p.name not in ref_names and mentioned(p, text[:at]) and p.colour_name in by_colour:
                candidates.append((sum(c(p) for c in constraints), ev.quality(p), by_colour[p.colour_name], p))
    else:
        for option in options:
            for p in by_option(ev.seen, option):
                if p.name not in ref_names:
                    candidates.append((sum(c(p) for c in constraints), ev.quality(p), option, p))
    fitting = [c for c in candidates if c[0] == len(constraints)]
    if not fitting:
        return _unknown("the object the question describes has not been seen")
    best = max(fitting, key=lambda c: (c[1], c[2]))
    rivals = {c[2] for c in fitting if c[2] != best[2]}
    # objects of two options fitting the description leave a coin toss
    margin = 0.0 if rivals else math.inf
    return AnswerReply(
        best[2],
        confidence(margin=margin, quality=best[1]),
        f"the {best[3].display_name} fits the description: {best[2]}"
        + (f" (so might: {', '.join(sorted(rivals))})" if rivals else ""),
    )


def _inside(p: Percept, box: Percept) -> bool:
    c = p.centroid
    return bool(
        np.all(c[:2] > box.lo[:2])
        and np.all(c[:2] < box.hi[:2])
        and p.lo[2] >= box.lo[2] - 0.5 * (box.hi[2] - box.lo[2])
    )


def _under(p: Percept, above: Percept, cal: Calibration = CALIBRATION) -> bool:
    """Whether ``p`` stands under ``above``: its centre within ``above``'s footprint and its top
    a voxel or more below ``above``'s top (what covers it, a bench's or a shelf's top)."""
    c = p.centroid
    return bool(
        np.all(c[:2] > above.lo[:2])
        and np.all(c[:2] < above.hi[:2])
        and float(p.hi[2]) < float(above.hi[2]) - cal.voxel
    )


def _depth_inside(c: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> float:
    """How far a point lies inside a footprint (negative: outside), in metres."""
    return float(np.min([c[0] - lo[0], hi[0] - c[0], c[1] - lo[1], hi[1] - c[1]]))


# -- count ------------------------------------------------------------------------------------


def largest_square(mask: np.ndarray) -> int:
    """Side (cells) of the largest axis-aligned square of True cells in a 2-D mask."""
    best = 0
    prev = np.zeros(mask.shape[1] + 1, dtype=int)
    for row in mask:
        cur = np.zeros_like(prev)
        for j, cell in enumerate(row):
            if cell:
                cur[j + 1] = min(prev[j], prev[j + 1], cur[j]) + 1
                best = max(best, int(cur[j + 1]))
        prev = cur
    return best


def largest_hole(
    question: Question, surface: Surface, height: float, route: Sequence[View], cal: Calibration = CALIBRATION
) -> float:
    """Width (m) of the widest square patch of ``surface`` where an object up to ``height`` tall
    could stand unseen: neither the surface nor the layer just above it has been observed
    there, and nothing was seen standing there up to that height."""
    region = Region((*surface.lo, surface.level - cal.voxel), (*surface.hi, surface.level + height))
    occupancy = memory_of(question, cal).route_map(route, region)
    grid = occupancy.grid
    # the surface's part of the question's grid (which may cover more than the surface)
    lo = np.floor(np.asarray(region.lo) / grid.voxel).astype(int) - np.asarray(grid.lo)
    hi = np.ceil(np.asarray(region.hi) / grid.voxel).astype(int) - np.asarray(grid.lo)
    lo, hi = np.clip(lo, 0, grid.shape), np.clip(np.maximum(hi, lo + 1), 0, grid.shape)
    part = np.s_[lo[0] : hi[0], lo[1] : hi[1], lo[2] : hi[2]]
    known, occupied = occupancy.known()[part], occupancy.occupied()[part]
    base = math.floor(surface.level / grid.voxel) - grid.lo[2] - lo[2]
    base = min(max(base, 0), known.shape[2] - 1)
    observed = np.asarray(known[:, :, base : base + 2].any(axis=2) | occupied[:, :, base:].any(axis=2))
    return largest_square(~observed) * grid.voxel


def count(ev: Evidence) -> AnswerReply:
    """Distinct objects matching the counted phrase; trusted once no unobserved patch of the
    surfaces they stand on is wide enough to hide one more of them."""
    phrase = counted_phrase(tokens(ev.question.text))
    counted = [p for p in ev.seen.values() if phrase and mentioned(p, phrase)]
    if not counted:
        return _unknown(f"no {' '.join(phrase) or 'matching object'} seen yet")
    surfaces: dict[tuple[str, int], Surface] = {}
    for p in counted:
        s = support_of(p, ev.route, ev.seen, ev.cal)
        if s is not None:
            surfaces.setdefault((s.name, round(s.level / ev.cal.voxel)), s)
    # a surface the question names ("on the table") is searched too
    text = tokens(ev.question.text)
    for p in ev.seen.values():
        if p not in counted and mentioned(p, text):
            s = top_surface(p, ev.seen, ev.cal)
            if s is not None:
                surfaces.setdefault((s.name, round(s.level / ev.cal.voxel)), s)
    width = min(float(np.min(p.hi[:2] - p.lo[:2])) for p in counted)
    height = max(float(p.hi[2] - p.lo[2]) for p in counted)
    hole = max((largest_hole(ev.question, s, height, ev.route, ev.cal) for s in surfaces.values()), default=math.inf)
    answer = str(len(counted))
    if math.isinf(hole):
        return AnswerReply(answer, 0.5, f"{answer} seen; the surface they stand on was not found")
    # a run of cells measures a width to +-half a cell at each end (uniform): sigma = voxel / sqrt 6
    conf = confidence(margin=width - hole, sigma=ev.cal.voxel / math.sqrt(6))
    return AnswerReply(
        answer,
        conf,
        f"{answer} seen; the widest unobserved patch is {hole * 100:.0f} cm across, one of them {width * 100:.0f} cm",
    )


# -- contact ----------------------------------------------------------------------------------


def _pair(ev: Evidence) -> list[Percept]:
    """The two objects a yes/no question names, in order of mention (surfaces others stand on,
    like the table, are the setting rather than the subject)."""
    refs = [p for p in ev.references() if top_surface(p, ev.seen, ev.cal) is None]
    return refs[:2]


def _seen_through(ev: Evidence, start: np.ndarray, end: np.ndarray, clear: float) -> bool:
    """Whether some image of the route saw past a point of the open segment ``start``..``end``
    more than ``clear`` (the facing edges' own error, a pixel footprint) from either end: points
    one pixel footprint apart, each seen past by more than that footprint."""
    length = float(np.linalg.norm(end - start))
    step = ev.cal.pixel_footprint(
        float(np.linalg.norm((start + end) / 2 - ev.route[-1].observation.camera.pos)), ev.focal
    )
    if length <= 2 * clear:
        return False
    t = np.arange(clear, length - clear, max(step, 1e-3)) / length
    points = start + (end - start) * t[:, None]
    return any(
        seen_past(
            v.observation,
            points,
            ev.cal.pixel_footprint(float(np.linalg.norm(points[0] - v.observation.camera.pos)), ev.focal),
        ).any()
        for v in ev.route
    )


def contact(ev: Evidence) -> AnswerReply:
    """Touching when the gap between their facing surfaces, measured at a common height along
    the horizontal line between them, is below what one pixel on each edge can resolve. The
    best view looks across that line (horizontal line of sight perpendicular to it)."""
    pair = _pair(ev)
    if len(pair) < 2:
        return _unknown("the two objects have not both been seen")
    a_name, b_name = pair[0].name, pair[1].name
    # (sigma, gap, side-on, quality, the gap's ends)
    best: tuple[float, float, float, float, tuple[np.ndarray, np.ndarray]] | None = None
    for view, percepts in zip(ev.route, ev.views, strict=True):
        if a_name not in percepts or b_name not in percepts:
            continue
        a, b = percepts[a_name], percepts[b_name]
        axis = (b.centroid - a.centroid)[:2]
        if float(np.linalg.norm(axis)) < 1e-6:
            continue
        u = axis / np.linalg.norm(axis)
        sight = ((a.centroid + b.centroid) / 2 - np.asarray(view.observation.camera.pos))[:2]
        side_on = abs(float(u[0] * sight[1] - u[1] * sight[0])) / (float(np.linalg.norm(sight)) + 1e-9)
        low, high = max(float(a.lo[2]), float(b.lo[2])), min(float(a.hi[2]), float(b.hi[2]))
        band_a = a.points[(a.points[:, 2] >= low) & (a.points[:, 2] <= high)]
        band_b = b.points[(b.points[:, 2] >= low) & (b.points[:, 2] <= high)]
        if len(band_a) < 3 or len(band_b) < 3 or side_on < 1e-3:
            continue
        near, far = float(np.percentile(band_a[:, :2] @ u, 99)), float(np.percentile(band_b[:, :2] @ u, 1))
        gap = far - near
        quality = min(ev.quality(a), ev.quality(b))
        sigma = ev.cal.pixel_footprint(max(a.distance, b.distance), ev.focal) / side_on
        if best is None or sigma / max(quality, 1e-6) < best[0] / max(best[3], 1e-6):
            # the gap's two ends, on the line between the centroids at the common band's middle
            middle = (a.centroid + b.centroid)[:2] / 2
            across = middle - u * float(middle @ u)
            level = (low + high) / 2
            ends = (np.array([*(across + u * near), level]), np.array([*(across + u * far), level]))
            best = (sigma, gap, side_on, quality, ends)
    if best is None:
        return _unknown("the two objects have not been seen together at a common height")
    sigma, gap, side_on, quality, ends = best
    # a gap within two standard errors of zero (each facing edge is exact to a pixel of a
    # side-on view, so the gap to sqrt 2 pixels) cannot be told from touching
    resolvable = 2 * math.sqrt(2) * sigma * side_on
    if gap > resolvable and not _seen_through(ev, *ends, sigma * side_on):
        # the facing surfaces measured are the visible ones: where no line of sight went through
        # the space between them, hidden parts of either may fill it, and nothing shows a gap
        return _unknown(
            f"the visible facing surfaces are {gap * 100:.1f} cm apart, but no view has seen through the "
            "space between them"
        )
    # "is there a gap between them" asks the other way round
    answer = "yes" if (gap <= resolvable) != gap_question(ev.question) else "no"
    conf = confidence(margin=abs(gap - resolvable), sigma=sigma, quality=quality)
    return AnswerReply(
        answer, conf, f"facing surfaces {gap * 100:.1f} cm apart (+-{sigma * 100:.1f} cm, side-on {side_on:.2f})"
    )


# -- metric comparisons -----------------------------------------------------------------------


def _centre_error(ev: Evidence, ps: Sequence[Percept]) -> float:
    """Error of a visible-surface centroid as an object's centre: the surface centroid of a
    hemisphere lies half a radius from the centre, plus a pixel."""
    return max(float(np.max(p.hi[:2] - p.lo[:2])) / 4 + ev.footprint(p) for p in ps)


def distance(ev: Evidence) -> AnswerReply:
    """Which option is nearer (or farther) the reference object, centre to centre on the ground plane."""
    refs = ev.references()
    options = [(o, ev.option(o)) for o in ev.question.option_texts]
    if not refs or any(p is None for _, p in options):
        return _unknown("the reference or an option has not been seen")
    ref = refs[0]
    dists = {o: float(np.linalg.norm((p.centroid - ref.centroid)[:2])) for o, p in options if p is not None}
    far = asks_far(ev.question)
    ordered = sorted(dists, key=dists.__getitem__, reverse=far)
    pick = ordered[0]
    margin = abs(dists[ordered[1]] - dists[pick]) if len(ordered) > 1 else math.inf
    seen = [ref, *(p for _, p in options if p is not None)]
    conf = confidence(margin=margin, sigma=_centre_error(ev, seen), quality=min(ev.quality(p) for p in seen))
    return AnswerReply(
        pick, conf, f"distances to the {ref.display_name}: " + ", ".join(f"{o} {d:.2f} m" for o, d in dists.items())
    )


def height(ev: Evidence) -> AnswerReply:
    """Which option is taller (or shorter): top above the surface it stands on. An object whose
    base has not been seen (an occluder hides its lower part), or whose top no image showed (a
    shelf or the frame cut it off), has only a lower bound on its height, which decides nothing
    unless it already exceeds the others."""
    options = [(o, ev.option(o)) for o in ev.question.option_texts]
    if any(p is None for _, p in options):
        return _unknown("not every option has been seen")
    heights: dict[str, float] = {}
    bounded: set[str] = set()
    for o, p in options:
        assert p is not None
        s = support_of(p, ev.route, ev.seen, ev.cal)
        if s is None or float(p.lo[2]) - s.level > ev.cal.voxel or not p.top_seen:
            bounded.add(o)
        heights[o] = float(p.hi[2]) - (s.level if s is not None else float(p.lo[2]))
    low = asks_low(ev.question)
    ordered = sorted(heights, key=heights.__getitem__, reverse=not low)
    pick = ordered[0]
    # a lower bound can still grow: it rules out being the shortest, never being the tallest
    open_ended = [o for o in bounded if (o != pick) != low]
    reasoning = "heights: " + ", ".join(
        f"{o} {h * 100:.1f} cm{' or more' if o in bounded else ''}" for o, h in heights.items()
    )
    if open_ended:
        return AnswerReply(pick, 0.5, reasoning + "; not every base and top has been seen")
    return _measured_pick(ev, options, heights, ordered, reasoning)


def _measured_pick(
    ev: Evidence,
    options: Sequence[tuple[str, Percept | None]],
    values: dict[str, float],
    ordered: Sequence[str],
    reasoning: str,
) -> AnswerReply:
    """The first of ``ordered`` (options by a measured value), as sure as its margin over the
    runner-up is against the measurement's noise (the largest footprint) and the worst view."""
    pick = ordered[0]
    margin = abs(values[pick] - values[ordered[1]]) if len(ordered) > 1 else math.inf
    seen = [p for _, p in options if p is not None]
    sigma = max(ev.footprint(p) for p in seen)
    return AnswerReply(
        pick, confidence(margin=margin, sigma=sigma, quality=min(ev.quality(p) for p in seen)), reasoning
    )


def elevation(ev: Evidence) -> AnswerReply:
    """Which option is higher up (or lower): the level of the surface it stands on, a pedestal's
    top or the floor, not its own height. An option whose support has not been seen has only its
    seen bottom, which its hidden base may lie below; it decides nothing."""
    options = [(o, ev.option(o)) for o in ev.question.option_texts]
    if any(p is None for _, p in options):
        return _unknown("not every option has been seen")
    levels: dict[str, float] = {}
    unsure: set[str] = set()
    for o, p in options:
        assert p is not None
        s = support_of(p, ev.route, ev.seen, ev.cal)
        if s is None or float(p.lo[2]) - s.level > ev.cal.voxel:
            unsure.add(o)
        levels[o] = s.level if s is not None else float(p.lo[2])
    low = asks_low(ev.question)
    ordered = sorted(levels, key=levels.__getitem__, reverse=not low)
    pick = ordered[0]
    reasoning = "standing at " + ", ".join(f"{o} {h * 100:.1f} cm" for o, h in levels.items())
    if unsure:
        return AnswerReply(pick, 0.5, reasoning + "; not every base has been seen")
    return _measured_pick(ev, options, levels, ordered, reasoning)


def relation(ev: Evidence) -> AnswerReply:
    """Whether the relation a yes/no question asks about holds between its two objects, measured
    on their points: resting on (the surface under the first is the second's), inside (the
    first's centre within the second's walls) or under (within its footprint, below its top).
    The margin is how far the deciding point lies from the boundary it is tested against."""
    read = reading(ev.question)
    named = ev.references()
    if read is None or len(named) < 2:
        return _unknown("the two objects have not both been seen")
    figure, ground = (named[1], named[0]) if read.ground_first else (named[0], named[1])
    if read.relation is Relation.ON:
        s = support_of(figure, ev.route, ev.seen, ev.cal)
        if s is None:
            return _unknown(f"what the {figure.display_name} stands on has not been seen")
        holds = s.name == ground.name
        # how far its base is from the other's top when it stands elsewhere; how far inside the
        # other's top its centre is when it stands on it
        margin = (
            _depth_inside(figure.centroid, ground.lo, ground.hi)
            if holds
            else abs(float(figure.lo[2]) - float(ground.hi[2]))
        )
        found = f"the {figure.display_name} stands on {'the ' + ground.display_name if holds else 'something else'}"
    elif read.relation is Relation.INSIDE:
        holds = _inside(figure, ground)
        margin = abs(_depth_inside(figure.centroid, ground.lo, ground.hi))
        found = f"the {figure.display_name} is {'inside' if holds else 'outside'} the {ground.display_name}"
    else:
        holds = _under(figure, ground, ev.cal)
        inside = _depth_inside(figure.centroid, ground.lo, ground.hi)
        margin = abs(min(inside, float(ground.hi[2]) - ev.cal.voxel - float(figure.hi[2])))
        found = f"the {figure.display_name} is {'' if holds else 'not '}under the {ground.display_name}"
    answer = "yes" if holds != read.negated else "no"
    conf = confidence(
        margin=margin, sigma=_centre_error(ev, [figure, ground]), quality=min(ev.quality(figure), ev.quality(ground))
    )
    return AnswerReply(answer, conf, found)


# -- containment ------------------------------------------------------------------------------


def inner_width(box: Percept, cal: Calibration = CALIBRATION) -> float:
    """A box's narrower inner width: its outer width less two walls, the wall thickness measured
    as how far its rim's points reach in from the outer edges."""
    lo, hi = box.lo, box.hi
    rim = box.points[box.points[:, 2] > hi[2] - cal.voxel / 2]
    if len(rim) < 10:
        return 0.0
    to_edge = np.min(np.stack([rim[:, 0] - lo[0], hi[0] - rim[:, 0], rim[:, 1] - lo[1], hi[1] - rim[:, 1]]), axis=0)
    wall = float(np.percentile(np.clip(to_edge, 0, None), 95))
    return float(np.min(hi[:2] - lo[:2])) - 2 * wall


def containment(ev: Evidence) -> AnswerReply:
    """Which box the object fits inside best: the smallest whose inner width exceeds the object's
    width. A tried ``put ... inside`` that ended below the rim proves that box fits; whether a
    smaller one would is still measured."""
    refs = ev.references()
    boxes = [(o, ev.option(o)) for o in ev.question.option_texts]
    proven: set[str] = set()
    for view in ev.route:
        put = view.last_action
        if put is None or put.kind is not Kind.PUT_INSIDE or put.obj is None or put.target is None:
            continue
        now = perceive(view.observation)
        obj, box = now.get(put.obj), now.get(put.target)
        if obj is not None and box is not None and float(obj.lo[2]) < float(box.hi[2]):
            proven |= {o for o, p in boxes if p is not None and p.name == box.name}
    if not refs or any(p is None for _, p in boxes):
        return _unknown("the object or a box has not been seen")
    item = refs[0]
    need = float(np.max(item.hi[:2] - item.lo[:2]))
    widths = {o: inner_width(p, ev.cal) for o, p in boxes if p is not None}
    fitting = sorted((w, o) for o, w in widths.items() if w > need or o in proven)
    if not fitting:
        return _unknown("no box looks large enough")
    width, best = fitting[0]
    margins = [need - w for o, w in widths.items() if w <= need and o not in proven]
    if best not in proven:
        margins.append(width - need)
    if len(fitting) > 1:
        margins.append(fitting[1][0] - width)
    seen = [item, *(p for _, p in boxes if p is not None)]
    sigma = 2 * max(ev.footprint(p) for p in seen)  # two edges per width
    conf = confidence(margin=min(margins, default=math.inf), sigma=sigma, quality=min(ev.quality(p) for p in seen))
    tried = f"; it went inside the {', '.join(sorted(proven))}" if proven else ""
    return AnswerReply(
        best,
        conf,
        f"object {need * 100:.1f} cm wide; inner widths "
        + ", ".join(f"{o} {w * 100:.1f} cm" for o, w in widths.items())
        + tried,
    )


# -- sliding ----------------------------------------------------------------------------------


def _slope(ev: Evidence, percepts: Mapping[str, Percept], option_names: set[str]) -> Percept | None:
    """The slope in an image: a seen object the question names that no option names."""
    text = tokens(ev.question.text)
    found = [p for p in percepts.values() if p.name not in option_names and mentioned(p, text)]
    found += [
        p
        for p in percepts.values()
        if p.name not in option_names and {"ramp", "slope", "incline"} & set(tokens(p.category))
    ]
    return found[0] if found else None


def sliding(ev: Evidence) -> AnswerReply:
    """Which option slides: one put on the slope that ended on its lower half (it did not stay
    where it was put), or, once every other option stayed, the remaining one."""
    options = ev.question.option_texts
    option_names = {p.name for o in options for p in by_option(ev.seen, o)}
    tried: dict[str, tuple[bool, float]] = {}
    for view in ev.route:
        put = view.last_action
        if put is None or put.kind is not Kind.PUT_ON_SLOPE or put.obj is None:
            continue
        now = perceive(view.observation)
        obj, ramp = now.get(put.obj), _slope(ev, now, option_names)
        if obj is None or ramp is None:
            continue
        option = next(
            (o for o in options if obj in by_option(now, o) or obj.name in {p.name for p in by_option(ev.seen, o)}),
            None,
        )
        if option is None:
            continue
        middle = float(ramp.lo[2] + ramp.hi[2]) / 2
        margin = middle - float(obj.lo[2])
        sigma = ev.footprint(obj)
        tried[option] = (margin > 0, confidence(margin=abs(margin), sigma=sigma, quality=ev.quality(obj)))
    slid = [o for o, (s, _) in tried.items() if s]
    if slid:
        return AnswerReply(slid[0], tried[slid[0]][1], f"the {slid[0]} slid down when placed on the slope")
    rest = [o for o in options if o not in tried]
    if tried and len(rest) == 1:
        conf = min(c for _, c in tried.values())
        return AnswerReply(rest[0], conf, f"the {', '.join(tried)} stayed put, so it must be the {rest[0]}")
    return _unknown("no option has been tried on the slope yet")


# -- order (stacking) -------------------------------------------------------------------------


def _footprints(
    ev: Evidence,
    views: Sequence[Mapping[str, Percept]],
    whole: set[str] | None = None,
    errors: dict[str, float] | None = None,
) -> dict[str, float] | None:
    """Each option's footprint, the largest any single image shows (objects may move between
    images). The options some image showed whole (no edge cut, its top face seen from above)
    are added to ``whole``; ``errors`` gets the error of each footprint from its image."""
    sizes: dict[str, float] = {}
    for view in views:
        for option in ev.question.option_texts:
            found = by_option(view, option)
            if not found:
                continue
            p = max(found, key=lambda q: q.pixels)
            extent = p.hi[:2] - p.lo[:2]
            size = float(np.prod(extent))
            if option not in sizes or size > sizes[option]:
                sizes[option] = size
                if errors is not None:
                    errors[option] = _footprint_error(p, extent, ev.cal.pixel_footprint(p.distance, ev.focal))
            if whole is not None and p.whole and p.top_elevation > 0:
                whole.add(option)
    return sizes if ev.question.option_texts and set(sizes) == set(ev.question.option_texts) else None


def _footprint_error(p: Percept, extent: np.ndarray, pixel: float) -> float:
    """Error of a footprint ``extent`` (x, y) measured on ``p``'s top face: each edge is exact to
    a pixel across the line of sight and to a pixel over the sine of the elevation along it (a
    horizontal face foreshortens), so an edge's x and y errors mix the two by the sight's
    horizontal direction; the area's error is each extent's two edges times the other extent."""
    if p.top_elevation <= 0:
        return math.inf  # the top face was not seen: its extent along the line of sight is unknown
    ux, uy, _ = p.top_sight
    horizontal = math.hypot(ux, uy) or 1.0  # straight down: no direction is foreshortened
    ux, uy = ux / horizontal, uy / horizontal
    stretch = 1 / p.top_elevation
    sigma_x = pixel * math.hypot(uy, ux * stretch)
    sigma_y = pixel * math.hypot(ux, uy * stretch)
    return 2 * (sigma_x * float(extent[1]) + sigma_y * float(extent[0]))


def order(ev: Evidence) -> AnswerReply:
    """The most stable stack: largest footprint at the bottom. A partly hidden item looks smaller
    than it is, so the error of a footprint is a pixel around its edge, stretched along the line
    of sight by how obliquely its top was seen, plus what the last view still added to it; an
    item no image showed whole (the frame or something nearer cut its silhouette, or its top face
    was never seen from above) has only a lower bound, which decides nothing unless it is
    already the largest."""
    whole: set[str] = set()
    errors: dict[str, float] = {}
    sizes = _footprints(ev, ev.views, whole, errors)
    if sizes is None:
        return _unknown("not every item has been seen")
    ranked = sorted(sizes, key=lambda o: -sizes[o])
    reasoning = "footprints " + ", ".join(
        f"{o} {s * 1e4:.0f} cm2{'' if o in whole else ' or more'}" for o, s in sizes.items()
    )
    # a lower bound can still grow past the items ranked above it: only the largest may be one
    if any(o not in whole for o in ranked[1:]):
        return AnswerReply(", ".join(ranked), 0.5, reasoning + "; not every item has been seen whole")
    earlier = _footprints(ev, ev.views[:-1]) if len(ev.views) > 1 else None
    growth = max((sizes[o] - earlier[o] for o in ranked), default=0.0) if earlier else max(sizes.values())
    seen = [p for o in ranked if (p := ev.option(o)) is not None]
    margin = min((sizes[a] - sizes[b] for a, b in itertools.pairwise(ranked)), default=math.inf)
    # the largest may be a lower bound, which cannot shrink below the rest: only the others' errors
    sigma = max((errors[o] for o in ranked if o in whole), default=0.0) + growth
    conf = confidence(margin=margin, sigma=sigma, quality=min(ev.quality(p) for p in seen))
    return AnswerReply(", ".join(ranked), conf, reasoning)


def arrangement(ev: Evidence) -> AnswerReply:
    """The options in the order they stand, by the height of each one's middle (the median height
    of its visible surface): stacked items occupy heights that do not overlap, so their middles
    keep their order however much of each is hidden. From the bottom unless asked from the top;
    the error of a height is one pixel footprint where the item was seen best."""
    items = {o: ev.option(o) for o in ev.question.option_texts}
    seen = {o: p for o, p in items.items() if p is not None}
    if len(seen) < len(items):
        return _unknown("not every item has been seen")
    middle = {o: float(np.median(p.points[:, 2])) for o, p in seen.items()}
    ranked = sorted(middle, key=lambda o: middle[o], reverse=asks_top_first(ev.question))
    margin = min((abs(middle[a] - middle[b]) for a, b in itertools.pairwise(ranked)), default=math.inf)
    sigma = max(ev.footprint(p) for p in seen.values())
    conf = confidence(margin=margin, sigma=sigma, quality=min(ev.quality(p) for p in seen.values()))
    reasoning = "heights of their middles: " + ", ".join(f"{o} {middle[o] * 100:.1f} cm" for o in ranked)
    return AnswerReply(", ".join(ranked), conf, reasoning)


def unmeasured(ev: Evidence) -> AnswerReply:
    """An abstention that says why: no relation the agents measure is in the question."""
    measured = sorted({" ".join(phrase) for phrase, _ in RELATION_PHRASES} | CONTACT_WORDS | GAP_WORDS)
    return _unknown(
        "abstaining: the offline agents have no measure for the relation this yes/no question asks "
        f"(they measure: {', '.join(measured)})"
    )


HANDLERS: dict[QuestionKind, Callable[[Evidence], AnswerReply]] = {
    QuestionKind.COUNT: count,
    QuestionKind.ORDER: order,
    QuestionKind.ARRANGEMENT: arrangement,
    QuestionKind.CONTACT: contact,
    QuestionKind.RELATION: relation,
    QuestionKind.DISTANCE: distance,
    QuestionKind.HEIGHT: height,
    QuestionKind.ELEVATION: elevation,
    QuestionKind.CONTAINMENT: containment,
    QuestionKind.SLIDING: sliding,
    QuestionKind.IDENTIFY: identify,
    QuestionKind.UNMEASURED: unmeasured,
}


def guess(question: Question) -> str:
    """A forced answer with no evidence: the first option (a count of 1 when there are none)."""
    options = question.option_texts
    if question.answer_type == "sequence":
        return ", ".join(options)
    return options[0] if options else "1"
