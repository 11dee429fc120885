"""Perception for the offline agents: what the rgb, depth and segmentation of an image show.

Depth pixels are back-projected into world points with the camera pose and field of view that
come with each observation, so an agent can measure positions, sizes and gaps of the objects
it has *seen*. An object is known only by what segmentation shows of it (``Observation.seen``:
its category and display name once visible), never by the scene's full label list. Nothing
here reads the scene registry or the simulator.
"""

from __future__ import annotations

import colorsys
import functools
import math
import weakref
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from pw_ray.world.observation import Observation

#: At most this many points per object and image (evenly subsampled), to keep merging cheap.
MAX_POINTS = 1500

#: Depth step (metres) between neighbouring pixels that marks another surface in front: an
#: object's own surface changes depth from one pixel to the next by about a pixel's footprint
#: (6 mm at a tabletop's 1.2 m) times its slope, so a step of the agents' 2 cm voxel is an edge.
#: Within the same 2 cm of an object's highest point, a visible point counts as its top.
DEPTH_STEP = 0.02

#: Basic colour terms (Berlin & Kay) by hue in degrees; greys are told apart by saturation.
HUES = {"red": 0.0, "orange": 30.0, "yellow": 55.0, "green": 120.0, "blue": 225.0, "purple": 280.0, "pink": 330.0}
ACHROMATIC = ("black", "grey", "gray", "white")
COLOUR_WORDS = frozenset(HUES) | frozenset(ACHROMATIC) | {"brown"}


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
    distance: float = 1.0
    """Camera distance (metres) of the image where it was seen best."""
    top_seen: bool = True
    """Whether an image showed the object's highest visible points with its silhouette uncut
    there (inside the frame, nothing nearer beside them): then its top was seen, not cut off by
    an occluder such as a shelf above it, and the highest point measured is the top."""
    whole: bool = True
    """Whether an image showed its silhouette with no edge cut, by the frame or by a nearer
    surface beside it: then every extent measured in that image is the object's own, not a
    lower bound."""
    cover: float | None = None
    """Where no image showed its top but a nearer surface cut it off there (a cabinet's roof): the
    height of that surface's highest pixel beside the cut, up to which the hidden top may reach
    (seen from above it, a line of sight past that pixel only descends). ``None`` otherwise."""
    top_sight: tuple[float, float, float] = (0.0, 0.0, -1.0)
    """Unit direction from the camera to the object's highest visible points, in the image that
    looked down on them most steeply (straight down: (0, 0, -1))."""

    @cached_property
    def centroid(self) -> np.ndarray:
        return self.points.mean(axis=0)

    @cached_property
    def lo(self) -> np.ndarray:
        return np.percentile(self.points, 2, axis=0)

    @cached_property
    def hi(self) -> np.ndarray:
        return np.percentile(self.points, 98, axis=0)

    @property
    def top_elevation(self) -> float:
        """Sine of the angle at which the camera looked down onto the object's top (1 from straight
        above, 0 level with it, below 0 from underneath): a horizontal face foreshortens by this
        factor along the line of sight."""
        return -self.top_sight[2]

    @property
    def colour_name(self) -> str:
        """The colour word a viewer would use: from the display name if it has one, else measured."""
        for word in self.display_name.lower().split():
            if word in COLOUR_WORDS:
                return "grey" if word == "gray" else word
        return colour_name(self.colour)


def colour_name(rgb: tuple[float, float, float]) -> str:
    """Nearest basic colour term of a mean rgb (0..1): by hue, or by lightness when unsaturated."""
    h, s, v = colorsys.rgb_to_hsv(*rgb)
    if s < 0.25:
        return "black" if v < 0.2 else "white" if v > 0.85 else "grey"
    hue = h * 360.0
    return min(HUES, key=lambda n: min(abs(hue - HUES[n]), 360.0 - abs(hue - HUES[n])))


def focal_pixels(obs: Observation) -> float:
    """Focal length in pixels (square pixels, vertical field of view ``obs.fovy``)."""
    return (obs.rgb.shape[0] / 2) / math.tan(math.radians(obs.fovy) / 2)


def camera_basis(yaw: float, pitch: float) -> np.ndarray:
    """The camera's axes as rows, in world coordinates: forward (the optical axis), image right,
    image up (degrees; no roll). A point's camera coordinates are ``basis @ (point - pos)``."""
    y, p = math.radians(yaw), math.radians(pitch)
    forward = np.array([math.cos(p) * math.cos(y), math.cos(p) * math.sin(y), math.sin(p)])
    left = np.array([-math.sin(y), math.cos(y), 0.0])
    return np.stack([forward, -left, np.cross(forward, left)])


@functools.lru_cache(maxsize=64)
def camera_rays(yaw: float, pitch: float, fovy: float, height: int, width: int) -> np.ndarray:
    """(H, W, 3) ray directions scaled so that ``pos + ray * depth`` is a pixel's world point
    (each ray's component along the optical axis is 1; MuJoCo depth is distance along that axis).

    Read-only and cached by orientation: every role measures the same images (perception, the
    occupancy scan, the support samples), and sibling views share a pose, so most images' rays
    were computed already; 64 of them at 320x240 hold 59 MB."""
    forward, right, up = camera_basis(yaw, pitch)
    focal = (height / 2) / math.tan(math.radians(fovy) / 2)
    cols = (np.arange(width) + 0.5 - width / 2) / focal
    rows = (height / 2 - np.arange(height) - 0.5) / focal
    rays = forward + cols[None, :, None] * right + rows[:, None, None] * up
    rays.setflags(write=False)
    return rays


def seen_past(obs: Observation, points: np.ndarray, margin: float) -> np.ndarray:
    """Which world ``points`` (N, 3) ``obs`` saw past: each lies inside the frame, and the surface
    its pixel shows is more than ``margin`` (metres along the optical axis) beyond it, so the
    line of sight went through it. Without depth, none."""
    if obs.depth is None or not len(points):
        return np.zeros(len(points), dtype=bool)
    cam = obs.camera
    local = (np.asarray(points, dtype=float) - np.asarray(cam.pos)) @ camera_basis(cam.yaw, cam.pitch).T
    height, width = obs.depth.shape
    focal = focal_pixels(obs)
    z = local[:, 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        col = np.floor(local[:, 1] / z * focal + width / 2)
        row = np.floor(height / 2 - local[:, 2] / z * focal)
    inside = (z > 1e-6) & (col >= 0) & (col < width) & (row >= 0) & (row < height)
    out = np.zeros(len(points), dtype=bool)
    at = np.flatnonzero(inside)
    out[at] = obs.depth[row[at].astype(np.intp), col[at].astype(np.intp)] > z[at] + margin
    return out


def world_points(obs: Observation, pixels: tuple[slice, slice] = (slice(None), slice(None))) -> np.ndarray | None:
    """World coordinates of the pixels ``pixels`` selects (rows, columns; all by default):
    (H', W', 3), or ``None`` without a depth channel."""
    if obs.depth is None:
        return None
    cam = obs.camera
    rays = camera_rays(cam.yaw, cam.pitch, obs.fovy, *obs.depth.shape)[pixels]
    return np.asarray(cam.pos) + rays * obs.depth[pixels][..., None].astype(np.float64)


#: Percepts per image, kept as long as the image is: every role measures the same images.
_PERCEPTS: weakref.WeakKeyDictionary[Observation, dict[str, Percept]] = weakref.WeakKeyDictionary()


def perceive(obs: Observation) -> dict[str, Percept]:
    """Percepts of every object visible in ``obs`` (none without depth and segmentation)."""
    cached = _PERCEPTS.get(obs)
    if cached is None:
        cached = _PERCEPTS[obs] = _perceive(obs)
    return dict(cached)


def _perceive(obs: Observation) -> dict[str, Percept]:
    depth = obs.depth
    if obs.segmentation is None or depth is None:  # nothing to measure without both
        return {}
    cam = obs.camera
    out: dict[str, Percept] = {}
    for name, seen in obs.seen.items():
        # the index of a *visible* object's label, which is what the segmentation image holds
        full = obs.segmentation == obs.labels.index(name)
        count = int(full.sum())
        if not count:
            continue
        # measured in the object's bounding box and a pixel round it, which holds every pixel the
        # measures below read: its pixels, in the same order, and their four neighbours
        window = _window(full)
        mask, window_depth, points = full[window], depth[window], world_points(obs, window)
        assert points is not None  # the image has depth
        pts = points[mask]
        if len(pts) > MAX_POINTS:
            pts = pts[np.linspace(0, len(pts) - 1, MAX_POINTS).astype(int)]
        colour = tuple(float(c) for c in obs.rgb[window][mask].mean(axis=0) / 255.0)
        distance = float(np.linalg.norm(pts.mean(axis=0) - np.asarray(cam.pos))) if len(pts) else 1.0
        cut, over = _cut(mask, window_depth, points[..., 2])
        top_cut = cut & _top_band(mask, points)
        out[name] = Percept(
            name,
            seen.category,
            seen.display_name,
            count,
            pts,
            colour,  # type: ignore[arg-type]
            distance=distance,
            # uncut near its highest visible point: neither the frame nor a nearer surface beside
            # it there (a shelf above it, a wall in front) can hide more of it higher up
            top_seen=not top_cut.any(),
            whole=not cut.any(),
            cover=_cover(top_cut, over),
            top_sight=_top_sight(pts, cam.pos),
        )
    return out


def _window(mask: np.ndarray) -> tuple[slice, slice]:
    """The rows and columns of ``mask``'s bounding box, a pixel wider on each side inside the frame.

    Cropped to it, an edge of the crop either is the frame's edge or holds none of the mask, so
    :func:`_cut` finds the same cut pixels in the crop as in the frame."""
    rows, cols = np.flatnonzero(mask.any(axis=1)), np.flatnonzero(mask.any(axis=0))
    return (
        slice(max(int(rows[0]) - 1, 0), int(rows[-1]) + 2),
        slice(max(int(cols[0]) - 1, 0), int(cols[-1]) + 2),
    )


def _cut(mask: np.ndarray, depth: np.ndarray, height: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The object's pixels where its silhouette is cut: on the frame's edge, or beside (above,
    below, left or right) a pixel of another surface nearer by more than a depth step; and per
    pixel, the world height of the highest such nearer neighbour (-inf where none)."""
    cut = np.zeros_like(mask)
    over = np.full(mask.shape, -np.inf)
    for axis in (0, 1):
        for shift in (1, -1):  # rolled by +1, each pixel holds its upper (left) neighbour's values
            neighbour_mask, neighbour_depth = np.roll(mask, shift, axis), np.roll(depth, shift, axis)
            here = mask & ~neighbour_mask & (neighbour_depth < depth - DEPTH_STEP)
            cut |= here
            over = np.where(here, np.maximum(over, np.roll(height, shift, axis)), over)
    # the edges of the image given (where the roll wrapped round)
    for edge in (np.s_[0, :], np.s_[-1, :], np.s_[:, 0], np.s_[:, -1]):
        cut[edge] |= mask[edge]
        over[edge] = np.where(mask[edge], -np.inf, over[edge])
    return cut, over


def _top_band(mask: np.ndarray, points: np.ndarray) -> np.ndarray:
    """The object's pixels within a depth step of its highest visible point."""
    top = float(points[mask][:, 2].max())
    return mask & (points[..., 2] >= top - DEPTH_STEP)


def _cover(top_cut: np.ndarray, over: np.ndarray) -> float | None:
    """The height of the highest nearer surface that cuts the object near its highest visible
    point (``top_cut``: those cut pixels; ``over``: from :func:`_cut`), ``None`` where none does."""
    heights = over[top_cut]
    heights = heights[np.isfinite(heights)]
    return float(heights.max()) if len(heights) else None


def _top_sight(points: np.ndarray, camera: tuple[float, float, float]) -> tuple[float, float, float]:
    """Unit direction from the camera to the points within a depth step of the highest."""
    top = points[points[:, 2] >= points[:, 2].max() - DEPTH_STEP].mean(axis=0)
    sight = top - np.asarray(camera)
    x, y, z = sight / max(float(np.linalg.norm(sight)), 1e-9)
    return float(x), float(y), float(z)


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
            name,
            best.category,
            best.display_name,
            best.pixels,
            pts,
            best.colour,
            views=sum(p.views for p in ps),
            distance=best.distance,
            top_seen=(top_seen := any(p.top_seen for p in ps)),
            cover=None if top_seen else max((p.cover for p in ps if p.cover is not None), default=None),
            whole=any(p.whole for p in ps),
            top_sight=max(ps, key=lambda p: p.top_elevation).top_sight,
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
