"""What the question is about, found in what the images show.

Relevance comes from the question's and options' words matched against what segmentation shows
of each visible object (its category, display name and colour), never from the scene's author.
The *region* of a question is where its evidence can be: the relevant objects, and the surfaces
they stand on (a registered table or an unregistered floor alike, found from depth) up to the
height of the tallest thing standing there; anything an occluder hides on a surface is no taller
than the occluder, or it would show. On an unregistered surface, which nothing but the seen
extent bounds, only the parts where something can stand unseen count (:func:`hideouts`).
"""

from __future__ import annotations

import weakref
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from pw_ray.agents.base import Question, View
from pw_ray.agents.offline.calibration import CALIBRATION, Calibration
from pw_ray.agents.offline.kinds import MEASURED_NAMES, PAIR_KINDS, classify, needs_interaction
from pw_ray.agents.perception import COLOUR_WORDS, Percept, focal_pixels, world_points
from pw_ray.tasks.answers import normalize
from pw_ray.world.observation import Observation


def singular(word: str) -> str:
    if word.endswith("ies") and len(word) > 4:
        return word[:-3] + "y"
    if word.endswith(("ches", "shes", "xes", "ses")) and len(word) > 4:
        return word[:-2]
    return word[:-1] if word.endswith("s") and not word.endswith("ss") and len(word) > 3 else word


def tokens(text: str) -> list[str]:
    return [singular(w) for w in normalize(text).split()]


def find_phrase(phrase: Sequence[str], text: Sequence[str]) -> list[int]:
    """Start indices of ``phrase`` (a word list) in ``text``."""
    n = len(phrase)
    return [i for i in range(len(text) - n + 1) if n and list(text[i : i + n]) == list(phrase)]


def names_of(p: Percept) -> list[list[str]]:
    """The word lists an object can be called by: display name, category, and category with colour."""
    out = [tokens(p.display_name), tokens(p.category)]
    out.append([p.colour_name, *tokens(p.category)])
    return [n for n in out if n]


def mentioned(p: Percept, text: Sequence[str]) -> bool:
    """Whether ``text`` (tokens) names ``p``; a colour word just before the name must be its colour."""
    for name in names_of(p):
        for i in find_phrase(name, text):
            before = text[i - 1] if i else ""
            if before in COLOUR_WORDS and before not in name and before != p.colour_name:
                continue
            return True
    return False


def question_tokens(question: Question) -> list[str]:
    return tokens(" ".join([question.text, *question.option_texts]))


def relevant(question: Question, seen: Mapping[str, Percept]) -> dict[str, Percept]:
    """The seen objects the question or its options name."""
    text = question_tokens(question)
    return {n: p for n, p in seen.items() if mentioned(p, text)}


def by_option(seen: Mapping[str, Percept], option: str) -> list[Percept]:
    """Seen objects an option names (by display name, or category with colour)."""
    text = tokens(option)
    exact = [p for p in seen.values() if any(name == text for name in names_of(p))]
    return exact or [p for p in seen.values() if mentioned(p, text)]


def references(question: Question, seen: Mapping[str, Percept]) -> list[Percept]:
    """Seen objects the question's text names that no option names, in order of mention."""
    text = tokens(question.text)
    option_objects = {p.name for o in question.option_texts for p in by_option(seen, o)}
    found = []
    for p in seen.values():
        if p.name in option_objects or not mentioned(p, text):
            continue
        first = min(i for n in names_of(p) for i in find_phrase(n, text) or [len(text)])
        found.append((first, -len(p.display_name), p.name, p))
    return [p for *_, p in sorted(found)]


# -- surfaces ---------------------------------------------------------------------------------

#: An axis-aligned box: its low and high corners (metres).
Box = tuple[np.ndarray, np.ndarray]


@dataclass(frozen=True, eq=False)
class Samples:
    """An image's pixels on a grid as world points with the name of the object each shows
    (``""``: something no visible registry object covers, e.g. the floor)."""

    points: np.ndarray
    names: np.ndarray


_SAMPLES: weakref.WeakKeyDictionary[Observation, Samples] = weakref.WeakKeyDictionary()


def samples(obs: Observation, cal: Calibration = CALIBRATION) -> Samples:
    """Every pixel one voxel apart at 1 m (the image is measured, not rendered again)."""
    cached = _SAMPLES.get(obs)
    if cached is not None:
        return cached
    stride = max(1, int(cal.voxel * focal_pixels(obs)))
    pts = world_points(obs, np.s_[::stride, ::stride])
    if pts is None or obs.segmentation is None:
        out = Samples(np.zeros((0, 3)), np.zeros(0, dtype=object))
    else:
        labels = obs.segmentation[::stride, ::stride].ravel()
        names = np.array([""] + [n if n in obs.seen else "" for n in obs.labels[1:]], dtype=object)
        out = Samples(pts.reshape(-1, 3), names[labels])
    _SAMPLES[obs] = out
    return out


@dataclass(frozen=True)
class Surface:
    """A horizontal surface things stand on: its level, extent and what (if registered) it is."""

    level: float
    lo: tuple[float, float]
    hi: tuple[float, float]
    name: str
    """The registry name of the object whose top it is, ``""`` when unregistered (e.g. a floor)."""


def support_of(
    p: Percept, route: Sequence[View], seen: Mapping[str, Percept], cal: Calibration = CALIBRATION
) -> Surface | None:
    """The surface ``p`` stands on, from the depth around its base (any surface, registered or not)."""
    v = cal.voxel
    bottom = float(p.lo[2])
    lo, hi = p.lo[:2] - v, p.hi[:2] + v
    pts, names = [], []
    for view in route:
        s = samples(view.observation, cal)
        if not len(s.points):
            continue
        near = (
            np.all((s.points[:, :2] >= lo) & (s.points[:, :2] <= hi), axis=1)
            & (s.points[:, 2] > bottom - 1.5 * v)
            & (s.points[:, 2] < bottom + 0.5 * v)
            & (s.names != p.name)
        )
        pts.append(s.points[near])
        names.append(s.names[near])
    if not pts or sum(len(a) for a in pts) < 3:
        return None
    points, owners = np.concatenate(pts), np.concatenate(names)
    values, counts = np.unique(owners.astype(str), return_counts=True)
    owner = str(values[int(np.argmax(counts))])
    level = float(np.median(points[owners == owner][:, 2]))
    return surface(level, owner, route, seen, cal)


def surface(
    level: float, owner: str, route: Sequence[View], seen: Mapping[str, Percept], cal: Calibration = CALIBRATION
) -> Surface:
    """The extent of the surface at ``level`` that ``owner`` shows (``""``: unregistered)."""
    v = cal.voxel
    if owner and owner in seen:
        pts = seen[owner].points
    else:
        grids = [samples(view.observation, cal) for view in route]
        pts = np.concatenate([g.points[g.names == ""] for g in grids])
    top = pts[np.abs(pts[:, 2] - level) < v] if len(pts) else pts
    if len(top) < 3:
        top = pts
    lo, hi = np.percentile(top[:, :2], 1, axis=0), np.percentile(top[:, :2], 99, axis=0)
    return Surface(level, (float(lo[0]), float(lo[1])), (float(hi[0]), float(hi[1])), owner)


def standing_on(s: Surface, seen: Mapping[str, Percept], cal: Calibration = CALIBRATION) -> list[Percept]:
    """Seen objects whose base is at the surface's level and inside its extent."""
    out = []
    for p in seen.values():
        if p.name == s.name:
            continue
        c = p.centroid
        if (
            abs(float(p.lo[2]) - s.level) < 1.5 * cal.voxel
            and s.lo[0] <= c[0] <= s.hi[0]
            and s.lo[1] <= c[1] <= s.hi[1]
        ):
            out.append(p)
    return out


def top_surface(p: Percept, seen: Mapping[str, Percept], cal: Calibration = CALIBRATION) -> Surface | None:
    """``p``'s top as a surface, when some other seen object stands on it (a table, a shelf)."""
    level = float(np.percentile(p.points[:, 2], 95))
    s = Surface(level, (float(p.lo[0]), float(p.lo[1])), (float(p.hi[0]), float(p.hi[1])), p.name)
    return s if standing_on(s, seen, cal) else None


def hideouts(
    s: Surface, route: Sequence[View], seen: Mapping[str, Percept], cal: Calibration = CALIBRATION
) -> list[Box]:
    """Where on an unregistered surface (a floor) something can stand unseen: the layer above it
    under the objects standing there and in their shadows, as boxes.

    A floor has no object to bound it, only what was seen of it, which from a low camera runs to
    the horizon; but the seen floor itself hides nothing. A point of the layer is hidden from a
    camera only if its line of sight passes through something, and the first thing a line of
    sight meets is a surface that camera sees: an object standing there. So the point lies
    between that object (its box, one voxel wider) and the object's projection from the camera
    onto the surface's level; that holds for what a hidden object hides in turn, which lies in
    the same cone. Where a camera is not above an object's top, its shadow has no end and the
    seen extent bounds it."""
    v, layer = cal.voxel, cal.smallest_object
    cameras = [np.asarray(view.observation.camera.pos, dtype=float) for view in route]
    boxes = []
    for p in standing_on(s, seen, cal):
        lo, hi = p.lo - v, p.hi + v
        corners = np.array(
            [[x, y, max(z, s.level)] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])]
        )
        reach = [corners[:, :2]]
        for c in cameras:
            if c[2] <= corners[:, 2].max():  # a line of sight over the top never comes down
                reach = [np.array([s.lo, s.hi])]
                break
            t = (c[2] - s.level) / (c[2] - corners[:, 2])
            reach.append((c + (corners - c) * t[:, None])[:, :2])
        xy = np.concatenate(reach)
        a, b = np.maximum(xy.min(axis=0), s.lo), np.minimum(xy.max(axis=0), s.hi)
        if np.all(a < b):
            boxes.append((np.array([*a, s.level - v]), np.array([*b, s.level + layer])))
    return boxes


@dataclass(frozen=True)
class Region:
    """Where the question's evidence can be: a union of axis-aligned boxes (metres)."""

    lo: tuple[float, float, float]
    hi: tuple[float, float, float]
    parts: tuple[tuple[tuple[float, float, float], tuple[float, float, float]], ...] = ()
    """The boxes whose union it is; empty: the whole box ``lo``..``hi``."""


def _triple(a: np.ndarray) -> tuple[float, float, float]:
    return (float(a[0]), float(a[1]), float(a[2]))


def subjects(question: Question, seen: Mapping[str, Percept], cal: Calibration = CALIBRATION) -> list[Percept] | None:
    """The objects a measurement question is answered on (:data:`~.kinds.MEASURED_NAMES`), once
    every one has been seen: the best seen for each option, then the objects its text names
    besides (not a surface others stand on, the setting). ``None`` while one is unseen, and for
    the other kinds."""
    kind = classify(question)
    wanted = MEASURED_NAMES.get(kind)
    if wanted is None:
        return None
    options = [] if kind in PAIR_KINDS else [by_option(seen, o) for o in question.option_texts]
    if not all(options):
        return None
    named = [max(found, key=lambda p: p.pixels) for found in options]
    refs = [p for p in references(question, seen) if top_surface(p, seen, cal) is None]
    return [*named, *refs[:wanted]] if len(refs) >= wanted else None


def extent(p: Percept, under: Surface | None, cal: Calibration = CALIBRATION) -> Box:
    """Where an object's unseen parts can be: its seen box a voxel wider, down to ``under``, the
    surface it stands on, and up to the surface that cut its top off (:attr:`Percept.cover`)."""
    lo, hi = p.lo - cal.voxel, p.hi + cal.voxel
    if under is not None:
        lo[2] = min(lo[2], under.level - cal.voxel)
    if p.cover is not None:
        hi[2] = max(hi[2], p.cover + cal.voxel)
    return lo, hi


def region(
    question: Question, route: Sequence[View], seen: Mapping[str, Percept], cal: Calibration = CALIBRATION
) -> Region | None:
    """The question's region on ``route``: the relevant objects themselves, and the layer where
    further objects could stand unseen on the surfaces they stand on (one smallest-object height
    above each surface: whatever rests there, hidden or not, fills that layer). With nothing
    relevant seen yet, the objects and surfaces of everything seen. For a question only an
    interaction answers, just the named objects and the layer above them. For a measurement,
    once every object it is measured on has been seen, just where their unseen parts can be
    (:func:`extent`; for a contact, also the space between the two): what else stands unseen on
    the surfaces cannot change it."""
    kind = classify(question)
    rel = relevant(question, seen) or dict(seen)
    boxes: list[Box] = []
    layer = cal.smallest_object
    measured = subjects(question, seen, cal)
    if needs_interaction(kind):
        # what objects do is the evidence, not what might be hidden on a surface: the region is
        # the named objects and the layer just above them, where a moved one comes to rest
        for p in rel.values():
            boxes.append((p.lo - cal.voxel, p.hi + np.array([cal.voxel, cal.voxel, layer])))
        rel = {}
    elif measured is not None:
        boxes = [extent(p, support_of(p, route, seen, cal), cal) for p in measured]
        if kind in PAIR_KINDS:  # the space between the two decides too (a gap, a box's inside)
            boxes.append((np.min([b[0] for b in boxes], axis=0), np.max([b[1] for b in boxes], axis=0)))
        rel = {}
    for p in rel.values():
        top = top_surface(p, seen, cal)
        surfaces = [top] if top is not None else []
        if top is None:
            under = support_of(p, route, seen, cal)
            boxes.append(extent(p, under, cal))
            if under is not None:
                surfaces.append(under)
        for s in surfaces:
            if s.name:  # a registered surface is bounded by its object
                boxes.append((np.array([*s.lo, s.level - cal.voxel]), np.array([*s.hi, s.level + layer])))
            else:
                boxes.extend(hideouts(s, route, seen, cal))
    if not boxes:
        return None
    lo = np.min([b[0] for b in boxes], axis=0)
    hi = np.max([b[1] for b in boxes], axis=0)
    return Region(_triple(lo), _triple(hi), tuple((_triple(a), _triple(b)) for a, b in boxes))
