"""What the simulator pool and the VLM worker pool share about keeping Ray actors alive.

A pool holds :class:`Slot` objects, and a :class:`Supervisor` gives a slot a fresh actor when
its actor fails. A caller notes the slot's ``generation`` before its call and passes it to
:meth:`Supervisor.replace` when the call fails. Several callers may see the same death, and
only the first one replaces the actor.
:func:`actor_failures` is the one list of exceptions that mean an actor failed (as opposed to
a method that raised); :func:`remote_cause` unwraps what a method raised; :func:`remote` calls
an actor method through the actor class's own function, so mypy checks the arguments and the
result type.

Ray loads only when these functions run: :mod:`pw_ray.vlm` imports this module and must import
without Ray.
"""

from __future__ import annotations

import asyncio
import contextlib
import functools
import logging
from collections.abc import Awaitable, Callable, Iterable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Concatenate, Generic, ParamSpec, TypeVar, overload

if TYPE_CHECKING:
    from ray import ObjectRef

log = logging.getLogger(__name__)

P = ParamSpec("P")
R = TypeVar("R")


@functools.cache
def actor_failures() -> tuple[type[BaseException], ...]:
    """The exceptions that mean an actor is gone, unreachable or did not answer in time.

    Catch :class:`ray.exceptions.RayTaskError` before these. Ray re-raises a method's exception
    as a class derived from both ``RayTaskError`` and the exception's own class. So a method
    that raised ``TimeoutError`` would otherwise look like an actor that timed out.
    """
    from ray.exceptions import ActorUnavailableError, GetTimeoutError, ObjectLostError, RayActorError

    # ActorUnavailableError derives from RayActorError only in newer Ray versions
    return (RayActorError, ActorUnavailableError, ObjectLostError, GetTimeoutError, asyncio.TimeoutError)


def remote_cause(exc: BaseException) -> BaseException:
    """The exception an actor method raised, without Ray's wrapper and its remote traceback.

    ``RayTaskError.as_instanceof_cause()`` keeps the cause's class, but its message is the whole
    remote traceback, with terminal colour codes. The cause itself carries only its own message.
    A chain of tasks nests wrappers, so this unwraps every level.
    """
    from ray.exceptions import RayTaskError

    while isinstance(exc, RayTaskError) and isinstance(exc.cause, BaseException):
        exc = exc.cause
    return exc


@overload
def remote(
    handle: Any, method: Callable[Concatenate[Any, P], Awaitable[R]], **options: Any
) -> Callable[P, ObjectRef[R]]: ...
@overload
def remote(handle: Any, method: Callable[Concatenate[Any, P], R], **options: Any) -> Callable[P, ObjectRef[R]]: ...
def remote(handle: Any, method: Callable[..., Any], **options: Any) -> Callable[..., Any]:
    """``method`` of the actor behind ``handle`` as a function that submits a call to it.

    ``method`` is the actor class's function (``SimulatorActor.reset``), so its arguments are
    checked and its result type carried. ``options`` go to Ray's ``.options()`` (for example a
    ``concurrency_group``).
    """
    bound = getattr(handle, method.__name__)
    return (bound.options(**options) if options else bound).remote


async def result(ref: ObjectRef[R], timeout_s: float | None) -> R:
    """``ref``'s value, waiting at most ``timeout_s`` (:class:`asyncio.TimeoutError` past it)."""
    return await asyncio.wait_for(asyncio.wrap_future(ref.future()), timeout_s)


def kill_actor(handle: Any) -> None:
    """Kill an actor for good, if Ray still runs. Best effort: it may be gone already."""
    import ray

    if ray.is_initialized():  # once Ray has shut down, its actors are gone with it
        with contextlib.suppress(Exception):
            ray.kill(handle, no_restart=True)


@dataclass(eq=False)
class Slot:
    """One place in a pool: the actor that holds it now, and how often it was replaced."""

    index: int
    handle: Any = None
    generation: int = 0


S = TypeVar("S", bound=Slot)


def _keep(slot: Slot) -> None:
    """Nothing to clean up for a slot whose actor died."""


class Supervisor(Generic[S]):
    """The slots of one pool, each given a fresh actor when its actor fails.

    ``spawn(slot)`` starts an actor for ``slot``. ``retire(slot)`` runs after the dead actor
    is killed and before its replacement starts: it drops the dead actor's state in the slot.
    ``kill`` stops an actor, and tests pass a fake for it.
    """

    def __init__(
        self,
        what: str,
        slots: Iterable[S],
        spawn: Callable[[S], Any],
        retire: Callable[[S], None] = _keep,
        kill: Callable[[Any], None] = kill_actor,
    ) -> None:
        self.what = what
        self.slots = list(slots)
        self._spawn, self._retire, self._kill = spawn, retire, kill
        for slot in self.slots:
            slot.handle = spawn(slot)
        self.replaced = 0

    @property
    def handles(self) -> list[Any]:
        return [s.handle for s in self.slots]

    def replace(self, slot: S, generation: int, exc: BaseException) -> bool:
        """Give ``slot`` a fresh actor if it still holds the one of ``generation``.

        Returns True if this call replaced the actor. It returns False if another caller
        replaced it already, or if the pool is closed.
        """
        if slot.generation != generation or slot not in self.slots:
            return False
        log.warning("%s %d failed (%s); replacing it", self.what, slot.index, type(exc).__name__)
        self._kill(slot.handle)
        self._retire(slot)
        slot.handle = self._spawn(slot)
        slot.generation += 1
        self.replaced += 1
        return True

    def close(self) -> None:
        """Kill every actor; the pool holds no slot afterwards."""
        slots, self.slots = self.slots, []
        for slot in slots:
            self._kill(slot.handle)
