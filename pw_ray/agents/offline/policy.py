"""The offline Active policy: a greedy next-best-view explorer on the same occupancy map.

It sees only its own route (no look-ahead rendering). For every executable camera action it
predicts the pose the action leads to (ESI-Bench's documented steps) and casts rays from there
through the current map of the question's region, counting the unknown voxels it would observe
(the receding-horizon NBV of Bircher et al. 2016 with a horizon of one action, and the volumetric
gain of Isler et al. 2016). When no action is predicted to observe anything, it turns or moves
towards the largest frontier (Yamauchi 1997): the unknown voxels of the region that border
observed free space. For questions only an interaction answers (what slides), it tries each
option on the slope in turn.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from pw_ray.agents.base import ActiveReply, Earlier, Question, View
from pw_ray.agents.offline._thread import measure
from pw_ray.agents.offline.answerer import OfflineAnswerer
from pw_ray.agents.offline.calibration import CALIBRATION, Calibration
from pw_ray.agents.offline.kinds import QuestionKind, classify
from pw_ray.agents.offline.occupancy import FREE, UNKNOWN, OccupancyMap, dilate
from pw_ray.agents.offline.scene import by_option
from pw_ray.agents.offline.verifier import route_map
from pw_ray.agents.perception import camera_basis, merge, perceive
from pw_ray.world.actions import Action, Kind
from pw_ray.world.camera import CameraPose, move_delta


def predicted_pose(pose: CameraPose, action: Action, cal: Calibration = CALIBRATION) -> CameraPose | None:
    """Where a camera action takes the camera (``None`` for other actions)."""
    turn = cal.turn_step
    delta = move_delta(pose, action.kind, cal.move_step)
    if delta is not None:
        return pose.moved(delta)
    turns = {
        Kind.TURN_LEFT: (turn, 0.0),
        Kind.TURN_RIGHT: (-turn, 0.0),
        Kind.TURN_UP: (0.0, turn),
        Kind.TURN_DOWN: (0.0, -turn),
    }
    if action.kind in turns:
        return pose.turned(*turns[action.kind])
    return None


def frontier_centre(occupancy: OccupancyMap) -> np.ndarray | None:
    """Centre (world) of the unknown voxels that border observed free space, ``None`` if none."""
    shape = occupancy.grid.shape
    state = occupancy.state.reshape(shape)
    frontier = (state == UNKNOWN) & dilate(state == FREE)
    if not frontier.any():
        return None
    idx = np.argwhere(frontier).mean(axis=0)
    return (idx + np.asarray(occupancy.grid.lo) + 0.5) * occupancy.grid.voxel


def _aim_error(pose: CameraPose, target: np.ndarray) -> float:
    """Angle (radians) between the optical axis and the direction to ``target``."""
    axis = camera_basis(pose.yaw, pose.pitch)[0]
    d = target - np.asarray(pose.pos)
    return math.acos(max(-1.0, min(1.0, float(axis @ d) / (float(np.linalg.norm(d)) + 1e-9))))


class OfflineActivePolicy:
    """Active Exploration without a model: one action at a time from the history only."""

    def __init__(self, calibration: Calibration = CALIBRATION) -> None:
        self.calibration = calibration
        self._answerer = OfflineAnswerer(calibration)

    async def act(
        self, question: Question, history: Sequence[View], actions: Sequence[Action], *, earlier: Sequence[Earlier] = ()
    ) -> ActiveReply:
        # earlier replies are text (its own), which perception does not read
        return await measure(self.act_sync, question, history, actions)

    def act_sync(self, question: Question, history: Sequence[View], actions: Sequence[Action]) -> ActiveReply:
        reply = self._answerer.answer_sync(question, history)
        action, why = self._interaction(question, history, actions) or self._next_best_view(question, history, actions)
        return ActiveReply(
            action=action,
            reasoning=f"{why}; {reply.reasoning}",
            answer=reply.answer,
            confidence=reply.confidence,
            stop=action is None,
        )

    def _interaction(
        self, question: Question, history: Sequence[View], actions: Sequence[Action]
    ) -> tuple[Action, str] | None:
        """For a question about what slides: put each option on the slope in turn (pick up, then place)."""
        if classify(question) is not QuestionKind.SLIDING:
            return None
        onto = [a for a in actions if a.kind is Kind.PUT_ON_SLOPE]
        if onto:
            return onto[0], "trying it on the slope"
        done = {v.last_action for v in history}
        seen = merge(perceive(v.observation) for v in history)
        for option in question.option_texts:
            for p in by_option(seen, option):
                pick = Action(Kind.PICK_UP, obj=p.name)
                if pick in actions and Action(Kind.PUT_ON_SLOPE, obj=p.name) not in done:
                    return pick, f"picking up the {option} to try it on the slope"
        return None

    def _next_best_view(
        self, question: Question, history: Sequence[View], actions: Sequence[Action]
    ) -> tuple[Action | None, str]:
        """The camera action predicted to observe most of the question's region (``None``: stop)."""
        cam_actions = [
            a for a in actions if predicted_pose(history[-1].observation.camera, a, self.calibration) is not None
        ]
        if not cam_actions:
            return None, "no camera action is possible"
        last = history[-1].observation
        occupancy = route_map(question, history, self.calibration)
        if occupancy is None:
            return cam_actions[0], "nothing seen yet to explore around"
        aspect = last.rgb.shape[1] / last.rgb.shape[0]
        # a view the route has already taken is in the map: taking it again observes nothing,
        # whatever a prediction through unknown space says (this keeps the greedy from looping)
        visited = {v.observation.camera for v in history}
        poses = {a: predicted_pose(last.camera, a, self.calibration) for a in cam_actions}
        fresh = [a for a in cam_actions if poses[a] not in visited]
        gains = []
        for a in fresh:
            pose = poses[a]
            assert pose is not None
            gains.append(occupancy.predicted_gain(pose.pos, pose.yaw, pose.pitch, last.fovy, aspect, self.calibration))
        best = max(gains, default=0)
        if best > 0:
            action = fresh[gains.index(best)]
            return action, f"{action.name} should observe {best} unknown voxels of the question's region"
        centre = frontier_centre(occupancy)
        if centre is None:
            return None, "the question's region is fully observed"
        pool = fresh or cam_actions
        errors = []
        for a in pool:
            pose = poses[a]
            assert pose is not None
            errors.append(_aim_error(pose, centre))
        action = pool[int(np.argmin(errors))]
        return action, f"{action.name} faces the frontier of unobserved space"
