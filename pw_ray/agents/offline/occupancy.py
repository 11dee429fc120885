"""A voxel occupancy map over a question's region, built from depth images, and information gain.

Each voxel is unknown, free or occupied. A depth image carves free space in front of the measured
surface and marks the voxels its surface points lie in occupied (space carving as in
occupancy-grid mapping, Elfes 1989), each voxel projected into the image once (the projective
integration of KinectFusion, Newcombe et al. 2011) rather than each ray marched through the grid.
Voxels hold log-odds of occupancy updated with OctoMap's sensor model, so that views which
disagree only about where a surface falls inside a voxel do not flip it. The *gain* of a view over
a map is the number of voxels of the question's region whose state it changes: unknown voxels it
observes (the volumetric information of Isler et al. 2016, counted as in Delmerico et al. 2018's
"unobserved voxel" formulation), and voxels it turns between free and occupied (an object that
was moved, once the evidence outweighs the map's).

The *predicted* gain of a pose is the same count along rays cast through the current map from
that pose, without rendering: unknown voxels up to the first occupied one (Delmerico et al.'s
unobserved-voxel count, which treats unknown space as see-through).
"""

from __future__ import annotations

import math
import weakref
from dataclasses import dataclass

import numpy as np

from pw_ray.agents.offline.calibration import CALIBRATION, Calibration
from pw_ray.agents.offline.scene import Region
from pw_ray.agents.perception import camera_basis, camera_rays, focal_pixels, world_points
from pw_ray.world.observation import Observation

UNKNOWN, FREE, OCCUPIED = 0, 1, 2


@dataclass(frozen=True)
class Grid:
    """Voxels of edge ``voxel`` covering a region, aligned to the world origin (so grids of the
    same region always agree voxel for voxel)."""

    lo: tuple[int, int, int]
    shape: tuple[int, int, int]
    voxel: float

    @classmethod
    def of(cls, region: Region, voxel: float) -> Grid:
        lo = np.floor(np.asarray(region.lo) / voxel).astype(int)
        hi = np.ceil(np.asarray(region.hi) / voxel).astype(int)
        shape = np.maximum(hi - lo, 1)
        return cls((int(lo[0]), int(lo[1]), int(lo[2])), (int(shape[0]), int(shape[1]), int(shape[2])), voxel)

    def mask(self, region: Region) -> np.ndarray:
        """Flat mask of the voxels whose centres lie in ``region`` (its union of parts)."""
        axes = [(np.arange(n) + lo + 0.5) * self.voxel for n, lo in zip(self.shape, self.lo, strict=True)]
        out = np.zeros(self.shape, dtype=bool)
        for plo, phi in region.parts or ((region.lo, region.hi),):
            inside = [(a >= plo[i]) & (a <= phi[i]) for i, a in enumerate(axes)]
            out |= inside[0][:, None, None] & inside[1][None, :, None] & inside[2][None, None, :]
        return out.ravel()

    @property
    def size(self) -> int:
        return math.prod(self.shape)

    @property
    def world_lo(self) -> np.ndarray:
        return np.asarray(self.lo, dtype=float) * self.voxel

    @property
    def world_hi(self) -> np.ndarray:
        return (np.asarray(self.lo) + np.asarray(self.shape)).astype(float) * self.voxel

    def flat(self, points: np.ndarray) -> np.ndarray:
        """Flat voxel indices of the points inside the grid (others dropped)."""
        idx = np.floor(points / self.voxel).astype(np.int64) - np.asarray(self.lo)
        ok = np.all((idx >= 0) & (idx < np.asarray(self.shape)), axis=1)
        return np.ravel_multi_index(idx[ok].T, self.shape) if ok.any() else np.zeros(0, dtype=np.int64)

    def hit(self, flat: np.ndarray) -> np.ndarray:
        """Dense mask of the voxels in ``flat``: a linear-time stand-in for ``np.unique``, whose
        hashing dominated on large regions (a floor seen whole)."""
        mask = np.zeros(self.size, dtype=bool)
        mask[flat] = True
        return mask


@dataclass(frozen=True, eq=False)
class Scan:
    """What one depth image says about a grid: voxels it saw free, and voxels it saw a surface in."""

    free: np.ndarray
    occupied: np.ndarray


def _clip(origin: np.ndarray, rays: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Ray parameters where each ray enters and leaves the box (slab method); enter > leave: misses."""
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / np.where(np.abs(rays) < 1e-12, 1e-12, rays)
        t1, t2 = (lo - origin) * inv, (hi - origin) * inv
    enter = np.maximum(np.max(np.minimum(t1, t2), axis=1), 0.0)
    leave = np.min(np.maximum(t1, t2), axis=1)
    return enter, leave


def _march(
    origin: np.ndarray, rays: np.ndarray, start: np.ndarray, stop: np.ndarray, voxel: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Points every half voxel along each ray from ``start`` to ``stop``: (points, ray index, step)."""
    dt = 0.5 * voxel / np.linalg.norm(rays, axis=1)
    n = np.where(stop > start, np.ceil((stop - start) / dt), 0).astype(np.int64)
    total = int(n.sum())
    ray = np.repeat(np.arange(len(rays)), n)
    step = np.arange(total) - np.repeat(np.cumsum(n) - n, n)
    t = start[ray] + (step + 0.5) * dt[ray]
    return origin + rays[ray] * t[:, None], ray, step


def _normals(points: np.ndarray) -> np.ndarray:
    """Unit surface normals of an (H, W, 3) grid of points, from central differences."""
    padded = np.pad(points, ((1, 1), (1, 1), (0, 0)), mode="edge")
    du = padded[1:-1, 2:] - padded[1:-1, :-2]
    dv = padded[2:, 1:-1] - padded[:-2, 1:-1]
    n = np.cross(du, dv)
    norm = np.linalg.norm(n, axis=-1, keepdims=True)
    return np.where(norm > 1e-12, n / np.maximum(norm, 1e-12), 0.0)


def dilate(mask: np.ndarray) -> np.ndarray:
    """A 3-D boolean mask grown by one voxel (26-neighbourhood)."""
    padded = np.pad(mask, 1)
    out = np.zeros_like(mask)
    nx, ny, nz = mask.shape
    for dx in range(3):
        for dy in range(3):
            for dz in range(3):
                out |= padded[dx : dx + nx, dy : dy + ny, dz : dz + nz]
    return out


_SCANS: weakref.WeakKeyDictionary[Observation, dict[Grid, Scan]] = weakref.WeakKeyDictionary()


def scan(obs: Observation, grid: Grid, cal: Calibration = CALIBRATION) -> Scan:
    """Carve ``obs``'s depth into ``grid`` (cached per image and grid).

    A voxel is seen free when its centre lies in front of the surface its pixel shows by more
    than half a voxel diagonal, measured along that surface's normal (from the neighbouring depth
    pixels): then no part of the voxel reaches the surface, however the surface is inclined,
    so a ray grazing a surface does not carve the voxels that surface lies in. A voxel is seen
    occupied when a surface point the image measured lies in it. Each voxel is projected into
    the image once (the projective integration of KinectFusion, Newcombe et al. 2011), so the
    cost is the grid's size, which :func:`budgeted` bounds, and not the rays' lengths.
    """
    per_obs = _SCANS.setdefault(obs, {})
    if grid in per_obs:
        return per_obs[grid]
    empty = np.zeros(0, dtype=np.int64)
    if obs.depth is None:
        result = Scan(empty, empty)
        per_obs[grid] = result
        return result
    cam = obs.camera
    origin = np.asarray(cam.pos, dtype=float)
    lo, hi = grid.world_lo, grid.world_hi
    height, width = obs.depth.shape
    focal = focal_pixels(obs)
    # one measured point per voxel at the grid's distance: finer re-counts voxels, coarser skips them
    distance = max(float(np.linalg.norm((lo + hi) / 2 - origin)), grid.voxel)
    stride = max(1, int(grid.voxel * focal / distance))
    hits = world_points(obs, np.s_[::stride, ::stride])
    assert hits is not None  # the image has depth
    normals = _normals(hits)
    occupied_mask = grid.hit(grid.flat(hits.reshape(-1, 3)))
    # every voxel centre in the camera's frame (in single precision: millimetres at 10 m are
    # far below a voxel): the grid is a lattice, so each camera coordinate is a sum of one term
    # per grid axis, broadcast, with no (voxels, 3) array
    basis = camera_basis(cam.yaw, cam.pitch)
    axes = [
        ((np.arange(n) + lo + 0.5) * grid.voxel - origin[i]).astype(np.float32)
        for i, (n, lo) in enumerate(zip(grid.shape, grid.lo, strict=True))
    ]
    z, across, upward = (
        (
            (axes[0] * np.float32(b[0]))[:, None, None]
            + (axes[1] * np.float32(b[1]))[None, :, None]
            + (axes[2] * np.float32(b[2]))[None, None, :]
        ).ravel()
        for b in basis
    )
    with np.errstate(divide="ignore", invalid="ignore"):
        col = across / z * np.float32(focal) + np.float32(width / 2)
        row = np.float32(height / 2) - upward / z * np.float32(focal)
    seen = np.flatnonzero((z > 1e-6) & (col >= 0) & (col < width) & (row >= 0) & (row < height))
    c, r = col[seen].astype(np.intp), row[seen].astype(np.intp)
    # a centre's distance from the surface's plane is its distance along its pixel's ray times
    # the ray's incidence on the surface (the normal dotted with the ray, whose optical-axis
    # component is 1)
    rays = camera_rays(cam.yaw, cam.pitch, obs.fovy, height, width)[::stride, ::stride]
    incidence = np.abs(np.einsum("ijk,ijk->ij", normals, rays)).astype(np.float32).ravel()
    sampled_width = rays.shape[1]
    clearance = (obs.depth.ravel()[r * width + c] - z[seen]) * incidence[(r // stride) * sampled_width + c // stride]
    seen_free = seen[clearance > 0.5 * math.sqrt(3) * grid.voxel]
    free = seen_free[~occupied_mask[seen_free]]
    result = Scan(free, np.flatnonzero(occupied_mask))
    per_obs[grid] = result
    return result


#: OctoMap's sensor model (Hornung et al. 2013): log-odds of a hit and of a miss, and the
#: clamping bounds that keep a voxel able to change its state.
LOG_HIT, LOG_MISS = math.log(0.7 / 0.3), math.log(0.4 / 0.6)
LOG_MIN, LOG_MAX = math.log(0.12 / 0.88), math.log(0.97 / 0.03)


class OccupancyMap:
    """Unknown / free / occupied voxels of one grid, from the images of one route.

    Each voxel keeps the log-odds of being occupied, updated per image with OctoMap's hit and
    miss probabilities and clamping; it is occupied above even odds. Two views that disagree
    about a voxel only because of where a surface falls inside it (a ray grazing a surface
    another view hit) leave it as it was; repeated evidence, such as an object that moved,
    changes it.
    """

    def __init__(self, grid: Grid, region: Region | None = None) -> None:
        self.grid = grid
        self.logodds = np.zeros(grid.size, dtype=np.float64)
        self.observed = np.zeros(grid.size, dtype=bool)
        self.region = grid.mask(region) if region is not None else np.ones(grid.size, dtype=bool)
        """The voxels gains are counted over."""

    def copy(self) -> OccupancyMap:
        """An independent map holding the same evidence, to integrate more into."""
        out = OccupancyMap.__new__(OccupancyMap)
        out.grid, out.region = self.grid, self.region
        out.logodds, out.observed = self.logodds.copy(), self.observed.copy()
        return out

    def over(self, region: np.ndarray) -> OccupancyMap:
        """This map counting gains over another flat voxel mask (the evidence is shared, not
        copied: integrate into a :meth:`copy`, never into a view)."""
        out = OccupancyMap.__new__(OccupancyMap)
        out.grid, out.region = self.grid, region
        out.logodds, out.observed = self.logodds, self.observed
        return out

    @property
    def state(self) -> np.ndarray:
        """Flat UNKNOWN / FREE / OCCUPIED per voxel."""
        out = np.full(self.grid.size, UNKNOWN, dtype=np.uint8)
        out[self.observed] = FREE
        out[self.observed & (self.logodds > 0)] = OCCUPIED
        return out

    def _updated(self, s: Scan) -> tuple[np.ndarray, np.ndarray]:
        touched = np.concatenate([s.free, s.occupied])
        delta = np.concatenate([np.full(len(s.free), LOG_MISS), np.full(len(s.occupied), LOG_HIT)])
        return touched, np.clip(self.logodds[touched] + delta, LOG_MIN, LOG_MAX)

    def integrate(self, s: Scan) -> None:
        """Add one image."""
        touched, value = self._updated(s)
        self.logodds[touched] = value
        self.observed[touched] = True

    def gain(self, s: Scan, *, surfaces: bool = False) -> int:
        """Voxels of the region whose state ``s`` would change: newly observed, or turned
        between free and occupied. With ``surfaces``, only those left occupied count (more of
        the objects' surfaces, not more of the empty space around them)."""
        touched, value = self._updated(s)
        before = self.logodds[touched] > 0
        changed = ~self.observed[touched] | (before != (value > 0))
        if surfaces:
            changed &= value > 0
        return int(np.count_nonzero(changed & self.region[touched]))

    def coverage(self, *, surfaces: bool = False) -> int:
        """Voxels of the region observed so far; with ``surfaces``, those observed occupied."""
        seen = self.observed & self.region
        if surfaces:
            seen &= self.logodds > 0
        return int(np.count_nonzero(seen))

    def known(self) -> np.ndarray:
        """Dense (x, y, z) mask of observed voxels."""
        return self.observed.reshape(self.grid.shape)

    def occupied(self) -> np.ndarray:
        return (self.observed & (self.logodds > 0)).reshape(self.grid.shape)

    def predicted_gain(
        self,
        pos: tuple[float, float, float],
        yaw: float,
        pitch: float,
        fovy: float,
        aspect: float,
        cal: Calibration = CALIBRATION,
    ) -> int:
        """Unknown voxels a camera at this pose would see, up to the first occupied voxel per ray."""
        rows = cal.predict_rows
        rays = camera_rays(yaw, pitch, fovy, rows, max(1, round(rows * aspect))).reshape(-1, 3)
        origin = np.asarray(pos, dtype=float)
        enter, leave = _clip(origin, rays, self.grid.world_lo, self.grid.world_hi)
        points, ray, step = _march(origin, rays, enter, leave, self.grid.voxel)
        if not len(points):
            return 0
        idx = np.floor(points / self.grid.voxel).astype(np.int64) - np.asarray(self.grid.lo)
        idx = np.clip(idx, 0, np.asarray(self.grid.shape) - 1)
        flat = np.ravel_multi_index(idx.T, self.grid.shape)
        state = self.state[flat]
        # the first occupied sample of each ray stops it
        blocked = np.full(len(rays), np.iinfo(np.int64).max)
        occ = state == OCCUPIED
        np.minimum.at(blocked, ray[occ], step[occ])
        visible = (state == UNKNOWN) & (step < blocked[ray]) & self.region[flat]
        return int(np.count_nonzero(self.grid.hit(flat[visible])))
