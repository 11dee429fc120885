"""Offscreen rendering of the agent camera: RGB, depth and registry-labelled segmentation.

rgb and depth come from one render pass; segmentation, which draws every geom in a flat id
colour, is a second pass made when it is asked for (or for depth, whose sky pixels it finds). A
frame whose depth is read is rendered without multisampling, so that its depth is bit for bit
``mujoco.Renderer``'s depth mode and its channels agree at each pixel's centre; an rgb-only frame
(what a VLM sees) keeps it. A renderer is used and closed on the thread that made it, and one GL
context per thread is shared by every scene rendered there. The reasons, and what each costs,
are in docs/world.md ("Rendering").
"""

from __future__ import annotations

import threading
from typing import Any

import mujoco
import numpy as np
from mujoco import gl_context

from pw_ray.config import MAX_RENDER_HEIGHT, MAX_RENDER_WIDTH, RenderConfig
from pw_ray.errors import RenderError
from pw_ray.world.camera import CameraPose
from pw_ray.world.imaging import encode_jpeg, encode_png, encode_thumbnail
from pw_ray.world.observation import EncodedImage, Needs, Observation, SeenObject
from pw_ray.world.scene import Scene

_thread = threading.local()


def _gl() -> Any:
    """The calling thread's GL context, current; ``None`` where MuJoCo has no GL backend to make
    one (the caller's own context is then current)."""
    if gl_context.GLContext is None:
        return None
    gl = getattr(_thread, "gl", None)
    if gl is None:
        # the size is unused by EGL, and only bounds the window buffer for OSMesa: MuJoCo renders
        # into its own offscreen framebuffer
        gl = _thread.gl = gl_context.GLContext(MAX_RENDER_WIDTH, MAX_RENDER_HEIGHT)
    gl.make_current()  # another library may have made its own current on this thread
    return gl


class _Context:
    """One MuJoCo render context and scene for one model, on the thread's GL context (what
    ``mujoco.Renderer`` holds), with or without multisampling."""

    def __init__(
        self, model: mujoco.MjModel, width: int, height: int, *, multisample: bool, config: RenderConfig
    ) -> None:
        self.width, self.height = width, height
        self.rect = mujoco.MjrRect(0, 0, width, height)
        self.scene = mujoco.MjvScene(model=model, maxgeom=10000)
        self.option = mujoco.MjvOption()
        self.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = config.shadows
        self.scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = config.reflections
        self.gl = _gl()
        # read when the context is made; the model is left as it was. The offscreen buffers are
        # the frame's size, not the model's 1280x960 bound, and no shadow map is made for a
        # renderer that draws no shadows (MuJoCo's default is 4096x4096): the same pixels, and a
        # scene opens faster (docs/world.md, "Measured cost")
        quality, buffer = model.vis.quality, model.vis.global_
        saved = quality.offsamples, quality.shadowsize, buffer.offwidth, buffer.offheight
        if not multisample:
            quality.offsamples = 0
        if not config.shadows:
            quality.shadowsize = 0
        buffer.offwidth, buffer.offheight = width, height
        try:
            self.mjr = mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_150.value)
        finally:
            quality.offsamples, quality.shadowsize, buffer.offwidth, buffer.offheight = saved
        self.mjr.readDepthMap = mujoco.mjtDepthMap.mjDEPTH_ZEROFAR  # reversed z, as mujoco.Renderer
        self.camera = mujoco.MjvCamera()
        self.camera.type = mujoco.mjtCamera.mjCAMERA_FIXED

    def render(
        self, model: mujoco.MjModel, data: mujoco.MjData, camera_id: int, *, depth: bool, segment: bool
    ) -> tuple[np.ndarray, np.ndarray | None]:
        """One pass: the rgb (or segment-id colours) and, if asked, the metric depth, top row first."""
        if self.gl is not None:  # the context it was made in (another may be current here)
            self.gl.make_current()
        # the framebuffer bound last may be another scene's, on the shared GL context
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN.value, self.mjr)
        self.camera.fixedcamid = camera_id
        mujoco.mjv_updateScene(
            model, data, self.option, None, self.camera, mujoco.mjtCatBit.mjCAT_ALL.value, self.scene
        )
        flags = self.scene.flags
        flags[mujoco.mjtRndFlag.mjRND_SEGMENT] = segment
        flags[mujoco.mjtRndFlag.mjRND_IDCOLOR] = segment
        rgb = np.empty((self.height, self.width, 3), dtype=np.uint8)
        raw = np.empty((self.height, self.width), dtype=np.float32) if depth else None
        try:
            mujoco.mjr_render(self.rect, self.scene, self.mjr)
            mujoco.mjr_readPixels(rgb, raw, self.rect, self.mjr)
        finally:
            flags[mujoco.mjtRndFlag.mjRND_SEGMENT] = False
            flags[mujoco.mjtRndFlag.mjRND_IDCOLOR] = False
        metric = (
            None if raw is None else _metric_depth(model, raw, orthographic=bool(self.scene.camera[0].orthographic))
        )
        if self.gl is not None:  # EGL and OSMesa read bottom row first
            rgb = np.flipud(rgb)
            metric = None if metric is None else np.flipud(metric)
        return np.ascontiguousarray(rgb), None if metric is None else np.ascontiguousarray(metric)

    def close(self) -> None:
        if self.gl is not None:  # the context it was made in; that stays, for the next scene
            self.gl.make_current()
        self.mjr.free()


def _metric_depth(model: mujoco.MjModel, raw: np.ndarray, *, orthographic: bool) -> np.ndarray:
    """Depth buffer values -> metres, exactly as ``mujoco.Renderer`` converts them (float32
    frustum constants as glFrustum has them, reversed z, float64 arithmetic, float32 result)."""
    extent = model.stat.extent
    znear = np.float32(model.vis.map.znear * extent)
    zfar = np.float32(model.vis.map.zfar * extent)
    z = raw.astype(np.float64)
    if orthographic:
        z = zfar - z * (zfar - znear)
    else:
        c = -(zfar + znear) / (zfar - znear)
        d = -(np.float32(2) * zfar * znear) / (zfar - znear)
        c = np.float32(-0.5) * c - np.float32(0.5)
        d = np.float32(-0.5) * d
        z = d / (z + c)
    return z.astype(np.float32)


def _segid(colours: np.ndarray) -> np.ndarray:
    """A segmentation pass's id colours as ids, decoded as ``mujoco.Renderer`` does: colour =
    scene geom's segid + 1, 0 where no geom was drawn."""
    c = colours.astype(np.int64)
    return c[..., 0] + (c[..., 1] << 8) + (c[..., 2] << 16)


class SceneRenderer:
    """Render contexts for one scene, created lazily (one with multisampling for rgb-only frames,
    one without for frames with depth or segmentation) and closed explicitly."""

    def __init__(self, scene: Scene, config: RenderConfig) -> None:
        self._scene = scene
        self._config = config
        self._contexts: dict[bool, _Context] = {}
        self.passes = 0
        """Render passes made so far (tests check that a pass is made only for a channel asked for)."""

    def _context(self, multisample: bool) -> _Context:
        ctx = self._contexts.get(multisample)
        if ctx is None:
            cfg = self._config
            try:
                ctx = _Context(self._scene.model, cfg.width, cfg.height, multisample=multisample, config=cfg)
            except Exception as exc:  # mujoco raises ValueError / RuntimeError / GL errors
                raise RenderError(
                    f"cannot create a {cfg.width}x{cfg.height} renderer for scene {self._scene.name!r} "
                    f"(is MUJOCO_GL=egl and Mesa's EGL installed?): {exc}"
                ) from exc
            self._contexts[multisample] = ctx
        return ctx

    def render(self, data: mujoco.MjData, camera: CameraPose, needs: Needs) -> Observation:
        """What ``needs`` asks for of the current data, seen from the agent camera."""
        model, cam = self._scene.model, self._scene.camera_id
        want_depth = "depth" in needs.channels
        want_seg = "segmentation" in needs.channels
        # multisampled only when no per-pixel channel must agree with the rgb (see the module doc)
        ctx = self._context(multisample=self._config.antialias and not (want_depth or want_seg))
        rgb, depth = ctx.render(model, data, cam, depth=want_depth, segment=False)
        self.passes += 1
        seg = None
        if want_seg or want_depth:
            colours, _ = ctx.render(model, data, cam, depth=False, segment=True)
            self.passes += 1
            segid = _segid(colours)
            if depth is not None:  # the sky is at the far plane, not on the skybox
                sky = _metric_depth(model, np.zeros(1, np.float32), orthographic=bool(ctx.scene.camera[0].orthographic))
                depth[segid == 0] = sky[0]
            seg = self._labels(ctx, segid) if want_seg else None
        seen = {}
        if seg is not None:
            present = np.flatnonzero(np.bincount(seg.ravel(), minlength=len(self._scene.labels)))
            for index in present:
                if index:
                    spec = self._scene.objects[self._scene.labels[index]].spec
                    seen[spec.name] = SeenObject(category=spec.category, display_name=spec.display_name)
        image = None
        if needs.image == "jpeg":
            image = EncodedImage(encode_jpeg(rgb, needs.quality), "image/jpeg")
        elif needs.image == "png":
            image = EncodedImage(encode_png(rgb), "image/png")
        return Observation(
            rgb if "rgb" in needs.channels else None,
            camera,
            self._scene.labels,
            depth,
            seg,
            float(model.cam_fovy[cam]),
            seen,
            image=image,
            thumbnail=encode_thumbnail(rgb, needs.thumbnail) if needs.thumbnail else b"",
        )

    def _labels(self, ctx: _Context, segid: np.ndarray) -> np.ndarray:
        """Registry labels from a segmentation pass's ids (see :func:`_segid`)."""
        scene = ctx.scene
        lut = np.zeros(scene.ngeom + 1, dtype=np.uint16)
        geom_type = int(mujoco.mjtObj.mjOBJ_GEOM)
        for g in scene.geoms[: scene.ngeom]:
            if g.segid != -1 and g.objtype == geom_type and g.objid >= 0:
                lut[g.segid + 1] = self._scene.geom_label[g.objid]
        return lut[np.minimum(segid, scene.ngeom)]

    def close(self) -> None:
        for ctx in self._contexts.values():
            ctx.close()
        self._contexts.clear()
