"""Scenes: an MJCF model plus an object registry, compiled once and cached by fingerprint.

A :class:`Scene` is immutable and may be shared by many simulators in one process. Loading
injects the agent camera rig (a mocap body carrying a camera, so the camera pose is part of
the restorable MuJoCo state) when the MJCF does not define one, and gives the rig a probe
sphere that collides with nothing and is never drawn: the camera's body for distance queries
(:mod:`pw_ray.world.sight`). A start camera inside or within ``camera.clearance`` of solid
geometry is refused.
"""

from __future__ import annotations

import hashlib
import json
import math
import threading
from collections import OrderedDict
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
from pydantic import ValidationError

from pw_ray.config import MAX_RENDER_HEIGHT, MAX_RENDER_WIDTH, CameraConfig
from pw_ray.errors import MJCFError, SceneError, UnknownObjectError
from pw_ray.world.camera import CAMERA_IN_RIG_QUAT, CameraPose
from pw_ray.world.registry import ObjectSpec
from pw_ray.world.sight import PROBE_GROUP, PROBE_RADIUS, CameraBody, geom_names

RIG_BODY = "pw_camera_rig"
RIG_CAMERA = "pw_camera"
RIG_PROBE = "pw_camera_probe"
#: Where held objects wait, far outside any scene and beyond the renderer's far plane.
PARKING_ORIGIN = np.array([5000.0, 5000.0, 5000.0])
PARKING_SPACING = 10.0


@dataclass(frozen=True)
class ObjectInfo:
    """Compiled facts about a registry object."""

    spec: ObjectSpec
    body_id: int
    geom_ids: tuple[int, ...]
    qpos_adr: int | None  # free joint qpos address (7 values), None if it has none
    dof_adr: int | None  # free joint dof address (6 values)
    parking: tuple[float, float, float] | None  # where it waits while held

    @property
    def name(self) -> str:
        return self.spec.name

    @property
    def movable(self) -> bool:
        return bool(self.spec.movable) and self.qpos_adr is not None


@dataclass(frozen=True)
class Scene:
    """A compiled MuJoCo model with its object registry, rig and bounds."""

    name: str
    model: mujoco.MjModel
    objects: Mapping[str, ObjectInfo]
    fingerprint: str
    start_camera: CameraPose
    camera_bounds: tuple[tuple[float, float, float], tuple[float, float, float]]
    rig_mocap_id: int
    camera_id: int
    geom_label: np.ndarray = field(repr=False)  # geom id -> 1 + registry index, 0 for none
    rig_body_id: int = -1
    probe_geom_id: int = -1
    """The rig's probe sphere (see :mod:`pw_ray.world.sight`)."""

    @property
    def labels(self) -> tuple[str, ...]:
        """Segmentation labels: index 0 is background / unregistered geometry."""
        return ("", *self.objects)

    def object(self, name: str) -> ObjectInfo:
        try:
            return self.objects[name]
        except KeyError:
            known = ", ".join(self.objects) or "none"
            raise UnknownObjectError(f"scene {self.name!r} has no object {name!r} (known objects: {known})") from None

    def in_bounds(self, pos: Iterable[float]) -> bool:
        lo, hi = self.camera_bounds
        return all(a - 1e-9 <= x <= b + 1e-9 for x, a, b in zip(pos, lo, hi, strict=True))


def model_fingerprint(model: mujoco.MjModel) -> str:
    """A stable hash of the compiled model (its MJB serialization)."""
    buf = np.zeros(mujoco.mj_sizeModel(model), dtype=np.uint8)
    mujoco.mj_saveModel(model, None, buf)
    return hashlib.sha256(buf.tobytes()).hexdigest()[:20]


def _parse_registry(registry: Iterable[ObjectSpec | Mapping[str, Any]] | None, where: str) -> list[ObjectSpec]:
    specs: list[ObjectSpec] = []
    for i, entry in enumerate(registry or ()):
        if isinstance(entry, ObjectSpec):
            specs.append(entry)
            continue
        try:
            specs.append(ObjectSpec.model_validate(entry))
        except ValidationError as exc:
            problems = "; ".join(f"{'.'.join(map(str, e['loc'])) or 'entry'}: {e['msg']}" for e in exc.errors())
            raise SceneError(f"{where}: object registry entry {i}: {problems}") from exc
    names = [s.name for s in specs]
    dupes = sorted({n for n in names if names.count(n) > 1})
    if dupes:
        raise SceneError(f"{where}: object registry names {dupes} more than once")
    return specs


def _spec_from_source(mjcf: str | Path, assets: Mapping[str, bytes] | None, where: str) -> mujoco.MjSpec:
    try:
        if isinstance(mjcf, Path):
            return mujoco.MjSpec.from_file(str(mjcf), assets=dict(assets or {}))
        return mujoco.MjSpec.from_string(mjcf, assets=dict(assets or {}))
    except ValueError as exc:
        raise MJCFError(f"{where}: invalid MJCF: {exc}") from exc


def _ensure_rig(spec: mujoco.MjSpec, start: CameraPose, cfg: CameraConfig, where: str) -> None:
    rig = spec.body(RIG_BODY)
    if rig is None:
        rig = spec.worldbody.add_body(name=RIG_BODY, mocap=True)
        rig.add_camera(name=RIG_CAMERA, quat=list(CAMERA_IN_RIG_QUAT), fovy=cfg.fovy_deg)
    else:
        if not rig.mocap:
            raise SceneError(f"{where}: body {RIG_BODY!r} must be a mocap body to act as the camera rig")
        if spec.camera(RIG_CAMERA) is None:
            raise SceneError(f"{where}: body {RIG_BODY!r} exists but has no camera {RIG_CAMERA!r}")
    if spec.geom(RIG_PROBE) is None:
        rig.add_geom(
            name=RIG_PROBE,
            type=mujoco.mjtGeom.mjGEOM_SPHERE,
            size=[PROBE_RADIUS, 0, 0],
            contype=0,
            conaffinity=0,
            group=PROBE_GROUP,
            rgba=[0, 0, 0, 0],
            mass=0,
        )
    rig.pos = list(start.pos)
    rig.quat = list(start.quat())
    # Let the renderer allocate frames up to the size RenderConfig allows, whatever the MJCF asks for.
    spec.visual.global_.offwidth = max(spec.visual.global_.offwidth, MAX_RENDER_WIDTH)
    spec.visual.global_.offheight = max(spec.visual.global_.offheight, MAX_RENDER_HEIGHT)


def _body_subtree_geoms(model: mujoco.MjModel, body_id: int, stop: set[int]) -> tuple[int, ...]:
    """Geoms of ``body_id`` and of its descendants that are not other registry bodies."""
    bodies = {body_id}
    for b in range(body_id + 1, model.nbody):
        parent = int(model.body_parentid[b])
        if parent in bodies and b not in stop:
            bodies.add(b)
    return tuple(g for g in range(model.ngeom) if int(model.geom_bodyid[g]) in bodies)


def _free_joint(model: mujoco.MjModel, body_id: int) -> tuple[int | None, int | None]:
    for j in range(model.njnt):
        if int(model.jnt_bodyid[j]) == body_id and model.jnt_type[j] == mujoco.mjtJoint.mjJNT_FREE:
            return int(model.jnt_qposadr[j]), int(model.jnt_dofadr[j])
    return None, None


def geoms_aabb(model: mujoco.MjModel, data: mujoco.MjData, geom_ids: Iterable[int]) -> tuple[np.ndarray, np.ndarray]:
    """World-frame axis-aligned bounding box of the given geoms (planes ignored)."""
    lo = np.full(3, np.inf)
    hi = np.full(3, -np.inf)
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], dtype=float)
    for g in geom_ids:
        if model.geom_type[g] == mujoco.mjtGeom.mjGEOM_PLANE:
            continue
        center = model.geom_aabb[g, :3]
        half = model.geom_aabb[g, 3:]
        corners = center + signs * half
        world = data.geom_xpos[g] + corners @ data.geom_xmat[g].reshape(3, 3).T
        lo = np.minimum(lo, world.min(axis=0))
        hi = np.maximum(hi, world.max(axis=0))
    return lo, hi


def build_scene(
    mjcf: str | Path,
    registry: Iterable[ObjectSpec | Mapping[str, Any]] | None = None,
    *,
    name: str | None = None,
    assets: Mapping[str, bytes] | None = None,
    start_camera: CameraPose | None = None,
    camera_bounds: tuple[Iterable[float], Iterable[float]] | None = None,
    camera: CameraConfig | None = None,
) -> Scene:
    """Compile a scene without the cache. Prefer :func:`load_scene`."""
    cfg = camera or CameraConfig()
    where = name or (str(mjcf) if isinstance(mjcf, Path) else "<mjcf string>")
    specs = _parse_registry(registry, where)
    spec = _spec_from_source(mjcf, assets, where)
    # Without a given start pose, compile once to find the objects' extent, then place the rig.
    provisional = start_camera or CameraPose(pos=(0.0, 0.0, 1.0))
    _ensure_rig(spec, provisional, cfg, where)
    try:
        model = spec.compile()
    except ValueError as exc:
        raise MJCFError(f"{where}: MuJoCo could not compile the model: {exc}") from exc

    objects: dict[str, ObjectInfo] = {}
    body_ids: dict[str, int] = {}
    for s in specs:
        bid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, s.body)
        if bid < 0:
            raise UnknownObjectError(f"{where}: registry object {s.name!r} names body {s.body!r}, which the MJCF lacks")
        body_ids[s.name] = bid
    stop = set(body_ids.values())
    parking_index = 0
    for s in specs:
        bid = body_ids[s.name]
        qadr, dadr = _free_joint(model, bid)
        movable = s.movable if s.movable is not None else qadr is not None
        if (movable or s.graspable) and qadr is None:
            raise SceneError(
                f"{where}: object {s.name!r} is movable or graspable but body {s.body!r} has no free joint"
            )
        parking = None
        if s.graspable:
            parking = tuple(float(v) for v in PARKING_ORIGIN + np.array([PARKING_SPACING * parking_index, 0.0, 0.0]))
            parking_index += 1
        objects[s.name] = ObjectInfo(
            spec=s.model_copy(update={"movable": movable}),
            body_id=bid,
            geom_ids=_body_subtree_geoms(model, bid, stop - {bid}),
            qpos_adr=qadr,
            dof_adr=dadr,
            parking=parking,  # type: ignore[arg-type]
        )
    slopes = [o.name for o in objects.values() if o.spec.slope]
    if len(slopes) > 1:
        raise SceneError(f"{where}: more than one object is marked as the slope: {slopes}")

    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    rig_body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, RIG_BODY)
    all_geoms = [g for info in objects.values() for g in info.geom_ids] or [
        g for g in range(model.ngeom) if int(model.geom_bodyid[g]) != rig_body
    ]
    lo, hi = geoms_aabb(model, data, all_geoms)
    if not np.all(np.isfinite(lo)):
        lo, hi = np.array([-1.0, -1.0, 0.0]), np.array([1.0, 1.0, 1.0])
    if start_camera is None:
        center = (lo + hi) / 2
        span = float(max(hi[0] - lo[0], hi[1] - lo[1], 0.5))
        eye = (float(center[0] - 1.2 * span), float(center[1]), float(hi[2] + 0.6 * span))
        start_camera = CameraPose.looking_at(eye, (float(center[0]), float(center[1]), float(center[2])))
        start_camera = CameraPose(start_camera.pos, start_camera.yaw, max(-cfg.pitch_limit_deg, start_camera.pitch))
    if camera_bounds is None:
        m = cfg.bounds_margin
        blo = np.minimum(lo - m, start_camera.pos)
        bhi = np.maximum(hi + m, start_camera.pos)
        blo[2] = min(lo[2] + 0.05, start_camera.pos[2])
        bounds = (tuple(map(float, blo)), tuple(map(float, bhi)))
    else:
        blo_in, bhi_in = (tuple(float(v) for v in b) for b in camera_bounds)
        if len(blo_in) != 3 or len(bhi_in) != 3:
            raise SceneError(f"{where}: camera_bounds must be two lists of 3 numbers")
        bounds = (blo_in, bhi_in)
    if start_camera != provisional:
        # Recompile with the rig at the computed start pose so the model's defaults carry it.
        rig = spec.body(RIG_BODY)
        rig.pos = list(start_camera.pos)
        rig.quat = list(start_camera.quat())
        model = spec.compile()
    camera_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, RIG_CAMERA)
    fit_near_plane(model, camera_id, cfg.clearance)
    scene = Scene(
        name=name or where,
        model=model,
        objects=objects,
        fingerprint=model_fingerprint(model),
        start_camera=start_camera,
        camera_bounds=bounds,  # type: ignore[arg-type]
        rig_mocap_id=int(model.body_mocapid[rig_body]),
        camera_id=camera_id,
        geom_label=_geom_labels(model, objects),
        rig_body_id=rig_body,
        probe_geom_id=mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, RIG_PROBE),
    )
    if not scene.in_bounds(start_camera.pos):
        raise SceneError(f"{where}: start camera position {start_camera.pos} lies outside camera_bounds {bounds}")
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    near = scene_body(scene).nearest(data, np.asarray(start_camera.pos), cfg.clearance)
    if near is not None:
        raise SceneError(
            f"{where}: start camera position {start_camera.pos} is {near[1]:.3f} m from {near[0]}, "
            f"closer than the camera clearance of {cfg.clearance} m"
        )
    return scene


#: The widest image (width / height) that :func:`fit_near_plane` fits the near plane for; the
#: simulator refuses a wider render whose near-plane corners would reach past the clearance.
NEAR_PLANE_ASPECT = 2.0


def near_plane_reach(model: mujoco.MjModel, camera_id: int, aspect: float) -> float:
    """Distance (m) from the eye to the corners of the near clipping plane."""
    half = math.tan(math.radians(float(model.cam_fovy[camera_id])) / 2)
    return float(model.vis.map.znear * model.stat.extent) * math.sqrt(1 + half**2 * (1 + aspect**2))


def fit_near_plane(model: mujoco.MjModel, camera_id: int, clearance: float) -> None:
    """Bring the near clipping plane within half the camera's clearance.

    The renderer cuts away geometry nearer than ``znear x extent``; MuJoCo's default znear is
    0.01 of the model's extent, which for a room-scale scene (extent ~20 m) reaches 0.2 m, past
    the camera's clearance: a pose the body allows would then clip a wall open and show what is
    behind it. Half the clearance leaves the same 2x margin as the built-in scenes have, which
    this leaves as they are.
    """
    reach = near_plane_reach(model, camera_id, NEAR_PLANE_ASPECT)
    if reach > clearance / 2:
        model.vis.map.znear *= clearance / 2 / reach


def scene_body(scene: Scene) -> CameraBody:
    """The camera-body queries for ``scene``'s model."""
    names = geom_names(scene.model, scene.geom_label, scene.labels)
    return CameraBody(scene.model, scene.rig_body_id, scene.probe_geom_id, names)


def _geom_labels(model: mujoco.MjModel, objects: Mapping[str, ObjectInfo]) -> np.ndarray:
    labels = np.zeros(model.ngeom, dtype=np.uint16)
    for index, info in enumerate(objects.values(), start=1):
        labels[list(info.geom_ids)] = index
    return labels


class SceneCache:
    """Compiled scenes by source hash, also findable by model fingerprint (thread-safe LRU)."""

    def __init__(self, capacity: int = 64) -> None:
        self._capacity = capacity
        self._by_source: OrderedDict[str, Scene] = OrderedDict()
        self._lock = threading.Lock()

    def get_or_build(self, key: str, build: Any) -> Scene:
        with self._lock:
            if key in self._by_source:
                self._by_source.move_to_end(key)
                return self._by_source[key]
        scene: Scene = build()
        with self._lock:
            self._by_source[key] = scene
            while len(self._by_source) > self._capacity:
                self._by_source.popitem(last=False)
        return scene

    def by_fingerprint(self, fingerprint: str) -> Scene | None:
        with self._lock:
            for scene in self._by_source.values():
                if scene.fingerprint == fingerprint:
                    return scene
        return None

    def __len__(self) -> int:
        return len(self._by_source)


SCENES = SceneCache()


def load_scene(
    mjcf: str | Path,
    registry: Iterable[ObjectSpec | Mapping[str, Any]] | None = None,
    *,
    name: str | None = None,
    assets: Mapping[str, bytes] | None = None,
    start_camera: CameraPose | None = None,
    camera_bounds: tuple[Iterable[float], Iterable[float]] | None = None,
    camera: CameraConfig | None = None,
) -> Scene:
    """Load a scene from MJCF text or a file path, compiling it only once per process.

    ``mjcf`` given as :class:`pathlib.Path` is read from disk (relative includes and meshes
    resolve against it); a ``str`` is MJCF text.
    """
    specs = _parse_registry(registry, name or "<scene>")
    source = mjcf.read_bytes() if isinstance(mjcf, Path) and mjcf.is_file() else str(mjcf).encode()
    h = hashlib.sha256(source)
    h.update(json.dumps([s.model_dump() for s in specs], sort_keys=True).encode())
    for key in sorted(assets or {}):
        h.update(key.encode())
        h.update((assets or {})[key])
    h.update(repr((name, start_camera, camera_bounds and [list(b) for b in camera_bounds], camera)).encode())
    if isinstance(mjcf, Path):
        h.update(str(mjcf.resolve()).encode())
    return SCENES.get_or_build(
        h.hexdigest(),
        lambda: build_scene(
            mjcf, specs, name=name, assets=assets, start_camera=start_camera, camera_bounds=camera_bounds, camera=camera
        ),
    )
