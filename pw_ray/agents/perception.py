"""Perception for the offline agents: what the rgb, depth and segmentation of an image show.

Depth pixels are back-projected into world points with the camera pose and field of view that
come with each observation, so an agent can measure positions, sizes and gaps of the objects
it has *seen*. Nothing here reads the scene registry or the simulator.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass

import numpy as np

from pw_ray.world.render import Observation

#: At most this many points per object and image (evenly subsampled), to keep merging cheap.
MAX_POINTS = 1500


@dataclass(frozen=True, eq=False)
class Percept:
    """One object as seen in one or more images."""

    name: str
    category: str
    display_name: str
    pixels: int
    """Visible pixels (the most in any single image when merged)."""
    points: np.ndarray
    """World points (N, 3) on the object's visible surface."""
    colour: tuple[float, float, float]
    views: int = 1
    """How many images it was seen in."""

    @property
    def centroid(self) -> np.ndarray:
        return self.points.mean(axis=0)

    @property
    def lo(self) -> np.ndarray:
        return np.percentile(self.points, 2, axis=0)

    @property
    def hi(self) -> np.ndarray:
        return np.percentile(self.points, 98, axis=0)


def world_points(obs: Observation) -> np.ndarray | None:
    """(H, W, 3) world coordinates of every pixel, or ``None`` without a depth channel."""
    if obs.depth is None:
        return None
    h, w = obs.depth.shape
    cam = obs.camera
    yaw, pitch = math.radians(cam.yaw), math.radians(cam.pitch)
    forward = np.array([math.cos(pitch) * math.cos(yaw), math.cos(pitch) * math.sin(yaw), math.sin(pitch)])
    left = np.array([-math.sin(yaw), math.cos(yaw), 0.0])
    up = np.cross(forward, left)
    focal = (h / 2) / math.tan(math.radians(obs.fovy) / 2)
    cols = (np.arange(w) + 0.5 - w / 2) / focal
    rows = (h / 2 - np.arange(h) - 0.5) / focal
    rays = forward + cols[None, :, None] * -left + rows[:, None, None] * up
    return np.asarray(cam.pos) + rays * obs.depth[..., None].astype(np.float64)


def perceive(obs: Observation) -> dict[str, Percept]:
    """Percepts of every registry object visible in ``obs`` (needs depth and segmentation)."""
    if obs.segmentation is None:
        return {}
    points = world_points(obs)
    out: dict[str, Percept] = {}
    for name, seen in obs.seen.items():
        mask = obs.segmentation == obs.labels.index(name)
        count = int(mask.sum())
        if not count:
            continue
        pts = points[mask] if points is not None else np.zeros((0, 3))
        if len(pts) > MAX_POINTS:
            pts = pts[np.linspace(0, len(pts) - 1, MAX_POINTS).astype(int)]
        colour = tuple(float(c) for c in obs.rgb[mask].mean(axis=0) / 255.0)
        out[name] = Percept(name, seen.category, seen.display_name, count, pts, colour)  # type: ignore[arg-type]
    return out


def merge(percepts: Iterable[Mapping[str, Percept]]) -> dict[str, Percept]:
    """Combine the percepts of several images: points pooled, best pixel count kept."""
    pooled: dict[str, list[Percept]] = {}
    for view in percepts:
        for name, p in view.items():
            pooled.setdefault(name, []).append(p)
    merged = {}
    for name, ps in pooled.items():
        best = max(ps, key=lambda p: p.pixels)
        pts = np.concatenate([p.points for p in ps]) if len(ps) > 1 else best.points
        merged[name] = Percept(
            name, best.category, best.display_name, best.pixels, pts, best.colour, views=sum(p.views for p in ps)
        )
    return merged


def min_gap(a: Percept, b: Percept) -> float:
    """Smallest distance between the visible surfaces of two objects (metres)."""
    pa, pb = a.points, b.points
    if not len(pa) or not len(pb):
        return math.inf
    best = math.inf
    for start in range(0, len(pa), 256):  # chunked to bound memory
        chunk = pa[start : start + 256]
        d = np.sqrt(((chunk[:, None, :] - pb[None, :, :]) ** 2).sum(axis=-1)).min()
        best = min(best, float(d))
    return best


def observed_voxels(obs: Observation, size: float = 0.03, max_range: float = 2.5) -> set[tuple[int, int, int]]:
    """Voxels (``size`` metres) holding surface points seen in ``obs`` within ``max_range`` metres."""
    points = world_points(obs)
    if points is None or obs.depth is None:
        return set()
    # every other row and column: coverage needs no more detail, and it is 4x cheaper
    points, depth = points[::2, ::2], obs.depth[::2, ::2]
    near = points[depth < max_range]
    if not len(near):
        return set()
    cells = np.unique(np.floor(near / size).astype(np.int64), axis=0)
    return {(int(a), int(b), int(c)) for a, b, c in cells}
