"""The robot's configuration space on a map: the configuration lattice (the map refined and
inflated by the robot radius), exact point clearance, the geodesic distance field to a goal,
and the labels of the lattice's connected components.

The env shapes its progress reward with the geodesic field and draws connected starts and
goals with the labels; the functions are pure (numpy, numba, scipy).
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numba import njit
from scipy import ndimage

from iacodwa_gym.maps.grid import OccupancyGrid, bilinear_at

GEODESIC_SPACING = 0.1  # metres: target lattice spacing of the geodesic distance field
GEODESIC_MAX_SAMPLES = 1_000_000


@njit(cache=True)
def _dijkstra(
    free: np.ndarray, seeds_r: np.ndarray, seeds_c: np.ndarray, seeds_d: np.ndarray, spacing: float
) -> np.ndarray:
    """8-connected Dijkstra on a lattice, no corner cutting, from seeds with initial values."""
    h, w = free.shape
    dist = np.full((h, w), np.inf)
    diag = spacing * math.sqrt(2.0)
    drs = (-1, 1, 0, 0, -1, -1, 1, 1)
    dcs = (0, 0, -1, 1, -1, 1, -1, 1)
    heap = [(np.inf, -1)]
    heap.pop()
    for k in range(seeds_r.shape[0]):
        r = seeds_r[k]
        c = seeds_c[k]
        if seeds_d[k] < dist[r, c]:
            dist[r, c] = seeds_d[k]
            heapq.heappush(heap, (seeds_d[k], r * w + c))
    while len(heap) > 0:
        d, idx = heapq.heappop(heap)
        r = idx // w
        c = idx - r * w
        if d > dist[r, c]:
            continue
        for k in range(8):
            nr = r + drs[k]
            nc = c + dcs[k]
            if nr < 0 or nr >= h or nc < 0 or nc >= w or not free[nr, nc]:
                continue
            if k >= 4:
                if not free[nr, c] or not free[r, nc]:
                    continue
                nd = d + diag
            else:
                nd = d + spacing
            if nd < dist[nr, nc]:
                dist[nr, nc] = nd
                heapq.heappush(heap, (nd, nr * w + nc))
    return dist


@njit(cache=True)
def point_clearance(
    cells: np.ndarray, res: float, ox: float, oy: float, x: float, y: float, limit: float
) -> float:
    """Exact distance (metres) from a point to the nearest blocked cell or the map's edge.

    Only cells within ``limit`` metres are examined: the result is ``min(distance, limit)``.
    0 inside a blocked cell or outside the map.
    """
    h, w = cells.shape
    u = (x - ox) / res
    v = (y - oy) / res
    if u < 0.0 or v < 0.0 or u > w or v > h:
        return 0.0
    best = min(limit / res, u, v, w - u, h - v)
    n = int(math.ceil(best)) + 1
    i0 = int(math.floor(u))
    j0 = int(math.floor(v))
    for j in range(max(j0 - n, 0), min(j0 + n + 1, h)):
        dy = max(j - v, 0.0, v - (j + 1))
        if dy >= best:
            continue
        row = h - 1 - j
        for i in range(max(i0 - n, 0), min(i0 + n + 1, w)):
            if not cells[row, i]:
                continue
            dx = max(i - u, 0.0, u - (i + 1))
            d = math.sqrt(dx * dx + dy * dy)
            if d < best:
                best = d
    return best * res


@njit(cache=True)
def _clearances(cells, res, ox, oy, xs, ys, limit):
    out = np.empty(xs.shape[0])
    for k in range(xs.shape[0]):
        out[k] = point_clearance(cells, res, ox, oy, xs[k], ys[k], limit)
    return out


def clearances(grid: OccupancyGrid, xy: Any, limit: float) -> np.ndarray:
    """:func:`point_clearance` at many points (n, 2), metres, capped at ``limit``."""
    p = np.asarray(xy, dtype=float).reshape(-1, 2)
    return _clearances(
        grid.cells,
        grid.resolution,
        grid.origin[0],
        grid.origin[1],
        np.ascontiguousarray(p[:, 0]),
        np.ascontiguousarray(p[:, 1]),
        float(limit),
    )


def labels_at(lattice: OccupancyGrid, comp: np.ndarray, xy: np.ndarray) -> np.ndarray:
    """Component label of the lattice sample under each point, else of a neighbouring one."""
    h, w = comp.shape
    rc = lattice.world_to_cell(xy).reshape(-1, 2)
    r = np.clip(rc[:, 0], 0, h - 1)
    c = np.clip(rc[:, 1], 0, w - 1)
    labs = comp[r, c]
    if (labs == 0).any():
        near = ndimage.maximum_filter(comp, size=3, mode="constant")
        labs = np.where(labs > 0, labs, near[r, c])
    return labs.astype(np.int64)


@dataclass(frozen=True, eq=False)
class GeodesicField:
    """Shortest-path distance (metres) to the goal in the robot's configuration space.

    Computed by 8-connected Dijkstra (no corner cutting) on a lattice finer than the map
    (spacing about ``GEODESIC_SPACING``) whose samples within the robot radius of a blocked
    cell or of the map's edge are blocked; looked up by bilinear interpolation. Samples the
    robot cannot reach hold the value of the nearest reachable sample plus the straight
    distance to it, so the field is finite everywhere and rises away from free space.

    Attributes:
        values: (H, W) metres, row 0 at the top.
        reachable: (H, W) bool, samples connected to the goal.
        spacing: metres between samples.
        origin: world (x, y) of the lattice's bottom-left corner (the map's).
    """

    values: np.ndarray
    reachable: np.ndarray
    spacing: float
    origin: tuple[float, float]

    def __call__(self, xy: Any) -> np.ndarray:
        """Geodesic distance at world points ``(..., 2)``, metres."""
        p = np.asarray(xy, dtype=float)
        flat = p.reshape(-1, 2)
        out = np.array([self.at(float(a), float(b)) for a, b in flat])
        return out.reshape(p.shape[:-1])

    def at(self, x: float, y: float) -> float:
        """Geodesic distance at one world point, metres."""
        return bilinear_at(self.values, self.spacing, self.origin[0], self.origin[1], x, y)

    def reaches(self, xy: Any) -> bool:
        """Whether a world point is within 1.5 samples of a sample connected to the goal."""
        x, y = (float(v) for v in xy)
        h, w = self.reachable.shape
        c = int(math.floor((x - self.origin[0]) / self.spacing))
        r = h - 1 - int(math.floor((y - self.origin[1]) / self.spacing))
        r0, r1 = max(r - 1, 0), min(r + 2, h)
        c0, c1 = max(c - 1, 0), min(c + 2, w)
        return bool(r0 < r1 and c0 < c1 and self.reachable[r0:r1, c0:c1].any())


def configuration_lattice(grid: OccupancyGrid, radius: float) -> OccupancyGrid:
    """The map refined to about ``GEODESIC_SPACING`` and inflated by ``radius`` (edge too)."""
    k = max(1, math.ceil(grid.resolution / GEODESIC_SPACING - 1e-9))
    k = max(1, min(k, int(math.sqrt(GEODESIC_MAX_SAMPLES / grid.cells.size))))
    fine = np.kron(grid.cells, np.ones((k, k), dtype=bool)) if k > 1 else grid.cells
    lattice = OccupancyGrid(fine, grid.resolution / k, grid.origin)
    return lattice.inflate(radius, outside_blocked=True)


def geodesic_field(
    grid: OccupancyGrid, goal: Any, radius: float, lattice: OccupancyGrid | None = None
) -> GeodesicField:
    """The geodesic distance to ``goal`` for a disc of ``radius`` metres (see GeodesicField)."""
    if lattice is None:
        lattice = configuration_lattice(grid, radius)
    s = lattice.resolution
    free = ~lattice.cells
    gx, gy = (float(v) for v in goal)
    h, w = free.shape
    gc = min(max(int(math.floor((gx - grid.origin[0]) / s)), 0), w - 1)
    gr = min(max(h - 1 - int(math.floor((gy - grid.origin[1]) / s)), 0), h - 1)
    free = free.copy()
    free[gr, gc] = True  # the goal's own sample is always a seed
    # Seeds: the free samples within two spacings of the goal, at their straight distance
    # (one seed at the goal's sample would add up to a diagonal spacing everywhere).
    rr, cc = np.mgrid[max(gr - 2, 0) : min(gr + 3, h), max(gc - 2, 0) : min(gc + 3, w)]
    rr, cc = rr.ravel(), cc.ravel()
    keep = free[rr, cc]
    rr, cc = rr[keep], cc[keep]
    centres = lattice.cell_to_world(np.stack([rr, cc], axis=1))
    d0 = np.hypot(centres[:, 0] - gx, centres[:, 1] - gy)
    near = (d0 <= 2.0 * s) | ((rr == gr) & (cc == gc))
    dist = _dijkstra(free, rr[near].astype(np.int64), cc[near].astype(np.int64), d0[near], s)
    reachable = np.isfinite(dist)
    edt, (ir, ic) = ndimage.distance_transform_edt(~reachable, return_indices=True)
    values = np.where(reachable, dist, dist[ir, ic] + edt * s)
    return GeodesicField(np.ascontiguousarray(values), reachable, s, grid.origin)
