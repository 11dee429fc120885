"""Rendering: channels, registry-labelled segmentation, shadows off by default, encoding."""

from __future__ import annotations

import numpy as np
import pytest

from pw_ray import Simulator
from pw_ray.config import RenderConfig, WorldConfig
from pw_ray.errors import RenderError
from pw_ray.world import decode_image, encode_jpeg, encode_png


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


def test_rgb_only_config(world_config: WorldConfig) -> None:
    cfg = world_config.model_copy(update={"render": RenderConfig(width=96, height=72, channels=("rgb",))})
    with Simulator.for_scene("tabletop", config=cfg) as sim:
        obs = sim.reset().observation
    assert obs.depth is None and obs.segmentation is None
    with pytest.raises(RenderError, match="without the 'segmentation'"):
        obs.visible_pixels()
