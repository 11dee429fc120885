"""The driver keeps a thumbnail of every rendered candidate, before it releases images; a ``route``
trace stores those the report shows as pictures."""

from __future__ import annotations

import asyncio
from dataclasses import replace

from pw_ray.bench.report.tree import route_ids
from pw_ray.bench.runner import shown_thumbnails
from pw_ray.config import ScheduleConfig, SearchConfig
from pw_ray.search.parallel_world import ParallelWorldSearch
from pw_ray.tasks import TaskRecord
from pw_ray.world.imaging import decode_image

from ..search.fakes import B, FakeWorld, L, R, ScriptedAnswerer, ScriptedVerifier, agents

TASK = TaskRecord(
    id="q1", big_task="C", small_task="S", question="Which?", answer="pencil", options=["pencil", "straw"]
)


def _solve(thumbnails: int):  # type: ignore[no-untyped-def]
    # L then R returns to the parent's world, so the tree has pruned duplicates too
    world = FakeWorld(lambda path: [L, R, B], thumbnail=thumbnails)
    config = SearchConfig(max_steps=3, schedule=ScheduleConfig(kind="fixed", fixed_k=2), thumbnails=thumbnails)
    search = ParallelWorldSearch(config, agents(ScriptedVerifier(), ScriptedAnswerer([("unknown", 0.1)])))
    return asyncio.run(search.solve(TASK, world))


def test_every_rendered_node_has_a_thumbnail_and_duplicates_none() -> None:
    result = _solve(thumbnails=1)
    rendered = {n["id"] for n in result.nodes if n["pruned"] is None}
    assert any(n["pruned"] == "duplicate" for n in result.nodes)
    assert set(result.thumbnails) == rendered
    for jpeg in result.thumbnails.values():
        assert jpeg[:2] == b"\xff\xd8" and decode_image(jpeg).shape[:2] == (1, 1)  # 2x2 fake images, max side 1
    assert "thumbnails" not in result.to_dict()


def test_thumbnails_off_keep_nothing() -> None:
    assert _solve(thumbnails=0).thumbnails == {}


def test_a_route_trace_keeps_images_of_kept_nodes_only_and_the_route_s_own() -> None:
    result = _solve(thumbnails=1)
    top = result.steps[-1].kept[0]
    chain = route_ids(result.nodes, top)
    route = [f"route {i}".encode() for i in range(len(chain))]  # one per node of the final route, root first
    kept = {n["id"] for n in result.nodes if n["kept"]}
    rendered_not_kept = {n["id"] for n in result.nodes if not n["kept"] and n["pruned"] is None}
    assert rendered_not_kept and set(chain) < kept  # the tree has candidates that were not kept
    shown = shown_thumbnails(replace(result, route_images=route), route)
    assert set(shown) == kept and not set(shown) & rendered_not_kept
    assert [shown[i] for i in chain] == route  # a route node shows its route image: no file of its own
    assert all(shown[i] == result.thumbnails[i] for i in kept - set(chain))
    # without route images (or with ones that do not match the route), kept nodes keep their thumbnails
    assert shown_thumbnails(result, []) == {i: result.thumbnails[i] for i in kept}
