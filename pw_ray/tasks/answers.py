"""Valid(ŷ; q): map a free-text answer into the task's answer space, deterministically.

:func:`parse_answer` returns the normalized answer (an option as the task spells it, a count as
decimal text, a sequence as a bottom-to-top tuple, a multi-part answer as a dict), or ``None``
when the text is invalid: an abstention, no option or several, a count out of range. It never
raises on arbitrary text and never calls a model. The rules, in the order they apply, are in
docs/tasks.md ("Answers").
"""

from __future__ import annotations

import json
import re
from collections.abc import Mapping, Sequence
from typing import Any

from pw_ray.tasks.records import TaskRecord

Answer = str | tuple[str, ...] | dict[str, str]

#: Matched in normalized text, where "can't" reads "can t" and "don't" reads "don t".
_ABSTAIN = re.compile(
    r"\b(unknown|not sure|unsure|uncertain|not certain|undetermined|unclear|indeterminate|no idea|"
    r"(?:can ?not|can ?t|cannot|could ?not|couldn ?t|unable to|impossible to|hard to|difficult to) "
    r"(?:be )?(?:determined?|tell|say|know|see|answer|decide|be sure)|"
    r"(?:don ?t|do not|doesn ?t|does not) know|insufficient|not enough information|"
    r"none of the (?:above|options)|n a)\b"
)
#: Words that never name an option on their own (an option's unique words minus these).
_STOP_WORDS = frozenset(
    ["a", "an", "the", "of", "on", "in", "at", "to", "with", "and", "or", "is", "it", "one", "its", "this", "that"]
)
_NUMBER_WORDS = {
    w: i
    for i, w in enumerate(
        [
            "zero",
            "one",
            "two",
            "three",
            "four",
            "five",
            "six",
            "seven",
            "eight",
            "nine",
            "ten",
            "eleven",
            "twelve",
            "thirteen",
            "fourteen",
            "fifteen",
            "sixteen",
            "seventeen",
            "eighteen",
            "nineteen",
            "twenty",
        ]
    )
}
_NUMBER_WORDS.update({"none": 0, "no": 0, "a single": 1, "single": 1, "a pair of": 2, "a couple of": 2})
_REVERSED = re.compile(r"\b(top (?:to|down to) (?:the )?bottom|top down|from the top)\b")
_LABEL_EXPLICIT = re.compile(r"(?:\boption|\banswer(?: is)?|\bchoice|\bletter)\s*[:=]?\s*\(?([a-z])\)?(?![a-z])", re.I)
_LABEL_BARE = re.compile(r"(?<![A-Za-z'])\(?([A-Z])\)?(?![A-Za-z'])")
_COUNT_MAX = 1000


def normalize(text: str) -> str:
    """Lower case, ``_``/``-`` as spaces, punctuation dropped, whitespace collapsed."""
    text = text.lower().replace("_", " ").replace("-", " ").replace("/", " ")
    text = re.sub(r"[^\w\s]", " ", text)
    return " ".join(text.split())


def is_abstention(text: str) -> bool:
    n = normalize(text)
    return not n or bool(_ABSTAIN.search(n))


def parse_answer(task: TaskRecord, text: Any) -> Answer | None:
    """The normalized answer for ``task``, or ``None`` when ``text`` is not a valid answer."""
    if not isinstance(text, str):
        text = "" if text is None else json.dumps(text) if isinstance(text, (list, dict)) else str(text)
    try:
        return _dispatch(task, text)
    except RecursionError:  # pathological nesting in embedded JSON
        return None


def _dispatch(task: TaskRecord, text: str) -> Answer | None:
    options = task.options
    if isinstance(options, Mapping) and options and all(isinstance(v, list) for v in options.values()):
        return _parse_parts({str(k): [str(x) for x in v] for k, v in options.items()}, text)
    labels, values = _labelled(options)
    if task.answer_type == "sequence":
        return _parse_sequence(values, text)
    if task.answer_type == "count" or (values and all(_as_int(v) is not None for v in values)):
        return _parse_count(labels, values, text)
    if task.answer_type == "yesno" or (values and {normalize(v) for v in values} <= {"yes", "no"}):
        return _parse_yesno(values, text)
    return _parse_choice(labels, values, text)


def _labelled(options: Any) -> tuple[list[str], list[str]]:
    if isinstance(options, Mapping):
        return [str(k) for k in options], [str(v) for v in options.values()]
    if isinstance(options, Sequence) and not isinstance(options, str):
        values = [str(v) for v in options]
        return [chr(ord("A") + i) for i in range(len(values))], values
    return [], []


def _as_int(value: str) -> int | None:
    v = value.strip()
    return int(v) if re.fullmatch(r"-?\d+", v) else None


def _label(labels: list[str], values: list[str], text: str) -> str | None:
    """An option picked by its label: ``B``, ``(B)``, ``option b``, ``answer: B``."""
    upper = {lab.upper(): val for lab, val in zip(labels, values, strict=True) if len(lab) == 1}
    if not upper:
        return None
    found = {m.group(1).upper() for m in _LABEL_EXPLICIT.finditer(text)}
    if not found:
        stripped = text.strip().strip(".:)(*\"'")
        if len(stripped) == 1:
            found = {stripped.upper()}
        else:
            found = {m.group(1) for m in _LABEL_BARE.finditer(text) if m.group(1) != "I"}
    picked = {upper[f] for f in found if f in upper}
    return picked.pop() if len(picked) == 1 else None


def _occurrences(values: Sequence[str], n: str, aliases: bool = False) -> list[tuple[int, int, str]]:
    """Non-overlapping (start, end, option) matches in normalized text, longest names first.

    With ``aliases``, an option is also named by the words that are its alone (see :func:`_unique_words`).
    """
    names = [(normalize(v), v) for v in set(values)]
    if aliases:
        names += [(" ".join(words), v) for v, words in _unique_words(values).items() if words]
    spans: list[tuple[int, int, str]] = []
    for key, value in sorted(names, key=lambda kv: (-len(kv[0]), kv[0])):
        if not key:
            continue
        for m in re.finditer(rf"(?<!\w){re.escape(key)}(?!\w)", n):
            if all(m.end() <= s or m.start() >= e for s, e, _ in spans):
                spans.append((m.start(), m.end(), value))
    return sorted(spans)


def _unique_words(values: Sequence[str]) -> dict[str, list[str]]:
    """Each option's words that no other option has (stop words left out), in its own order."""
    words = {v: normalize(v).split() for v in values}
    unique: dict[str, list[str]] = {}
    for v, ws in words.items():
        others = {w for u, us in words.items() if u != v for w in us}
        unique[v] = [w for w in ws if w not in others and w not in _STOP_WORDS]
    return unique


def _parse_choice(labels: list[str], values: list[str], text: str) -> str | None:
    n = normalize(text)
    exact = [v for v in values if normalize(v) == n]
    if exact:
        return exact[0]
    if is_abstention(text):
        return None
    matched = {v for _, _, v in _occurrences(values, n)} | _named_by_distinct_words(values, n)
    if len(matched) == 1:
        return matched.pop()
    if matched:
        return None  # names two options: ambiguous
    return _label(labels, values, text)


def _named_by_distinct_words(values: list[str], n: str) -> set[str]:
    """Options named by a word that is theirs alone ("the medium one", "large or small box")."""
    present = set(n.split())
    return {v for v, words in _unique_words(values).items() if present & set(words)}


def _parse_yesno(values: list[str], text: str) -> str | None:
    n = normalize(text)
    if is_abstention(text):
        return None
    words = set(n.split())
    yes = bool(words & {"yes", "yeah", "yep", "true", "correct", "affirmative"})
    no = bool(words & {"no", "nope", "false", "incorrect", "negative"})
    if yes == no:
        return None
    want = "yes" if yes else "no"
    for v in values:
        if normalize(v) == want:
            return v
    return want


def _parse_count(labels: list[str], values: list[str], text: str) -> str | None:
    n = normalize(text)
    if not n or _ABSTAIN.search(n):
        return None
    # a decimal (3.5, 1,000) is no count; a full stop or comma after a number is punctuation
    numbers = {int(m) for m in re.findall(r"(?<![\w.])(?<!\d,)\d+(?!\w|[.,]\d)", text)}
    for phrase, value in _NUMBER_WORDS.items():
        if re.search(rf"(?<!\w){phrase}(?!\w)", n) and not (phrase == "no" and numbers):
            numbers.add(value)
    if not numbers and values:
        picked = _as_int(_label(labels, values, text) or "")  # options that are no numbers pick none
        if picked is not None:
            numbers = {picked}
    if len(numbers) != 1:
        return None
    (value,) = numbers
    allowed = [_as_int(v) for v in values]
    if values and value not in allowed:
        return None
    if not 0 <= value <= _COUNT_MAX:
        return None
    return str(value)


def _parse_sequence(values: list[str], text: str) -> tuple[str, ...] | None:
    if not values or is_abstention(text):
        return None
    embedded = _embedded_json(text, "[", "]")
    if isinstance(embedded, list) and embedded and all(isinstance(x, str) for x in embedded):
        text_for_order = " , ".join(embedded)
    else:
        text_for_order = text
    n = normalize(text_for_order)
    order = [v for _, _, v in _occurrences(values, n, aliases=True)]
    if sorted(order) != sorted(values):
        return None
    if _REVERSED.search(normalize(text)):
        order.reverse()
    return tuple(order)


def _parse_parts(parts: dict[str, list[str]], text: str) -> dict[str, str] | None:
    if is_abstention(text):
        return None
    embedded = _embedded_json(text, "{", "}")
    result: dict[str, str] = {}
    if isinstance(embedded, dict):
        for key, value in embedded.items():
            part = _part_key(str(key), parts)
            if part is not None and isinstance(value, str):
                picked = _parse_choice([], parts[part], value)
                if picked is not None:
                    result[part] = picked
    else:
        # "A: right, C: left" -- each part's text runs to the next part label
        keys = "|".join(re.escape(k) for k in parts)
        pieces = re.split(rf"(?:^|[\s,;(])(?:answer[_ ])?({keys})\s*[:=)\-]", text, flags=re.I)
        for key, chunk in zip(pieces[1::2], pieces[2::2], strict=False):
            part = _part_key(key, parts)
            if part is not None and part not in result:
                picked = _parse_choice([], parts[part], chunk)
                if picked is not None:
                    result[part] = picked
    return result if set(result) == set(parts) else None


def _part_key(key: str, parts: Mapping[str, list[str]]) -> str | None:
    k = key.strip()
    if k.lower().startswith("answer_"):
        k = k[len("answer_") :]
    for part in parts:
        if part.lower() == k.lower():
            return part
    return None


def _embedded_json(text: str, open_: str, close: str) -> Any:
    start, end = text.find(open_), text.rfind(close)
    if start < 0 or end <= start:
        return None
    try:
        return json.loads(text[start : end + 1])
    except (json.JSONDecodeError, ValueError):
        return None


def truth(task: TaskRecord) -> set[Any]:
    """The set of normalized answers that count as correct for ``task``."""
    answer = task.answer
    if answer is None:
        return set()
    if task.answer_type == "sequence":
        seqs = answer if isinstance(answer, list) and answer and isinstance(answer[0], list) else [answer]
        return {tuple(str(x) for x in s) for s in seqs if isinstance(s, list)}
    if isinstance(answer, dict):
        parsed = parse_answer(task, json.dumps(answer))
        return {json.dumps(parsed, sort_keys=True)} if parsed is not None else set()
    parsed = parse_answer(task, str(answer))
    return {parsed} if parsed is not None else set()


def score(task: TaskRecord, answer: Answer | None) -> bool:
    """Whether a normalized answer (from :func:`parse_answer`) is correct."""
    if answer is None:
        return False
    key: Any = json.dumps(answer, sort_keys=True) if isinstance(answer, dict) else answer
    return key in truth(task)
