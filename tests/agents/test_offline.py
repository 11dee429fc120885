"""Offline agents: honest perception, no ground truth, evidence-driven ranking and answers."""

from __future__ import annotations

import asyncio
import dataclasses
import math

import numpy as np
import pytest

from pw_ray import Simulator
from pw_ray.agents import (
    Candidate,
    OfflineActivePolicy,
    OfflineAnswerer,
    OfflineVerifier,
    Question,
    View,
    perceive,
)
from pw_ray.config import RenderConfig, WorldConfig
from pw_ray.tasks import load_tasks, parse_answer, score
from pw_ray.world import Transition
from pw_ray.world.actions import Action, Kind
from tests.agents.scenes import LOOK

MINI = load_tasks("builtin:mini")
DEFAULT = WorldConfig()  # the agents' pixel thresholds are set for 320x240


def _explore(sim: Simulator, root: Transition, want: str, depth: int = 3) -> Transition:
    """Breadth-first over camera moves until ``want`` is visible (test helper, not an agent)."""
    frontier = [root]
    for _ in range(depth):
        frontier = [
            sim.step(t.state, a)
            for t in frontier
            for a in ("move_up", "move_left", "move_right", "turn_left", "turn_right")
        ]
        for t in frontier:
            if want in t.observation.visible_pixels():
                return t
    pytest.fail(f"{want} never came into view")


def test_back_projected_points_lie_on_the_object(world_config: WorldConfig) -> None:
    xml = """<mujoco><worldbody><light pos="0 0 3"/><geom type="plane" size="3 3 .1"/>
    <body name="ball" pos="0.6 0.1 0.2"><geom type="sphere" size=".1" rgba="1 0 0 1"/></body></worldbody></mujoco>"""
    from pw_ray.world import CameraPose

    with Simulator.for_scene(
        xml, [{"name": "ball"}], config=DEFAULT, start_camera=CameraPose(pos=(-0.5, 0.0, 0.5), yaw=5.0, pitch=-12.0)
    ) as sim:
        obs = sim.reset().observation
    ball = perceive(obs)["ball"]
    radii = np.linalg.norm(ball.points - np.array([0.6, 0.1, 0.2]), axis=1)
    assert ball.pixels > 500
    assert np.abs(radii - 0.1).max() < 0.01


def test_questions_carry_no_ground_truth() -> None:
    task = MINI[0]
    q = Question.from_task(task)
    assert "answer" not in {f.name for f in dataclasses.fields(q)}
    assert Question.from_task(task.without_answer()) == q


def test_agents_run_on_tasks_whose_answers_were_removed() -> None:
    answerer, verifier, policy = OfflineAnswerer(), OfflineVerifier(), OfflineActivePolicy()
    # small renders: this checks that every kind of question runs without its answer, not accuracy
    small = WorldConfig(render=RenderConfig(width=96, height=72))
    for task in MINI:
        blind = task.without_answer()
        assert blind.answer is None
        q = Question.from_task(blind)
        with Simulator.for_task(blind, small) as sim:
            root = sim.reset()
            history = [View((), root.observation)]
            actions = sim.actions(root.state)
            cands = [
                Candidate(str(i), View((a,), sim.step(root.state, a).observation)) for i, a in enumerate(actions[:6])
            ]
            order = asyncio.run(verifier.rank(q, history, cands))
            assert sorted(order) == sorted(c.id for c in cands)
            reply = asyncio.run(answerer.answer(q, history))
            assert 0.0 <= reply.confidence <= 1.0
            move = asyncio.run(policy.act(q, history, actions))
            assert (move.action is None) == move.stop and (move.stop or move.action in actions)


def test_occlusion_abstains_until_the_object_is_seen() -> None:
    task = next(t for t in MINI if t.small_task == "Partial Occlusion")
    q = Question.from_task(task.without_answer())
    with Simulator.for_task(task, DEFAULT) as sim:
        root = sim.reset()
        start = OfflineAnswerer().answer_sync(q, [View((), root.observation)])
        assert parse_answer(task, start.answer) is None and start.confidence < 0.5
        seen = _explore(sim, root, "hidden_object")
        reply = OfflineAnswerer().answer_sync(q, [View((), root.observation), View((LOOK,), seen.observation)])
    assert score(task, parse_answer(task, reply.answer)) and reply.confidence > 0.5


def test_verifier_prefers_the_branch_that_reveals_the_target() -> None:
    task = next(t for t in MINI if t.small_task == "Partial Occlusion")
    q = Question.from_task(task.without_answer())
    with Simulator.for_task(task, DEFAULT) as sim:
        root = sim.reset()
        revealing = _explore(sim, root, "hidden_object")
        others = [sim.step(root.state, a) for a in ("turn_left", "turn_right", "move_backward")]
        cands = [Candidate(f"c{i}", View((LOOK,), t.observation)) for i, t in enumerate(others)]
        cands.insert(1, Candidate("reveal", View((LOOK,), revealing.observation)))
        order = OfflineVerifier().rank_sync(q, [View((), root.observation)], cands)
    assert order[0] == "reveal"


def test_count_is_not_trusted_while_part_of_the_table_is_unseen() -> None:
    task = next(t for t in MINI if t.small_task == "Counting w Occlusion")
    q = Question.from_task(task.without_answer())
    with Simulator.for_task(task, DEFAULT) as sim:
        root = sim.reset()
        route = [View((), root.observation)]
        state = root.state
        for a in map(Action.parse, ("turn_left", "turn_right", "turn_left")):  # looking again from the same spot
            child = sim.step(state, a)
            route.append(View((a,), child.observation))
            state = child.state
        reply = OfflineAnswerer().answer_sync(q, route)
    assert int(reply.answer) < int(task.answer)  # some cubes are behind the screen
    assert reply.confidence < 0.8


def test_active_policy_tries_the_slope_for_a_sliding_question() -> None:
    task = next(t for t in MINI if t.small_task == "Inclined Plane")
    q = Question.from_task(task.without_answer())
    policy = OfflineActivePolicy()
    with Simulator.for_task(task, DEFAULT) as sim:
        root = sim.reset()
        first = policy.act_sync(q, [View((), root.observation)], sim.actions(root.state))
        assert first.action is not None and first.action.kind is Kind.PICK_UP
        held = sim.step(root.state, first.action)
        history = [View((), root.observation), View((first.action,), held.observation)]
        second = policy.act_sync(q, history, sim.actions(held.state))
        assert second.action == Action(Kind.PUT_ON_SLOPE, obj=first.action.obj)
        placed = sim.step(held.state, second.action)
        history.append(View((first.action, second.action), placed.observation, placed.frames))
        reply = policy.act_sync(q, history, sim.actions(placed.state))
    assert parse_answer(task, reply.answer) is not None and reply.confidence > 0.8
    assert score(task, parse_answer(task, reply.answer))


def test_verifier_ranks_an_untried_option_on_the_slope_first_for_a_sliding_question() -> None:
    """Views of the ramp tell nothing about friction: holding an option, putting it on the slope
    is the step whose outcome answers, whatever a camera move would newly observe."""
    task = next(t for t in MINI if t.small_task == "Inclined Plane")
    q = Question.from_task(task.without_answer())
    with Simulator.for_task(task, DEFAULT) as sim:
        root = sim.reset()
        pick = OfflineActivePolicy().act_sync(q, [View((), root.observation)], sim.actions(root.state)).action
        assert pick is not None and pick.kind is Kind.PICK_UP
        held = sim.step(root.state, pick)
        history = [View((), root.observation), View((pick,), held.observation)]
        candidates = []
        for i, action in enumerate(sim.actions(held.state)):
            child = sim.step(held.state, action)
            candidates.append(Candidate(str(i), View((pick, action), child.observation, child.frames), tuple(history)))
        by_id = {c.id: c for c in candidates}
        order = OfflineVerifier().rank_sync(q, history, candidates)
        assert by_id[order[0]].view.last_action == Action(Kind.PUT_ON_SLOPE, obj=pick.obj)
        # once tried on this route, the same placement is no longer new
        placed = by_id[order[0]]
        again = Candidate(
            "again", View((pick, placed.view.last_action), placed.view.observation), (*history, placed.view)
        )
        camera = next(c for c in candidates if c.view.last_action.kind is Kind.TURN_LEFT)
        moved = Candidate("moved", camera.view, (*history, placed.view))
        assert OfflineVerifier().rank_sync(q, [*history, placed.view], [again, moved])[0] == "moved"


def test_verifier_ranks_a_route_by_everything_it_has_seen() -> None:
    """A branch that has already seen more of the question's region outranks one that is still
    seeing it for the first time: the score is the route's accumulated gain over one region
    shared by every candidate, not the last view's gain alone (which is 0 for a view repeated)."""
    from pw_ray.agents.offline.verifier import route_map, shared_region

    task = next(t for t in MINI if t.small_task == "Partial Occlusion")
    q = Question.from_task(task.without_answer())
    with Simulator.for_task(task, DEFAULT) as sim:
        root = sim.reset()
        move_up, turn_left = Action(Kind.MOVE_UP), Action(Kind.TURN_LEFT)
        up = sim.step(root.state, move_up)
        up_left = sim.step(up.state, turn_left)
        start, above = View((), root.observation), View((move_up,), up.observation)
        further = View((move_up, turn_left), up_left.observation)
        # the branch that went on looking (its last view repeats its parent's) ...
        ahead = Candidate("ahead", View((move_up, turn_left, LOOK), up_left.observation), (start, above, further))
        # ... and the branch whose candidate is the first look from above
        behind = Candidate("behind", above, (start,))
        history = [start]
        box = shared_region(q, history, [ahead, behind])
        assert box is not None
        first, both = route_map(q, [start, above], box=box), route_map(q, [start, above, further], box=box)
        assert first is not None and both is not None and both.coverage() > first.coverage()
        order = OfflineVerifier().rank_sync(q, history, [behind, ahead])
    assert order[0] == "ahead"


def test_active_policy_uses_every_camera_action_and_predicts_gain() -> None:
    """The policy picks the camera action with the largest predicted gain, up and down included."""
    from pw_ray.agents.offline.policy import predicted_pose
    from pw_ray.agents.offline.verifier import route_map

    task = next(t for t in MINI if t.small_task == "Partial Occlusion")
    q = Question.from_task(task.without_answer())
    with Simulator.for_task(task, DEFAULT) as sim:
        root = sim.reset()
        history = [View((), root.observation)]
        actions = sim.actions(root.state)
        reply = OfflineActivePolicy().act_sync(q, history, actions)
        occupancy = route_map(q, history)
        assert occupancy is not None
        obs = root.observation
        gains = {}
        for a in actions:
            pose = predicted_pose(obs.camera, a)
            assert pose is not None
            gains[a] = occupancy.predicted_gain(pose.pos, pose.yaw, pose.pitch, obs.fovy, 4 / 3)
    assert {"move_up", "move_down", "turn_up", "turn_down"} <= {a.name for a in gains}
    assert reply.action == max(gains, key=gains.__getitem__)
    assert gains[reply.action] > 0


def test_without_depth_nothing_is_measured_and_nothing_breaks() -> None:
    task = next(t for t in MINI if t.small_task == "Spatial Distance")
    q = Question.from_task(task.without_answer())
    with Simulator.for_task(task, DEFAULT) as sim:
        root = sim.reset()
        flat = dataclasses.replace(root.observation, depth=None)
        child = dataclasses.replace(sim.step(root.state, "move_up").observation, depth=None)
    reply = OfflineAnswerer().answer_sync(q, [View((), flat)])
    assert reply.answer == "unknown" and reply.confidence == 0.0
    order = OfflineVerifier().rank_sync(q, [View((), flat)], [Candidate("a", View((Action(Kind.MOVE_UP),), child))])
    assert order == ["a"]


def _score(cid: str, gain: int, index: int, lacking: bool = False, coverage: int = 0):  # type: ignore[no-untyped-def]
    from pw_ray.agents.offline.verifier import _Score

    return _Score(True, lacking, -(coverage + gain), index, cid, gain)


class _Scored(OfflineVerifier):
    """The offline verifier over scripted scores, to check its selection rule alone."""

    def __init__(self, scored) -> None:  # type: ignore[no-untyped-def]
        super().__init__()
        self.scored = scored

    def _scored(self, question, history, candidates):  # type: ignore[no-untyped-def]
        return sorted(self.scored)


def test_offline_selection_keeps_the_candidates_within_the_gain_ratio_of_the_best() -> None:
    from pw_ray.agents.offline.verifier import GAIN_RATIO

    q = Question.from_task(MINI[0].without_answer())
    most = 100
    edge = math.ceil(GAIN_RATIO * most)  # 64: the least gain within the ratio
    scored = [_score("a", most, 0), _score("b", edge, 1), _score("c", edge - 1, 2)]
    assert _Scored(scored).select_sync(q, [], [], None).ids == ("a", "b")
    # the gain counts, not the route's accumulated score: in the ranking's order
    routes = [_score("a", 10, 0, coverage=500), _score("b", most, 1), _score("c", edge, 2)]
    assert _Scored(routes).select_sync(q, [], [], None).ids == ("b", "c")
    # another class (a lacking measurement) is never kept beside the best, whatever its gain
    assert _Scored([scored[0], _score("d", most, 1, lacking=True)]).select_sync(q, [], [], None).ids == ("a",)
    # nothing new anywhere: no gain tells the candidates apart, so the best alone
    assert _Scored([_score("a", 0, 0, coverage=5), _score("b", 0, 1)]).select_sync(q, [], [], None).ids == ("a",)
    # told K: the ranking's first K, whatever the gains
    assert _Scored(scored).select_sync(q, [], [], 3).ids == ("a", "b", "c")


def test_offline_selection_is_a_subset_in_ranking_order_on_a_real_scene() -> None:
    task = next(t for t in MINI if t.small_task == "Partial Occlusion")
    q = Question.from_task(task.without_answer())
    small = WorldConfig(render=RenderConfig(width=96, height=72))
    with Simulator.for_task(task, small) as sim:
        root = sim.reset()
        history = [View((), root.observation)]
        cands = [
            Candidate(str(i), View((a,), sim.step(root.state, a).observation))
            for i, a in enumerate(sim.actions(root.state))
        ]
        verifier = OfflineVerifier()
        order = verifier.rank_sync(q, history, cands)
        chosen = verifier.select_sync(q, history, cands, None).ids
        assert 1 <= len(chosen) < len(cands)
        assert list(chosen) == [cid for cid in order if cid in chosen]  # in the ranking's order
        assert verifier.select_sync(q, history, cands, 2).ids == tuple(order[:2])
