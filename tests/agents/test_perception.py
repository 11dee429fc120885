"""Perception's image measures: an object measured in its window is measured as in the frame."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pw_ray.agents.perception import _cut, _window, camera_rays


@settings(max_examples=300, deadline=None)
@given(
    st.integers(2, 9),
    st.integers(2, 9),
    st.floats(0.05, 0.9),
    st.integers(0, 2**32 - 1),
)
def test_the_cut_in_an_objects_window_is_the_cut_in_the_frame(rows: int, cols: int, share: float, seed: int) -> None:
    """Masks anywhere, on the frame's edges included, with nearer surfaces round them at random."""
    rng = np.random.default_rng(seed)
    mask = rng.random((rows, cols)) < share
    if not mask.any():
        mask[rng.integers(rows), rng.integers(cols)] = True
    depth = rng.choice([1.0, 1.1, 0.9, 1.5], size=(rows, cols))  # steps above and below DEPTH_STEP
    height = rng.random((rows, cols))
    cut, over = _cut(mask, depth, height)
    window = _window(mask)
    window_cut, window_over = _cut(mask[window], depth[window], height[window])
    np.testing.assert_array_equal(window_cut, cut[window])
    np.testing.assert_array_equal(window_over, over[window])
    outside = np.ones_like(mask)
    outside[window] = False
    assert not cut[outside].any() and np.all(over[outside] == -np.inf)  # the window holds every cut


def test_camera_rays_are_shared_read_only() -> None:
    rays = camera_rays(30.0, -20.0, 45.0, 24, 32)
    assert camera_rays(30.0, -20.0, 45.0, 24, 32) is rays
    with pytest.raises(ValueError):
        rays[0, 0, 0] = 0.0  # a caller writing into them would change every later image's points
