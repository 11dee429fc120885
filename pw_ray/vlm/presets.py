"""Provider presets: YAML files with a ``provider:`` section (see ``configs/providers/``)."""

from __future__ import annotations

from pathlib import Path

import yaml
from pydantic import ValidationError

from pw_ray.config import ProviderConfig, format_validation_error
from pw_ray.errors import ConfigError

#: Searched in order for a preset given by name.
PRESET_DIRS = (Path.cwd() / "configs" / "providers", Path(__file__).resolve().parents[2] / "configs" / "providers")


def preset_path(name: str) -> Path:
    if name.endswith((".yaml", ".yml")):
        path = Path(name)
        if not path.is_file():
            raise ConfigError(f"provider preset file {name!r} does not exist")
        return path
    for folder in PRESET_DIRS:
        path = folder / f"{name}.yaml"
        if path.is_file():
            return path
    known = sorted({p.stem for d in PRESET_DIRS if d.is_dir() for p in d.glob("*.yaml")})
    raise ConfigError(f"unknown agents backend or provider preset {name!r} (known: offline, vlm, {', '.join(known)})")


def load_preset(name: str) -> ProviderConfig:
    """The provider section of a preset, by name (``openai``) or path."""
    path = preset_path(name)
    try:
        raw = yaml.safe_load(path.read_text(encoding="utf-8")) or {}
    except yaml.YAMLError as exc:
        raise ConfigError(f"{path}: invalid YAML: {exc}") from exc
    unknown = sorted(set(raw) - {"provider", "agents"})
    if unknown:
        raise ConfigError(f"{path}: unknown key(s) {unknown}; a preset holds a 'provider' section")
    try:
        return ProviderConfig.model_validate(raw.get("provider") or {})
    except ValidationError as exc:
        raise ConfigError(format_validation_error(exc, str(path)).replace(f"{path}: ", f"{path}: provider.")) from exc
