"""Offscreen rendering of the agent camera: RGB, depth and registry-labelled segmentation.

A MuJoCo renderer is bound to the thread that created it, so a :class:`SceneRenderer` must be
used and closed on one thread (a simulator actor is a single-threaded process).
"""

from __future__ import annotations

import mujoco
import numpy as np

from pw_ray.config import RenderConfig
from pw_ray.errors import RenderError
from pw_ray.world.camera import CameraPose
from pw_ray.world.observation import Observation, SeenObject
from pw_ray.world.scene import Scene


class SceneRenderer:
    """One mujoco.Renderer for one scene, created lazily and closed explicitly."""

    def __init__(self, scene: Scene, config: RenderConfig) -> None:
        self._scene = scene
        self._config = config
        self._renderer: mujoco.Renderer | None = None

    def _ensure(self) -> mujoco.Renderer:
        if self._renderer is None:
            cfg = self._config
            try:
                renderer = mujoco.Renderer(self._scene.model, height=cfg.height, width=cfg.width)
            except Exception as exc:  # mujoco raises ValueError / RuntimeError / GL errors
                raise RenderError(
                    f"cannot create a {cfg.width}x{cfg.height} renderer for scene {self._scene.name!r} "
                    f"(is MUJOCO_GL=egl and Mesa's EGL installed?): {exc}"
                ) from exc
            renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = cfg.shadows
            renderer.scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = cfg.reflections
            self._renderer = renderer
        return self._renderer

    def render(self, data: mujoco.MjData, camera: CameraPose, channels: tuple[str, ...]) -> Observation:
        renderer = self._ensure()
        renderer.update_scene(data, camera=self._scene.camera_id)
        rgb = renderer.render().copy()
        depth = seg = None
        if "depth" in channels:
            renderer.enable_depth_rendering()
            depth = renderer.render().copy()
            renderer.disable_depth_rendering()
        if "segmentation" in channels:
            renderer.enable_segmentation_rendering()
            raw = renderer.render()
            renderer.disable_segmentation_rendering()
            seg = self._labels(raw)
        seen = {}
        if seg is not None:
            present = np.flatnonzero(np.bincount(seg.ravel(), minlength=len(self._scene.labels)))
            for index in present:
                if index:
                    spec = self._scene.objects[self._scene.labels[index]].spec
                    seen[spec.name] = SeenObject(category=spec.category, display_name=spec.display_name)
        return Observation(
            rgb=rgb,
            camera=camera,
            labels=self._scene.labels,
            depth=depth,
            segmentation=seg,
            fovy=float(self._scene.model.cam_fovy[self._scene.camera_id]),
            seen=seen,
        )

    def _labels(self, raw: np.ndarray) -> np.ndarray:
        ids, types = raw[..., 0], raw[..., 1]
        is_geom = (types == int(mujoco.mjtObj.mjOBJ_GEOM)) & (ids >= 0)
        out = np.zeros(ids.shape, dtype=np.uint16)
        out[is_geom] = self._scene.geom_label[ids[is_geom]]
        return out

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
