"""The built-in suite: ESI-Bench-style questions on procedurally generated MuJoCo scenes.

Every instance is generated deterministically from its seed (same seed, same record and MJCF,
byte for byte) from MuJoCo primitives, with the ground truth known from the construction. Each
instance hides or blurs the deciding evidence in the start view, so it needs exploration. The
questions come from the task families (:mod:`pw_ray.tasks.families`); each instance's
:class:`~pw_ray.tasks.families.Witness` is what the tests check it against.
"""

from __future__ import annotations

from pw_ray.errors import TaskError
from pw_ray.tasks.families import BY_SLUG, FAMILIES, Family, Instance, Witness
from pw_ray.tasks.records import TaskRecord

INSTANCES_PER_SUBCATEGORY = 20
MINI_PER_SUBCATEGORY = 2

FIRST_OF_CATEGORY = "first of each category"
"""The families of ``builtin:sample``: each ESI category's first subcategory, once."""

#: ``builtin:<variant>``: which families (a tier, all, or the first of each category), and how
#: many instances of each
VARIANTS = {
    "full": ("all", INSTANCES_PER_SUBCATEGORY),
    "mini": ("all", MINI_PER_SUBCATEGORY),
    "sample": (FIRST_OF_CATEGORY, 1),
    "standard": ("standard", INSTANCES_PER_SUBCATEGORY),
    "hard": ("hard", INSTANCES_PER_SUBCATEGORY),
}


def family(slug: str) -> Family:
    """The family whose records' ``metadata.generator`` is ``slug``."""
    try:
        return BY_SLUG[slug]
    except KeyError:
        raise TaskError(f"unknown built-in subcategory {slug!r} (available: {', '.join(BY_SLUG)})") from None


def instance(slug: str, index: int) -> Instance:
    """Instance ``index`` of the family ``slug``: its record and its witness."""
    return family(slug).instance(index)


def generate(slug: str, index: int) -> TaskRecord:
    """Instance ``index``'s record of the family ``slug``; its seed is derived from both."""
    return instance(slug, index).record


def witness(task: TaskRecord) -> Witness:
    """What the construction of built-in ``task`` knows about its evidence (for checks only)."""
    meta = task.metadata
    slug = meta.get("generator") if isinstance(meta, dict) else None
    if not isinstance(slug, str) or not task.id.startswith(f"{slug}-"):
        raise TaskError(f"task {task.id!r} is not a built-in suite instance (no metadata.generator)")
    return instance(slug, int(task.id[len(slug) + 1 :])).witness


def builtin_tasks(variant: str = "full") -> list[TaskRecord]:
    """The built-in suite: ``full`` (all instances), ``mini`` (two per subcategory), ``sample``
    (one question per ESI category, the first of mini's: a first look in minutes), or one tier
    (``standard`` or ``hard``)."""
    if variant not in VARIANTS:
        names = ", ".join(["builtin"] + [f"builtin:{v}" for v in VARIANTS if v != "full"])
        raise TaskError(f"unknown built-in suite 'builtin:{variant}' (use {names})")
    tier, count = VARIANTS[variant]
    families: list[Family] = []
    for f in FAMILIES:
        first = all(f.category != g.category for g in families)
        if (first and tier == FIRST_OF_CATEGORY) or tier in ("all", f.tier):
            families.append(f)
    return [f.instance(i).record for f in families for i in range(count)]
