"""What the agent camera saw, as plain arrays or encoded images (no MuJoCo): the type agents and
the search use, and :class:`Needs`, what a run asks the world to render and ship for it."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from pw_ray.config import Channel
from pw_ray.errors import ConfigError, RenderError
from pw_ray.world.camera import CameraPose
from pw_ray.world.imaging import decode_image, encode_png

ImageFormat = Literal["none", "jpeg", "png"]
CHANNELS: tuple[Channel, ...] = ("rgb", "depth", "segmentation")


@dataclass(frozen=True)
class Needs:
    """What the agents (and the trace) of a run use of each observation.

    ``channels`` are the raw arrays shipped with it; ``image`` an encoded copy of its rgb made
    where it was rendered (a VLM run ships only that: ``channels=()``); ``thumbnail`` a small
    JPEG of it (0 = none); ``frames`` whether physical actions keep their intermediate frames.
    """

    channels: tuple[Channel, ...] = CHANNELS
    image: ImageFormat = "none"
    quality: int = 90
    """JPEG quality of ``image``."""
    thumbnail: int = 0
    """Longer side of the thumbnail in pixels (0 = none)."""
    frames: bool = True

    def __post_init__(self) -> None:
        unknown = [c for c in self.channels if c not in CHANNELS]
        if unknown or len(set(self.channels)) != len(self.channels):
            raise ConfigError(f"observation channels {list(self.channels)}: each of {list(CHANNELS)} at most once")
        if not self.channels and self.image == "none":
            raise ConfigError("observation needs: no raw channel and no encoded image would ship nothing to see")
        if not 1 <= self.quality <= 95:
            raise ConfigError(f"observation needs: JPEG quality {self.quality} is outside 1..95")


@dataclass(frozen=True)
class EncodedImage:
    """An image encoded where it was rendered."""

    data: bytes = field(repr=False)
    media_type: str
    """``image/jpeg`` or ``image/png``."""


@dataclass(frozen=True)
class SeenObject:
    """What recognising a visible object tells an agent: its category and display name."""

    category: str
    display_name: str


@dataclass(frozen=True, eq=False, init=False)
class Observation:
    """What the agent camera sees. ``segmentation`` holds indices into ``labels``.

    The rgb is held raw (``pixels``), encoded (``image``), or both; :attr:`rgb` gives the array
    either way (decoding the image when only that was shipped).

    ``seen`` describes only the registry objects visible in this image, so an agent learns an
    object's category by seeing it, as a vision model would, and never from the registry.
    """

    pixels: np.ndarray | None
    camera: CameraPose
    labels: tuple[str, ...]
    depth: np.ndarray | None
    segmentation: np.ndarray | None
    fovy: float
    """Vertical field of view of the camera, degrees."""
    seen: Mapping[str, SeenObject]
    """Category and display name of each registry object visible in this image."""
    image: EncodedImage | None
    thumbnail: bytes
    """A small JPEG of it (empty when not asked for)."""

    def __init__(
        self,
        rgb: np.ndarray | None = None,
        camera: CameraPose | None = None,
        labels: tuple[str, ...] = ("",),
        depth: np.ndarray | None = None,
        segmentation: np.ndarray | None = None,
        fovy: float = 45.0,
        seen: Mapping[str, SeenObject] | None = None,
        *,
        image: EncodedImage | None = None,
        thumbnail: bytes = b"",
        pixels: np.ndarray | None = None,
    ) -> None:
        # ``pixels`` is the field's own name, which dataclasses.replace passes
        rgb = rgb if rgb is not None else pixels
        if rgb is None and image is None:
            raise RenderError("an observation needs its rgb, raw or encoded")
        if camera is None:
            raise RenderError("an observation needs the camera pose it was seen from")
        for name, value in (
            ("pixels", rgb), ("camera", camera), ("labels", labels), ("depth", depth),
            ("segmentation", segmentation), ("fovy", fovy), ("seen", seen or {}), ("image", image),
            ("thumbnail", thumbnail),
        ):  # fmt: skip
            object.__setattr__(self, name, value)

    def __repr__(self) -> str:
        held = [
            n
            for n, v in (("rgb", self.pixels), ("depth", self.depth), ("segmentation", self.segmentation))
            if v is not None
        ]
        if self.image is not None:
            held.append(self.image.media_type)
        return f"Observation(camera={self.camera!r}, holds={held})"

    @property
    def rgb(self) -> np.ndarray:
        """The (H, W, 3) uint8 image: the raw array, else the encoded image decoded."""
        if self.pixels is not None:
            return self.pixels
        assert self.image is not None  # __init__ requires one of them
        return decode_image(self.image.data)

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
        if self.image is not None and self.image.media_type == "image/png":
            return self.image.data
        return encode_png(self.rgb)
