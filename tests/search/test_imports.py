"""The search layer imports without Ray and MuJoCo, and a driver on the Ray pool without MuJoCo.

Which layer may import which is tests/test_layers.py; this checks what importing one loads."""

from __future__ import annotations

import subprocess
import sys

import pytest

PLAIN = ["pw_ray.search", "pw_ray.agents.base", "pw_ray.tasks", "pw_ray.vlm", "pw_ray.world.observation"]


@pytest.mark.parametrize("module", PLAIN)
def test_importing_loads_neither_mujoco_nor_ray(module: str) -> None:
    code = f"import sys, {module}; print(sorted(m for m in ('mujoco', 'ray') if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]", f"importing {module} loaded {out.strip()}"


#: What a driver on the Ray pool imports: MuJoCo loads only in the simulator actors' processes.
DRIVER = ["pw_ray.client", "pw_ray.cluster.world", "pw_ray.agents.offline", "pw_ray.bench.runner", "pw_ray.cli"]


def test_a_driver_on_the_pool_does_not_load_mujoco() -> None:
    code = f"import sys, {', '.join(DRIVER)}; print('mujoco' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "False"


def test_lazy_exports_resolve_and_list() -> None:
    import pw_ray
    import pw_ray.world

    assert pw_ray.Simulator is pw_ray.world.Simulator
    assert {"ParallelWorld", "Simulator", "tasks"} <= set(dir(pw_ray))
    with pytest.raises(AttributeError, match="no attribute 'Nope'"):
        _ = pw_ray.Nope  # type: ignore[attr-defined]


def test_sorted_exports() -> None:
    import pw_ray.search
    import pw_ray.vlm

    for package in (pw_ray.search, pw_ray.vlm):
        assert package.__all__ == sorted(package.__all__)
        assert all(hasattr(package, name) for name in package.__all__)
