"""Question kinds, and every word of a question's wording the offline agents act on.

:func:`classify` reads which kind a question is; the word sets below also say what turns a kind
(farther or nearer, shorter or taller, the relation an ``identify`` question describes, the
phrase a count counts), and the handlers read them from here. Which *objects* a question names
is not wording: ``scene.py`` matches names against what was seen.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from enum import Enum

from pw_ray.agents.base import Question
from pw_ray.tasks.answers import normalize


class QuestionKind(str, Enum):
    """What a question asks for, and so what has to be measured."""

    COUNT = "count"
    ORDER = "order"
    """A sequence of the options to build (the most stable stacking order, bottom to top)."""
    ARRANGEMENT = "arrangement"
    """A sequence of the options as they stand (a stack's items, bottom to top or top down)."""
    CONTACT = "contact"
    RELATION = "relation"
    """Yes or no: does a spatial relation (:class:`Relation`) hold between two named objects."""
    DISTANCE = "distance"
    HEIGHT = "height"
    """Which option is taller or shorter: its own height, top above the surface it stands on."""
    ELEVATION = "elevation"
    """Which option is higher up or lower: where it stands, not how tall it is."""
    CONTAINMENT = "containment"
    SLIDING = "sliding"
    IDENTIFY = "identify"
    UNMEASURED = "unmeasured"
    """A yes or no question about a relation the offline agents have no measure for (say "to the
    left of"): they abstain and say which, rather than read it as something else."""
    """Which option an object described by the question is (e.g. the occluded one)."""


FAR_WORDS = frozenset({"farther", "farthest", "further", "furthest"})
"""A distance question asks for the farthest option when it says one of these (or a greater
distance: :data:`MORE_WORDS` with ``distance``), else the nearest."""
DISTANCE_WORDS = frozenset({"closer", "closest", "nearer", "nearest", "distance", "distant"}) | FAR_WORDS
MORE_WORDS = frozenset({"greater", "larger", "more", "longer", "bigger"})
LESS_WORDS = frozenset({"smaller", "lesser", "less", "least", "shorter"})
LOW_WORDS = frozenset({"shorter", "shortest", "lower", "lowest"})
"""A height or elevation question asks for the lowest option when it says one of these (or a
smaller height: :data:`LESS_WORDS` with ``height``), else the highest."""
HEIGHT_WORDS = frozenset({"taller", "tallest", "shorter", "shortest", "height"})
#: "higher" and "lower" ask where a thing is, not how tall it is: a small cube on a pedestal is
#: higher up than a tall block on the floor
ELEVATION_WORDS = frozenset({"higher", "highest", "lower", "lowest", "raised", "elevated"})
SLIDING_WORDS = frozenset({"slide", "slides", "sliding", "roll", "rolls", "rolling", "slip", "slips"})
CONTACT_WORDS = frozenset({"touch", "touching", "touches", "contact"})
#: A contact question asked the other way round: yes means the two do not touch.
GAP_WORDS = frozenset({"gap", "apart", "separated"})
FIT_WORDS = frozenset({"fit", "fits"})

#: The relations an ``identify`` question describes its object by (hidden behind X, inside X, on
#: X, holding X); the objects named after the first of them are its references.
HIDDEN_WORDS = frozenset({"hidden", "behind", "occluded", "obscured", "concealed", "covered"})
INSIDE_WORDS = frozenset({"inside", "in", "within", "contained"})
ON_WORDS = frozenset({"on", "atop", "onto"})
HOLD_WORDS = frozenset({"hold", "holds", "holding", "contain", "contains", "containing"})
UNDER_WORDS = frozenset({"under", "beneath", "below", "underneath"})
RELATION_WORDS = HIDDEN_WORDS | INSIDE_WORDS | ON_WORDS | HOLD_WORDS | UNDER_WORDS


class Relation(str, Enum):
    """What a yes/no :attr:`QuestionKind.RELATION` question asks of its two objects."""

    ON = "on"
    """The first rests on the second (the surface it stands on is the second's)."""
    INSIDE = "inside"
    UNDER = "under"


@dataclass(frozen=True)
class Reading:
    """How a relation question reads: the relation, in which order it names its two objects,
    and whether yes means that the relation does not hold."""

    relation: Relation
    ground_first: bool = False
    """The object related to is named first ("does the box contain the ball")."""
    negated: bool = False
    """Yes means the relation does not hold ("is the ball outside the box")."""


#: The relation phrases, longest first where one begins another: each is (words, reading).
RELATION_PHRASES: tuple[tuple[tuple[str, ...], Reading], ...] = (
    (("hold", "up"), Reading(Relation.ON, ground_first=True)),
    (("holds", "up"), Reading(Relation.ON, ground_first=True)),
    (("supported", "by"), Reading(Relation.ON)),
    (("support",), Reading(Relation.ON, ground_first=True)),
    (("supports",), Reading(Relation.ON, ground_first=True)),
    (("on", "top", "of"), Reading(Relation.ON)),
    *(((w,), Reading(Relation.ON)) for w in sorted(ON_WORDS)),
    (("outside",), Reading(Relation.INSIDE, negated=True)),
    *(((w,), Reading(Relation.INSIDE, ground_first=True)) for w in sorted(HOLD_WORDS)),
    *(((w,), Reading(Relation.INSIDE)) for w in sorted(INSIDE_WORDS)),
    *(((w,), Reading(Relation.UNDER)) for w in sorted(UNDER_WORDS)),
)

#: Words that end the phrase a count question counts ("how many red cubes are on the table").
COUNT_END = frozenset(
    {"are", "is", "can", "do", "does", "did", "in", "on", "there", "inside", "under", "behind", "at", "near", "of"}
)


def words(text: str) -> list[str]:
    return normalize(text).split()


#: What a count question's counted phrase follows: "how many X", else "count (the) X" or
#: "the number of (the) X".
COUNT_LEADS = (("many",), ("count", "the"), ("count",), ("number", "of", "the"), ("number", "of"))


def counted_phrase(words: Sequence[str]) -> list[str]:
    """The words after the first of :data:`COUNT_LEADS` up to the first of :data:`COUNT_END`
    (``[]`` when no lead is there)."""
    words = list(words)
    start = None
    for lead in COUNT_LEADS:
        n = len(lead)
        at = next((i + n for i in range(len(words) - n + 1) if tuple(words[i : i + n]) == lead), None)
        if at is not None:
            start = at
            break
    if start is None:
        return []
    out = []
    for w in words[start:]:
        if w in COUNT_END:
            break
        out.append(w)
    return out


def asks_far(question: Question) -> bool:
    """Whether a distance question asks for the farthest option ("farther", "a greater distance")."""
    text = set(words(question.text))
    return bool(FAR_WORDS & text or ({"distance", "distant"} & text and MORE_WORDS & text))


def asks_low(question: Question) -> bool:
    """Whether a height or elevation question asks for the lowest option ("shorter", "lower",
    "the smaller height")."""
    text = set(words(question.text))
    return bool(LOW_WORDS & text or ("height" in text and LESS_WORDS & text))


#: Words that make a sequence question a plan ("how should you stack them", "the most stable
#: stack") rather than a description of how the items stand ("in what order are they stacked").
PLAN_WORDS = frozenset({"should", "would", "could", "best", "stable", "stably", "stability", "make", "build"})


def asks_top_first(question: Question) -> bool:
    """Whether a sequence is asked from the top ("from top to bottom", "from the top down"): the
    text says "top" before it says "bottom" (from the bottom up is the convention otherwise)."""
    text = words(question.text)
    top = text.index("top") if "top" in text else None
    bottom = text.index("bottom") if "bottom" in text else None
    return top is not None and (bottom is None or top < bottom)


def is_yes_no(question: Question) -> bool:
    return {normalize(o) for o in question.option_texts} == {"yes", "no"}


def gap_question(question: Question) -> bool:
    """Whether a contact question asks for a gap (yes: they do not touch)."""
    return bool(GAP_WORDS & set(words(question.text))) and not CONTACT_WORDS & set(words(question.text))


def reading(question: Question) -> Reading | None:
    """The relation a yes/no question asks about: the first relation phrase of its text."""
    text = words(question.text)
    for i in range(len(text)):
        for phrase, read in RELATION_PHRASES:
            if tuple(text[i : i + len(phrase)]) == phrase:
                return read
    return None


def classify(question: Question) -> QuestionKind:
    """The kind of ``question`` from its answer form (answer type and options) first, then its
    wording."""
    text = set(words(question.text))
    options = question.option_texts
    if question.answer_type == "count" or (options and all(o.strip().isdigit() for o in options)):
        return QuestionKind.COUNT
    if question.answer_type == "sequence":
        # a modal or a goal asks what to do with the items; otherwise the question asks how they are
        return QuestionKind.ORDER if PLAN_WORDS & text else QuestionKind.ARRANGEMENT
    if is_yes_no(question) and (CONTACT_WORDS | GAP_WORDS) & text:
        return QuestionKind.CONTACT
    if is_yes_no(question) and not SLIDING_WORDS & text:
        return QuestionKind.RELATION if reading(question) is not None else QuestionKind.UNMEASURED
    if DISTANCE_WORDS & text:
        return QuestionKind.DISTANCE
    if ELEVATION_WORDS & text:
        return QuestionKind.ELEVATION
    if HEIGHT_WORDS & text:
        return QuestionKind.HEIGHT
    if SLIDING_WORDS & text:
        return QuestionKind.SLIDING
    if FIT_WORDS & text:
        return QuestionKind.CONTAINMENT
    return QuestionKind.IDENTIFY


#: Kinds answered by measuring the objects the question names (sizes, gaps, positions): once all
#: of them have been seen, nothing else that may stand unseen changes the answer. With how many
#: of them the question's text names besides its options ("are A and B touching", "closer to R",
#: "does X fit inside", "which is taller: A or B", "stack A, B and C").
MEASURED_NAMES = {
    QuestionKind.CONTACT: 2,
    QuestionKind.RELATION: 2,
    QuestionKind.DISTANCE: 1,
    QuestionKind.CONTAINMENT: 1,
    QuestionKind.HEIGHT: 0,
    QuestionKind.ELEVATION: 0,
    QuestionKind.ORDER: 0,
    QuestionKind.ARRANGEMENT: 0,
}
#: Kinds whose two objects are named in the text and whose options are yes and no.
PAIR_KINDS = frozenset({QuestionKind.CONTACT, QuestionKind.RELATION})


def needs_interaction(kind: QuestionKind) -> bool:
    """Kinds whose deciding evidence only an action on the objects shows."""
    return kind is QuestionKind.SLIDING
