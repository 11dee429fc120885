"""Question kinds, and every word of a question's wording the offline agents act on.

:func:`classify` reads which kind a question is; the word sets below also say what turns a kind
(farther or nearer, shorter or taller, the relation an ``identify`` question describes, the
phrase a count counts), and the handlers read them from here. Which *objects* a question names
is not wording: ``scene.py`` matches names against what was seen.
"""

from __future__ import annotations

from collections.abc import Sequence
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


FAR_WORDS = frozenset({"farther", "farthest", "further", "furthest"})
"""A distance question asks for the farthest option when it says one of these, else the nearest."""
DISTANCE_WORDS = frozenset({"closer", "closest", "nearer", "nearest"}) | FAR_WORDS
LOW_WORDS = frozenset({"shorter", "shortest", "lower", "lowest"})
"""A height question asks for the shortest option when it says one of these, else the tallest."""
HEIGHT_WORDS = frozenset({"taller", "tallest", "higher", "highest"}) | LOW_WORDS
SLIDING_WORDS = frozenset({"slide", "slides", "sliding", "roll", "rolls", "rolling", "slip", "slips"})
CONTACT_WORDS = frozenset({"touch", "touching", "touches", "contact"})
FIT_WORDS = frozenset({"fit", "fits"})

#: The relations an ``identify`` question describes its object by (hidden behind X, inside X, on
#: X, holding X); the objects named after the first of them are its references.
HIDDEN_WORDS = frozenset({"hidden", "behind", "occluded", "obscured", "concealed", "covered"})
INSIDE_WORDS = frozenset({"inside", "in", "within", "contained"})
ON_WORDS = frozenset({"on", "atop", "onto"})
HOLD_WORDS = frozenset({"hold", "holds", "holding", "contain", "contains", "containing"})
RELATION_WORDS = HIDDEN_WORDS | INSIDE_WORDS | ON_WORDS | HOLD_WORDS

#: Words that end the phrase a count question counts ("how many red cubes are on the table").
COUNT_END = frozenset(
    {"are", "is", "can", "do", "does", "did", "in", "on", "there", "inside", "under", "behind", "at", "near", "of"}
)


def words(text: str) -> list[str]:
    return normalize(text).split()


def counted_phrase(words: Sequence[str]) -> list[str]:
    """The words after ``many`` up to the first of :data:`COUNT_END` (``[]`` without ``many``)."""
    if "many" not in words:
        return []
    out = []
    for w in words[list(words).index("many") + 1 :]:
        if w in COUNT_END:
            break
        out.append(w)
    return out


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
