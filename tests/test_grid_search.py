"""A*, Theta*, the visibility graph, line of sight, fewest bends and the turns front."""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np
import pytest
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from iacodwa_gym.maps import NEIGHBOUR_COSTS, OccupancyGrid, load_map
from iacodwa_gym.maps.io import read_scen
from planners.base import PlanStatus
from planners.grid import corner_vertices, neighbour_table
from planners.grid_search import (
    AStar,
    GridSearchConfig,
    ThetaStar,
    VisibilityConfig,
    VisibilityGraph,
    fewest_bends,
    turns_front,
)
from planners.registry import make_planner

SHARED = Path(__file__).resolve().parents[1].parent / "shared"
ACO_MAP = SHARED / "benchmarks" / "aco" / "aco_classic_20x20.txt"
MOVINGAI = SHARED / "benchmarks" / "movingai"


def read_01(path: Path) -> OccupancyGrid:
    rows = path.read_text().split()
    return OccupancyGrid(np.array([[ch == "1" for ch in r] for r in rows]))


def random_grid(rng: np.random.Generator, h: int, w: int, p: float) -> OccupancyGrid:
    cells = rng.random((h, w)) < p
    cells[0, 0] = cells[-1, -1] = False
    return OccupancyGrid(cells)


def centre(grid: OccupancyGrid, r: int, c: int) -> tuple[float, float]:
    x, y = grid.cell_to_world((r, c))
    return float(x), float(y)


def dijkstra_length(grid: OccupancyGrid, s: tuple, t: tuple, corner_cutting: bool) -> float:
    h, w = grid.shape
    nbr = neighbour_table(grid.cells, corner_cutting)
    src, k = np.nonzero(nbr >= 0)
    adj = csr_matrix((NEIGHBOUR_COSTS[k], (src, nbr[src, k])), shape=(h * w, h * w))
    d = dijkstra(adj, indices=s[0] * w + s[1])
    return float(d[t[0] * w + t[1]])


# --------------------------------------------------------------------- line of sight
def test_squeeze_between_diagonal_blocks_needs_corner_cutting():
    cells = np.zeros((4, 4), bool)
    cells[1, 2] = cells[2, 1] = True  # touch at the vertex (u=2, w=2)
    grid = OccupancyGrid(cells)
    a, b = centre(grid, 1, 1), centre(grid, 2, 2)
    assert not grid.line_of_sight(a, b, corner_cutting=False)
    assert grid.line_of_sight(a, b, corner_cutting=True)
    assert grid.line_of_sight(a, b)  # the exact test alone lets it through
    # A longer segment through the same vertex.
    assert not grid.line_of_sight(centre(grid, 0, 0), centre(grid, 3, 3), corner_cutting=False)
    # Grazing a single corner is allowed.
    cells2 = np.zeros((4, 4), bool)
    cells2[1, 2] = True
    g2 = OccupancyGrid(cells2)
    assert g2.line_of_sight(centre(g2, 1, 1), centre(g2, 2, 2), corner_cutting=False)


def test_segment_along_grid_line_inside_a_wall_is_blocked():
    cells = np.zeros((3, 4), bool)
    cells[1, 1] = cells[1, 2] = True  # a wall of two cells, row 1
    grid = OccupancyGrid(cells)
    # Along the vertical line x = 2 through the wall (between the two blocked cells).
    assert not grid.line_of_sight((2.0, 0.5), (2.0, 2.5), corner_cutting=False)
    # Along the wall's top edge: one side free, allowed.
    assert grid.line_of_sight((0.5, 2.0), (3.5, 2.0), corner_cutting=False)
    # Leaving the map is blocked; running along its boundary is not.
    assert not grid.line_of_sight((0.5, 0.5), (-0.5, 0.5), corner_cutting=False)
    assert grid.line_of_sight((0.0, 0.0), (0.0, 3.0), corner_cutting=False)


# --------------------------------------------------------------------- A*
@pytest.mark.parametrize("corner_cutting", [False, True])
def test_astar_is_optimal_on_random_grids(corner_cutting):
    rng = np.random.default_rng(1)
    planner = AStar(GridSearchConfig(corner_cutting=corner_cutting))
    checked = 0
    for _ in range(30):
        grid = random_grid(rng, 14, 18, 0.3)
        ref = dijkstra_length(grid, (0, 0), (13, 17), corner_cutting)
        res = planner.plan(grid, centre(grid, 0, 0), centre(grid, 13, 17))
        if not math.isfinite(ref):
            assert res.status is PlanStatus.NO_PATH
            continue
        checked += 1
        assert res.found
        assert res.length == pytest.approx(ref, abs=1e-9)
        steps = np.abs(np.diff(res.grid_path, axis=0))
        assert steps.max() == 1 and (steps.sum(axis=1) >= 1).all()
        assert grid.polyline_free(res.path, corner_cutting)
    assert checked >= 10


def test_astar_refuses_corner_cuts_unless_asked():
    cells = np.zeros((2, 2), bool)
    cells[0, 1] = True
    grid = OccupancyGrid(cells)
    s, g = centre(grid, 1, 0), centre(grid, 0, 0)
    cells2 = np.array([[0, 1], [1, 0]], bool)
    g2 = OccupancyGrid(cells2)
    a, b = centre(g2, 0, 0), centre(g2, 1, 1)
    assert AStar().plan(g2, a, b).status is PlanStatus.NO_PATH
    res = AStar(GridSearchConfig(corner_cutting=True)).plan(g2, a, b)
    assert res.found and res.length == pytest.approx(math.sqrt(2))
    assert res.corner_cutting and "corner_cutting=True" in res.message
    assert AStar().plan(grid, s, g).length == pytest.approx(1.0)


# --------------------------------------------------------------------- Theta* and visibility
@pytest.mark.parametrize("corner_cutting", [False, True])
def test_theta_between_visibility_and_astar(corner_cutting):
    rng = np.random.default_rng(2)
    cfg = GridSearchConfig(corner_cutting=corner_cutting)
    vis = VisibilityGraph(VisibilityConfig(corner_cutting=corner_cutting))
    checked = 0
    for _ in range(25):
        grid = random_grid(rng, 12, 16, 0.25)
        s, g = centre(grid, 0, 0), centre(grid, 11, 15)
        a = AStar(cfg).plan(grid, s, g)
        if not a.found:
            continue
        checked += 1
        t = ThetaStar(cfg).plan(grid, s, g)
        v = vis.plan(grid, s, g)
        assert t.found and v.found
        assert t.length <= a.length + 1e-9
        assert v.length <= t.length + 1e-9
        for res in (t, v):
            assert grid.polyline_free(res.path, corner_cutting)
            assert all(
                grid.line_of_sight(p, q) for p, q in zip(res.path[:-1], res.path[1:], strict=True)
            )
    assert checked >= 10


def test_visibility_on_known_maps():
    grid = OccupancyGrid(np.zeros((5, 5), bool))
    res = VisibilityGraph().plan(grid, (0.5, 0.5), (4.5, 3.5))
    assert len(res.path) == 2 and res.length == pytest.approx(5.0)
    # One blocked cell in the way: the path bends at its corners.
    cells = np.zeros((3, 3), bool)
    cells[1, 1] = True
    grid = OccupancyGrid(cells)
    res = VisibilityGraph().plan(grid, (0.5, 1.5), (2.5, 1.5))
    assert res.length == pytest.approx(1.0 + math.sqrt(2.0))  # over the top edge
    assert corner_vertices(cells).shape == (4, 2)


# --------------------------------------------------------------------- Moving AI
def _movingai_cases():
    mapf = MOVINGAI / "mapf"
    return [
        (mapf / "room-32-32-4.map", mapf / "room-32-32-4-random-1.scen", 60),
        (mapf / "maze-32-32-2.map", mapf / "maze-32-32-2-random-1.scen", 60),
        (mapf / "random-64-64-20.map", mapf / "random-64-64-20-random-1.scen", 40),
        (mapf / "warehouse-10-20-10-2-1.map", mapf / "warehouse-10-20-10-2-1-random-1.scen", 20),
        (MOVINGAI / "grid" / "arena2.map", MOVINGAI / "grid" / "arena2.map.scen", 20),
    ]


@pytest.mark.skipif(not MOVINGAI.is_dir(), reason="shared/benchmarks not present")
@pytest.mark.parametrize("map_path,scen_path,n", _movingai_cases(), ids=lambda v: str(v)[-24:])
def test_astar_matches_movingai_optimum_and_theta_is_never_longer(map_path, scen_path, n):
    grid = load_map(map_path)
    lines = read_scen(scen_path)
    step = max(1, len(lines) // n)
    astar, theta = AStar(), ThetaStar()
    for sc in lines[::step][:n]:
        s, g = sc.start_goal_m(grid)
        a = astar.plan(grid, s, g)
        assert a.found, sc
        assert a.length == pytest.approx(sc.optimal_length, abs=1e-6), sc
        t = theta.plan(grid, s, g)
        assert t.found and t.length <= a.length + 1e-9, sc


@pytest.mark.skipif(not ACO_MAP.is_file(), reason="shared/benchmarks not present")
def test_astar_matches_aco_ground_truth_both_move_models():
    import csv

    truth = {}
    with open(ACO_MAP.parent / "aco_ground_truth.csv") as fh:
        for row in csv.DictReader(fh):
            truth[row["file"]] = row
    grid = read_01(ACO_MAP)
    row = truth[ACO_MAP.name]
    s, g = centre(grid, 0, 0), centre(grid, 19, 19)
    for cc, key in ((True, "opt_len_8conn_cornercut"), (False, "opt_len_8conn_nocornercut")):
        res = AStar(GridSearchConfig(corner_cutting=cc)).plan(grid, s, g)
        assert res.length == pytest.approx(float(row[key]), abs=1e-6)
        theta = ThetaStar(GridSearchConfig(corner_cutting=cc)).plan(grid, s, g)
        vis = VisibilityGraph(VisibilityConfig(corner_cutting=cc)).plan(grid, s, g)
        assert vis.length <= theta.length <= res.length


# --------------------------------------------------------------------- edge cases
GRID_PLANNERS = [
    AStar(),
    ThetaStar(),
    VisibilityGraph(),
    AStar(GridSearchConfig(corner_cutting=True, key_nodes=True)),
]


@pytest.mark.parametrize("planner", GRID_PLANNERS, ids=repr)
def test_edge_cases(planner):
    cells = np.zeros((6, 6), bool)
    cells[:, 3] = True  # a wall splits the map
    cells[0, 0] = True
    grid = OccupancyGrid(cells)
    res = planner.plan(grid, (1.5, 2.5), (1.5, 2.5))
    assert res.found and res.length == 0.0 and len(res.path) == 1
    t0 = time.perf_counter()
    res = planner.plan(grid, (1.5, 2.5), (5.5, 2.5))
    assert res.status is PlanStatus.NO_PATH and time.perf_counter() - t0 < 1.0
    assert "not connected" in res.message
    res = planner.plan(grid, (0.5, 5.5), (1.5, 1.5))
    assert res.status is PlanStatus.INVALID_QUERY and "blocked" in res.message
    res = planner.plan(grid, (1.5, 1.5), (9.0, 1.5))
    assert res.status is PlanStatus.INVALID_QUERY and "outside" in res.message
    res = planner.plan(grid, (1.5, 1.5), (float("nan"), 1.5))
    assert res.status is PlanStatus.INVALID_QUERY


@pytest.mark.parametrize("name", ["astar", "theta", "visibility", "astar-key"])
def test_one_cell_corridor(name):
    cells = np.ones((7, 9), bool)
    cells[1, 1:8] = False  # a serpentine corridor one cell wide
    cells[1:6, 7] = False
    cells[5, 1:8] = False
    grid = OccupancyGrid(cells)
    res = make_planner(name).plan(grid, centre(grid, 1, 1), centre(grid, 5, 1))
    assert res.found
    if name == "visibility":  # bends at the corridor's inner corners
        assert res.length == pytest.approx(2 * math.hypot(5.5, 0.5) + 3.0, abs=1e-9)
    else:
        assert res.length == pytest.approx(6 + 4 + 6, abs=1e-9)
    assert res.turns == 2
    assert grid.polyline_free(res.path, False)


# --------------------------------------------------------------------- bends and turns
def test_turns_front_trades_turns_for_length():
    cells = np.zeros((6, 9), dtype=bool)
    cells[1:5, 4] = True  # a wall with gaps above and below
    grid = OccupancyGrid(cells, 1.0)
    s, g = (0.5, 3.0), (8.5, 3.0)
    assert turns_front(OccupancyGrid(np.zeros((6, 9), bool), 1.0), s, g, False) == {
        0: pytest.approx(8.0)
    }
    front = turns_front(grid, s, g, False)
    # Around the wall's end: the shortest path bends at both corners of it (2 turns); no
    # corner-bending path has fewer.
    exact = make_planner("visibility").plan(grid, s, g)
    assert min(front) == 2 and front[2] == pytest.approx(exact.length)
    cells[5, 4] = True  # only the top gap is left, and a post that forces a longer route
    cells[0, 2] = True
    front = turns_front(OccupancyGrid(cells, 1.0), s, g, False)
    lengths = [front[k] for k in sorted(front)]
    assert all(a > b for a, b in zip(lengths, lengths[1:]))  # more turns only if shorter


def test_fewest_bends_counts_segments_at_any_length():
    s, g = (0.5, 3.0), (8.5, 3.0)
    assert fewest_bends(OccupancyGrid(np.zeros((6, 9), bool), 1.0), s, g, False) == 0
    cells = np.zeros((6, 9), dtype=bool)
    cells[1:5, 4] = True  # a wall with gaps above and below
    # One bend above the wall's end, in open space; a path bending at corners needs two.
    assert fewest_bends(OccupancyGrid(cells, 1.0), s, g, False) == 1
    assert min(turns_front(OccupancyGrid(cells, 1.0), s, g, False)) == 2
    cells[:, 4] = True  # closed
    assert fewest_bends(OccupancyGrid(cells, 1.0), s, g, False) == -1
