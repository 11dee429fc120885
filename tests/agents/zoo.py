"""A zoo of scenes nobody wrote the offline agents for: their generalisation gate.

The built-in suite's families put a few objects on one 1.2 m table, seen from one start pose.
The zoo draws what a user brings instead: a table of random size and height, or the floor of a
walled room from 3 m to 10 m across; occluders of random size and kind (screens and boards on a
table, low walls and crates in a room); random objects, colours and sizes; and one question per
relation, in several wordings and in the answer form that relation takes (yes or no, one of the
options, a whole number, an order). The ground truth is the construction's, and
tests/agents/test_zoo.py measures every drawn instance again in the settled world.

Nothing in pw_ray is built from the zoo, and an evaluation draws it with a fresh seed
(``benchmarks/offline_accuracy.py --zoo N`` prints the seed it drew, to rerun the same draw), so
a rule fitted to one draw is judged on the next. Run as a script it prints a draw's records as
JSON lines (``python -m tests.agents.zoo N SEED``), a task file any pw_ray command can load.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from pw_ray.tasks.records import TaskRecord
from pw_ray.world.builtin import COLOURS, SHAPES, mjcf_document, open_box, shape_geom

#: Each relation's answer form: the record's ``answer_type`` and what its options are.
FORMS: dict[str, str] = {
    "count": "integer",
    "contact": "yesno",
    "on": "yesno",
    "inside": "yesno",
    "nearer": "option",
    "taller": "option",
    "higher": "option",
    "hidden": "option",
    "under": "option",
    "stack": "sequence",
}
RELATIONS = tuple(FORMS)

#: The wordings of each relation. ``{A}``, ``{B}``, ``{R}`` are objects as an observer names them
#: (colour and shape), ``{S}`` the support ("table" or "floor"), ``{O}`` an occluder, ``{X}``,
#: ``{Y}`` shapes; a ``!`` prefix marks a wording whose yes means the relation does NOT hold, and
#: a ``~`` one that asks for the opposite extreme (farther, shorter, lower, top to bottom).
WORDINGS: dict[str, tuple[str, ...]] = {
    "count": (
        "How many {C}s are on the {S}?",
        "Count the {C}s on the {S}.",
        "What is the number of {C}s on the {S}?",
        "How many {C}s can be found on the {S} in total?",
    ),
    "contact": (
        "Is the {A} touching the {B}?",
        "Are the {A} and the {B} in contact?",
        "Does the {A} touch the {B}?",
        "!Is there a gap between the {A} and the {B}?",
    ),
    "on": (
        "Is the {A} resting on the {B}?",
        "Is the {A} on top of the {B}?",
        "Is the {A} supported by the {B}?",
        "Does the {B} hold up the {A}?",
    ),
    "inside": (
        "Is the {A} inside the {B}?",
        "Is the {A} in the {B}?",
        "Does the {B} contain the {A}?",
        "!Is the {A} outside the {B}?",
    ),
    "nearer": (
        "Which is closer to the {R}: the {A} or the {B}?",
        "Which object is nearer the {R}, the {A} or the {B}?",
        "~Of the {A} and the {B}, which is farther from the {R}?",
        "~Which lies at a greater distance from the {R}: the {A} or the {B}?",
    ),
    "taller": (
        "Which is taller: the {A} or the {B}?",
        "~Which of the two is shorter, the {A} or the {B}?",
        "Which object has the greater height: the {A} or the {B}?",
    ),
    "higher": (
        "Which is higher up: the {A} or the {B}?",
        "~Which is placed lower: the {A} or the {B}?",
        "Which one is raised higher above the {S}: the {A} or the {B}?",
    ),
    "hidden": (
        "What is behind the {O}: a {X} or a {Y}?",
        "Which shape is concealed by the {O}, a {X} or a {Y}?",
        "Hidden behind the {O} is either a {X} or a {Y}. Which is it?",
    ),
    "under": (
        "Which object is under the {B}: the {X} or the {Y}?",
        "Which one stands beneath the {B}, the {X} or the {Y}?",
    ),
    "stack": (
        "List the cubes of the stack from bottom to top.",
        "In what order are the cubes stacked, from the bottom up?",
        "~Name the stacked cubes from top to bottom.",
    ),
}

#: Scenes drawn per instance before giving up: a draw fails when its support is too small for
#: its layout (a few in a hundred on the smallest tables), so a handful of redraws always suffice.
ATTEMPTS = 20
GREY = ".55 .55 .57 1"
WOOD = ".55 .38 .22 1"
WALL = ".88 .87 .84 1"


class Crowded(Exception):
    """The support has no room left for what a layout places: the instance is drawn again."""


@dataclass(frozen=True)
class Support:
    """Where the objects stand: a table's top or a room's floor, centred on the origin."""

    word: str
    """What the question calls it."""
    top: float
    half: tuple[float, float]
    """The support's half extent; objects stand within ``zone``."""
    zone: tuple[float, float, float, float]
    """(x0, x1, y0, y1): where objects may stand (clear of the edges and of the camera's end)."""
    camera: tuple[float, float, float]
    """The start camera's position; it looks along +x."""
    bounds: tuple[tuple[float, float, float], tuple[float, float, float]]
    scale: float
    """Object size scale: 1 on a table, larger in a room so that objects are seen across it."""

    @property
    def margin(self) -> float:
        """Clearance between placed objects: a few centimetres on a table, more in a room."""
        return 0.03 * self.scale


#: A drawn support and its MJCF.
Layout = Callable[[np.random.Generator], tuple[Support, str]]


def _table(rng: np.random.Generator) -> tuple[Support, str]:
    hx, hy = float(rng.uniform(0.4, 0.9)), float(rng.uniform(0.3, 0.6))
    return table(hx, hy, float(rng.uniform(0.6, 0.9)))


def table(hx: float, hy: float, top: float) -> tuple[Support, str]:
    """A table of half extent ``hx`` by ``hy`` with its top at ``top``."""
    legs = "".join(
        f'<geom type="box" size=".03 .03 {top / 2 - 0.02:.4f}" pos="{x:.3f} {y:.3f} {top / 2 - 0.02:.4f}" rgba="{WOOD}"/>'
        for x in (-hx + 0.05, hx - 0.05)
        for y in (-hy + 0.05, hy - 0.05)
    )
    mjcf = f'<body name="table"><geom type="box" size="{hx:.3f} {hy:.3f} .02" pos="0 0 {top - 0.02:.4f}" rgba="{WOOD}"/>{legs}</body>'
    cam_x, cam_h = -hx - 0.75, top + 0.45
    support = Support(
        "table",
        top,
        (hx, hy),
        (-hx + 0.1, hx - 0.1, -hy + 0.1, hy - 0.1),
        (cam_x, 0.0, cam_h),
        ((-hx - 1.5, -hy - 1.3, top + 0.1), (hx + 1.5, hy + 1.3, top + 1.4)),
        1.0,
    )
    return support, mjcf


def _room(rng: np.random.Generator) -> tuple[Support, str]:
    return room(float(rng.uniform(1.5, 5.0)), float(rng.uniform(1.5, 5.0)))


def room(rx: float, ry: float) -> tuple[Support, str]:
    """A walled room of half extent ``rx`` by ``ry``."""
    walls = "".join(
        f'<geom type="box" size="{sx:.3f} {sy:.3f} .6" pos="{x:.3f} {y:.3f} .6" rgba="{WALL}"/>'
        for sx, sy, x, y in (
            (0.05, ry, rx + 0.05, 0),
            (0.05, ry, -rx - 0.05, 0),
            (rx, 0.05, 0, ry + 0.05),
            (rx, 0.05, 0, -ry - 0.05),
        )
    )
    support = Support(
        "floor",
        0.0,
        (rx, ry),
        (-rx + 1.3, rx - 0.4, -ry + 0.4, ry - 0.4),
        (-rx + 0.35, 0.0, 1.35),
        ((-rx + 0.25, -ry + 0.25, 0.3), (rx - 0.25, ry - 0.25, 2.4)),
        3.0,
    )
    return support, walls


@dataclass
class Scene:
    """One instance's scene as it is built: the MJCF parts, the registry and what is placed."""

    support: Support
    rng: np.random.Generator
    parts: list[str] = field(default_factory=list)
    objects: list[dict[str, object]] = field(default_factory=list)
    discs: list[tuple[float, float, float]] = field(default_factory=list)
    """(x, y, radius) of the things standing on the support, for placing more without overlap."""
    rects: list[tuple[float, float, float, float]] = field(default_factory=list)
    """(x0, x1, y0, y1) footprints of the occluders, which are long and thin, not round."""
    occluders: list[tuple[float, float, float, float, str, str]] = field(default_factory=list)
    """Each occluder facing the camera: x of its back face, y, half width, height above the
    support, registry name, and how an observer names it."""
    names: int = 0

    def name(self) -> str:
        """A registry name that tells nothing: ``obj_<n>`` in the order things are added."""
        self.names += 1
        return f"obj_{self.names - 1}"

    def free(self, x: float, y: float, r: float) -> bool:
        x0, x1, y0, y1 = self.support.zone
        if not (x0 + r <= x <= x1 - r and y0 + r <= y <= y1 - r):
            return False
        clear = r + self.support.margin
        if any(math.hypot(max(a - x, 0, x - b), max(c - y, 0, y - d)) < clear for a, b, c, d in self.rects):
            return False
        return all(math.hypot(x - dx, y - dy) >= clear + dr for dx, dy, dr in self.discs)

    def in_shadow(self, x: float, y: float, r: float) -> bool:
        """Whether a thing at (x, y) of radius ``r`` stands behind an occluder, seen from the start."""
        cx, cy, _ = self.support.camera
        for ox, oy, hw, *_ in self.occluders:
            if x > ox - r:
                at = cy + (y - cy) * (ox - cx) / (x - cx)
                if abs(at - oy) < hw + r * 2:
                    return True
        return False

    def spot(self, r: float, *, visible: bool = True) -> tuple[float, float]:
        """A free spot for a thing of radius ``r``; ``visible``: not behind an occluder."""
        x0, x1, y0, y1 = self.support.zone
        for _ in range(400):
            x, y = float(self.rng.uniform(x0, x1)), float(self.rng.uniform(y0, y1))
            if self.free(x, y, r) and not (visible and self.in_shadow(x, y, r)):
                return x, y
        raise Crowded("no free spot left on the support")

    def add(self, mjcf: str, spec: dict[str, object], disc: tuple[float, float, float] | None) -> str:
        self.parts.append(mjcf)
        self.objects.append(spec)
        if disc is not None:
            self.discs.append(disc)
        return str(spec["name"])

    def thing(
        self, shape: str, colour: str, size: float, at: tuple[float, float], base: float | None = None
    ) -> tuple[str, str]:
        """A free object of one of :data:`SHAPES`; returns its registry name and how an observer
        names it ("red cube")."""
        name = self.name()
        geom, half_height = shape_geom(shape, size, COLOURS[colour])
        z = (self.support.top if base is None else base) + half_height + 0.001
        body = f'<body name="{name}" pos="{at[0]:.4f} {at[1]:.4f} {z:.4f}"><freejoint/>{geom}</body>'
        spoken = f"{colour} {shape}"
        spec = {"name": name, "category": shape, "display_name": spoken, "graspable": True}
        self.add(body, spec, (at[0], at[1], size * 1.5) if base is None else None)
        return name, spoken

    def box(
        self,
        category: str,
        colour: str,
        half: tuple[float, float, float],
        at: tuple[float, float],
        base: float | None = None,
    ) -> tuple[str, str]:
        """A free box (a block, a pedestal, a stacked cube) standing at ``at``."""
        name = self.name()
        hx, hy, hz = half
        z = (self.support.top if base is None else base) + hz + 0.001
        body = (
            f'<body name="{name}" pos="{at[0]:.4f} {at[1]:.4f} {z:.4f}"><freejoint/>'
            f'<geom type="box" size="{hx:.4f} {hy:.4f} {hz:.4f}" rgba="{COLOURS[colour]}" mass=".2"/></body>'
        )
        spoken = f"{colour} {category}"
        spec = {"name": name, "category": category, "display_name": spoken, "graspable": True}
        self.add(body, spec, (at[0], at[1], math.hypot(hx, hy)) if base is None else None)
        return name, spoken

    def occluder(self, x: float, y: float, hw: float, height: float) -> tuple[str, str]:
        """A static occluder facing the camera (its kind drawn for the support)."""
        kinds = ("screen", "board") if self.support.word == "table" else ("low wall", "crate", "partition")
        kind = str(self.rng.choice(kinds))
        depth = 0.01 if kind in ("screen", "board", "partition") else float(self.rng.uniform(0.15, 0.3))
        rgba, colour = (GREY, "grey") if kind != "crate" else (WOOD, "wooden")
        name = self.name()
        top = self.support.top
        body = (
            f'<body name="{name}"><geom type="box" size="{depth:.3f} {hw:.3f} {height / 2:.4f}" '
            f'pos="{x:.4f} {y:.4f} {top + height / 2:.4f}" rgba="{rgba}"/></body>'
        )
        said = f"{colour} {kind}"
        self.add(body, {"name": name, "category": kind, "display_name": said}, None)
        self.rects.append((x - depth, x + depth, y - hw, y + hw))
        self.occluders.append((x + depth, y, hw, height, name, said))
        return name, said

    def behind(
        self, occluder: tuple[float, float, float, float], r: float, height: float
    ) -> tuple[float, float] | None:
        """A free spot behind ``occluder`` (x of its back face, y, half width, height) where a
        thing of radius ``r`` and ``height`` is out of the start view: in the occluder's shadow
        in width (by perspective) and in depth (below the sight line over its top)."""
        s = self.support
        cx, cy, cz = s.camera
        ox, oy, hw, occ_h = occluder
        eye, d = cz - s.top, ox - cx
        depth_max = 0.7 * d * (occ_h - height) / (eye - occ_h)  # 0.7: clear of the sight line
        if depth_max < r + 0.03 * s.scale:
            return None
        b = float(self.rng.uniform(r + 0.02 * s.scale, depth_max))
        x = ox + b
        room = 0.8 * hw - r * d / (x - cx)  # its whole width, projected onto the occluder, inside
        if room <= 0:
            return None
        at = float(self.rng.uniform(-room, room))  # where its sight line meets the occluder
        y = cy + (oy + at - cy) * (x - cx) / d
        return (x, y) if self.free(x, y, r) else None

    def hideout(self, r: float, height: float) -> tuple[str, str, tuple[float, float]]:
        """An occluder (one already there, or a new one) and a spot behind it out of the start
        view for a thing of radius ``r`` and ``height``."""
        s = self.support
        eye = s.camera[2] - s.top
        for _ in range(300):
            if self.occluders and self.rng.random() < 0.5:
                ox, oy, hw, occ_h, name, said = self.occluders[int(self.rng.integers(len(self.occluders)))]
                at = self.behind((ox, oy, hw, occ_h), r, height)
                if at is not None:
                    return name, said, at
                continue
            # wide enough to hide the thing with room to spare on either side
            hw = float(self.rng.uniform(max(0.1 * s.scale, 2.5 * r), max(0.2 * s.scale, 4 * r)))
            low, high = max(height * 1.6, 0.08 * s.scale), min(0.25 * s.scale, eye * 0.7)
            if low >= high:
                raise Crowded(f"nothing of height {height:.3f} can hide on this support")
            occ_h = float(self.rng.uniform(low, high))
            x0, x1, y0, y1 = s.zone
            ox, oy = float(self.rng.uniform(x0, x1)), float(self.rng.uniform(y0, y1))
            if not self.free(ox, oy, hw) or self.in_shadow(ox, oy, hw):
                continue
            at = self.behind((ox + 0.01, oy, hw, occ_h), r, height)  # the thinnest occluder's back
            if at is None:
                continue
            name, said = self.occluder(ox, oy, hw, occ_h)
            back = self.occluders[-1][0]
            if at[0] - r < back + 0.005:  # a crate is deeper than a screen: step back behind it
                at = (back + r + 0.01, at[1])
            return name, said, at
        raise Crowded("no hideout on this support")


@dataclass(frozen=True)
class Body:
    """What a relation's maker returns besides the scene."""

    question: str
    answer: object
    options: list[str]
    targets: list[str]


def _colours(rng: np.random.Generator, n: int) -> list[str]:
    return [str(c) for c in rng.choice(list(COLOURS), size=n, replace=False)]


def _wording(rng: np.random.Generator, relation: str) -> tuple[str, bool]:
    """A wording of ``relation``, and whether it is inverted (``!`` or ``~``)."""
    text = str(rng.choice(WORDINGS[relation]))
    return text.lstrip("!~"), text[0] in "!~"


def _yes_no(truth: bool, index: int) -> tuple[str, list[str]]:
    options = ["yes", "no"] if (index // 2) % 2 == 0 else ["no", "yes"]
    return ("yes" if truth else "no"), options


def _pair(answer: str, other: str, index: int) -> list[str]:
    """The two options, the answer's place alternating with the instance."""
    return [answer, other] if (index // 2) % 2 == 0 else [other, answer]


def _size(sc: Scene) -> float:
    return float(sc.rng.uniform(0.025, 0.04)) * sc.support.scale


def _count(sc: Scene, index: int) -> Body:
    rng = sc.rng
    colour, shape = _colours(rng, 1)[0], str(rng.choice(SHAPES))
    size = _size(sc)
    total = int(rng.integers(1, 6))
    hidden = min(total, int(rng.integers(0, 3)))
    half_h = shape_geom(shape, size, "1 1 1 1")[1]
    for _ in range(hidden):
        *_, at = sc.hideout(size * 1.5, 2 * half_h)
        sc.thing(shape, colour, size, at)
    for _ in range(total - hidden):
        sc.thing(shape, colour, size, sc.spot(size * 1.5))
    for _ in range(int(rng.integers(1, 5))):  # the same shape in another colour, or another shape
        other = _colours(rng, 2)
        c = other[0] if other[0] != colour else other[1]
        s = shape if rng.random() < 0.5 else str(rng.choice([x for x in SHAPES if x != shape]))
        c = colour if s != shape and rng.random() < 0.5 else c
        sc.thing(s, c, size, sc.spot(size * 1.5, visible=rng.random() < 0.7))
    text, _ = _wording(rng, "count")
    return Body(text.format(C=f"{colour} {shape}", S=sc.support.word), str(total), [], [])


def _contact(sc: Scene, index: int) -> Body:
    rng = sc.rng
    touching = index % 2 == 0
    size = _size(sc)
    shapes = [str(rng.choice(["cube", "cylinder"])) for _ in range(2)]
    gap = 0.0 if touching else float(rng.uniform(0.02, 0.06)) * sc.support.scale
    x, y = sc.spot(size * 3.5)
    angle = float(rng.integers(4)) * math.pi / 2  # face to face: a cube's faces are axis-aligned
    offset = (2 * size + gap) / 2
    dx, dy = offset * math.cos(angle), offset * math.sin(angle)
    ca, cb = _colours(rng, 2)
    sc.discs.append((x, y, size * 3.5))
    a, a_said = sc.thing(shapes[0], ca, size, (x - dx, y - dy), base=sc.support.top)
    b, b_said = sc.thing(shapes[1], cb, size, (x + dx, y + dy), base=sc.support.top)
    text, inverted = _wording(rng, "contact")
    answer, options = _yes_no(touching != inverted, index)
    return Body(text.format(A=a_said, B=b_said), answer, options, [a, b])


def _on(sc: Scene, index: int) -> Body:
    rng = sc.rng
    on = index % 2 == 0
    block_half = float(rng.uniform(0.05, 0.08)) * sc.support.scale
    height = float(rng.uniform(0.03, 0.07)) * sc.support.scale
    x, y = sc.spot(block_half * 2.3)
    toward = -1.0 if y > 0 else 1.0  # beside it on the side facing the support's middle
    cb, ca = _colours(rng, 2)
    b, b_said = sc.box("block", cb, (block_half, block_half, height), (x, y))
    size = block_half * float(rng.uniform(0.35, 0.55))
    shape = str(rng.choice(["cube", "cylinder"]))
    if on:
        a, a_said = sc.thing(shape, ca, size, (x, y), base=sc.support.top + 2 * height + 0.002)
    else:
        # beside it on the support: against its side (touching, not resting on it) or apart
        apart = 0.0 if rng.random() < 0.5 else float(rng.uniform(0.5, 1.5)) * size
        a, a_said = sc.thing(shape, ca, size, (x, y + toward * (block_half + size + apart)), base=sc.support.top)
    text, _ = _wording(rng, "on")
    answer, options = _yes_no(on, index)
    return Body(text.format(A=a_said, B=b_said), answer, options, [a, b])


def _inside(sc: Scene, index: int) -> Body:
    rng = sc.rng
    inside = index % 2 == 0
    s = sc.support.scale
    half = (float(rng.uniform(0.06, 0.09)) * s, float(rng.uniform(0.06, 0.09)) * s, float(rng.uniform(0.04, 0.06)) * s)
    x, y = sc.spot(max(half[:2]) * 2.5)
    toward = -1.0 if y > 0 else 1.0  # outside it on the side facing the support's middle
    cb, ca = _colours(rng, 2)
    box = sc.name()
    sc.add(
        open_box(box, (x, y, sc.support.top), half, COLOURS[cb], wall=0.008 * s, free=True),
        {"name": box, "category": "box", "display_name": f"{cb} box", "container": True},
        None,
    )
    size = min(half[:2]) * 0.45
    shape = str(rng.choice(["cube", "ball", "cylinder"]))
    if inside:
        a, a_said = sc.thing(shape, ca, size, (x, y), base=sc.support.top + 0.016 * s)
    else:
        a, a_said = sc.thing(shape, ca, size, (x, y + toward * (half[1] + size * 2.5)), base=sc.support.top)
    text, inverted = _wording(rng, "inside")
    answer, options = _yes_no(inside != inverted, index)
    return Body(text.format(A=a_said, B=f"{cb} box"), answer, options, [a, box])


def _nearer(sc: Scene, index: int) -> Body:
    rng = sc.rng
    size = _size(sc)
    shapes = [str(s) for s in rng.choice(SHAPES, size=3)]
    cols = _colours(rng, 3)
    r, r_said = sc.thing(shapes[0], cols[0], size, sc.spot(size * 1.5))
    rx, ry = sc.discs[-1][:2]
    while True:
        pa, pb = sc.spot(size * 1.5), sc.spot(size * 1.5)
        da, db = math.dist(pa, (rx, ry)), math.dist(pb, (rx, ry))
        if max(da, db) >= 1.4 * min(da, db):  # a difference an observer can tell, not a guess
            break
    a, a_said = sc.thing(shapes[1], cols[1], size, pa)
    b, b_said = sc.thing(shapes[2], cols[2], size, pb)
    text, far = _wording(rng, "nearer")
    near = a_said if da < db else b_said
    answer = (b_said if near == a_said else a_said) if far else near
    other = b_said if answer == a_said else a_said
    return Body(text.format(R=r_said, A=a_said, B=b_said), answer, _pair(answer, other, index), [r, a, b])


def _taller(sc: Scene, index: int) -> Body:
    rng = sc.rng
    s = sc.support.scale
    cols = _colours(rng, 2)
    short, tall = sorted(float(h) * s for h in rng.uniform(0.03, 0.12, size=2))
    tall = max(tall, short * 1.3)  # at least 30% taller: told apart at a glance, not guessed
    heights = (short, tall) if index % 2 == 0 else (tall, short)
    half = float(rng.uniform(0.02, 0.035)) * s
    (a, a_said), (b, b_said) = (
        sc.box("block", c, (half, half, h / 2), sc.spot(half * 2)) for c, h in zip(cols, heights, strict=True)
    )
    text, shorter = _wording(rng, "taller")
    answer = a_said if (heights[0] > heights[1]) != shorter else b_said
    other = b_said if answer == a_said else a_said
    return Body(text.format(A=a_said, B=b_said), answer, _pair(answer, other, index), [a, b])


def _higher(sc: Scene, index: int) -> Body:
    rng = sc.rng
    s = sc.support.scale
    cols = _colours(rng, 3)
    pedestal = float(rng.uniform(0.12, 0.16)) * s
    ped_half = 0.05 * s
    px, py = sc.spot(ped_half * 2)
    sc.box("pedestal", cols[2], (ped_half, ped_half, pedestal / 2), (px, py))
    # small enough that a block 1.3 times its height still tops out below the pedestal's top
    small = float(rng.uniform(0.015, 0.02)) * s
    shape = str(rng.choice(["cube", "cylinder"]))
    raised, raised_said = sc.thing(shape, cols[0], small, (px, py), base=sc.support.top + pedestal + 0.002)
    raised_height = 2 * shape_geom(shape, small, "1 1 1 1")[1]
    # the one on the support tops out below the raised one's base, so every reading of "higher"
    # agrees; in half the instances it is the taller of the two, so that height does not tell
    if index % 2 == 0:
        height = float(rng.uniform(1.3 * raised_height, 0.85 * pedestal))
    else:
        height = float(rng.uniform(0.5, 0.8)) * raised_height
    low, low_said = sc.box("block", cols[1], (0.025 * s, 0.025 * s, height / 2), sc.spot(0.04 * s))
    text, lower = _wording(rng, "higher")
    answer = low_said if lower else raised_said
    other = raised_said if answer == low_said else low_said
    question = text.format(A=raised_said, B=low_said, S=sc.support.word)
    return Body(question, answer, _pair(answer, other, index), [raised, low])


def _hidden(sc: Scene, index: int) -> Body:
    rng = sc.rng
    size = _size(sc)
    hidden_shape, decoy_shape = (str(x) for x in rng.choice(SHAPES, size=2, replace=False))
    half_h = shape_geom(hidden_shape, size, "1 1 1 1")[1]
    _, occ_said, at = sc.hideout(size * 1.5, 2 * half_h)
    ch, cd = _colours(rng, 2)
    hid, _ = sc.thing(hidden_shape, ch, size, at)
    sc.thing(decoy_shape, cd, size, sc.spot(size * 1.5))
    text, _ = _wording(rng, "hidden")
    options = _pair(hidden_shape, decoy_shape, index)
    return Body(text.format(O=occ_said, X=options[0], Y=options[1]), hidden_shape, options, [hid])


def _under(sc: Scene, index: int) -> Body:
    rng = sc.rng
    s = sc.support.scale
    hb = float(rng.uniform(0.12, 0.2)) * s
    hx, hy = float(rng.uniform(0.08, 0.12)) * s, float(rng.uniform(0.06, 0.1)) * s
    x, y = sc.spot(max(hx, hy) * 2.2)
    leg = 0.008 * s
    top = sc.support.top
    legs = "".join(
        f'<geom type="box" size="{leg:.4f} {leg:.4f} {hb / 2:.4f}" pos="{x + lx:.4f} {y + ly:.4f} {top + hb / 2:.4f}" rgba="{WOOD}"/>'
        for lx in (-hx + leg, hx - leg)
        for ly in (-hy + leg, hy - leg)
    )
    bench = sc.name()
    sc.add(
        f'<body name="{bench}"><geom type="box" size="{hx:.4f} {hy:.4f} {0.006 * s:.4f}" '
        f'pos="{x:.4f} {y:.4f} {top + hb + 0.006 * s:.4f}" rgba="{WOOD}"/>{legs}</body>',
        {"name": bench, "category": "bench", "display_name": "wooden bench"},
        None,
    )
    size = min(hb * 0.3, min(hx, hy) * 0.4)
    shapes = [str(x) for x in rng.choice(SHAPES, size=2, replace=False)]
    cols = _colours(rng, 2)
    under, under_said = sc.thing(shapes[0], cols[0], size, (x, y), base=top)
    sc.discs.append((x, y, max(hx, hy) * 1.6))
    beside, beside_said = sc.thing(shapes[1], cols[1], size, sc.spot(size * 1.5))
    text, _ = _wording(rng, "under")
    options = _pair(under_said, beside_said, index)
    return Body(text.format(B="wooden bench", X=options[0], Y=options[1]), under_said, options, [under, beside, bench])


def _stack(sc: Scene, index: int) -> Body:
    rng = sc.rng
    s = sc.support.scale
    halves = sorted((float(h) * s for h in rng.uniform(0.02, 0.045, size=3)), reverse=True)
    x, y = sc.spot(halves[0] * 2)
    cols = _colours(rng, 3)
    base = sc.support.top
    spoken = []
    for i, (c, h) in enumerate(zip(cols, halves, strict=True)):
        name, said = sc.box("cube", c, (h, h, h), (x, y), base=base if i else None)
        spoken.append((name, said))
        base += 2 * h + 0.001
    order = [said for _, said in spoken]
    text, top_down = _wording(rng, "stack")
    answer = order[::-1] if top_down else order
    options = [order[int(i)] for i in rng.permutation(3)]
    return Body(text, [answer], options, [n for n, _ in spoken])


MAKERS: dict[str, Callable[[Scene, int], Body]] = {
    "count": _count,
    "contact": _contact,
    "on": _on,
    "inside": _inside,
    "nearer": _nearer,
    "taller": _taller,
    "higher": _higher,
    "hidden": _hidden,
    "under": _under,
    "stack": _stack,
}


def instance(seed: int, index: int, layout: Layout | None = None) -> TaskRecord:
    """Instance ``index`` of the draw ``seed``: relation ``RELATIONS[index % 10]``, on a table or
    in a room as the seed draws (or on ``layout``'s support: a benchmark's fixed scene size);
    the same record, byte for byte, for the same arguments."""
    relation = RELATIONS[index % len(RELATIONS)]
    for attempt in range(ATTEMPTS):
        rng = np.random.default_rng([seed, index, attempt])
        drawn = _table if rng.random() < 0.5 else _room
        support, base = (layout or drawn)(rng)
        sc = Scene(support, rng)
        try:
            body = MAKERS[relation](sc, index // len(RELATIONS))
            break
        except Crowded:
            continue  # a support too small for this layout: draw the scene again
    else:
        raise RuntimeError(f"zoo {seed} #{index}: no layout of {relation} fits in {ATTEMPTS} draws")
    x, y, z = support.camera
    centre = (support.zone[0] + support.zone[1]) / 2
    pitch = -math.degrees(math.atan2(z - support.top, centre - x))
    objects = list(sc.objects)
    if support.word == "table":
        objects.append({"name": "table", "category": "table"})
    raw = {
        "id": f"zoo-{seed}-{index:03d}-{relation}",
        "big_task": "Zoo",
        "small_task": f"zoo {relation}",
        "runner_task": relation,
        "scene": "zoo",
        "room": support.word,
        "question": body.question,
        "answer": body.answer,
        "answer_type": {"integer": "count", "sequence": "sequence"}.get(FORMS[relation], "choice"),
        "options": body.options,
        "metadata": {
            "generator": "zoo",
            "seed": seed,
            "mujoco": {
                "mjcf": mjcf_document(f"zoo_{index}", "", base + "".join(sc.parts)),
                "objects": objects,
                "actions": ["camera"],
                "targets": body.targets,
                "camera": {"pos": [round(x, 4), y, round(z, 4)], "yaw": 0.0, "pitch": round(pitch, 2)},
                "camera_bounds": [[round(v, 4) for v in support.bounds[0]], [round(v, 4) for v in support.bounds[1]]],
            },
        },
    }
    return TaskRecord.from_record(raw, where=f"zoo {seed} #{index}")


def draw(n: int, seed: int) -> list[TaskRecord]:
    """``n`` instances of the draw ``seed``, every relation in turn."""
    return [instance(seed, i) for i in range(n)]


if __name__ == "__main__":
    count, drawn_seed = int(sys.argv[1]), int(sys.argv[2])
    for record in draw(count, drawn_seed):
        print(record.model_dump_json())
