"""Grid plumbing shared by the grid planners (A*, Theta*, the visibility graph, the ant colony,
key nodes): cells of world points, cell paths as polylines, the move table of the 8-connected
grid, the obstacles' convex corners and configs as plain dicts.

Move model: a cell has up to eight neighbours, ``NEIGHBOUR_OFFSETS[k]`` (row, col) of
:mod:`iacodwa_gym.maps`; without corner cutting a diagonal move needs both orthogonally adjacent
cells free, with it only its two end cells.
"""

from __future__ import annotations

from dataclasses import fields
from typing import Any

import numpy as np

from iacodwa_gym.maps import NEIGHBOUR_OFFSETS, OccupancyGrid, neighbour_mask


# --------------------------------------------------------------------- config helpers
def config_dict(config: Any) -> dict[str, Any]:
    """A planner config as a plain dict (JSON-ready)."""
    return {f.name: getattr(config, f.name) for f in fields(config)}


# --------------------------------------------------------------------- graph helpers
def neighbour_table(cells: np.ndarray, corner_cutting: bool) -> np.ndarray:
    """``nbr[n, k]``: flat index of the cell reached from flat cell ``n`` by move ``k``
    (``NEIGHBOUR_OFFSETS[k]``), or -1 where the move is not allowed."""
    h, w = cells.shape
    mask = neighbour_mask(cells, corner_cutting).reshape(h * w, 8)
    flat = np.arange(h * w, dtype=np.int64)[:, None]
    step = NEIGHBOUR_OFFSETS[:, 0] * w + NEIGHBOUR_OFFSETS[:, 1]
    return np.where(mask, flat + step[None, :], -1).astype(np.int64)


def corner_vertices(cells: np.ndarray, corner_cutting: bool = False) -> np.ndarray:
    """Grid vertices (u, w) where a shortest any-angle path can bend.

    These are the convex corners of the obstacles: vertices with exactly one blocked cell among
    the four around them (the map's outside counts as blocked); with corner cutting also the
    vertices shared by exactly two diagonally opposite blocked cells.
    """
    p = np.pad(cells, 1, constant_values=True)
    nw, ne, sw, se = p[:-1, :-1], p[:-1, 1:], p[1:, :-1], p[1:, 1:]
    count = nw.astype(int) + ne + sw + se
    keep = count == 1
    if corner_cutting:
        keep |= (count == 2) & ((nw & se) | (ne & sw))
    kw, ku = np.nonzero(keep)  # vertex (ku, kw) sits at padded index [kw, ku]
    return np.stack([ku, kw], axis=1).astype(float)


# --------------------------------------------------------------------- cells and polylines
def cell_of(grid: OccupancyGrid, xy: Any) -> tuple[int, int]:
    """(row, col) of the cell holding a world point inside the map's bounds; a point on the
    top or right edge belongs to the first row / last column."""
    r, c = (int(v) for v in grid.world_to_cell(xy))
    return min(max(r, 0), grid.height - 1), min(max(c, 0), grid.width - 1)


def cells_to_polyline(
    grid: OccupancyGrid, cells_rc: np.ndarray, start: np.ndarray, goal: np.ndarray
) -> np.ndarray:
    """Centres of a cell path in metres, with the exact start and goal at its ends.

    The exact start (goal) is prepended (appended) only where it differs from its cell's
    centre, so the first and last segments stay inside one cell and cannot cut a corner.
    """
    pts = grid.cell_to_world(cells_rc) if len(cells_rc) else np.zeros((0, 2))

    def differ(a: np.ndarray, b: np.ndarray) -> bool:
        return bool(np.abs(a - b).max() > 1e-12)

    parts = []
    if len(pts) == 0 or differ(pts[0], start):
        parts.append(start[None, :])
    parts.append(pts)
    if len(pts) == 0 or differ(pts[-1], goal):
        parts.append(goal[None, :])
    out = np.concatenate(parts, axis=0)
    if len(out) == 2 and not differ(out[0], out[1]):
        out = out[:1]
    return out
