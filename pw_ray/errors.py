"""The pw_ray exception tree.

Every error pw_ray raises on purpose derives from :class:`PwRayError`; third-party errors are
translated at the boundary (``raise ... from exc``) so callers need to catch only this tree::

    PwRayError
    ├── ConfigError              a config file or value is invalid (names file and key)
    ├── SceneError               a scene cannot be built
    │   ├── MJCFError            MuJoCo rejected the MJCF (carries the parser's message)
    │   └── UnknownObjectError   a name is not in the scene's object registry
    ├── StateError               a serialized world state cannot be restored
    │   ├── StateFormatError     truncated / not a pw_ray state / wrong field type
    │   ├── StateVersionError    written by an unsupported state format version
    │   └── StateMismatchError   written for another model, MuJoCo build or signature
    ├── ActionError              an action cannot be used
    │   ├── ActionParseError     an action name does not parse
    │   └── ActionNotExecutable  the action's preconditions do not hold in this state
    ├── RenderError              the offscreen renderer failed
    ├── TaskError                a task file or record is invalid (names file, record, field)
    ├── VLMError                 a model API call failed
    │   ├── VLMRequestError      the request cannot succeed as sent (auth, quota, bad request, ...)
    │   ├── VLMRetryError        retries ran out, or the server asked to wait too long
    │   ├── VLMResponseError     the reply could not be read (not JSON, no content)
    │   ├── VLMRefusal           the model refused or a content filter withheld the reply
    │   └── VLMWorkerError       VLM workers or the shared rate limiter kept dying
    ├── PoolError                the simulator pool could not complete a call (retries ran out)
    │   └── UnknownTaskKey       an actor was asked about a task it has not opened (the pool reopens it)
    └── BenchError               a benchmark run cannot go on (a bad results file, a task id twice)
        └── RunLockedError       another ``pw-ray bench`` holds the results folder (names its pid)

    KeyboardInterrupt
    └── Interrupted              Ctrl-C stopped a ``pw-ray bench``; says what was kept (exit code 130)

:class:`Interrupted` is no error, so it stays under :class:`KeyboardInterrupt` (code that stops
on Ctrl-C still stops). The tree is closed: no other module defines an exception class (but for
a private one that its module raises and catches itself), and every public entry point raises
only these for bad input (``tests/faults/test_bad_input.py``). An error raised inside a Ray
actor reaches the caller as its own class with its own message (the simulator pool and the VLM
client unwrap Ray's ``RayTaskError``); :func:`one_line` gives any error's message as one line
for result rows.
"""

from __future__ import annotations

import re

_ANSI = re.compile(r"\x1b\[[0-9;?]*[A-Za-z]")


class PwRayError(Exception):
    """Root of every error pw_ray raises on purpose."""


def one_line(exc: BaseException, limit: int = 500) -> str:
    """``exc``'s message on one line: terminal colour codes removed, lines joined, at most ``limit`` chars."""
    text = " | ".join(part.strip() for part in _ANSI.sub("", str(exc)).splitlines() if part.strip())
    text = text or type(exc).__name__
    return text if len(text) <= limit else text[: limit - 3] + "..."


class ConfigError(PwRayError, ValueError):
    """A configuration file or value is invalid."""


class SceneError(PwRayError):
    """A scene (MJCF model plus object registry) cannot be built."""


class MJCFError(SceneError):
    """MuJoCo's parser or compiler rejected a model."""


class UnknownObjectError(SceneError, KeyError):
    """An object name is not in the scene's registry."""

    def __str__(self) -> str:  # KeyError would repr() the message
        return str(self.args[0]) if self.args else ""


class StateError(PwRayError):
    """A serialized world state cannot be restored."""


class StateFormatError(StateError):
    """The bytes are not a well-formed pw_ray state (truncated, wrong types, missing fields)."""


class StateVersionError(StateError):
    """The state was written by an unsupported state format version."""


class StateMismatchError(StateError):
    """The state belongs to another model, MuJoCo build or state signature."""


class ActionError(PwRayError):
    """An action cannot be used."""


class ActionParseError(ActionError, ValueError):
    """An action name does not parse."""


class ActionNotExecutable(ActionError):
    """The action's preconditions do not hold in the given state."""


class RenderError(PwRayError):
    """The offscreen renderer failed (no GL context, size too large, ...)."""


class TaskError(PwRayError):
    """A task file or record is invalid; the message names the file, the record and the field."""


class VLMError(PwRayError):
    """A model API call failed. Messages never contain API keys."""

    def __init__(self, message: str, *, status: int | None = None) -> None:
        super().__init__(message)
        self.status = status


class VLMRequestError(VLMError):
    """The request cannot succeed as sent: fix the key, quota, model name or request."""


class VLMRetryError(VLMError):
    """Transient failures outlasted the retries, or the server asked for a longer wait than allowed."""


class VLMResponseError(VLMError):
    """The server answered, but the reply could not be read."""


class VLMRefusal(VLMError):
    """The model refused, or the provider's content filter withheld the reply: deterministic, so
    never retried. ``reply`` is the billed call (its usage and cost), so that it is still counted."""

    def __init__(self, message: str, *, status: int | None = None, reply: object = None) -> None:
        super().__init__(message, status=status)
        self.reply = reply


class VLMWorkerError(VLMError):
    """VLM worker actors, or the shared rate limiter, failed and replacing them did not help."""


class PoolError(PwRayError):
    """The simulator pool could not complete a call (every retry failed, or no actor became free)."""


class UnknownTaskKey(PoolError):
    """An actor was asked about a task it has not opened (e.g. it is a fresh replacement)."""


class BenchError(PwRayError):
    """A benchmark run cannot go on (e.g. its results file is not result rows)."""


class RunLockedError(BenchError):
    """Another ``pw-ray bench`` is writing to the same results folder."""

    def __init__(self, message: str, *, pid: int | None = None) -> None:
        super().__init__(message)
        self.pid = pid


class Interrupted(KeyboardInterrupt):
    """Ctrl-C stopped a run; the message says what was kept. Not an error: exit code 130."""
