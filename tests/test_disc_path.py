"""The exact shortest path for a disc robot (planners/disc_path.py, ``visibility`` radius)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from iacodwa_gym.maps import OccupancyGrid
from iacodwa_gym.maps.generators import generate
from planners.base import PlanStatus
from planners.registry import make_planner


def disc(grid, s, g, r):
    return make_planner("visibility", radius=r).plan(grid, s, g)


def box_distance(grid: OccupancyGrid, pts: np.ndarray) -> np.ndarray:
    """Brute force: distance from each point (metres) to the nearest blocked cell or the edge."""
    uw = grid.grid_coords(pts)
    h, w = grid.shape
    rows, cols = np.nonzero(grid.cells)
    u, v = uw[:, :1], uw[:, 1:]
    dx = np.maximum(np.maximum(cols[None] - u, u - cols[None] - 1), 0.0)
    dy = np.maximum(np.maximum(rows[None] - v, v - rows[None] - 1), 0.0)
    d = np.hypot(dx, dy).min(axis=1) if len(rows) else np.full(len(pts), np.inf)
    edge = np.minimum.reduce([uw[:, 0], uw[:, 1], w - uw[:, 0], h - uw[:, 1]])
    return np.minimum(d, edge) * grid.resolution


def lattice_length(grid: OccupancyGrid, s, g, r: float, step: float = 0.05) -> float:
    """Brute force: Dijkstra on a fine lattice of the points with clearance >= r, 16-connected.

    Its paths are drivable (up to the lattice's chords), so it can only be longer than the
    exact optimum, by at most a few per cent (16 directions)."""
    h, w = grid.shape
    xs = np.arange(step / 2, w * grid.resolution, step)
    ys = np.arange(step / 2, h * grid.resolution, step)
    X, Y = np.meshgrid(xs, ys)
    pts = np.stack([X.ravel(), Y.ravel()], axis=1)
    ok = box_distance(grid, pts) >= r
    idx = np.arange(len(pts)).reshape(X.shape)
    moves = [(1, 0), (0, 1), (1, 1), (1, -1), (2, 1), (1, 2), (2, -1), (1, -2)]
    src, dst, wgt = [], [], []
    ny, nx = X.shape
    for dx, dy in moves:  # a = idx[y, x], b = idx[y + dy, x + dx]
        if dy >= 0:
            a, b = idx[: ny - dy, : nx - dx], idx[dy:, dx:]
        else:
            a, b = idx[-dy:, : nx - dx], idx[: ny + dy, dx:]
        a, b = a.ravel(), b.ravel()
        mid = (pts[a] + pts[b]) / 2
        keep = ok[a] & ok[b] & (box_distance(grid, mid) >= r)
        src += [a[keep]]
        dst += [b[keep]]
        wgt += [np.full(keep.sum(), step * math.hypot(dx, dy))]
    src, dst, wgt = map(np.concatenate, (src, dst, wgt))
    adj = coo_matrix((wgt, (src, dst)), shape=(len(pts),) * 2).tocsr()
    near = lambda p: int(np.argmin(np.where(ok, np.hypot(*(pts - p).T), np.inf)))  # noqa: E731
    i, j = near(np.asarray(s)), near(np.asarray(g))
    d = dijkstra(adj, directed=False, indices=i)[j]
    return d + np.hypot(*(pts[i] - s)) + np.hypot(*(pts[j] - g))


def test_one_block_matches_the_closed_form():
    cells = np.zeros((5, 5), bool)
    cells[2, 2] = True
    grid = OccupancyGrid(cells, resolution=1.0)
    r = 0.2
    res = disc(grid, (1.0, 2.5), (4.0, 2.5), r)
    # Tangent from the start to the circle at a corner, a quarter of it, the block's top
    # offset by r, and the same again: 2 (sqrt(D^2 - r^2) + r (atan(1/2) + asin(r/D))) + 1.
    D = math.hypot(1.0, 0.5)
    expected = 2 * (math.sqrt(D * D - r * r) + r * (math.atan2(0.5, 1.0) + math.asin(r / D))) + 1
    assert res.found and res.length == pytest.approx(expected, abs=1e-9)


def test_tiny_radius_is_the_point_path_and_radius_lengthens():
    grid = generate("caves", np.random.default_rng(4), size=(16, 16))
    free = np.argwhere(~grid.cells)
    s = grid.cell_to_world(free[0])
    g = grid.cell_to_world(free[-1])
    point = make_planner("visibility").plan(grid, s, g)
    assert point.found
    lengths = [disc(grid, s, g, r).length for r in (1e-6, 0.1, 0.2, 0.3)]
    assert lengths[0] == pytest.approx(point.length, abs=1e-4)
    assert all(a <= b + 1e-9 for a, b in zip(lengths, lengths[1:]))


@pytest.mark.parametrize("seed", [2, 3, 4])  # maps where a path exists
def test_clear_and_no_longer_than_a_brute_force_lattice(seed):
    rng = np.random.default_rng(seed)
    cells = rng.random((8, 8)) < 0.25
    cells[0, 0] = cells[7, 7] = False
    grid = OccupancyGrid(cells, resolution=1.0)
    s, g = grid.cell_to_world((0, 0)), grid.cell_to_world((7, 7))
    r = 0.25
    res = disc(grid, s, g, r)
    ref = lattice_length(grid, s, g, r)
    assert math.isfinite(ref) and res.found
    dense = np.concatenate([np.linspace(p, q, 50) for p, q in zip(res.path[:-1], res.path[1:])])
    # Arcs are drawn as 5-degree chords, which sag r (1 - cos 2.5 deg) inside the circle.
    assert box_distance(grid, dense).min() >= r * math.cos(math.radians(2.5)) - 1e-9
    assert res.length <= ref + 1e-6  # the lattice path is drivable: the optimum is no longer
    assert res.length >= ref / 1.04  # and not much shorter: nothing cuts through obstacles


def test_too_narrow_or_too_close_is_a_status_not_a_crash():
    cells = np.ones((5, 9), bool)
    cells[2, :] = False  # a 1 m corridor
    grid = OccupancyGrid(cells, resolution=1.0)
    s, g = grid.cell_to_world((2, 0)), grid.cell_to_world((2, 8))
    assert disc(grid, s, g, 0.45).found
    res = disc(grid, s, g, 0.55)
    assert res.status is PlanStatus.INVALID_QUERY and "does not fit at the start" in res.message
    cells = np.ones((5, 9), bool)
    cells[1:4, :] = False  # a 3 m corridor ...
    cells[[1, 3], 4] = True  # ... with a 1 m gap: a point gets through, a 1.1 m disc not
    grid = OccupancyGrid(cells, resolution=1.0)
    s, g = grid.cell_to_world((2, 1)), grid.cell_to_world((2, 7))
    assert disc(grid, s, g, 0.45).found
    res = disc(grid, s, g, 0.55)
    assert res.status is PlanStatus.NO_PATH and "no route" in res.message


def test_bad_radius_is_named():
    with pytest.raises(ValueError, match="radius"):
        make_planner("visibility", radius=-0.1)
