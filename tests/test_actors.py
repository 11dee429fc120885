"""The actor-slot supervisor both pools share, with fake actors: no Ray cluster needed."""

from __future__ import annotations

import asyncio
import concurrent.futures
from typing import Any

import pytest
from ray.exceptions import GetTimeoutError, ObjectLostError, RayActorError, RayTaskError

from pw_ray._actors import Slot, Supervisor, actor_failures, remote, remote_cause, result
from pw_ray.errors import MJCFError, VLMRequestError, VLMWorkerError
from pw_ray.vlm.worker import _translate


class Actors:
    """Fake actors: numbered handles, and a record of which were started and killed."""

    def __init__(self) -> None:
        self.started: list[int] = []
        self.killed: list[int] = []
        self.retired: list[int] = []

    def spawn(self, slot: Slot) -> int:
        self.started.append(len(self.started))
        return self.started[-1]

    def supervisor(self, count: int) -> Supervisor[Slot]:
        return Supervisor("fake actor", map(Slot, range(count)), self.spawn, self.retire, self.killed.append)

    def retire(self, slot: Slot) -> None:
        self.retired.append(slot.index)


def test_a_death_seen_by_two_callers_replaces_the_actor_once() -> None:
    actors = Actors()
    sup = actors.supervisor(2)
    dead = sup.slots[0]
    died = asyncio.Event()

    async def caller() -> bool:
        generation = dead.generation  # noted before the call, as the pools do
        await died.wait()  # the call fails when the actor dies
        return sup.replace(dead, generation, RayActorError())

    async def both() -> list[bool]:
        calls = asyncio.gather(caller(), caller())
        await asyncio.sleep(0)
        died.set()
        return list(await calls)

    assert sorted(asyncio.run(both())) == [False, True]
    assert sup.replaced == 1 and actors.killed == [0] and actors.retired == [0]
    assert sup.handles == [2, 1] and dead.generation == 1

    # the replacement's own death is a new one: replaced again, once
    assert sup.replace(dead, 1, RayActorError()) and not sup.replace(dead, 1, RayActorError())
    assert sup.replaced == 2 and actors.killed == [0, 2] and sup.handles == [3, 1]


def test_one_slot_is_replaced_in_place() -> None:
    actors = Actors()
    sup = actors.supervisor(1)
    slot = sup.slots[0]
    assert sup.replace(slot, 0, asyncio.TimeoutError())
    assert sup.slots == [slot] and slot.handle == 1  # the retry finds the replacement in the same slot


def test_a_closed_pool_replaces_nothing() -> None:
    actors = Actors()
    sup = actors.supervisor(2)
    slot = sup.slots[1]
    sup.close()
    assert actors.killed == [0, 1] and sup.slots == [] and sup.handles == []
    assert not sup.replace(slot, 0, RayActorError())  # a call that failed while the pool closed
    assert actors.started == [0, 1] and sup.replaced == 0


def wrapped(cause: BaseException) -> RayTaskError:
    return RayTaskError("expand", "Traceback (most recent call last):\n\x1b[31m  ...\x1b[0m", cause)


def test_remote_cause_unwraps_every_level() -> None:
    cause = MJCFError("task t: invalid MJCF")
    assert remote_cause(wrapped(cause)) is cause
    assert remote_cause(wrapped(cause).as_instanceof_cause()) is cause  # what awaiting a ref raises
    assert remote_cause(wrapped(wrapped(cause))) is cause  # a task that called a task
    other = ValueError("not from Ray")
    assert remote_cause(other) is other


def test_actor_failures_are_deaths_and_timeouts_not_raised_errors() -> None:
    failures = actor_failures()
    for exc in (RayActorError(), ObjectLostError("00" * 28, None, ""), GetTimeoutError(), asyncio.TimeoutError()):
        assert isinstance(exc, failures)
    assert not isinstance(wrapped(ValueError("x")), failures)
    # why the pools catch RayTaskError first: a method that raised TimeoutError reaches the
    # caller as a class derived from both
    assert isinstance(wrapped(TimeoutError("x")).as_instanceof_cause(), failures)


class FakeMethod:
    def __init__(self, name: str, options: dict[str, Any]) -> None:
        self.name, self._options = name, options

    def options(self, **options: Any) -> FakeMethod:
        return FakeMethod(self.name, options)

    def remote(self, *args: Any) -> tuple[str, dict[str, Any], tuple[Any, ...]]:
        return self.name, self._options, args


class FakeHandle:
    def __getattr__(self, name: str) -> FakeMethod:
        return FakeMethod(name, {})


class Actor:
    def status(self, call: str) -> float:
        return 0.0

    async def complete(self, prompt: str, model: str) -> str:
        return prompt


def test_remote_calls_the_method_of_the_same_name() -> None:
    handle: Any = FakeHandle()
    assert remote(handle, Actor.complete)("p", "m") == ("complete", {}, ("p", "m"))
    assert remote(handle, Actor.status, concurrency_group="status")("c") == (
        "status",
        {"concurrency_group": "status"},
        ("c",),
    )


class Ref:
    """An object ref whose value is ``value`` (or never comes)."""

    def __init__(self, *value: object) -> None:
        self._future: concurrent.futures.Future[object] = concurrent.futures.Future()
        if value:
            self._future.set_result(value[0])

    def future(self) -> concurrent.futures.Future[object]:
        return self._future


def test_result_waits_with_a_timeout() -> None:
    done: Any = Ref(7)
    never: Any = Ref()
    assert asyncio.run(result(done, 1.0)) == 7
    with pytest.raises(asyncio.TimeoutError):
        asyncio.run(result(never, 0.01))


def test_worker_errors_become_one_line_naming_provider_and_model() -> None:
    provider = "provider 'p'"
    # every terminal escape goes, not only colours (\x1b[?25l hides the cursor)
    cause = VLMRequestError("provider 'p': \x1b[1mHTTP 401\x1b[0m\x1b[?25l\nbad key\n", status=401)
    error = _translate(cause, provider, "m")
    assert type(error) is VLMRequestError and error.status == 401
    assert str(error) == "provider 'p' model 'm': HTTP 401 | bad key"
    bug = _translate(KeyError("x"), provider, "m")
    assert type(bug) is VLMWorkerError and str(bug) == "provider 'p' model 'm': the worker raised KeyError: 'x'"
