"""The family registry: keyed by ESI category and subcategory, and holding every built-in record's family."""

from __future__ import annotations

from pw_ray.tasks import load_tasks
from pw_ray.tasks.families import BY_SLUG, ESI_TAXONOMY, FAMILIES, REGISTRY
from pw_ray.tasks.families.base import ANSWER_TYPES


def test_the_registry_is_keyed_by_category_and_subcategory() -> None:
    assert len(REGISTRY) == len(FAMILIES) == len(BY_SLUG)  # no key and no slug is taken twice
    for (category, subcategory), family in REGISTRY.items():
        assert (family.category, family.subcategory) == (category, subcategory)
        assert category in ESI_TAXONOMY, family.slug  # every family sits in one of ESI-Bench's categories
        # an ESI subcategory is named exactly as ESI-Bench names it; pw_ray's own takes none of its names
        assert (subcategory in ESI_TAXONOMY[category]) == family.esi, family.slug
        if not family.esi:
            assert all(subcategory not in names for names in ESI_TAXONOMY.values()), family.slug


def test_every_built_in_record_belongs_to_its_registered_family() -> None:
    records = load_tasks("builtin")
    assert {(t.big_task, t.small_task) for t in records} == set(REGISTRY)
    for task in records:
        family = REGISTRY[task.big_task, task.small_task]
        assert task.metadata["generator"] == family.slug and task.id.startswith(f"{family.slug}-")
        assert task.metadata["tier"] == family.tier and task.runner_task == family.runner_task
        assert task.answer_type == ANSWER_TYPES[family.answer_form]
        assert task.allowed_actions == family.actions
