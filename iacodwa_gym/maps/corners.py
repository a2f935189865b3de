"""Far-corner starts and goals on a grid: the start near one corner of the map, the goal near
the opposite one, both in the largest free region for the robot (the far-corner episodes of
:class:`iacodwa_gym.wrappers.RandomMapEnv` and of the docs/RL.md test)."""

from __future__ import annotations

import numpy as np

from iacodwa_gym.maps.generators import DEFAULT_ROBOT_RADIUS, Point
from iacodwa_gym.maps.grid import MapError, OccupancyGrid

__all__ = ["CORNERS", "far_corners"]

#: The map's corners for :func:`far_corners`, counter-clockwise from the bottom-left; a start
#: at corner i has its goal at corner (i + 2) % 4, the opposite one.
CORNERS: tuple[str, ...] = ("bottom-left", "bottom-right", "top-right", "top-left")


def far_corners(
    grid: OccupancyGrid, corner: int, robot_radius: float = DEFAULT_ROBOT_RADIUS
) -> tuple[Point, Point] | None:
    """A start near ``CORNERS[corner]`` and a goal near the opposite corner (cell centres,
    metres), both in the largest connected free region of ``grid`` inflated by
    ``robot_radius`` (the border counted as obstacle, as for the generated start and goal).

    Start and goal are the region's cells closest (Euclidean, between cell centres and the
    corner points) to the two corners; ties go to the first cell in row-major order, so the
    pair depends on the grid and ``corner`` only.

    Returns:
        ``(start, goal)``, or None when the inflated grid has no free cell or the two picks
        coincide (a region of one cell).

    Raises:
        MapError: ``corner`` is not 0..3.
    """
    if isinstance(corner, bool) or not isinstance(corner, (int, np.integer)) or not 0 <= corner < 4:
        raise MapError(f"far_corners: corner must be 0..3 ({', '.join(CORNERS)}), got {corner!r}")
    inflated = grid.inflate(robot_radius, outside_blocked=True)
    labels = inflated.connected_components()
    if not (labels > 0).any():
        return None
    sizes = np.bincount(labels.ravel())
    sizes[0] = 0
    cells = np.argwhere(labels == int(np.argmax(sizes)))
    centres = grid.cell_to_world(cells)
    xmin, ymin, xmax, ymax = grid.bounds
    points = ((xmin, ymin), (xmax, ymin), (xmax, ymax), (xmin, ymax))

    def nearest(k: int) -> Point:
        d = np.hypot(centres[:, 0] - points[k][0], centres[:, 1] - points[k][1])
        c = centres[int(np.argmin(d))]
        return (float(c[0]), float(c[1]))

    start, goal = nearest(int(corner)), nearest((int(corner) + 2) % 4)
    return None if start == goal else (start, goal)
