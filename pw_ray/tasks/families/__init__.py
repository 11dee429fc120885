"""The task families: one module per subcategory, and one registry keyed by (category, subcategory).

A family (:class:`Family`) declares its ESI-Bench category and subcategory (or that the
subcategory is pw_ray's own), its answer form and its actions, and generates instances
(:class:`Instance`: the record and its :class:`Witness`) deterministically from their index.
The built-in suite (:mod:`pw_ray.tasks.suite`) is every registered family's instances. To add a
family, write a module with a ``make(rng, index) -> Draft`` and a ``FAMILY``, and list it here.
"""

from __future__ import annotations

from pw_ray.tasks.families import (
    attribute,
    cabinet,
    cabinet_row,
    contact,
    contact_cabinet,
    contact_heights,
    container_view,
    containment,
    contents,
    counting,
    counting_cabinet,
    counting_split,
    distance,
    distance_cabinet,
    occlusion,
    size,
    slope,
    stacking,
    wall_attribute,
)
from pw_ray.tasks.families.base import AnswerForm, Draft, Family, Instance, Witness
from pw_ray.tasks.families.esi import ESI_TAXONOMY
from pw_ray.tasks.records import TaskRecord

#: Every family, in the suite's order (records are listed family by family in this order).
FAMILIES: tuple[Family, ...] = tuple(
    module.FAMILY
    for module in (
        occlusion,
        counting,
        contact,
        slope,
        distance,
        # the hard tier: evidence inside open boxes that only a view from above shows, split
        # between two screens on opposite sides, decoys of every option in plain view, pairs of
        # unequal heights ...
        container_view,
        counting_split,
        contact_heights,
        attribute,
        contents,
        # ... and where the one-step-best action is the wrong one: an unseen wall cannot be told
        # from an opening, so only a search that renders the candidate steps sees what each shows
        cabinet,
        cabinet_row,
        wall_attribute,
        counting_cabinet,
        distance_cabinet,
        contact_cabinet,
        size,
        containment,
        stacking,
    )
)


#: The families by (ESI category, subcategory).
REGISTRY: dict[tuple[str, str], Family] = {f.key: f for f in FAMILIES}
#: The families by slug (the ``metadata.generator`` of their records).
BY_SLUG: dict[str, Family] = {f.slug: f for f in FAMILIES}


def forced_every_checkpoint(task: TaskRecord) -> bool:
    """Whether ``task``'s subcategory is one its family declares forced at every checkpoint
    (:attr:`Family.forced_every_checkpoint`); a record of no registered family is not."""
    family = REGISTRY.get((task.big_task, task.small_task))
    return family is not None and family.forced_every_checkpoint


__all__ = [
    "BY_SLUG",
    "ESI_TAXONOMY",
    "FAMILIES",
    "REGISTRY",
    "AnswerForm",
    "Draft",
    "Family",
    "Instance",
    "Witness",
    "forced_every_checkpoint",
]
