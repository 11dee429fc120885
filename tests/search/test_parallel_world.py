"""The search's exact semantics, proved with a scripted world and scripted agents."""

from __future__ import annotations

import asyncio

import pytest
from hypothesis import given
from hypothesis import strategies as st

from pw_ray.config import ScheduleConfig, SearchConfig, WidthConfig
from pw_ray.search.parallel_world import ParallelWorldSearch, ordered_ids
from pw_ray.search.schedule import width
from pw_ray.tasks import TaskRecord
from pw_ray.tasks.answers import score

from .fakes import A, B, C, FakeWorld, L, R, ScriptedAnswerer, ScriptedVerifier, X, Y, agents, path_of

TASK = TaskRecord(
    id="q1",
    big_task="Perceptual Grounding",
    small_task="Partial Occlusion",
    question="Which?",
    answer="pencil",
    options=["pencil", "straw"],
)
LOW = [("unknown", 0.1)]


def run(config: SearchConfig, world: FakeWorld, verifier: ScriptedVerifier, answerer: ScriptedAnswerer):  # type: ignore[no-untyped-def]
    return asyncio.run(ParallelWorldSearch(config, agents(verifier, answerer)).solve(TASK, world))


def test_candidates_are_every_executable_action_of_every_retained_branch() -> None:
    # A(ξ) depends on the state: 3 actions at even depth, 2 at odd depth
    world = FakeWorld(lambda path: [A, B, C] if len(path) % 2 == 0 else [X, Y])
    cfg = SearchConfig(max_steps=5, dedupe=False)
    result = run(cfg, world, ScriptedVerifier(), ScriptedAnswerer(LOW))
    retained = [0]
    by_id = {n["id"]: n for n in result.nodes}
    for step in result.steps:
        expected = sum(3 if by_id[i]["depth"] % 2 == 0 else 2 for i in retained)
        assert step.candidates == expected
        retained = step.kept


@pytest.mark.parametrize(
    "schedule",
    [ScheduleConfig()] + [ScheduleConfig(kind="fixed", fixed_k=k) for k in (2, 3, 4)],
    ids=["alternating", "K=2", "K=3", "K=4"],
)
def test_width_is_honoured_at_every_step(schedule: ScheduleConfig) -> None:
    cfg = SearchConfig(max_steps=7, schedule=schedule, dedupe=False)
    result = run(cfg, FakeWorld(), ScriptedVerifier(), ScriptedAnswerer(LOW))
    assert len(result.steps) == 7
    for step in result.steps:
        assert len(step.kept) == min(width(step.step, TASK.big_task, schedule), step.rendered)
    assert sum(n["kept"] for n in result.nodes) == 1 + sum(len(s.kept) for s in result.steps)


def test_answer_sees_one_view_per_depth_of_the_current_top_route() -> None:
    # step 1 (K=3) keeps A, B, C with A on top; step 2 (K=1) promotes a child of B, so the
    # route's ancestry must switch from A to B.
    def key(path: tuple[str, ...]) -> object:
        if len(path) == 1:
            return path
        return (0 if path[0] == B else 1, path)

    answerer = ScriptedAnswerer(LOW)
    result = run(SearchConfig(max_steps=3, dedupe=False), FakeWorld(), ScriptedVerifier(key), answerer)
    assert answerer.routes[0] == [(), (A,)]
    assert answerer.routes[1] == [(), (B,), (B, A)]
    for route in answerer.routes:
        assert [len(p) for p in route] == list(range(len(route)))  # one observation per depth
        assert all(route[i + 1][:i] == route[i][:i] for i in range(len(route) - 1))  # one chain
    assert tuple(result.route) == answerer.routes[-1][-1]


def test_stop_rule_is_strict_and_needs_a_valid_answer() -> None:
    script = [("pencil", 0.5), ("maybe a banana", 0.95), ("pencil", 0.8), ("straw", 0.81), ("pencil", 0.99)]
    answerer = ScriptedAnswerer(script)
    result = run(SearchConfig(max_steps=15), FakeWorld(), ScriptedVerifier(), answerer)
    assert result.stats.steps == 4 and result.stats.stop_reason == "confident"
    assert [c.valid for c in result.checkpoints] == [True, False, True, True]
    assert (result.answer, score(TASK, result.parsed)) == ("straw", False)


def test_budget_is_exact_and_ends_with_a_forced_final_choice() -> None:
    answerer = ScriptedAnswerer([("pencil", 0.8)] * 6 + [("straw", 0.3)])  # never above gamma
    result = run(SearchConfig(max_steps=6), FakeWorld(), ScriptedVerifier(), answerer)
    assert result.stats.steps == 6 and result.stats.stop_reason == "budget"
    # six checkpoints, then one forced choice over the same top route
    assert answerer.forces == [False] * 6 + [True] and answerer.routes[-1] == answerer.routes[-2]
    assert result.forced and result.to_dict()["forced"] is True
    assert (result.answer, score(TASK, result.parsed), result.stats.answer_calls) == ("straw", False, 7)
    assert result.checkpoints[-1].answer == "straw" and len(result.checkpoints) == 7


def test_a_confident_stop_is_not_forced() -> None:
    answerer = ScriptedAnswerer([("unknown", 0.1), ("pencil", 0.9)])
    result = run(SearchConfig(max_steps=6), FakeWorld(), ScriptedVerifier(), answerer)
    assert result.stats.stop_reason == "confident" and not result.forced and True not in answerer.forces


def test_a_root_without_executable_actions_is_answered_with_a_forced_choice() -> None:
    answerer = ScriptedAnswerer([("pencil", 0.2)])
    verifier = ScriptedVerifier()
    result = run(SearchConfig(max_steps=6), FakeWorld(lambda path: []), verifier, answerer)
    assert result.stats.stop_reason == "no executable action" and result.stats.steps == 0
    assert answerer.routes == [[()]] and answerer.forces == [True] and verifier.calls == []
    assert (result.answer, result.forced, score(TASK, result.parsed), result.route) == ("pencil", True, True, [])


def test_a_search_with_only_duplicate_worlds_left_is_answered_with_a_forced_choice() -> None:
    # L then R returns to the root: at step 2 every child repeats a world of its route
    world = FakeWorld(lambda path: [L] if not path else [R])
    answerer = ScriptedAnswerer([("unknown", 0.1), ("straw", 0.4)])
    result = run(SearchConfig(max_steps=6), world, ScriptedVerifier(), answerer)
    assert result.stats.stop_reason == "only duplicate worlds" and result.stats.steps == 1
    assert answerer.forces == [False, True] and answerer.routes[-1] == [(), (L,)]
    assert result.forced and result.answer == "straw"


def test_replay_verify_catches_a_planted_mismatch() -> None:
    world = FakeWorld()
    world.plant_on_replay = (A,)
    result = run(SearchConfig(max_steps=1, replay="verify"), world, ScriptedVerifier(), ScriptedAnswerer(LOW))
    assert result.stats.replay_mismatches == 1
    assert [(f.kind, f.step, f.action) for f in result.replay_faults] == [("replay state mismatch", 1, A)]
    assert result.to_dict()["replay_faults"] == [f"step 1: replay of {A!r} gave a different state than its candidate"]
    quiet = FakeWorld()
    quiet.plant_on_replay = (A,)
    off = run(SearchConfig(max_steps=1, replay="trust"), quiet, ScriptedVerifier(), ScriptedAnswerer(LOW))
    assert off.stats.replay_mismatches == 0 and len(quiet.expand_calls) == 1


def test_a_rendered_child_that_differs_from_its_probe_is_a_counted_fault() -> None:
    world = FakeWorld()
    world.plant_on_render = (B,)
    result = run(SearchConfig(max_steps=1, replay="trust"), world, ScriptedVerifier(), ScriptedAnswerer(LOW))
    assert [(f.kind, f.step, f.action) for f in result.replay_faults] == [("probe mismatch", 1, B)]
    assert result.stats.replay_mismatches == 1
    assert result.to_dict()["replay_faults"] == [f"step 1: {B!r} gave a different state when rendered than when probed"]


def test_duplicate_worlds_are_neither_rendered_nor_ranked() -> None:
    world = FakeWorld(lambda path: [L, R, B])
    verifier = ScriptedVerifier(lambda path: path)
    cfg = SearchConfig(max_steps=2, schedule=ScheduleConfig(kind="fixed", fixed_k=3), replay="trust")
    result = run(cfg, world, verifier, ScriptedAnswerer(LOW))
    # step 2: L->R and R->L return to the root's world
    assert result.steps[1].duplicates == 2
    ranked = [p for call in verifier.calls for p in call]
    assert (L, R) not in ranked and (R, L) not in ranked
    rendered = [path_of(s + b"/" + a.name.encode()) for call in world.expand_calls for s, a in call]
    assert (L, R) not in rendered
    dupes = [n for n in result.nodes if n["pruned"] == "duplicate"]
    assert {n["duplicate_of"] for n in dupes} == {0} and result.stats.duplicates_pruned == 2


def test_speculation_changes_nothing_but_time() -> None:
    script = [("unknown", 0.2), ("pencil", 0.6), ("pencil", 0.9)]
    on = run(SearchConfig(speculate=True), FakeWorld(delay=0.01), ScriptedVerifier(), ScriptedAnswerer(script))
    off = run(SearchConfig(speculate=False), FakeWorld(delay=0.01), ScriptedVerifier(), ScriptedAnswerer(script))
    assert on.decisions() == off.decisions()
    assert on.stats.speculative_cancelled == 1 and off.stats.speculative_cancelled == 0
    assert max(n["depth"] for n in on.nodes) == 3  # the cancelled step 4 left no node behind


@given(st.lists(st.sampled_from(["0", "1", "2", "3", "9", "x"]), max_size=10))
def test_verifier_orders_are_made_total(order: list[str]) -> None:
    ids = ["0", "1", "2", "3"]
    out = ordered_ids(order, ids)
    assert sorted(out) == ids
    firsts = [o for i, o in enumerate(order) if o in ids and o not in order[:i]]
    assert out[: len(firsts)] == firsts


@given(st.integers(1, 40), st.integers(1, 6), st.integers(1, 6), st.integers(1, 9))
def test_alternating_schedule(t: int, early: int, stable: int, early_steps: int) -> None:
    cfg = ScheduleConfig(default=WidthConfig(early=early, stable=stable, early_steps=early_steps), categories={})
    k = width(t, "Any", cfg)
    assert k == (1 if t % 2 == 0 else early if t <= early_steps else stable)
    assert width(t, "Any", ScheduleConfig(kind="fixed", fixed_k=3)) == 3


def test_the_search_never_grades() -> None:
    """Grading is the caller's: the driver answers and parses but leaves ``correct`` unset."""
    result = run(SearchConfig(), FakeWorld(), ScriptedVerifier(), ScriptedAnswerer([("pencil", 0.95)]))
    assert result.parsed == "pencil" and result.correct is None


@pytest.mark.parametrize("dedupe", [True, False])
def test_replay_modes_decide_alike_and_trust_simulates_each_kept_child_once(dedupe: bool) -> None:
    script = [("unknown", 0.2), ("pencil", 0.6), ("pencil", 0.9)]
    results, worlds = {}, {}
    for mode in ("always", "verify", "trust"):
        worlds[mode] = FakeWorld()
        cfg = SearchConfig(replay=mode, dedupe=dedupe, speculate=False)  # type: ignore[arg-type]
        results[mode] = run(cfg, worlds[mode], ScriptedVerifier(), ScriptedAnswerer(script))
    assert results["always"].decisions() == results["verify"].decisions() == results["trust"].decisions()
    # one expand call per step in trust mode; the replaying modes add one per step
    steps = results["trust"].stats.steps
    assert len(worlds["trust"].expand_calls) == steps
    assert len(worlds["always"].expand_calls) == len(worlds["verify"].expand_calls) == 2 * steps
    kept = sum(len(s.kept) for s in results["trust"].steps)
    assert worlds["always"].renders - worlds["trust"].renders == kept
