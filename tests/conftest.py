"""Shared fixtures: small renders for speed and one 2-CPU local Ray cluster per session."""

from __future__ import annotations

import os
import signal
from collections.abc import Iterator

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")
#: A planted API key: set before Ray starts so that worker processes inherit it, as on a real
#: cluster; tests search outputs and logs for it.
TEST_API_KEY = "sk-test-PLANTED-9f3c1e"
os.environ["PW_TEST_API_KEY"] = TEST_API_KEY

from hypothesis import settings  # noqa: E402

from pw_ray.config import RenderConfig, WorldConfig  # noqa: E402  (after the environment is set)

# CI (CI set) replays the same examples every run, so a red main means a change broke something,
# not a new random draw; elsewhere every run draws fresh examples. No deadline: the machine is shared.
settings.register_profile("ci", derandomize=True, deadline=None)
settings.register_profile("explore", deadline=None)
settings.load_profile("ci" if os.environ.get("CI") else "explore")

SMALL = WorldConfig(render=RenderConfig(width=96, height=72))


def pytest_configure(config: pytest.Config) -> None:
    # A shell without job control starts background commands (`make test &`, nohup) with SIGINT
    # ignored, Python then never raises KeyboardInterrupt, and neither do the commands the tests
    # start (an ignored signal stays ignored across exec). The Ctrl-C tests test what an
    # interrupt does, so the suite takes interrupts as a terminal would; a handler, unlike an
    # ignored signal, is reset to the default in every process started from here.
    if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
        signal.signal(signal.SIGINT, signal.default_int_handler)


@pytest.fixture(scope="session")
def world_config() -> WorldConfig:
    """Small renders (96x72): tests check behaviour, not pictures."""
    return SMALL


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    # `make test` runs the tests not marked 'ray' two at a time, and each would start a cluster
    for item in items:
        if "ray_cluster" in getattr(item, "fixturenames", ()) and item.get_closest_marker("ray") is None:
            raise pytest.UsageError(f"{item.nodeid} uses the Ray cluster but is not marked 'ray'")


@pytest.fixture(scope="session")
def ray_cluster() -> Iterator[object]:
    """A 2-CPU local Ray cluster shared by every test of the session that needs one (marked ``ray``)."""
    ray = pytest.importorskip("ray")
    if ray.is_initialized():
        yield ray
        return
    ray.init(
        num_cpus=2,
        include_dashboard=False,
        log_to_driver=False,
        configure_logging=False,
        runtime_env={"env_vars": {"MUJOCO_GL": os.environ["MUJOCO_GL"]}},
    )
    try:
        yield ray
    finally:
        ray.shutdown()
