"""Question kinds: the one place that reads a question's wording to decide how to answer it."""

from __future__ import annotations

from enum import Enum

from pw_ray.agents.base import Question
from pw_ray.tasks.answers import normalize


class QuestionKind(str, Enum):
    """What a question asks for, and so what has to be measured."""

    COUNT = "count"
    ORDER = "order"
    """A sequence of the options (e.g. a stacking order, bottom to top)."""
    CONTACT = "contact"
    DISTANCE = "distance"
    HEIGHT = "height"
    CONTAINMENT = "containment"
    SLIDING = "sliding"
    IDENTIFY = "identify"
    """Which option an object described by the question is (e.g. the occluded one)."""


DISTANCE_WORDS = frozenset({"closer", "closest", "nearer", "nearest", "farther", "farthest", "further", "furthest"})
HEIGHT_WORDS = frozenset({"taller", "tallest", "shorter", "shortest", "higher", "highest", "lower", "lowest"})
SLIDING_WORDS = frozenset({"slide", "slides", "sliding", "roll", "rolls", "rolling", "slip", "slips"})
CONTACT_WORDS = frozenset({"touch", "touching", "touches", "contact"})
FIT_WORDS = frozenset({"fit", "fits"})


def words(text: str) -> list[str]:
    return normalize(text).split()


def classify(question: Question) -> QuestionKind:
    """The kind of ``question`` from its answer type, options and wording."""
    text = set(words(question.text))
    options = question.option_texts
    if question.answer_type == "count" or (options and all(o.strip().isdigit() for o in options)):
        return QuestionKind.COUNT
    if question.answer_type == "sequence":
        return QuestionKind.ORDER
    if {normalize(o) for o in options} == {"yes", "no"} and CONTACT_WORDS & text:
        return QuestionKind.CONTACT
    if DISTANCE_WORDS & text:
        return QuestionKind.DISTANCE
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
    QuestionKind.DISTANCE: 1,
    QuestionKind.CONTAINMENT: 1,
    QuestionKind.HEIGHT: 0,
    QuestionKind.ORDER: 0,
}


def needs_interaction(kind: QuestionKind) -> bool:
    """Kinds whose deciding evidence only an action on the objects shows."""
    return kind is QuestionKind.SLIDING
