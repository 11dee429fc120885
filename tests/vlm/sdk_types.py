"""Request bodies checked against the providers' own SDK request types, recursively.

The official SDKs (``openai``, ``anthropic``; pinned in pyproject's test extras) publish every
request as a ``TypedDict``: ``CompletionCreateParamsNonStreaming`` and
``MessageCreateParamsNonStreaming``. :func:`problems` walks a JSON body against such a type and
lists every departure: a key the type does not declare, a required key missing, a value of the
wrong type, a string outside a ``Literal``. Those types are the rulebook; the loopback server
(tests/vlm/server.py) adds the rules the types cannot express (ranges, image limits, per-model
options) from the providers' documentation.
"""

from __future__ import annotations

import collections.abc
import types
import typing
from typing import Any

import typing_extensions
from anthropic.types.message_create_params import MessageCreateParamsNonStreaming
from openai.types.chat.completion_create_params import CompletionCreateParamsNonStreaming

#: The SDK type of each API's request body.
REQUEST_TYPES: dict[str, Any] = {
    "openai": CompletionCreateParamsNonStreaming,
    "anthropic": MessageCreateParamsNonStreaming,
}
#: Fields the SDK still declares but documents as deprecated for a service: api.openai.com's
#: ``max_tokens`` ("now deprecated in favor of max_completion_tokens, and is not compatible with
#: o-series models", the field's docstring). The other OpenAI-compatible services document it.
DEPRECATED: dict[str, frozenset[str]] = {"openai": frozenset({"max_tokens"})}

_WRAPPERS = {typing.Annotated, typing_extensions.Annotated, typing_extensions.Required, typing_extensions.NotRequired}
_WRAPPERS |= {getattr(typing, name) for name in ("Required", "NotRequired") if hasattr(typing, name)}
_UNIONS = (typing.Union, types.UnionType)
_LITERALS = (typing.Literal, typing_extensions.Literal)


def problems(body: Any, dialect: str, extra: collections.abc.Collection[str] = ()) -> list[str]:
    """Every way ``body`` departs from the SDK request type of ``dialect``'s API (``[]``: it conforms).

    ``extra``: top-level keys the provider documents beyond the SDK (vLLM's sampling fields,
    GLM's ``thinking``); they are the SDK's ``extra_body`` and are left to the server's rules.
    """
    if not isinstance(body, dict):
        return [f"<body>: expected an object, got {type(body).__name__}"]
    api = "anthropic" if dialect == "anthropic" else "openai"
    found = [
        f"{key}: deprecated for {dialect} by the SDK" for key in sorted(DEPRECATED.get(dialect, set()) & set(body))
    ]
    return found + _check({k: v for k, v in body.items() if k not in extra}, REQUEST_TYPES[api], "")


def _is_typeddict(tp: Any) -> bool:
    return (
        isinstance(tp, type)
        and issubclass(tp, dict)
        and hasattr(tp, "__annotations__")
        and hasattr(tp, "__required_keys__")
    )


def _check(value: Any, tp: Any, path: str) -> list[str]:
    where = path or "<body>"
    origin = typing.get_origin(tp)
    if origin in _WRAPPERS:
        return _check(value, typing.get_args(tp)[0], path)
    if tp is Any or tp is object:
        return []
    if tp is None or tp is type(None):
        return [] if value is None else [f"{where}: expected null, got {value!r:.60}"]
    if origin in _UNIONS:
        return _union(value, typing.get_args(tp), path)
    if origin in _LITERALS:
        allowed = typing.get_args(tp)
        ok = any(value == a and type(value) is type(a) for a in allowed)  # True is not 1 here
        return [] if ok else [f"{where}: {value!r:.60} is not one of {list(allowed)}"]
    if _is_typeddict(tp):
        return _typeddict(value, tp, path)
    if tp is str:
        return [] if isinstance(value, str) else [f"{where}: expected a string, got {type(value).__name__}"]
    if tp is bool:
        return [] if isinstance(value, bool) else [f"{where}: expected a boolean, got {type(value).__name__}"]
    if tp is int:
        ok = isinstance(value, int) and not isinstance(value, bool)
        return [] if ok else [f"{where}: expected an integer, got {value!r:.60}"]
    if tp is float:
        ok = isinstance(value, (int, float)) and not isinstance(value, bool)
        return [] if ok else [f"{where}: expected a number, got {value!r:.60}"]
    container = origin or tp
    if isinstance(container, type) and issubclass(container, collections.abc.Mapping):
        if not isinstance(value, dict):
            return [f"{where}: expected an object, got {type(value).__name__}"]
        args = typing.get_args(tp)
        item = args[1] if len(args) == 2 else Any
        return [p for k, v in value.items() for p in _check(v, item, _join(path, str(k)))]
    if isinstance(container, type) and issubclass(container, collections.abc.Iterable):
        # Iterable / List / Sequence / the SDKs' SequenceNotStr: a JSON array
        if not isinstance(value, list):
            return [f"{where}: expected an array, got {type(value).__name__}"]
        args = typing.get_args(tp)
        item = args[0] if args else Any
        return [p for i, v in enumerate(value) for p in _check(v, item, f"{path}[{i}]")]
    raise TypeError(f"{where}: the checker does not know the SDK type {tp!r}")


def _typeddict(value: Any, tp: Any, path: str) -> list[str]:
    where = path or "<body>"
    if not isinstance(value, dict):
        return [f"{where}: expected an object ({tp.__name__}), got {type(value).__name__}"]
    hints = typing_extensions.get_type_hints(tp, include_extras=True)
    out: list[str] = []
    for key in sorted(_required(tp, hints) - set(value)):
        out.append(f"{_join(path, key)}: required by {tp.__name__}, missing")
    for key, item in value.items():
        if key not in hints:
            out.append(f"{_join(path, key)}: not a field of {tp.__name__}")
        else:
            out += _check(item, hints[key], _join(path, key))
    return out


def _required(tp: Any, hints: dict[str, Any]) -> set[str]:
    """The keys a TypedDict requires. Read from the hints, since the SDKs' postponed annotations
    leave ``__required_keys__`` empty: ``Required[...]`` is required, ``NotRequired[...]`` is not,
    any other key as the class's totality says (the SDKs declare ``total=False`` throughout)."""
    marks = {typing_extensions.Required, getattr(typing, "Required", None)}
    optional = {typing_extensions.NotRequired, getattr(typing, "NotRequired", None)}
    out = set()
    for key, hint in hints.items():
        origin = typing.get_origin(hint)
        if origin in marks or (origin not in optional and getattr(tp, "__total__", True)):
            out.add(key)
    return out


def _join(path: str, key: str) -> str:
    return f"{path}.{key}" if path else key


def _union(value: Any, options: tuple[Any, ...], path: str) -> list[str]:
    """A value fits a union when it fits one member. When none fits, the problems reported are
    those of the member the value was evidently meant as: of its JSON kind (an array for an
    array), and for objects tagged by ``type`` or ``role`` (content parts, image sources,
    messages) the member whose Literal names the tag."""
    tried = []
    for option in options:
        found = _check(value, option, path)
        if not found:
            return []
        tried.append((option, found))
    meant = [(o, f) for o, f in tried if _kind(o) == _kind_of(value)] or tried
    for key in ("type", "role"):
        tag = value.get(key) if isinstance(value, dict) else None
        for option, found in meant:
            hint = (
                typing_extensions.get_type_hints(option, include_extras=True).get(key)
                if _is_typeddict(option)
                else None
            )
            if tag is not None and hint is not None and tag in _literal_values(hint):
                return found
    return min((found for _, found in meant), key=len)


def _kind_of(value: Any) -> str:
    return "object" if isinstance(value, dict) else "array" if isinstance(value, list) else "scalar"


def _kind(tp: Any) -> str:
    while typing.get_origin(tp) in _WRAPPERS:
        tp = typing.get_args(tp)[0]
    container = typing.get_origin(tp) or tp
    if _is_typeddict(tp) or (isinstance(container, type) and issubclass(container, collections.abc.Mapping)):
        return "object"
    if isinstance(container, type) and container is not str and issubclass(container, collections.abc.Iterable):
        return "array"
    return "scalar"


def _literal_values(tp: Any) -> tuple[Any, ...]:
    while typing.get_origin(tp) in _WRAPPERS:
        tp = typing.get_args(tp)[0]
    return typing.get_args(tp) if typing.get_origin(tp) in _LITERALS else ()
