"""The deployment files say what the project needs: they drift silently otherwise."""

from __future__ import annotations

import re
from pathlib import Path

import tomllib
import yaml

ROOT = Path(__file__).resolve().parents[1]


def _name(requirement: str) -> str:
    return re.split(r"[\[<>=!~ ;]", requirement, maxsplit=1)[0].lower()


def test_runtime_env_installs_every_dependency_but_ray() -> None:
    deps = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]["dependencies"]
    env = yaml.safe_load((ROOT / "deploy" / "runtime_env.yaml").read_text(encoding="utf-8"))
    wanted = sorted(d for d in deps if _name(d) != "ray")
    assert sorted(env["pip"]) == wanted
    assert env["env_vars"]["MUJOCO_GL"] == "egl"


#: What headless MuJoCo rendering needs from the system: Mesa's EGL, and libGL, which PyOpenGL
#: loads on its EGL platform too (found by building the image: ``import mujoco`` failed without it).
RENDERER = {"libegl1", "libegl-mesa0", "libgl1-mesa-dri", "libgl1"}


def _apt_packages(text: str, after: str) -> set[str]:
    """The words of the shell command that ``after`` starts, up to its end, ``&&`` or ``)``."""
    tail = text[text.index(after) + len(after) :].replace("\\\n", " ")  # shell line continuations
    command = re.split(r"&&|\)|\n", tail, maxsplit=1)[0]
    return set(command.split())


def test_one_list_of_system_packages_everywhere() -> None:
    docker = (ROOT / "Dockerfile").read_text(encoding="utf-8")
    script = (ROOT / "scripts" / "ensure-system-deps.sh").read_text(encoding="utf-8")
    cluster = (ROOT / "deploy" / "cluster.yaml").read_text(encoding="utf-8")
    assert _apt_packages(docker, "--no-install-recommends") == RENDERER
    assert _apt_packages(script, "packages+=(") == RENDERER
    assert _apt_packages(cluster, "install -y -qq") == RENDERER


def test_dockerfile_installs_the_project_on_a_replaceable_base() -> None:
    text = (ROOT / "Dockerfile").read_text(encoding="utf-8")
    assert re.search(r"^RUN pip install \.$", text, re.MULTILINE)
    assert "MUJOCO_GL=egl" in text
    copied = re.findall(r"^COPY (\S+)", text, re.MULTILINE)
    for path in copied:
        assert (ROOT / path).exists(), f"Dockerfile copies {path}, which the repository lacks"
    # the official base by default; scripts/build-image.sh passes its local one as BASE_IMAGE
    base = re.search(r"^ARG BASE_IMAGE=python:(\d+\.\d+)-slim$", text, re.MULTILINE)
    assert base and re.search(r"^FROM \$\{BASE_IMAGE\}$", text, re.MULTILINE)
    build = (ROOT / "scripts" / "build-image.sh").read_text(encoding="utf-8")
    assert f'base="${{PW_RAY_BASE:-python:{base[1]}-slim}}"' in build
    assert 'build_args+=(--build-arg "BASE_IMAGE=$base")' in build
    # the debootstrapped base is Debian bookworm, whose python3 is the official base's minor
    # version (3.11) and the apt step's suite
    assert base[1] == "3.11" and "python3,python3-venv" in build and " bookworm " in build
    low = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]["requires-python"]
    assert low.startswith(">=3.") and int(low.removeprefix(">=3.")) <= 11


def test_manifests_name_the_dockerfile_image() -> None:
    job = (ROOT / "deploy" / "rayjob.yaml").read_text(encoding="utf-8")
    docs = yaml.safe_load(job)
    assert docs["kind"] == "RayJob"
    assert "docker build" in job  # the manifest says how its image is made
