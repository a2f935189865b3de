"""The grid (:mod:`iacodwa_gym.maps.grid`): the coordinate convention, the distance field,
line of sight, inflation, neighbours, connectivity and query checks."""

from __future__ import annotations

import math
from collections import deque

import numpy as np
import pytest

from iacodwa_gym.maps import NEIGHBOUR_OFFSETS, MapError, MapMeta, OccupancyGrid, neighbour_mask


def random_cells(rng: np.random.Generator, h: int, w: int, p: float = 0.3) -> np.ndarray:
    return rng.random((h, w)) < p


# ============================================================= coordinate convention
def test_cell_centre_round_trips_and_top_row_is_highest_y() -> None:
    rng = np.random.default_rng(0)
    for _ in range(20):
        h, w = rng.integers(1, 30, size=2)
        res = float(rng.uniform(0.01, 3))
        origin = tuple(rng.uniform(-50, 50, size=2))
        g = OccupancyGrid(np.zeros((h, w), bool), res, origin)
        rc = np.stack([rng.integers(0, h, 100), rng.integers(0, w, 100)], axis=-1)
        assert (g.world_to_cell(g.cell_to_world(rc)) == rc).all()
        top, bottom = g.cell_to_world([0, 0]), g.cell_to_world([h - 1, 0])
        assert top[1] > bottom[1] or h == 1
        # The bottom-left cell's centre is half a cell from the origin in x and y.
        assert np.allclose(bottom, np.add(origin, res / 2))
        # Any point of a cell maps to it (not only the centre).
        jitter = rng.uniform(-0.499, 0.499, size=(100, 2)) * res
        assert (g.world_to_cell(g.cell_to_world(rc) + jitter) == rc).all()


def test_points_on_the_top_and_right_edges_belong_to_the_grid() -> None:
    # Regression: connected() looked these up in row -1 (the bottom row) / column W (IndexError).
    cells = np.zeros((3, 3), bool)
    cells[1, :] = True  # a wall splitting the top row from the bottom rows
    g = OccupancyGrid(cells)
    assert g.connected((0.5, 3.0), (2.9, 2.5))
    assert not g.connected((0.5, 3.0), (0.5, 0.5))
    g.check_query((3.0, 2.5), (0.5, 3.0))
    with pytest.raises(MapError, match="not connected"):
        g.check_query((3.0, 0.5), (0.5, 3.0))
    assert not g.connected((-1.0, 0.5), (0.5, 0.5))  # outside: never connected


def test_grid_does_not_freeze_the_callers_array() -> None:
    cells = np.zeros((3, 3), bool)
    g = OccupancyGrid(cells)
    cells[0, 0] = True  # still writable, and the grid kept its own copy
    assert not g.cells[0, 0]
    assert not g.cells.flags.writeable


# ============================================================= distance field
def brute_signed_distance(g: OccupancyGrid, pts: np.ndarray) -> np.ndarray:
    """Exact signed distance to the union of blocked squares and the map's outside."""
    res = g.resolution
    centres = g.cell_to_world(np.argwhere(np.ones(g.shape, bool)))
    blocked = g.cells.ravel()

    def to_squares(mask: np.ndarray) -> np.ndarray:
        if not mask.any():
            return np.full(len(pts), np.inf)
        c = centres[mask]
        dx = np.maximum(np.abs(pts[:, None, 0] - c[None, :, 0]) - res / 2, 0)
        dy = np.maximum(np.abs(pts[:, None, 1] - c[None, :, 1]) - res / 2, 0)
        return np.hypot(dx, dy).min(axis=1)

    xmin, ymin, xmax, ymax = g.bounds
    to_outside = np.minimum.reduce(
        [pts[:, 0] - xmin, xmax - pts[:, 0], pts[:, 1] - ymin, ymax - pts[:, 1]]
    )
    d_obstacle = np.minimum(to_squares(blocked), to_outside)
    d_free = to_squares(~blocked)
    inside = g.is_blocked(pts)
    return np.where(inside, -d_free, d_obstacle)


@pytest.mark.parametrize("res", [1.0, 0.5, 0.1])
def test_distance_field_matches_brute_force(res: float) -> None:
    rng = np.random.default_rng(int(res * 10))
    for _ in range(3):
        cells = random_cells(rng, 9, 11, 0.25)
        g = OccupancyGrid(cells, res, tuple(rng.uniform(-5, 5, 2)))
        xmin, ymin, xmax, ymax = g.bounds
        pts = np.column_stack([rng.uniform(xmin, xmax, 1500), rng.uniform(ymin, ymax, 1500)])
        got = g.distance_field(pts)
        want = brute_signed_distance(g, pts)
        spacing = g.distance_field.spacing
        assert spacing <= 0.05 + 1e-12
        assert np.abs(got - want).max() <= spacing
        assert np.allclose(g.clearance(pts), got)


def test_distance_field_is_exact_along_a_wall() -> None:
    cells = np.zeros((20, 10), bool)
    cells[:, 0] = True  # the outside counts as obstacle too: stay far from the other sides
    g = OccupancyGrid(cells, 1.0)
    pts = np.column_stack([np.linspace(1.5, 4.5, 7), np.full(7, 10.3)])
    assert np.allclose(g.distance_field(pts), pts[:, 0] - 1.0, atol=1e-9)
    assert np.allclose(g.distance_field([[0.5, 10.3]]), -0.5, atol=1e-9)


# ============================================================= line of sight
def brute_line_of_sight(g: OccupancyGrid, a: np.ndarray, b: np.ndarray, n: int = 20001) -> bool:
    """Dense sampling: blocked iff a sample lies in the interior of the union of the blocked
    cells and the map's outside, i.e. every cell whose closure holds the sample is blocked
    (outside cells count as blocked)."""
    t = np.linspace(0.0, 1.0, n)[:, None]
    p = a + t * (b - a)
    u = (p[:, 0] - g.origin[0]) / g.resolution
    v = (p[:, 1] - g.origin[1]) / g.resolution  # rows from the bottom
    eps = 1e-9
    padded = np.pad(g.cells, 1, constant_values=True)[::-1]  # [row from bottom + 1, col + 1]
    blocked_everywhere = np.ones(len(p), dtype=bool)
    for du in (-eps * 10, eps * 10):
        for dv in (-eps * 10, eps * 10):
            on_u = np.abs(u - np.round(u)) < eps
            on_v = np.abs(v - np.round(v)) < eps
            cu = np.floor(np.where(on_u, np.round(u) + du, u)).astype(int) + 1
            cv = np.floor(np.where(on_v, np.round(v) + dv, v)).astype(int) + 1
            inside = (cu >= 0) & (cu < padded.shape[1]) & (cv >= 0) & (cv < padded.shape[0])
            cell_blocked = np.ones(len(p), dtype=bool)
            cell_blocked[inside] = padded[cv[inside], cu[inside]]
            blocked_everywhere &= cell_blocked
    return not blocked_everywhere.any()


@pytest.mark.parametrize("res,origin", [(1.0, (0.0, 0.0)), (0.5, (-2.0, 3.0))])
def test_line_of_sight_matches_brute_force_on_a_lattice(res: float, origin: tuple) -> None:
    # Endpoints on a quarter-cell lattice hit grid lines and corners exactly (grazing cases)
    # while every interior piece stays long enough for dense sampling to see it.
    rng = np.random.default_rng(7)
    n_blocked_seen = n_clear_seen = 0
    for _ in range(6):
        h, w = (int(v) for v in rng.integers(3, 9, 2))
        g = OccupancyGrid(random_cells(rng, h, w, 0.3), res, origin)
        for _ in range(60):
            q = rng.integers(0, 4 * np.array([w, h]) + 1, size=(2, 2)) / 4.0
            a, b = np.asarray(origin) + q * res
            want = brute_line_of_sight(g, a, b)
            assert g.line_of_sight(a, b) == want, (g.cells.astype(int), a, b)
            n_blocked_seen += not want
            n_clear_seen += want
    assert n_blocked_seen > 50 and n_clear_seen > 50


def test_line_of_sight_random_segments_agree_outside_grazing_cases() -> None:
    rng = np.random.default_rng(11)
    for _ in range(4):
        g = OccupancyGrid(random_cells(rng, 8, 8, 0.3), 1.0)
        for _ in range(100):
            a, b = rng.uniform(0, 8, size=(2, 2))
            assert g.line_of_sight(a, b) == brute_line_of_sight(g, a, b)


def test_line_of_sight_grazing_edges_and_corners() -> None:
    cells = np.zeros((3, 3), bool)
    cells[1, 1] = True  # the centre square [1, 2] x [1, 2]
    g = OccupancyGrid(cells)
    assert g.line_of_sight((0, 2), (3, 2))  # along its top edge
    assert g.line_of_sight((1, 0), (1, 3))  # along its left edge
    assert g.line_of_sight((0, 3), (1, 2))  # ends at its corner
    assert g.line_of_sight((0, 1), (1, 0)) and g.line_of_sight((2, 3), (3, 2))
    assert not g.line_of_sight((0, 0), (3, 3))  # through the diagonal
    assert not g.line_of_sight((0, 1.5), (3, 1.5))  # through the middle
    assert not g.line_of_sight((0.5, 0.5), (1.5, 1.5))  # ends inside
    assert g.line_of_sight((0.5, 0.5), (0.5, 0.5)) and not g.line_of_sight((1.5, 1.5), (1.5, 1.5))
    assert g.line_of_sight((0, 0), (3, 0))  # along the map's border
    assert not g.line_of_sight((0, -0.1), (3, -0.1))  # outside
    # Two blocked squares touching at a corner: the segment through that point is clear.
    diag = OccupancyGrid(np.array([[False, True], [True, False]]))
    assert diag.line_of_sight((0, 2), (2, 0))
    assert not diag.line_of_sight((0, 0), (2, 2))
    assert g.line_of_sight_cells((0, 0), (0, 2)) and not g.line_of_sight_cells((0, 1), (2, 1))


def test_line_of_sight_along_a_shared_edge_of_two_blocked_cells_is_blocked() -> None:
    cells = np.zeros((4, 4), bool)
    cells[1, 1] = cells[1, 2] = True  # a wall x in [1, 3], y in [2, 3]
    cells[2, 0] = cells[3, 0] = True  # a wall against the map's left edge, y in [0, 2]
    g = OccupancyGrid(cells)
    assert not g.line_of_sight((2, 2.1), (2, 2.9))  # inside the wall, on the line x = 2
    assert not g.line_of_sight((2, 1.5), (2, 3.5))
    assert g.line_of_sight((0.5, 3), (3.5, 3))  # grazes the wall's top face
    assert g.line_of_sight((1, 0.5), (1, 1.9))  # runs along the left wall's face
    assert not g.line_of_sight((0, 0.5), (0, 1.5))  # on the map edge, against a blocked cell
    assert g.line_of_sight((0, 2.5), (0, 3.5))  # on the map edge, beside free cells


# ============================================================= inflation
def brute_inflate(g: OccupancyGrid, r: float, outside: bool) -> np.ndarray:
    h, w = g.shape
    res = g.resolution
    rc = np.argwhere(np.ones((h, w), bool))
    centres = g.cell_to_world(rc)
    bc = g.cell_to_world(np.argwhere(g.cells))
    out = g.cells.copy().ravel()
    if len(bc):
        dx = np.maximum(np.abs(centres[:, None, 0] - bc[None, :, 0]) - res / 2, 0)
        dy = np.maximum(np.abs(centres[:, None, 1] - bc[None, :, 1]) - res / 2, 0)
        out |= (np.hypot(dx, dy) <= r).any(axis=1)
    if outside:
        xmin, ymin, xmax, ymax = g.bounds
        edge = np.minimum.reduce(
            [centres[:, 0] - xmin, xmax - centres[:, 0], centres[:, 1] - ymin, ymax - centres[:, 1]]
        )
        out |= edge <= r
    return out.reshape(h, w)


@pytest.mark.parametrize("outside", [False, True])
def test_inflation_matches_brute_force(outside: bool) -> None:
    rng = np.random.default_rng(3)
    for _ in range(25):
        res = float(rng.choice([1.0, 0.25, 0.05]))
        g = OccupancyGrid(random_cells(rng, 12, 14, 0.08), res)
        r = float(rng.uniform(0, 4)) * res
        got = g.inflate(r, outside_blocked=outside).cells
        assert (got == brute_inflate(g, r, outside)).all(), (res, r)
        assert (got >= g.cells).all()


def test_inflation_below_half_a_cell_changes_nothing_and_rejects_bad_radius() -> None:
    g = OccupancyGrid(np.eye(5, dtype=bool))
    assert (g.inflate(0.2).cells == g.cells).all()
    assert (g.inflate(0.2, outside_blocked=True).cells == g.cells).all()
    assert g.inflate(0.5).cells.sum() > g.cells.sum()
    for bad in (-0.1, math.inf, math.nan):
        with pytest.raises(MapError, match="radius"):
            g.inflate(bad)


# ============================================================= neighbours, connectivity
def test_neighbours_with_and_without_corner_cutting() -> None:
    cells = np.zeros((3, 3), bool)
    cells[0, 1] = True  # above the centre
    g = OccupancyGrid(cells)
    strict = {tuple(v) for v in g.neighbours((1, 1))}
    cutting = {tuple(v) for v in g.neighbours((1, 1), corner_cutting=True)}
    assert strict == {(2, 1), (1, 0), (1, 2), (2, 0), (2, 2)}
    assert cutting == strict | {(0, 0), (0, 2)}
    assert len(g.neighbours((0, 1))) == 0  # a blocked cell has none
    assert {tuple(v) for v in g.neighbours((0, 0))} == {(1, 0)}  # the map's edge


def test_neighbour_mask_matches_a_loop() -> None:
    rng = np.random.default_rng(5)
    for corner in (False, True):
        cells = random_cells(rng, 9, 7, 0.35)
        mask = neighbour_mask(cells, corner)
        h, w = cells.shape

        def free(r: int, c: int, cells: np.ndarray = cells) -> bool:
            return 0 <= r < cells.shape[0] and 0 <= c < cells.shape[1] and not cells[r, c]

        for r in range(h):
            for c in range(w):
                for k, (dr, dc) in enumerate(NEIGHBOUR_OFFSETS):
                    ok = free(r, c) and free(r + dr, c + dc)
                    if k >= 4 and not corner:
                        ok = ok and free(r + dr, c) and free(r, c + dc)
                    assert mask[r, c, k] == ok


def bfs_labels(cells: np.ndarray, corner_cutting: bool) -> np.ndarray:
    h, w = cells.shape
    mask = neighbour_mask(cells, corner_cutting)
    labels = np.zeros((h, w), int)
    n = 0
    for r0 in range(h):
        for c0 in range(w):
            if cells[r0, c0] or labels[r0, c0]:
                continue
            n += 1
            labels[r0, c0] = n
            queue = deque([(r0, c0)])
            while queue:
                r, c = queue.popleft()
                for k, (dr, dc) in enumerate(NEIGHBOUR_OFFSETS):
                    if mask[r, c, k] and not labels[r + dr, c + dc]:
                        labels[r + dr, c + dc] = n
                        queue.append((r + dr, c + dc))
    return labels


def same_partition(a: np.ndarray, b: np.ndarray) -> bool:
    fa, fb = a.ravel(), b.ravel()
    if not ((fa == 0) == (fb == 0)).all():
        return False
    pairs = set(zip(fa[fa > 0].tolist(), fb[fb > 0].tolist(), strict=True))
    return len(pairs) == len(set(fa[fa > 0].tolist())) == len(set(fb[fb > 0].tolist()))


def test_connected_components_match_breadth_first_search() -> None:
    rng = np.random.default_rng(9)
    for _ in range(10):
        g = OccupancyGrid(random_cells(rng, 12, 10, 0.42))
        for corner in (False, True):
            assert same_partition(g.connected_components(corner), bfs_labels(g.cells, corner))
    diag = OccupancyGrid(np.array([[False, True], [True, False]]))
    assert diag.connected((0.5, 1.5), (1.5, 0.5), corner_cutting=True)
    assert not diag.connected((0.5, 1.5), (1.5, 0.5))


def test_check_query_errors() -> None:
    cells = np.zeros((4, 4), bool)
    cells[:, 2] = True
    g = OccupancyGrid(cells, meta=MapMeta(name="split"))
    s, goal = g.check_query((0.5, 0.5), (1.5, 3.5))
    assert np.allclose(s, (0.5, 0.5)) and np.allclose(goal, (1.5, 3.5))
    with pytest.raises(MapError, match=r"start \(-1, 0.5\) is outside the map 'split'"):
        g.check_query((-1, 0.5), (0.5, 0.5))
    with pytest.raises(MapError, match=r"goal \(2.5, 0.5\) lies in blocked cell \(3, 2\)"):
        g.check_query((0.5, 0.5), (2.5, 0.5))
    with pytest.raises(MapError, match="not connected"):
        g.check_query((0.5, 0.5), (3.5, 0.5))
    with pytest.raises(MapError, match="finite"):
        g.check_query((math.nan, 0.5), (0.5, 0.5))
    with pytest.raises(MapError, match="two finite numbers"):
        g.check_query((1, 2, 3), (0.5, 0.5))
