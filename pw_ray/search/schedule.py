"""The width schedule K_t = g(t, q)."""

from __future__ import annotations

from pw_ray.config import ScheduleConfig


def width(t: int, category: str, config: ScheduleConfig) -> int:
    """Branches kept at step ``t`` (1-based) for a question of ``category``.

    ``alternating``: odd steps keep several (``early`` for the first odd steps, ``stable``
    after), even steps keep 1. ``fixed``: always ``fixed_k``.
    """
    if t < 1:
        raise ValueError(f"steps count from 1, got {t}")
    if config.kind == "fixed":
        return config.fixed_k
    if t % 2 == 0:
        return 1
    widths = config.categories.get(category, config.default)
    return widths.early if t <= widths.early_steps else widths.stable
