"""The simulator: restore a state, list executable actions, act, settle and render.

A :class:`Simulator` is plain Python and single-threaded (its renderer is bound to the thread
that created it). It holds one ``MjData``; every call restores the parent state from bytes
first, so the same parent bytes and action always give byte-identical child bytes.

Two rules keep the agent honest (:mod:`pw_ray.world.sight`): every transition adds the objects
visible from its resulting camera pose to ``z.seen``, and a physical action is executable only
when every object it names (and the slope, for ``put <obj> on slope``) has been seen on the
route; a camera move is executable only when its straight path crosses no solid geom and its
end keeps ``camera.clearance`` from all of them.
"""

from __future__ import annotations

import hashlib
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any, Protocol

import msgpack
import mujoco
import numpy as np

from pw_ray.config import RunConfig, WorldConfig
from pw_ray.errors import ActionNotExecutable, ConfigError, SceneError
from pw_ray.world.actions import PHYSICAL_KINDS, PUSH_DIRECTIONS, Action, Kind, camera_actions, parse_allowed
from pw_ray.world.camera import CameraPose, move_delta
from pw_ray.world.observation import Needs, Observation
from pw_ray.world.render import SceneRenderer
from pw_ray.world.scene import (
    NEAR_PLANE_ASPECT,
    ObjectInfo,
    ObjectSpec,
    Scene,
    geoms_aabb,
    load_scene,
    near_plane_reach,
    scene_body,
)
from pw_ray.world.sight import SightGrid
from pw_ray.world.state import SIGNATURE, Interaction, WorldState, decode_state
from pw_ray.world.transition import ObjectState, StepInfo, Transition

__all__ = ["ObjectState", "SceneSource", "Simulator", "StepInfo", "Transition", "parse_allowed"]


class SceneSource(Protocol):
    """Anything that can build its scene: a task record, a built-in scene."""

    @property
    def allowed_actions(self) -> Sequence[str] | None: ...

    def load_scene(self, config: WorldConfig) -> Scene: ...


def _world_config(config: WorldConfig | RunConfig | None) -> WorldConfig:
    if isinstance(config, RunConfig):
        return config.world
    if config is not None and not isinstance(config, WorldConfig):
        raise ConfigError(f"config must be a WorldConfig or a RunConfig, got {type(config).__name__}")
    return config or WorldConfig()


class Simulator:
    """One MuJoCo world for one scene. Use as a context manager or call :meth:`close`."""

    def __init__(
        self,
        scene: Scene,
        config: WorldConfig | RunConfig | None = None,
        *,
        allowed_actions: Iterable[str] | None = None,
    ) -> None:
        self.config: WorldConfig = _world_config(config)
        self.scene = scene
        self.model = scene.model
        self.data = mujoco.MjData(scene.model)
        self.allowed = parse_allowed(allowed_actions)
        self._state_size = mujoco.mj_stateSize(self.model, SIGNATURE)
        self._renderer = SceneRenderer(scene, self.config.render)
        render, camera = self.config.render, self.config.camera
        reach = near_plane_reach(scene.model, scene.camera_id, render.width / render.height)
        if reach > camera.clearance:
            raise ConfigError(
                f"world.render {render.width}x{render.height}: the near clipping plane's corners reach "
                f"{reach:.3f} m from the eye in scene {scene.name!r}, past world.camera.clearance "
                f"({camera.clearance} m), so surfaces in reach would be cut open; use an image at most "
                f"{NEAR_PLANE_ASPECT}:1 wide or a larger clearance"
            )
        self._sight = SightGrid(
            scene.model,
            scene.camera_id,
            scene.rig_body_id,
            scene.geom_label,
            scene.labels,
            aspect=render.width / render.height,
            min_deg=camera.seen_min_deg,
        )
        self._body = scene_body(scene)

    # -- construction ----------------------------------------------------------------------

    @classmethod
    def for_task(cls, task: SceneSource, config: WorldConfig | RunConfig | None = None) -> Simulator:
        """A simulator for a task record (or any :class:`SceneSource`)."""
        world = _world_config(config)
        return cls(task.load_scene(world), world, allowed_actions=task.allowed_actions)

    @classmethod
    def for_scene(
        cls,
        scene: Scene | str | Path,
        registry: Iterable[ObjectSpec | Mapping[str, Any]] | None = None,
        config: WorldConfig | RunConfig | None = None,
        *,
        allowed_actions: Iterable[str] | None = None,
        **scene_options: Any,
    ) -> Simulator:
        """A simulator for a bare scene: a :class:`Scene`, a built-in scene id, MJCF text or a file path."""
        world = _world_config(config)
        if isinstance(scene, Scene):
            return cls(scene, world, allowed_actions=allowed_actions)
        if isinstance(scene, str) and "<" not in scene:
            from pw_ray.world.builtin import builtin_scene

            source = builtin_scene(scene)
            return cls(source.load_scene(world), world, allowed_actions=allowed_actions or source.allowed_actions)
        if not isinstance(scene, (str, Path)):
            raise SceneError(
                f"scene must be a Scene, a built-in scene id, MJCF text or a path, got {type(scene).__name__}"
            )
        compiled = load_scene(scene, registry, camera=world.camera, **scene_options)
        return cls(compiled, world, allowed_actions=allowed_actions)

    def close(self) -> None:
        """Release the renderer (its GL context)."""
        self._renderer.close()

    def __enter__(self) -> Simulator:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # -- public API ------------------------------------------------------------------------

    @property
    def needs(self) -> Needs:
        """What :meth:`step` renders when not told: ``world.render.channels``, raw."""
        return Needs(channels=self.config.render.channels)

    @property
    def render_passes(self) -> int:
        """Render passes made so far."""
        return self._renderer.passes

    def _needs(self, needs: Needs | None) -> Needs:
        if needs is None:
            return self.needs
        if not isinstance(needs, Needs):
            raise ConfigError(f"needs must be a pw_ray.world.observation.Needs, got {type(needs).__name__}")
        return needs

    def reset(self, needs: Needs | None = None) -> Transition:
        """The scene's initial state, settled to rest, and the start view."""
        mujoco.mj_resetData(self.model, self.data)
        p = self.scene.start_camera
        self._set_camera(p)
        _, steps, at_rest = self._settle(None, p, None)
        ws = self._capture(Interaction(), p)
        return self._transition(ws, None, self._needs(needs), steps=steps, at_rest=at_rest)

    def restore(self, state: bytes) -> WorldState:
        """Load ``state`` into this simulator's MjData (validated) and run ``mj_forward``."""
        ws = decode_state(state, self.scene.fingerprint, self._state_size, self.scene.objects)
        mujoco.mj_setState(self.model, self.data, ws.s, SIGNATURE)
        mujoco.mj_forward(self.model, self.data)
        return ws

    def observe(self, state: bytes, needs: Needs | None = None) -> Observation:
        """Render ``state`` without acting."""
        ws = self.restore(state)
        return self._renderer.render(self.data, ws.p, self._needs(needs))

    def actions(self, state: bytes) -> list[Action]:
        """The executable actions in ``state``, in a stable order (camera first)."""
        return list(self._executable(self.restore(state)))

    def step(self, state: bytes, action: Action | str, needs: Needs | None = None) -> Transition:
        """Restore ``state``, apply ``action``, settle the physics and render the child.

        ``needs`` says what to render and ship (default :attr:`needs`); the intermediate frames of
        a physical action are kept when ``needs.frames`` is set.
        """
        needs = self._needs(needs)
        act, child, frames, steps, at_rest = self._act(state, action, needs if needs.frames else None)
        return self._transition(child, act, needs, frames=frames, steps=steps, at_rest=at_rest)

    def advance(self, state: bytes, action: Action | str, *, with_actions: bool = True) -> Transition:
        """Like :meth:`step` but without rendering (its ``observation`` is ``None``).

        Cheap enough to find duplicate worlds before paying for their images; :meth:`step` on the
        same inputs gives the same child bytes. ``with_actions=False`` leaves ``actions`` empty
        and skips their precondition checks (the camera body's path checks, docs/world.md), for
        callers that only compare worlds.
        """
        act, child, _, steps, at_rest = self._act(state, action, None)
        return self._transition(child, act, None, steps=steps, at_rest=at_rest, with_actions=with_actions)

    def _act(
        self, state: bytes, action: Action | str, frame_needs: Needs | None
    ) -> tuple[Action, WorldState, list[Observation], int, bool]:
        """Restore, check the preconditions, act and settle: (action, child, frames, steps, at rest).

        Frames are rendered only for a physical action and only with ``frame_needs``."""
        if not isinstance(action, Action):
            action = Action.parse(action)  # names a non-string (e.g. None) in an ActionParseError
        ws = self.restore(state)
        reason = self._why_not(ws, action)
        if reason is not None:
            raise ActionNotExecutable(f"{action.name!r} is not executable in scene {self.scene.name!r}: {reason}")
        if action.is_camera:
            p = self._camera_target(ws.p, action.kind)
            assert p is not None  # _why_not checked it
            self._set_camera(p)
            mujoco.mj_forward(self.model, self.data)
            return action, self._capture(ws.z, p), [], 0, True
        z = self._apply_physical(ws, action)
        frames, steps, at_rest = self._settle(z.held, ws.p, frame_needs)
        return action, self._capture(z, ws.p), frames, steps, at_rest

    def world_key(self, state: bytes) -> str:
        """Identity of the world in ``state`` regardless of simulated time: two states with the
        same key look and behave the same (e.g. after ``turn_left`` then ``turn_right``).
        Transitions carry it already (``Transition.key``)."""
        return _world_key(self.decode(state))

    def decode(self, state: bytes) -> WorldState:
        """Decode and validate ``state`` without touching the simulator."""
        return decode_state(state, self.scene.fingerprint, self._state_size, self.scene.objects)

    # -- internals -------------------------------------------------------------------------

    def _executable(self, ws: WorldState) -> tuple[Action, ...]:
        """The actions executable in ``ws``, which is loaded in ``data`` with kinematics up to date."""
        return tuple(a for a in self._candidates() if self._why_not(ws, a) is None)

    def _candidates(self) -> list[Action]:
        out = [a for a in camera_actions() if a.kind in self.allowed]
        objs = list(self.scene.objects.values())
        for kind in PHYSICAL_KINDS:
            if kind not in self.allowed:
                continue
            for o in objs:
                if kind is Kind.PLACE:
                    out += [Action(kind, obj=o.name, target=t.name) for t in objs if t.name != o.name]
                elif kind is Kind.PUT_INSIDE:
                    out += [Action(kind, obj=o.name, target=t.name) for t in objs if t.spec.container]
                elif kind is Kind.PUSH:
                    out += [Action(kind, obj=o.name, direction=d) for d in PUSH_DIRECTIONS]
                else:
                    out.append(Action(kind, obj=o.name))
        return out

    def _why_not(self, ws: WorldState, action: Action) -> str | None:
        """Why ``action`` is not executable in ``ws`` (``None`` when it is)."""
        if action.kind not in self.allowed:
            return f"action kind {action.kind.value!r} is not allowed here"
        if action.is_camera:
            goal = self._camera_target(ws.p, action.kind)
            if goal is None:
                return "the camera would leave the scene bounds or pass the pitch limit"
            if goal.pos != ws.p.pos:
                return self._body_blocks(ws.p, goal)
            return None
        obj = self.scene.object(action.obj or "")
        named = [obj.name] + ([action.target] if action.target else [])
        if action.kind is Kind.PUT_ON_SLOPE and (slope := self._slope()) is not None:
            named.append(slope.name)
        unseen = [name for name in named if name not in ws.z.seen]
        if unseen:
            self.scene.object(unseen[0])  # an unknown name is reported as such
            return f"{unseen[0]!r} has not been seen on this route"
        held = ws.z.held
        if action.kind is Kind.PICK_UP:
            if held is not None:
                return f"already holding {held!r}"
            if not obj.spec.graspable:
                return f"{obj.name!r} is not graspable"
            above = self._resting_on(obj)
            if above:
                # the reason names only objects the route has seen (it may reach an agent)
                seen = [name for name in above if name in ws.z.seen]
                return f"{', '.join(seen) if seen else 'something'} rests on {obj.name!r}"
            return None
        if action.kind is Kind.PUSH:
            if held is not None:
                return f"hands are not free (holding {held!r})"
            if not obj.movable or obj.spec.slope:
                return f"{obj.name!r} cannot be moved"
            return None
        # the rest put down the held object
        if held != obj.name:
            return f"not holding {obj.name!r}" + (f" (holding {held!r})" if held else " (holding nothing)")
        reason = self._why_not_put_down(ws, action, obj)
        if reason is None and self._in_drop_space(ws, action, obj):
            return f"the camera is where {obj.name!r} would come down: move it away first"
        return reason

    def _why_not_put_down(self, ws: WorldState, action: Action, obj: ObjectInfo) -> str | None:
        if action.kind is Kind.PUT_BACK:
            return None if ws.z.home is not None else "no recorded pick-up pose"
        if action.kind is Kind.PUT_ON_SLOPE:
            return None if self._slope() is not None else "the scene has no slope"
        target = self.scene.object(action.target or "")
        if target.name == obj.name:
            return "an object cannot be placed on itself"
        if action.kind is Kind.PLACE:
            if target.spec.slope or target.spec.container:
                return f"{target.name!r} is a {'slope' if target.spec.slope else 'container'}: use the matching action"
            return None
        if not target.spec.container:
            return f"{target.name!r} is not a container"
        olo, ohi = geoms_aabb(self.model, self.data, obj.geom_ids)
        tlo, thi = geoms_aabb(self.model, self.data, target.geom_ids)
        if np.any((ohi - olo)[:2] >= (thi - tlo)[:2]):
            return f"{obj.name!r} is too large to fit inside {target.name!r}"
        return None

    def _in_drop_space(self, ws: WorldState, action: Action, obj: ObjectInfo) -> bool:
        """Whether the camera's body lies in the space the held object passes through as it is put
        down (its drop column over the support, down to the support's floor), so that the object
        would land on or around the camera. The camera is a body: nothing is dropped onto it."""
        olo, ohi = geoms_aabb(self.model, self.data, obj.geom_ids)  # at its parking pose
        half = (ohi - olo) / 2
        drop = self.config.settle.drop_clearance
        if action.kind is Kind.PUT_BACK:
            assert ws.z.home is not None
            centre = np.asarray(ws.z.home[:3]) + (olo + ohi) / 2 - self.data.xpos[obj.body_id]
            lo, hi = centre - half, centre + half
        else:
            support = self._slope() if action.kind is Kind.PUT_ON_SLOPE else self.scene.object(action.target or "")
            assert support is not None
            slo, shi = geoms_aabb(self.model, self.data, support.geom_ids)
            if action.kind is Kind.PUT_ON_SLOPE:  # it may slide anywhere over the slope
                lo, hi = slo - np.array([*half[:2], 0.0]), shi + np.array([*half[:2], 0.0])
            else:
                mid = (slo + shi) / 2
                lo = np.array([mid[0] - half[0], mid[1] - half[1], slo[2]])
                hi = np.array([mid[0] + half[0], mid[1] + half[1], shi[2]])
            hi = hi + np.array([0.0, 0.0, drop + 2 * half[2]])
        margin = self.config.camera.clearance
        pos = np.asarray(ws.p.pos)
        return bool(np.all(pos >= lo - margin) and np.all(pos <= hi + margin))

    def _body_blocks(self, p: CameraPose, target: CameraPose) -> str | None:
        """Why the camera's body cannot move from ``p`` to ``target`` (``None`` when it can)."""
        start, end = np.asarray(p.pos), np.asarray(target.pos)
        crossed = self._body.crossing(self.data, start, end)
        if crossed is not None:
            return f"the camera would pass through {crossed}"
        clearance = self.config.camera.clearance
        near = self._body.nearest(self.data, end, clearance)
        if near is not None:
            return f"the camera would end {near[1]:.3f} m from {near[0]}, inside its clearance of {clearance} m"
        return None

    def _camera_target(self, p: CameraPose, kind: Kind) -> CameraPose | None:
        cam = self.config.camera
        delta = move_delta(p, kind, cam.move_step)
        if delta is not None:
            moved = p.moved(delta)
            return moved if self.scene.in_bounds(moved.pos) else None
        turn = cam.turn_step_deg
        if kind is Kind.TURN_LEFT:
            return p.turned(dyaw=turn)
        if kind is Kind.TURN_RIGHT:
            return p.turned(dyaw=-turn)
        limit = cam.pitch_limit_deg
        pitch = min(limit, p.pitch + turn) if kind is Kind.TURN_UP else max(-limit, p.pitch - turn)
        if pitch == p.pitch:
            return None
        return replace(p, pitch=pitch)

    def _set_camera(self, p: CameraPose) -> None:
        mid = self.scene.rig_mocap_id
        self.data.mocap_pos[mid] = p.pos
        self.data.mocap_quat[mid] = p.quat()

    def _resting_on(self, obj: ObjectInfo) -> list[str]:
        """Movable registry objects in contact with ``obj`` and above its centre."""
        geom_owner = {g: o for o in self.scene.objects.values() for g in o.geom_ids}
        mine = set(obj.geom_ids)
        z = self.data.xpos[obj.body_id][2]
        above: set[str] = set()
        for i in range(self.data.ncon):
            c = self.data.contact[i]
            for a, b in ((c.geom1, c.geom2), (c.geom2, c.geom1)):
                if a in mine and b in geom_owner:
                    other = geom_owner[b]
                    if other.name != obj.name and other.movable and self.data.xpos[other.body_id][2] > z:
                        above.add(other.name)
        return sorted(above)

    def _slope(self) -> ObjectInfo | None:
        return next((o for o in self.scene.objects.values() if o.spec.slope), None)

    def _apply_physical(self, ws: WorldState, action: Action) -> Interaction:
        obj = self.scene.object(action.obj or "")
        assert obj.qpos_adr is not None and obj.dof_adr is not None
        qpos, dof = obj.qpos_adr, obj.dof_adr
        placements = dict(ws.z.placements)
        if action.kind is Kind.PICK_UP:
            home = tuple(float(v) for v in self.data.qpos[qpos : qpos + 7])
            self._park(obj)
            return replace(ws.z, held=obj.name, home=home, placements=placements)
        if action.kind is Kind.PUSH:
            sign = 1.0 if action.direction in ("forward", "left") else -1.0
            axis = ws.p.forward() if action.direction in ("forward", "backward") else ws.p.left()
            self.data.qvel[dof : dof + 3] = sign * axis * self.config.settle.push_speed
            placements[obj.name] = f"pushed:{action.direction}"
            return replace(ws.z, held=None, home=None, placements=placements)
        # putting the held object down: its geoms are at the parking pose right now
        lo, hi = geoms_aabb(self.model, self.data, obj.geom_ids)
        body = self.data.xpos[obj.body_id]
        offset = np.array([body[0] - (lo[0] + hi[0]) / 2, body[1] - (lo[1] + hi[1]) / 2, body[2] - lo[2]])
        clearance = self.config.settle.drop_clearance
        if action.kind is Kind.PUT_BACK:
            assert ws.z.home is not None
            self.data.qpos[qpos : qpos + 7] = ws.z.home
            placements[obj.name] = "back"
        elif action.kind is Kind.PUT_ON_SLOPE:
            slope = self._slope()
            assert slope is not None
            point, tan = self._slope_drop_point(slope)
            lift = math.hypot((hi[0] - lo[0]) / 2, (hi[1] - lo[1]) / 2) * tan
            self.data.qpos[qpos : qpos + 3] = point + offset + np.array([0.0, 0.0, clearance + lift])
            placements[obj.name] = "slope"
        else:
            target = self.scene.object(action.target or "")
            tlo, thi = geoms_aabb(self.model, self.data, target.geom_ids)
            support = np.array([(tlo[0] + thi[0]) / 2, (tlo[1] + thi[1]) / 2, thi[2] + clearance])
            self.data.qpos[qpos : qpos + 3] = support + offset
            relation = "on" if action.kind is Kind.PLACE else "inside"
            placements[obj.name] = f"{relation}:{target.name}"
        self.data.qvel[dof : dof + 6] = 0.0
        return replace(ws.z, held=None, home=None, placements=placements)

    def _slope_drop_point(self, slope: ObjectInfo) -> tuple[np.ndarray, float]:
        """A point near the top edge of the slope's upper face, and the face's gradient."""
        boxes = [g for g in slope.geom_ids if self.model.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX]
        if not boxes:
            raise SceneError(f"slope {slope.name!r} needs a box geom to define its surface")
        g = boxes[0]
        rot = self.data.geom_xmat[g].reshape(3, 3)
        half = self.model.geom_size[g]
        up_axis = int(np.argmax(np.abs(rot[2])))
        normal = rot[:, up_axis] * np.sign(rot[2, up_axis])
        others = [a for a in range(3) if a != up_axis]
        face_center = self.data.geom_xpos[g] + normal * half[up_axis]
        corners = [
            face_center + su * rot[:, others[0]] * half[others[0]] + sv * rot[:, others[1]] * half[others[1]]
            for su in (-1, 1)
            for sv in (-1, 1)
        ]
        corners.sort(key=lambda c: float(c[2]))
        high_edge = (corners[2] + corners[3]) / 2
        point = 0.75 * high_edge + 0.25 * face_center
        tan = math.hypot(normal[0], normal[1]) / max(normal[2], 1e-6)
        return point, tan

    def _park(self, obj: ObjectInfo) -> None:
        assert obj.qpos_adr is not None and obj.dof_adr is not None and obj.parking is not None
        self.data.qpos[obj.qpos_adr : obj.qpos_adr + 3] = obj.parking
        self.data.qvel[obj.dof_adr : obj.dof_adr + 6] = 0.0

    def _settle(
        self, held: str | None, camera: CameraPose, frame_needs: Needs | None
    ) -> tuple[list[Observation], int, bool]:
        """Step until at rest (or the cap), keeping evenly spaced frames rendered with
        ``frame_needs`` (none when ``None``); ends with mj_forward."""
        cfg = self.config.settle
        keep_frames = frame_needs is not None
        if frame_needs is not None:
            # frames carry the run's channels that world.render.frame_channels allows, no thumbnail
            kept = tuple(c for c in frame_needs.channels if c in self.config.render.frame_channels)
            if not kept and frame_needs.image == "none":
                kept = ("rgb",)  # a frame shows at least its rgb
            frame_needs = replace(frame_needs, channels=kept, thumbnail=0)
        held_obj = self.scene.object(held) if held else None
        if held_obj is not None:
            self._park(held_obj)
        mujoco.mj_forward(self.model, self.data)
        frames: list[tuple[int, Observation]] = []
        stride = cfg.frame_every
        calm = 0
        steps = 0
        at_rest = False
        while steps < cfg.max_steps:
            mujoco.mj_step(self.model, self.data)
            steps += 1
            if held_obj is not None:
                self._park(held_obj)
            speed = float(np.max(np.abs(self.data.qvel))) if self.model.nv else 0.0
            calm = calm + 1 if speed < cfg.rest_velocity else 0
            if steps >= cfg.min_steps and calm >= cfg.rest_steps:
                at_rest = True
                break
            if keep_frames and steps % stride == 0:
                if len(frames) >= cfg.max_frames - 1:
                    # Keep the frames evenly spaced: drop every other one and halve the rate.
                    frames = [f for f in frames if f[0] % (2 * stride) == 0]
                    stride *= 2
                if steps % stride == 0:
                    mujoco.mj_forward(self.model, self.data)
                    assert frame_needs is not None
                    frames.append((steps, self._renderer.render(self.data, camera, frame_needs)))
        mujoco.mj_forward(self.model, self.data)
        return [f for _, f in frames], steps, at_rest

    def _capture(self, z: Interaction, p: CameraPose) -> WorldState:
        """The current data as a state; ``z.seen`` gains what the camera sees now (kinematics are
        up to date: every caller ran ``mj_forward`` after the last change)."""
        z = z.saw(self._sight.visible(self.data))
        s = np.empty(self._state_size)
        mujoco.mj_getState(self.model, self.data, s, SIGNATURE)
        omega = {
            name: tuple(float(v) for v in (*self.data.xpos[o.body_id], *self.data.xquat[o.body_id]))
            for name, o in self.scene.objects.items()
        }
        return WorldState(s=s, z=z, p=p, omega=omega)

    def _transition(
        self,
        ws: WorldState,
        action: Action | None,
        needs: Needs | None,
        *,
        frames: Sequence[Observation] = (),
        steps: int = 0,
        at_rest: bool = True,
        with_actions: bool = True,
    ) -> Transition:
        """The transition to ``ws`` (loaded in ``data``), rendered with ``needs`` unless ``None``."""
        obs = None if needs is None else self._renderer.render(self.data, ws.p, needs)
        objects = {
            name: ObjectState(
                pos=(pose[0], pose[1], pose[2]), quat=(pose[3], pose[4], pose[5], pose[6]), held=name == ws.z.held
            )
            for name, pose in ws.omega.items()
        }
        name = action.name if action is not None else None
        info = StepInfo(
            action=name, objects=objects, settle_steps=steps, at_rest=at_rest, sim_time=float(self.data.time)
        )
        physical = action is not None and not action.is_camera
        return Transition(
            state=ws.encode(self.scene.fingerprint),
            key=_world_key(ws),
            actions=self._executable(ws) if with_actions else (),
            observation=obs,
            info=info,
            frames=(*frames, obs) if physical and obs is not None and needs is not None and needs.frames else (),
            action=action,
        )


def _world_key(ws: WorldState) -> str:
    """See :meth:`Simulator.world_key`; from the decoded state in hand."""
    s = ws.s.copy()
    s[0] = 0.0  # mjSTATE_TIME comes first in the signature
    digest = hashlib.sha256(s.tobytes())
    digest.update(msgpack.packb([ws.z.to_dict(), ws.p.to_dict()], use_bin_type=True))
    return digest.hexdigest()[:32]
