"""Rendering: channels, registry-labelled segmentation, shadows off by default, encoding."""

from __future__ import annotations

import io

import numpy as np
import pytest
from PIL import Image

from pw_ray import Simulator
from pw_ray.config import RenderConfig, WorldConfig
from pw_ray.errors import RenderError
from pw_ray.tasks import load_tasks
from pw_ray.world import decode_image, encode_jpeg, encode_png
from pw_ray.world.imaging import encode_thumbnail


@pytest.fixture(scope="module")
def sim(world_config: WorldConfig):
    with Simulator.for_scene("tabletop", config=world_config) as s:
        yield s


def test_channels_and_shapes(sim: Simulator) -> None:
    obs = sim.reset().observation
    assert obs.rgb.shape == (72, 96, 3) and obs.rgb.dtype == np.uint8
    assert obs.depth is not None and obs.depth.shape == (72, 96) and obs.depth.dtype == np.float32
    assert obs.segmentation is not None and obs.segmentation.shape == (72, 96)
    assert 0.3 < float(obs.depth.min()) < float(obs.depth.max())


def test_segmentation_uses_registry_names(sim: Simulator) -> None:
    root = sim.reset()
    visible = root.observation.visible_pixels()
    assert {"red_cube", "table", "tray"} <= set(visible)
    assert "yellow_block" not in visible  # hidden behind the screen in the start view
    held = sim.step(root.state, "pick_up red_cube")
    assert "red_cube" not in held.observation.visible_pixels()
    mask = root.observation.mask("red_cube")
    assert mask.sum() == visible["red_cube"]
    assert root.observation.rgb[mask][:, 0].mean() > 150  # the red cube is red
    with pytest.raises(RenderError, match="'unicorn'"):
        root.observation.mask("unicorn")


def test_frames_use_frame_channels(sim: Simulator) -> None:
    child = sim.step(sim.reset().state, "push red_cube left")
    *intermediate, last = child.frames
    assert last is child.observation
    for frame in intermediate:
        assert frame.segmentation is not None and frame.depth is None


def test_shadows_are_off_by_default_and_configurable(world_config: WorldConfig) -> None:
    assert RenderConfig().shadows is False
    shadowed = world_config.model_copy(update={"render": RenderConfig(width=96, height=72, shadows=True)})
    with Simulator.for_scene("tabletop", config=shadowed) as sim:
        dark = sim.reset().observation.rgb
    with Simulator.for_scene("tabletop", config=world_config) as sim:
        plain = sim.reset().observation.rgb
    assert not np.array_equal(dark, plain)


def test_png_round_trip_and_jpeg(sim: Simulator) -> None:
    rgb = sim.reset().observation.rgb
    assert np.array_equal(decode_image(encode_png(rgb)), rgb)
    jpeg = encode_jpeg(rgb)
    assert jpeg[:2] == b"\xff\xd8" and decode_image(jpeg).shape == rgb.shape


def test_a_thumbnail_is_an_optimized_jpeg_of_the_same_pixels(sim: Simulator) -> None:
    rgb = sim.reset().observation.rgb
    thumb = encode_thumbnail(rgb, 48)
    small = Image.fromarray(rgb)
    small.thumbnail((48, 48))
    plain = io.BytesIO()
    small.save(plain, format="JPEG", quality=80)  # the same encoding, without optimized Huffman tables
    assert max(decode_image(thumb).shape[:2]) == 48
    assert np.array_equal(decode_image(thumb), decode_image(plain.getvalue())) and len(thumb) < len(plain.getvalue())


def test_rgb_only_config(world_config: WorldConfig) -> None:
    cfg = world_config.model_copy(update={"render": RenderConfig(width=96, height=72, channels=("rgb",))})
    with Simulator.for_scene("tabletop", config=cfg) as sim:
        obs = sim.reset().observation
    assert obs.depth is None and obs.segmentation is None
    with pytest.raises(RenderError, match="without the 'segmentation'"):
        obs.visible_pixels()


def test_rendering_works_when_mujoco_was_imported_first() -> None:
    """Importing mujoco before pw_ray (no MUJOCO_GL set) must still render headless."""
    import os
    import subprocess
    import sys

    code = (
        "import mujoco, pw_ray\n"
        "from pw_ray.config import RenderConfig, WorldConfig\n"
        "sim = pw_ray.Simulator.for_scene('tabletop', config=WorldConfig(render=RenderConfig(width=32, height=24)))\n"
        "print(sim.reset().observation.rgb.shape)\n"
    )
    env = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "PYOPENGL_PLATFORM")}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=60)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.strip() == "(24, 32, 3)"


def test_scenes_sharing_the_threads_gl_context_render_as_alone(world_config: WorldConfig) -> None:
    # every scene's render context lives on the thread's one GL context: a scene drawn between
    # two frames of another must not change the other's bytes (nor leave its framebuffer bound)
    def frames(sim: Simulator) -> list[bytes]:
        root = sim.reset()
        obs = [root.observation] + [sim.step(root.state, a).observation for a in sim.actions(root.state)[:2]]
        return [o.rgb.tobytes() + o.depth.tobytes() + o.segmentation.tobytes() for o in obs]

    big = world_config.model_copy(update={"render": RenderConfig(width=160, height=120)})
    task = load_tasks("builtin:mini")[0]
    with Simulator.for_scene("tabletop", config=world_config) as sim:
        alone = frames(sim)
    with Simulator.for_scene("tabletop", config=world_config) as a, Simulator.for_task(task, big) as b:
        a.reset()  # a's render context is made first, b's is bound last
        other = frames(b)
        assert frames(a) == alone
        with Simulator.for_task(task, big) as c:
            assert frames(c) == other
    with Simulator.for_scene("tabletop", config=world_config) as sim:
        assert frames(sim) == alone  # after the others' contexts were freed
