"""What the env derives from one map for a robot of one radius, built once and kept across
resets (:class:`MapSite`), and the episode's start and goal checked or drawn on it
(:func:`place`).

A reset with a new start and goal on a kept map costs only the draw and the goal's geodesic
field, which :class:`~iacodwa_gym.maps.lazy_geodesic.LazyGeodesicField` computes on demand:
the same values, so the same episodes, whether the site was kept or built anew.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit
from scipy import ndimage

from iacodwa_gym.maps.geodesic import (
    clearances,
    configuration_lattice,
    labels_at,
    point_clearance,
)
from iacodwa_gym.maps.grid import OccupancyGrid
from iacodwa_gym.maps.lazy_geodesic import GeodesicLattice, LazyGeodesicField
from iacodwa_gym.registration import ENV_ID
from iacodwa_gym.validation import ConfigError

START_MARGIN = 0.01  # metres of clearance beyond the radius at a drawn start or goal


class MapSite:
    """One map seen by a robot of one radius: its configuration lattice, the free cells with
    room for the robot and their connected components, the goal-independent part of the
    geodesic field and the last goal's field, each built when first needed.

    A vector env's robots on one map share one site.

    Args:
        grid: the map.
        radius: the robot's radius, metres.
    """

    def __init__(self, grid: OccupancyGrid, radius: float) -> None:
        self.grid = grid
        self.radius = float(radius)
        self._lattice: OccupancyGrid | None = None
        self._feasible: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        self._base: GeodesicLattice | None = None
        self._field: tuple[tuple[float, float], LazyGeodesicField] | None = None

    @property
    def lattice(self) -> OccupancyGrid:
        """The configuration lattice (:func:`iacodwa_gym.maps.geodesic.configuration_lattice`)."""
        if self._lattice is None:
            self._lattice = configuration_lattice(self.grid, self.radius)
        return self._lattice

    def feasible_cells(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Centres (n, 2) of the free cells with room for the robot (its radius plus
        ``START_MARGIN``), their component labels (n,) in the lattice, and the label image."""
        if self._feasible is None:
            grid, lattice = self.grid, self.lattice
            xy = grid.cell_to_world(grid.free_cells())
            need = self.radius + START_MARGIN
            clear = clearances(grid, xy, need + 1.0)
            xy = xy[clear > need]
            comp, _ = ndimage.label(~lattice.cells)
            labs = labels_at(lattice, comp, xy)
            keep = labs > 0
            self._feasible = (xy[keep], labs[keep], comp)
        return self._feasible

    @property
    def geodesic_base(self) -> GeodesicLattice:
        """The goal-independent part of every goal's geodesic field."""
        if self._base is None:
            comp = None if self._feasible is None else self._feasible[2]
            self._base = GeodesicLattice(self.grid, self.radius, self.lattice, comp)
        return self._base

    def geodesic(self, goal: Any) -> LazyGeodesicField:
        """The geodesic field to ``goal`` (the last goal's is kept)."""
        key = (float(goal[0]), float(goal[1]))
        if self._field is None or self._field[0] != key:
            self._field = (key, self.geodesic_base.field(key))
        return self._field[1]


def check_clearance(grid: OccupancyGrid, p: Any, name: str, need: float, strict: bool) -> None:
    """Raise a ``ConfigError`` naming ``name`` unless ``p`` is in a free cell at least
    ``need`` metres (more than ``need`` when ``strict``) from every obstacle."""
    x, y = float(p[0]), float(p[1])
    if not grid.contains((x, y)) or grid.is_blocked((x, y)):
        raise ConfigError(
            f"{ENV_ID}: {name} {(x, y)} is outside the map or in a blocked cell of {grid!r}"
        )
    c = point_clearance(
        grid.cells, grid.resolution, grid.origin[0], grid.origin[1], x, y, need + 1.0
    )
    if c < need or (strict and c <= need):
        raise ConfigError(
            f"{ENV_ID}: {name} {(x, y)} is {c:.3f} m from an obstacle; the robot needs"
            f" {'more than ' if strict else ''}{need:.3f} m"
        )


@njit(cache=True)
def _far_cells(xy, labels, label, x, y, min_distance):
    """Indices of the cells ``xy`` (n, 2) of component ``label`` at least ``min_distance``
    metres from (x, y), in order (``np.flatnonzero`` of the two tests, in one pass)."""
    out = np.empty(xy.shape[0], dtype=np.int64)
    # The squared distance decides where it is clear of the boundary by far more than its
    # rounding; math.hypot (np.hypot's) decides the rest, so the test is np.hypot's.
    far2 = (min_distance * (1.0 + 1e-9)) ** 2 if min_distance > 0.0 else -1.0
    near2 = (min_distance * (1.0 - 1e-9)) ** 2
    m = 0
    for i in range(xy.shape[0]):
        if labels[i] != label:
            continue
        dx = xy[i, 0] - x
        dy = xy[i, 1] - y
        d2 = dx * dx + dy * dy
        if d2 > far2 or (d2 >= near2 and math.hypot(dx, dy) >= min_distance):
            out[m] = i
            m += 1
    return out[:m]


def place(
    site: MapSite,
    start: Any,
    goal: Any,
    rng: np.random.Generator,
    goal_tolerance: float,
    min_distance: float,
) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """The episode's start and goal: the given ones checked, the missing ones drawn from
    ``rng`` among the feasible cells of the given one's component, at least
    ``min_distance`` metres apart.

    Raises:
        ConfigError: a given point without room for the robot, or nothing to draw.
    """
    grid, r = site.grid, site.radius
    if start is not None:
        check_clearance(grid, start[:2], "start", r, strict=True)
    if goal is not None:
        check_clearance(grid, goal, "goal", max(r - goal_tolerance, 0.0), strict=False)
    if start is not None and goal is not None:
        return tuple(start), tuple(goal)
    cells_xy, labels, comp = site.feasible_cells()
    if len(cells_xy) == 0:
        raise ConfigError(f"{ENV_ID}: no free cell has room for the robot on {grid!r}")

    def draw_near(p: Any, what: str) -> tuple[float, float]:
        lab = int(labels_at(site.lattice, comp, np.asarray([p[:2]], dtype=float))[0])
        cand = _far_cells(cells_xy, labels, lab, float(p[0]), float(p[1]), min_distance)
        if lab == 0 or len(cand) == 0:
            raise ConfigError(
                f"{ENV_ID}: no {what} can be drawn at least {min_distance:g} m from {tuple(p)}"
                f" and connected to it on {grid!r}"
            )
        return tuple(float(v) for v in cells_xy[cand[rng.integers(len(cand))]])

    if start is not None:
        return tuple(start), draw_near(start, "goal")
    if goal is not None:
        return draw_near(goal, "start"), tuple(goal)
    for _ in range(100):
        i = int(rng.integers(len(cells_xy)))
        x, y = cells_xy[i]
        cand = _far_cells(cells_xy, labels, int(labels[i]), x, y, min_distance)
        if len(cand):
            j = int(cand[rng.integers(len(cand))])
            return tuple(float(v) for v in cells_xy[j]), tuple(float(v) for v in cells_xy[i])
    raise ConfigError(
        f"{ENV_ID}: no start/goal pair at least {min_distance:g} m apart with room for the robot"
        f" on {grid!r}"
    )
