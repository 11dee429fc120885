"""Provider presets (YAML files with a ``provider:`` section), merging and the preflight.

The shipped presets are package data (``pw_ray/presets/``), so they load from an installed
wheel whatever the current directory; any other preset is named by its path. The keys a run
config sets in its ``provider:`` section are merged over the preset, and the merged values are
what runs. :func:`preflight` checks a provider before anything starts (no Ray, no network).
"""

from __future__ import annotations

import os
from importlib import resources
from pathlib import Path
from typing import Any

import httpx
import yaml

from pw_ray.config import OFFLINE, ProviderConfig, RunConfig, Section, validate
from pw_ray.errors import ConfigError
from pw_ray.vlm.dialects import check_options

#: Backends that are not presets.
NOT_PRESETS = (OFFLINE, "vlm")


def preset_names() -> list[str]:
    """Names of the shipped presets."""
    folder = resources.files("pw_ray") / "presets"
    return sorted(p.name[: -len(".yaml")] for p in folder.iterdir() if p.name.endswith(".yaml"))


def _preset_text(name: str) -> tuple[str, str]:
    """(where it came from, YAML text) of a preset named by shipped name or path."""
    if name.endswith((".yaml", ".yml")):
        path = Path(name)
        if not path.is_file():
            raise ConfigError(f"provider preset file {name!r} does not exist")
        return str(path), path.read_text(encoding="utf-8")
    if name in preset_names():
        return f"preset {name!r}", (resources.files("pw_ray") / "presets" / f"{name}.yaml").read_text(encoding="utf-8")
    raise ConfigError(
        f"unknown agents backend or provider preset {name!r} (known: {', '.join([*NOT_PRESETS, *preset_names()])}, "
        "or a path to a preset .yaml file)"
    )


def load_preset(name: str) -> ProviderConfig:
    """The provider section of a preset, by shipped name (``openai``) or path."""
    where, text = _preset_text(name)
    try:
        raw = yaml.safe_load(text) or {}
    except yaml.YAMLError as exc:
        raise ConfigError(f"{where}: invalid YAML: {exc}") from exc
    if not isinstance(raw, dict):
        raise ConfigError(f"{where}: expected a mapping with a 'provider' section")
    return validate(_PresetFile, raw, where).provider


class _PresetFile(Section):
    """A preset file: a ``provider`` section (an ``agents`` line is allowed and ignored)."""

    provider: ProviderConfig = ProviderConfig()
    agents: Any = None


def merge(preset: ProviderConfig, overrides: ProviderConfig, source: str = "provider") -> ProviderConfig:
    """``preset`` with the keys ``overrides`` sets explicitly; ``prices`` merge per model."""
    given: dict[str, Any] = overrides.model_dump(exclude_unset=True)
    merged = preset.model_dump()
    if "prices" in given:
        given["prices"] = {**merged["prices"], **given["prices"]}
    merged.update(given)
    return validate(ProviderConfig, merged, source)


def resolve_provider(config: RunConfig, agents: str) -> ProviderConfig:
    """The provider that runs for ``agents`` (``vlm`` or a preset) under ``config``."""
    if agents == "vlm":
        return config.provider
    return merge(load_preset(agents), config.provider, f"provider (over preset {agents!r})")


def preflight(provider: ProviderConfig, agents: str = "vlm") -> None:
    """Fail at once, with one line, on what would fail the first call: the key, the URL, options."""
    where = f"agents {agents!r} (provider {provider.name!r})"
    env = provider.api_key_env
    if env and not os.environ.get(env):
        raise ConfigError(
            f"{where}: environment variable {env} is not set; export it where Ray starts "
            "(workers read the key from their own environment), or set provider.api_key_env"
        )
    try:
        url = httpx.URL(provider.base_url)
    except httpx.InvalidURL as exc:
        raise ConfigError(f"{where}: provider.base_url {provider.base_url!r} is not a URL ({exc})") from None
    if url.scheme not in ("http", "https") or not url.host:
        raise ConfigError(f"{where}: provider.base_url {provider.base_url!r} must be an http(s) URL with a host")
    for model in dict.fromkeys((provider.verifier_model, provider.answer_model)):
        try:
            check_options(provider, model)
        except ConfigError as exc:
            raise ConfigError(f"agents {agents!r}: {exc}") from None
