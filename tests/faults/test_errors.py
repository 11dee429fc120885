"""One closed error tree: every error pw_ray raises for bad input is a PwRayError from errors.py."""

from __future__ import annotations

import contextlib
import copy
import importlib
import inspect
import pkgutil
import sys
from collections.abc import Iterator

import msgpack
import pytest

import pw_ray
from pw_ray import ParallelWorld, RunConfig, Simulator, errors
from pw_ray.config import ScheduleConfig, WorldConfig
from pw_ray.errors import ActionParseError, ConfigError, PwRayError, StateError, one_line
from pw_ray.search.schedule import width


def _subclasses(cls: type) -> Iterator[type]:
    for sub in cls.__subclasses__():
        yield sub
        yield from _subclasses(sub)


def test_the_tree_is_closed_and_drawn() -> None:
    defined: list[type] = []
    for module in pkgutil.walk_packages(pw_ray.__path__, "pw_ray."):
        if not module.name.endswith("__main__"):  # importing it would run the command
            mod = importlib.import_module(module.name)
            defined += [
                c
                for c in vars(mod).values()
                if isinstance(c, type) and issubclass(c, BaseException) and c.__module__ == module.name
            ]
    # Ray re-raises an actor's error as a class it makes on the fly, RayTaskError(TheError),
    # deriving from both; those wrappers are Ray's, made by earlier tests in this process
    tree = [c for c in _subclasses(PwRayError) if not c.__name__.startswith("RayTaskError(")]
    assert {"PoolError", "UnknownTaskKey", "BenchError", "RunLockedError", "ConfigError"} <= {c.__name__ for c in tree}
    assert errors.Interrupted in defined and set(tree) <= set(defined)
    drawing = errors.__doc__ or ""
    for cls in defined:
        if cls.__name__.startswith("_") and not issubclass(cls, PwRayError):
            # a module's own control flow, which it catches where it raises it (vlm/check.py's _Unsent)
            source = inspect.getsource(sys.modules[cls.__module__])
            assert f"except {cls.__name__}" in source, f"{cls.__qualname__} is raised but never caught in its module"
            continue
        assert cls.__module__ == "pw_ray.errors", f"{cls.__qualname__} is defined in {cls.__module__}"
        assert cls is PwRayError or f"── {cls.__name__} " in drawing, (
            f"{cls.__name__} is missing from the tree in errors.py's docstring"
        )
    # the old homes still export them, as the same classes
    from pw_ray.bench import BenchError
    from pw_ray.cluster import PoolError

    assert BenchError is errors.BenchError and PoolError is errors.PoolError


def test_one_line_messages() -> None:
    exc = RuntimeError("\x1b[31mfirst\x1b[0m\n\n  second  \n" + "x" * 600)
    text = one_line(exc)
    assert text.startswith("first | second | xxx") and "\n" not in text and "\x1b" not in text
    assert len(text) == 500 and text.endswith("...")
    assert one_line(KeyError()) == "KeyError"


def test_config_errors_name_the_key() -> None:
    with pytest.raises(ConfigError, match=r"ParallelWorld\(...\): pool\.actors"):
        ParallelWorld(pool={"actors": 0})
    with pytest.raises(ConfigError, match=r"RunConfig\(...\): world\.render\.width: .*1280"):
        RunConfig(world={"render": {"width": 1281}})  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match=r"x\.yaml: world\.render\.height: .*960"):
        RunConfig.from_dict({"world": {"render": {"height": 961}}}, source="x.yaml")
    for t, category, cfg in (
        (0, "c", ScheduleConfig()),
        ("1", "c", ScheduleConfig()),
        (1, None, ScheduleConfig()),
        (1, "c", {}),
    ):
        with pytest.raises(ConfigError, match="schedule width"):
            width(t, category, cfg)  # type: ignore[arg-type]


@pytest.fixture(scope="module")
def sim(world_config: WorldConfig) -> Iterator[Simulator]:
    with Simulator.for_scene("tabletop", config=world_config) as s:
        yield s


def test_step_without_an_action_is_an_action_error(sim: Simulator) -> None:
    root = sim.reset()
    for action in (None, 3, b"turn_left"):
        with pytest.raises(ActionParseError, match="action name must be a string"):
            sim.step(root.state, action)  # type: ignore[arg-type]
        with pytest.raises(ActionParseError):
            sim.advance(root.state, action)  # type: ignore[arg-type]


def _paths(payload: dict[str, object], prefix: tuple[str, ...] = ()) -> Iterator[tuple[str, ...]]:
    for key, value in payload.items():
        yield (*prefix, key)
        if isinstance(value, dict):
            yield from _paths(value, (*prefix, key))


def test_malformed_state_fields_are_state_errors(sim: Simulator) -> None:
    """Every field of a real state, replaced by a value of another shape or removed: a StateError or valid."""
    base = msgpack.unpackb(sim.reset().state, raw=False)
    wrong = [None, True, 1, "x", b"x", [], ["a"] * 7, [[1]] * 7, [1] * 6, {}, {"a": 1}]
    for path in _paths(base):
        for value in [*wrong, ...]:
            payload = copy.deepcopy(base)
            parent = payload
            for key in path[:-1]:
                parent = parent[key]
            if value is ...:
                del parent[path[-1]]
            else:
                parent[path[-1]] = value
            with contextlib.suppress(StateError):  # accepted as valid, or a StateError: never a TypeError
                sim.restore(msgpack.packb(payload, use_bin_type=True))
    for path, value, message in (
        (("omega", "red_cube"), ["a"] * 7, r"field 'omega\.red_cube': expected 7 numbers"),
        (("z", "home"), [1] * 6, r"field 'z\.home': expected 7 numbers"),
        (("z", "held"), ["red_cube"], r"field 'z\.held'"),
        (("z", "placements"), {"red_cube": 1}, r"field 'z\.placements'"),
        (("version",), True, r"version True is not supported"),
    ):
        payload = copy.deepcopy(base)
        parent = payload
        for key in path[:-1]:
            parent = parent[key]
        parent[path[-1]] = value
        with pytest.raises(StateError, match=message):
            sim.restore(msgpack.packb(payload, use_bin_type=True))
