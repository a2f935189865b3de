"""A*, Theta*, the visibility graph, line of sight, key nodes and the registry."""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from iacodwa_gym.maps import NEIGHBOUR_COSTS, OccupancyGrid, load_map, segment_free_uw
from planners.base import PlanStatus
from planners.grid_search import (
    AStar,
    GridSearchConfig,
    ThetaStar,
    VisibilityConfig,
    VisibilityGraph,
    corner_vertices,
    fewest_bends,
    neighbour_table,
    read_scen,
)
from planners.key_nodes import (
    _box_clear,
    blocked_sums,
    key_node_indices,
    key_node_scan,
    key_nodes,
    taut_path,
)
from planners.registry import make_planner, planner_names, planner_params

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


# --------------------------------------------------------------------- key nodes
@pytest.mark.parametrize("corner_cutting", [False, True])
def test_key_nodes_never_cut_obstacles_and_never_lengthen(corner_cutting):
    rng = np.random.default_rng(3)
    cfg = GridSearchConfig(corner_cutting=corner_cutting)
    for _ in range(30):
        grid = random_grid(rng, 15, 15, 0.35)
        res = AStar(cfg).plan(grid, centre(grid, 0, 0), centre(grid, 14, 14))
        if not res.found:
            continue
        keys = key_nodes(grid, res.path, corner_cutting=corner_cutting)
        idx = key_node_indices(grid, res.path, corner_cutting=corner_cutting)
        assert np.array_equal(keys, res.path[idx])
        assert idx[0] == 0 and idx[-1] == len(res.path) - 1 and (np.diff(idx) > 0).all()
        assert grid.polyline_free(keys, corner_cutting)
        if not corner_cutting:
            # No key segment squeezes between diagonally touching blocked cells, which the
            # plain exact test alone would allow.
            assert grid.polyline_free(keys, False)
        dense = np.concatenate(
            [np.linspace(p, q, 50) for p, q in zip(keys[:-1], keys[1:], strict=True)]
        )
        inside = dense[~np.isclose(dense % 1.0, 0.0).any(axis=1)]  # off grid lines
        assert not grid.is_blocked(inside).any()
        length = np.hypot(*np.diff(keys, axis=0).T).sum()
        assert length <= res.length + 1e-9
        taut = taut_path(grid, keys, corner_cutting=corner_cutting)
        assert grid.polyline_free(taut, corner_cutting)
        assert np.hypot(*np.diff(taut, axis=0).T).sum() <= length + 1e-9


def test_key_nodes_follow_the_paper_procedure():
    grid = OccupancyGrid(np.zeros((5, 5), bool))
    # An L-shaped path on an empty map collapses to its ends.
    path = np.array([[0.5, 4.5], [1.5, 4.5], [2.5, 4.5], [2.5, 3.5], [2.5, 2.5]])
    assert np.array_equal(key_nodes(grid, path), path[[0, 4]])
    cells = np.zeros((5, 5), bool)
    cells[1:, 1] = True  # wall below the top row at column 1
    grid = OccupancyGrid(cells)
    path = np.array(
        [
            [0.5, 0.5],
            [0.5, 1.5],
            [0.5, 2.5],
            [0.5, 3.5],
            [0.5, 4.5],
            [1.5, 4.5],
            [2.5, 4.5],
            [2.5, 3.5],
            [2.5, 2.5],
            [2.5, 1.5],
        ]
    )
    keys = key_nodes(grid, path)
    # Sight from the start first breaks at (1.5, 4.5), so (0.5, 4.5) is a key node; from
    # there it breaks at (2.5, 3.5), so (2.5, 4.5) is the next one.
    assert keys.tolist() == [[0.5, 0.5], [0.5, 4.5], [2.5, 4.5], [2.5, 1.5]]
    with pytest.raises(ValueError, match="shape"):
        key_nodes(grid, np.zeros((3, 3)))


# --------------------------------------------------------------------- registry
def test_registry_names_params_and_errors():
    names = planner_names()
    for n in (
        "astar",
        "astar-key",
        "theta",
        "visibility",
        "aco",
        "iaco-exp1",
        "iaco-exp2",
        "iaco-exp3",
        "iaco",
    ):
        assert n in names
    assert planner_params("iaco")["R"] == 0.95
    assert make_planner("iaco", R=0.5).config.R == 0.5
    assert make_planner("astar", seed=3, corner_cutting=True).config.corner_cutting
    with pytest.raises(ValueError, match="valid names: astar"):
        make_planner("dijkstra")
    with pytest.raises(ValueError, match="unknown parameter.*betta.*valid:.*beta"):
        make_planner("aco", betta=3)
    with pytest.raises(ValueError, match="corner_cutting"):
        make_planner("theta", corner_cutting="yes")


def _bench_planners():
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "scripts" / "bench_planners.py"
    spec = importlib.util.spec_from_file_location("bench_planners", path)
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    return bench


def test_turns_front_trades_turns_for_length():
    bench = _bench_planners()
    cells = np.zeros((6, 9), dtype=bool)
    cells[1:5, 4] = True  # a wall with gaps above and below
    grid = OccupancyGrid(cells, 1.0)
    s, g = (0.5, 3.0), (8.5, 3.0)
    assert bench.turns_front(OccupancyGrid(np.zeros((6, 9), bool), 1.0), s, g, False) == {
        0: pytest.approx(8.0)
    }
    front = bench.turns_front(grid, s, g, False)
    # Around the wall's end: the shortest path bends at both corners of it (2 turns); no
    # corner-bending path has fewer.
    exact = make_planner("visibility").plan(grid, s, g)
    assert min(front) == 2 and front[2] == pytest.approx(exact.length)
    cells[5, 4] = True  # only the top gap is left, and a post that forces a longer route
    cells[0, 2] = True
    front = bench.turns_front(OccupancyGrid(cells, 1.0), s, g, False)
    lengths = [front[k] for k in sorted(front)]
    assert all(a > b for a, b in zip(lengths, lengths[1:]))  # more turns only if shorter


def test_fewest_bends_counts_segments_at_any_length():
    bench = _bench_planners()
    s, g = (0.5, 3.0), (8.5, 3.0)
    assert fewest_bends(OccupancyGrid(np.zeros((6, 9), bool), 1.0), s, g, False) == 0
    cells = np.zeros((6, 9), dtype=bool)
    cells[1:5, 4] = True  # a wall with gaps above and below
    # One bend above the wall's end, in open space; a path bending at corners needs two.
    assert fewest_bends(OccupancyGrid(cells, 1.0), s, g, False) == 1
    assert min(bench.turns_front(OccupancyGrid(cells, 1.0), s, g, False)) == 2
    cells[:, 4] = True  # closed
    assert fewest_bends(OccupancyGrid(cells, 1.0), s, g, False) == -1


def test_scenario_check_reports_a_wrong_optimum_and_reads_every_line(tmp_path):
    from iacodwa_gym.map_io import format_movingai

    bench = _bench_planners()
    cells = np.zeros((5, 7), dtype=bool)
    cells[1:4, 3] = True
    (tmp_path / "w.map").write_bytes(format_movingai(cells))
    s2 = math.sqrt(2.0)
    # Octile lengths around the wall: (0,2) -> (6,2) goes over the wall's top end or under
    # its bottom end: 2 diagonals up, 2 straight, 2 diagonals down = 4 sqrt(2) + 2.
    good = [(0, 0, 6, 0, 6.0), (0, 2, 6, 2, 4 * s2 + 2), (1, 1, 5, 3, 4 + 2 * s2)]
    lines = ["version 1"] + [
        f"0\tw.map\t7\t5\t{sx}\t{sy}\t{gx}\t{gy}\t{opt:.8f}" for sx, sy, gx, gy, opt in good
    ]
    (tmp_path / "good.scen").write_text("\n".join(lines) + "\n")
    r = bench.check_scenarios(tmp_path / "w.map", tmp_path / "good.scen", 0)
    assert r["lines"] == 3 and r["astar_exact"] and r["theta_longer_than_astar"] == 0
    (tmp_path / "bad.scen").write_text("\n".join(lines[:2]) + "\n" + lines[2][:-10] + "9.0\n")
    r = bench.check_scenarios(tmp_path / "w.map", tmp_path / "bad.scen", 0)
    assert not r["astar_exact"] and r["astar_max_abs_error"] > 0.1
    assert bench.check_scenarios(tmp_path / "w.map", tmp_path / "good.scen", 1)["lines"] == 1
    for bad in (["--movingai-lines", "-1"], ["--workers", "0"]):
        with pytest.raises(SystemExit) as exit_info:
            bench.main(bad)
        assert exit_info.value.code == 2


def _scan_reference(cells, uw, corner_cutting):
    """Section 3.2.4's scan with the exact test only (no box shortcut)."""
    keep, s, i = [0], 0, 2
    while i < len(uw):
        if segment_free_uw(cells, *uw[s], *uw[i], corner_cutting):
            i += 1
            continue
        s = i - 1
        keep.append(s)
        i = s + 2
    return keep + [len(uw) - 1] if len(uw) > 1 else keep


@settings(max_examples=150, deadline=None)
@given(
    st.integers(0, 2**32 - 1),
    st.floats(0.0, 0.5),
    st.booleans(),
    st.lists(st.tuples(st.floats(0.0, 8.0), st.floats(0.0, 6.0)), min_size=2, max_size=12),
)
def test_key_node_scan_box_shortcut_changes_nothing(seed, density, cc, points):
    cells = np.random.default_rng(seed).random((6, 8)) < density
    sums = blocked_sums(cells)
    uw = np.array(points, dtype=float)
    centres = np.floor(np.minimum(uw, [7.99, 5.99])) + 0.5  # the ants' cell-centre paths
    for pts in (uw, centres, np.vstack([centres, [[3.0, 2.0], [8.0, 6.0]]])):
        pts = np.ascontiguousarray(pts)
        assert list(key_node_scan(cells, sums, pts, cc)) == _scan_reference(cells, pts, cc)
        for a, b in zip(pts[:-1], pts[1:]):  # the shortcut never calls a blocked segment free
            if _box_clear(sums, *a, *b):
                assert segment_free_uw(cells, *a, *b, cc)
