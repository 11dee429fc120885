"""What the agent camera saw, as plain arrays (no MuJoCo): the type agents and the search use."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from pw_ray.errors import RenderError
from pw_ray.world.camera import CameraPose
from pw_ray.world.imaging import encode_png


@dataclass(frozen=True)
class SeenObject:
    """What recognising a visible object tells an agent: its category and display name."""

    category: str
    display_name: str


@dataclass(frozen=True, eq=False)
class Observation:
    """What the agent camera sees. ``segmentation`` holds indices into ``labels``.

    ``seen`` describes only the registry objects visible in this image, so an agent learns an
    object's category by seeing it, as a vision model would, and never from the registry.
    """

    rgb: np.ndarray
    camera: CameraPose
    labels: tuple[str, ...]
    depth: np.ndarray | None = field(default=None, repr=False)
    segmentation: np.ndarray | None = field(default=None, repr=False)
    fovy: float = 45.0
    """Vertical field of view of the camera, degrees."""
    seen: Mapping[str, SeenObject] = field(default_factory=dict, repr=False)
    """Category and display name of each registry object visible in this image."""

    def mask(self, name: str) -> np.ndarray:
        """Boolean mask of the pixels showing registry object ``name``."""
        if self.segmentation is None:
            raise RenderError("this observation was rendered without the 'segmentation' channel")
        try:
            index = self.labels.index(name)
        except ValueError:
            raise RenderError(f"{name!r} is not a registry object of this scene (labels: {self.labels[1:]})") from None
        if index == 0:
            raise RenderError("the empty label is background, not an object")
        return self.segmentation == index

    def visible_pixels(self) -> dict[str, int]:
        """Pixel count of every registry object that is visible."""
        if self.segmentation is None:
            raise RenderError("this observation was rendered without the 'segmentation' channel")
        counts = np.bincount(self.segmentation.ravel(), minlength=len(self.labels))
        return {self.labels[i]: int(c) for i, c in enumerate(counts) if i and c}

    def png(self) -> bytes:
        return encode_png(self.rgb)
