"""Command-line changes to a loaded config: ``--set key=value``, ``--variants``, ``--limit``.

``--set`` takes a dotted key (``search.max_steps``, ``bench.variants.0.fixed_k``) and a YAML
value (``6``, ``true``, ``[builtin:mini]``, ``{input: 1.25, output: 10}``; only ``true`` and
``false`` are booleans, so ``bench.progress=off`` is the word). Each assignment is validated on
its own, so an error names the assignment and the key.
"""

from __future__ import annotations

import copy
import warnings
from collections.abc import Iterable, Sequence
from typing import Any

import yaml

from pw_ray.config import RENAMED_KEYS, RunConfig
from pw_ray.errors import ConfigError


def apply_sets(config: RunConfig, assignments: Iterable[str]) -> RunConfig:
    """``config`` with every ``key=value`` applied in order."""
    for assignment in assignments:
        key, sep, text = assignment.partition("=")
        key = key.strip()
        where = f"--set {assignment}"
        if not sep or not key:
            raise ConfigError(f"{where}: expected KEY=VALUE with a dotted key, e.g. search.max_steps=6")
        try:
            value = yaml.safe_load(text) if text.strip() else ""
        except yaml.YAMLError as exc:
            raise ConfigError(f"{where}: the value is not valid YAML: {exc}") from exc
        if isinstance(value, bool) and text.strip().lower() not in ("true", "false"):
            value = text.strip()  # YAML 1.1 reads off/on/yes/no as booleans; here they stay words
        if key in RENAMED_KEYS:  # set under its new name, which the loaded config may already set
            warnings.warn(f"{where}: {key} is deprecated, use {RENAMED_KEYS[key]}", FutureWarning, stacklevel=2)
            key = RENAMED_KEYS[key]
        # Only the keys the config set explicitly are carried over, so that what was left to a
        # default stays a default: a provider preset is merged under the keys set here, and a
        # full dump would set every provider key and replace the preset with the defaults.
        data = config.model_dump(mode="json", exclude_unset=True)
        _assign(data, config.model_dump(mode="json"), key.split("."), value, where)
        config = RunConfig.from_dict(data, source=where)
    return config


def _assign(data: Any, full: Any, parts: Sequence[str], value: Any, where: str) -> None:
    """Set ``value`` at ``parts`` in ``data``; a path ``data`` lacks is copied from ``full``
    (the config with its defaults), so a list can be indexed where only its default exists."""
    node, whole = data, full
    for depth, part in enumerate(parts):
        last = depth == len(parts) - 1
        here = ".".join(parts[: depth + 1])
        if isinstance(node, list):
            if not part.isdigit() or int(part) >= len(node):
                raise ConfigError(f"{where}: '{here}': expected an index below {len(node)}")
            if last:
                node[int(part)] = value
            else:
                node, whole = node[int(part)], whole[int(part)] if isinstance(whole, list) else None
        elif isinstance(node, dict):
            if last:
                node[part] = value  # a key no section has is rejected by validation, by name
            else:
                default = whole.get(part) if isinstance(whole, dict) else None
                if part not in node:
                    node[part] = copy.deepcopy(default) if isinstance(default, list | dict) else {}
                node, whole = node[part], default
        else:
            raise ConfigError(f"{where}: '{'.'.join(parts[:depth])}' is a value, not a section")


def select_variants(config: RunConfig, names: Iterable[str]) -> RunConfig:
    """Only the named variants (comma-separated lists allowed), in the config's order."""
    wanted = [n.strip() for item in names for n in item.split(",") if n.strip()]
    known = [v.name for v in config.bench.variants]
    unknown = [n for n in wanted if n not in known]
    if unknown:
        raise ConfigError(f"--variants: unknown variant(s) {unknown} (this config has: {', '.join(known)})")
    if not wanted:
        raise ConfigError(f"--variants: no variant named (this config has: {', '.join(known)})")
    chosen = tuple(v for v in config.bench.variants if v.name in wanted)
    return config.model_copy(update={"bench": config.bench.model_copy(update={"variants": chosen})})


def set_limit(config: RunConfig, limit: int) -> RunConfig:
    """``bench.limit``: at most ``limit`` tasks per suite."""
    return apply_sets(config, [f"bench.limit={limit}"])
