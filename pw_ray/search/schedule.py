"""The width schedule K_t = g(t, q)."""

from __future__ import annotations

from pw_ray.config import ScheduleConfig
from pw_ray.errors import ConfigError


def width(t: int, category: str, config: ScheduleConfig) -> int:
    """Branches kept at step ``t`` (1-based) for a question of ``category``.

    ``alternating``: odd steps keep several (``early`` for the first odd steps, ``stable``
    after), even steps keep 1. ``fixed``: always ``fixed_k``. ``verifier``: the most the
    verifier's selection may keep (``verifier_k``, else ``max_keep``), 0 when unbounded (the
    verifier decides). Bad arguments raise
    :class:`~pw_ray.errors.ConfigError` naming the argument.
    """
    if not isinstance(t, int) or isinstance(t, bool) or t < 1:
        raise ConfigError(f"schedule width: step t counts from 1 (an int), got {t!r}")
    if not isinstance(category, str):
        raise ConfigError(f"schedule width: category must be a task category (str), got {type(category).__name__}")
    if not isinstance(config, ScheduleConfig):
        raise ConfigError(f"schedule width: config must be a ScheduleConfig, got {type(config).__name__}")
    if config.kind == "fixed":
        return config.fixed_k
    if config.kind == "verifier":
        return config.verifier_k or config.max_keep or 0
    if t % 2 == 0:
        return 1
    widths = config.categories.get(category, config.default)
    return widths.early if t <= widths.early_steps else widths.stable
