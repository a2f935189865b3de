"""The ant colony (planners.aco_colony): the pheromone update kernel, the colony's guarantees,
every registered planner on the edge cases."""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np
import pytest

from iacodwa_gym.maps import OccupancyGrid
from iacodwa_gym.metrics import path_length
from planners.aco_colony import _update_pheromone
from planners.base import PlanStatus
from planners.registry import make_planner, planner_names, planner_params

SHARED = Path(__file__).resolve().parents[1].parent / "shared"
ACO_MAP = SHARED / "benchmarks" / "aco" / "aco_classic_20x20.txt"
FAST = {"ants": 10, "iterations": 15}


def centre(grid: OccupancyGrid, r: int, c: int) -> tuple[float, float]:
    x, y = grid.cell_to_world((r, c))
    return float(x), float(y)


def maze() -> OccupancyGrid:
    """12 x 12 with walls, pockets (dead ends) and two routes."""
    cells = np.zeros((12, 12), bool)
    cells[3, 0:9] = True
    cells[7, 3:12] = True
    cells[3:6, 5] = True  # a pocket under the first wall
    cells[8:11, 8] = True
    return OccupancyGrid(cells)


# ------------------------------------------------------- Eqs. (2)-(4), (12)-(17) in the update
def update(tau, paths, moves, counts, lengths, rho, Q, graded, R, elite, tau_min, tau_max):
    """One update as the colony runs it with ``elite_path="iteration"`` (no global best)."""
    none = np.zeros((1, 1), dtype=np.int64)
    _update_pheromone(
        tau, paths, moves, counts, lengths, rho, Q, graded, R, elite, tau_min, tau_max,
        none, none, 0, np.inf,
    )  # fmt: skip


def _line_paths(n_cells: int, ants: list[list[int]]):
    """Paths along a row of cells, moving right (move 3) each step."""
    paths = np.zeros((len(ants), n_cells), dtype=np.int64)
    moves = np.full((len(ants), n_cells), 3, dtype=np.int64)
    counts = np.zeros(len(ants), dtype=np.int64)
    for a, cells in enumerate(ants):
        paths[a, : len(cells)] = cells
        counts[a] = len(cells)
    return paths, moves, counts


def test_classic_update_eqs2_4():
    tau = np.ones((4, 8))
    paths, moves, counts = _line_paths(4, [[0, 1, 2], [0, 1]])
    lengths = np.array([2.0, 1.0])
    update(tau, paths, moves, counts, lengths, 0.3, 1.0, False, 0.95, False, 1e-9, 1e9)
    assert tau[0, 3] == pytest.approx(0.7 + 1 / 2 + 1 / 1)  # both ants used 0 -> 1
    assert tau[1, 3] == pytest.approx(0.7 + 1 / 2)
    assert tau[2, 3] == pytest.approx(0.7)
    assert tau[0, 0] == pytest.approx(0.7)


def test_reward_penalty_eqs15_17_and_bounds():
    tau = np.full((4, 8), 0.01)
    paths, moves, counts = _line_paths(4, [[0, 1], [0, 1, 2, 3]])
    lengths = np.array([1.0, 3.0])
    update(tau, paths, moves, counts, lengths, 0.3, 1.0, True, 0.95, True, 1e-3, 0.5)
    lb, lw, la = 1.0, 3.0, 2.0
    first = 1 / lb + 1 / la - 1 / lw
    # Best path: evaporation + its graded deposit + rho Q / L_b - (worst shares this move).
    expect = 0.007 + first + 0.3 / lb - 1 / lw
    assert tau[0, 3] == pytest.approx(min(expect, 0.5))
    # The worst ant is third-level (fit 1/3 < R): only the penalty, which would go negative.
    assert 0.007 - 1 / lw < 0
    assert tau[2, 3] == pytest.approx(1e-3)  # clipped at tau_min
    tau2 = np.full((4, 8), 100.0)
    update(tau2, paths, moves, counts, lengths, 0.3, 1.0, True, 0.95, True, 1e-3, 0.5)
    assert tau2.max() == pytest.approx(0.5)  # clipped at tau_max


def test_elite_path_global_rewards_the_best_so_far():
    tau = np.full((4, 8), 1.0)
    paths, moves, counts = _line_paths(4, [[0, 1], [0, 1, 2, 3]])
    lengths = np.array([3.0, 3.0])  # this iteration: two ants, both 3 m
    gb_path = np.array([[0, 1, 2, 3]], dtype=np.int64)
    gb_moves = np.full((1, 4), 3, dtype=np.int64)
    # Best so far 2 m along 0 -> 1 -> 2 -> 3; the reward rho Q / L goes there.
    _update_pheromone(
        tau, paths, moves, counts, lengths, 0.3, 1.0, False, 0.95, True, 1e-9, 1e9,
        gb_path, gb_moves, 4, 2.0,
    )  # fmt: skip
    # Move 2 -> 3: only the second ant (1/3), the global best's reward (0.3/2), and the
    # worst path's penalty (the first ant on ties is both best and worst of the iteration).
    assert tau[2, 3] == pytest.approx(0.7 + 1 / 3 + 0.3 / 2)
    tau2 = np.full((4, 8), 1.0)
    update(tau2, paths, moves, counts, lengths, 0.3, 1.0, False, 0.95, True, 1e-9, 1e9)
    assert tau2[2, 3] == pytest.approx(0.7 + 1 / 3)  # iteration-best reward went to ant 0
    assert tau2[0, 3] == pytest.approx(0.7 + 2 / 3 + 0.3 / 3 - 1 / 3)


# --------------------------------------------------------------------- the colony
@pytest.mark.parametrize("name", ["aco", "iaco-exp1", "iaco-exp2", "iaco-exp3", "iaco"])
def test_colony_paths_are_valid(name):
    grid = maze()
    s, g = centre(grid, 0, 0), centre(grid, 11, 11)
    res = make_planner(name, seed=1, **FAST).plan(grid, s, g)
    assert res.found
    gp = res.grid_path
    assert tuple(gp[0]) == (0, 0) and tuple(gp[-1]) == (11, 11)
    steps = np.abs(np.diff(gp, axis=0))
    assert steps.max() == 1 and (steps.sum(axis=1) >= 1).all()  # 8-connected moves
    assert len({tuple(c) for c in gp}) == len(gp)  # tabu: no cell twice
    assert not grid.cells[gp[:, 0], gp[:, 1]].any()
    assert grid.polyline_free(res.path, False)
    # History: best so far, non-increasing; iterations_to_best where the final best appeared.
    h = res.history
    assert len(h) == FAST["iterations"] and (np.diff(h) <= 1e-12).all()
    assert h[res.iterations_to_best - 1] == pytest.approx(h[-1])
    if res.iterations_to_best > 1:
        assert h[res.iterations_to_best - 2] > h[-1]
    grid_len = np.hypot(*np.diff(grid.cell_to_world(gp), axis=0).T).sum()
    assert grid_len == pytest.approx(h[-1])
    # Key nodes are a subsequence of the grid path's points and never longer.
    k = res.key_nodes
    assert np.allclose(k[0], s) and np.allclose(k[-1], g)
    assert (
        res.length <= grid_len + 1e-9 if name == "iaco" else res.length == pytest.approx(grid_len)
    )


def test_determinism_under_seed():
    grid = maze()
    s, g = centre(grid, 0, 0), centre(grid, 11, 11)
    for name in ("aco", "iaco"):
        a = make_planner(name, seed=7, **FAST).plan(grid, s, g)
        b = make_planner(name, seed=7, **FAST).plan(grid, s, g)
        assert np.array_equal(a.grid_path, b.grid_path)
        assert np.array_equal(a.history, b.history)
        assert a.iterations_to_best == b.iterations_to_best
    runs = {
        make_planner("aco", seed=s_, **FAST).plan(grid, s, g).history.tobytes() for s_ in range(6)
    }
    assert len(runs) > 1  # the seed matters


def test_dead_ends_backtrack_or_discard_and_walks_are_capped():
    # A comb: many dead-end teeth hanging off a corridor.
    cells = np.ones((9, 15), bool)
    cells[1, 1:14] = False
    for c in range(1, 14, 2):
        cells[2:8, c] = False
    cells[7, 13] = False
    grid = OccupancyGrid(cells)
    s, g = centre(grid, 7, 1), centre(grid, 7, 13)
    res = make_planner("aco", seed=0, **FAST).plan(grid, s, g)
    assert res.found and res.length == pytest.approx(6 + 12 + 6)
    res = make_planner("aco", seed=0, dead_end="discard", **FAST).plan(grid, s, g)
    assert res.status in (PlanStatus.FOUND, PlanStatus.NO_PATH)
    if res.found:
        assert grid.polyline_free(res.path, False)
    t0 = time.perf_counter()
    res = make_planner("aco", seed=0, max_steps=5, **FAST).plan(grid, s, g)
    assert res.status is PlanStatus.NO_PATH and "no ant reached" in res.message
    assert time.perf_counter() - t0 < 2.0
    assert np.isinf(res.history).all()


def test_select_key_nodes_and_taut_never_worse():
    grid = maze()
    s, g = centre(grid, 0, 0), centre(grid, 11, 11)
    base = make_planner("iaco", seed=3, **FAST).plan(grid, s, g)
    sel = make_planner("iaco", seed=3, select="key_nodes", **FAST).plan(grid, s, g)
    taut = make_planner("iaco", seed=3, select="taut", taut=True, **FAST).plan(grid, s, g)
    assert sel.length <= base.length + 1e-9
    assert taut.length <= sel.length + 1e-9
    assert grid.polyline_free(taut.path, False)
    assert np.array_equal(sel.history, base.history)  # same colony, other choice
    assert np.array_equal(taut.history, base.history)
    assert 1 <= taut.iterations_to_best <= FAST["iterations"]


def test_select_taut_turn_tolerance_trades_length_for_turns():
    grid = maze()
    s, g = centre(grid, 0, 0), centre(grid, 11, 11)
    for seed in range(3):
        kw = {"seed": seed, "ants": 20, "iterations": 30}
        short = make_planner("iaco-taut", turn_tolerance=0.0, **kw).plan(grid, s, g)
        tol = make_planner("iaco-taut", turn_tolerance=0.1, **kw).plan(grid, s, g)
        assert tol.turns <= short.turns
        assert short.length <= tol.length + 1e-9 <= 1.1 * short.length + 1e-9
        assert grid.polyline_free(tol.path, False)
        # key_nodes of a taut result are its bends, for the fusion's local planner.
        assert np.allclose(tol.key_nodes, tol.path)


def test_tau_unit_reference_scales_tau0_and_bounds():
    grid = maze()
    s, g = centre(grid, 0, 0), centre(grid, 11, 11)
    l_ref = 11 * math.sqrt(2)  # octile distance between the start and goal cells, metres
    for name in ("aco", "iaco"):
        ref = make_planner(name, seed=2, tau0=2.0, tau_min=1e-2, **FAST).plan(grid, s, g)
        ab = make_planner(
            name,
            seed=2,
            tau_unit="absolute",
            tau0=2.0 / l_ref,
            tau_min=1e-2 / l_ref,
            tau_max=1e3 / l_ref,
            **FAST,
        ).plan(grid, s, g)
        assert np.array_equal(ref.grid_path, ab.grid_path)
        assert np.allclose(ref.history, ab.history)
    # The scale matters: tau0 = 1 absolute is another colony than tau0 = Q / L_ref.
    runs = [
        make_planner("iaco", seed=i, tau_unit=u, **FAST).plan(grid, s, g).history.tobytes()
        for i in range(4)
        for u in ("reference", "absolute")
    ]
    assert len(set(runs)) > 4


def test_iaco_fusion_is_the_taut_variant():
    assert planner_params("iaco-fusion") == planner_params("iaco-taut")
    p = planner_params("iaco-fusion")
    assert p["key_nodes"] and p["taut"] and p["select"] == "taut"
    assert p["heuristic"] == "paper" and p["graded_update"] and p["elite_update"]
    assert p["fitness"] == "key_nodes" and (p["tau_min"], p["tau_max"]) == (0.1, 10.0)


def test_key_node_fitness_ranks_ants_by_their_key_node_length():
    grid = maze()
    s, g = centre(grid, 0, 0), centre(grid, 11, 11)
    grid_fit = make_planner("iaco", seed=5, **FAST).plan(grid, s, g)
    kn_fit = make_planner("iaco", seed=5, fitness="key_nodes", **FAST).plan(grid, s, g)
    assert grid_fit.found and kn_fit.found
    # The grid fitness records grid lengths; the returned path is shorter after key nodes.
    assert grid_fit.history[-1] == pytest.approx(path_length(grid_fit.grid_path + 0.5))
    assert grid_fit.length < grid_fit.history[-1]
    # The key-node fitness records key-node lengths: the returned path's own length, computed
    # in the compiled colony exactly as key_nodes() computes it afterwards.
    assert kn_fit.history[-1] == pytest.approx(kn_fit.length, abs=1e-9)
    assert np.all(np.diff(kn_fit.history) <= 1e-12)
    again = make_planner("iaco", seed=5, fitness="key_nodes", **FAST).plan(grid, s, g)
    assert np.array_equal(again.path, kn_fit.path)


@pytest.mark.skipif(not ACO_MAP.is_file(), reason="shared/benchmarks not present")
def test_iaco_on_the_classic_map_beats_aco():
    rows = ACO_MAP.read_text().split()
    grid = OccupancyGrid(np.array([[ch == "1" for ch in r] for r in rows]))
    s, g = (0.5, 19.5), (19.5, 0.5)
    aco = [make_planner("aco", seed=i).plan(grid, s, g) for i in range(2)]
    iaco = [make_planner("iaco", seed=i).plan(grid, s, g) for i in range(2)]
    assert all(r.found for r in aco + iaco)
    assert min(r.length for r in iaco) < min(r.length for r in aco)
    assert min(r.turns for r in iaco) < min(r.turns for r in aco)
    for r in iaco:
        assert grid.polyline_free(r.path, False)
        assert r.time_s < 5.0


# --------------------------------------------------------------------- every planner
@pytest.mark.parametrize("name", planner_names())
def test_every_planner_on_edge_cases(name):
    params = FAST if "aco" in name else {}
    cells = np.zeros((6, 7), bool)
    cells[:, 3] = True  # a wall splits the map
    cells[0, 0] = True
    grid = OccupancyGrid(cells)
    planner = make_planner(name, seed=0, **params)
    res = planner.plan(grid, (1.5, 2.5), (1.5, 2.5))
    assert res.found and res.length == 0.0 and res.turns == 0
    t0 = time.perf_counter()
    res = planner.plan(grid, (1.5, 2.5), (5.5, 2.5))
    assert res.status is PlanStatus.NO_PATH and time.perf_counter() - t0 < 1.0
    assert len(res.path) == 0 and math.isinf(res.length)
    assert planner.plan(grid, (0.5, 5.5), (1.5, 1.5)).status is PlanStatus.INVALID_QUERY
    assert planner.plan(grid, (1.5, 1.5), (3.5, 1.5)).status is PlanStatus.INVALID_QUERY
    assert planner.plan(grid, (1.5, 1.5), (-1.0, 1.5)).status is PlanStatus.INVALID_QUERY
    # A start on the map's top edge belongs to the top row.
    res = planner.plan(grid, (1.5, 6.0), (2.5, 0.5))
    assert res.found and grid.polyline_free(res.path, False)


@pytest.mark.parametrize("name", planner_names())
def test_every_planner_in_a_one_cell_corridor(name):
    params = FAST if "aco" in name else {}
    cells = np.ones((7, 9), bool)
    cells[1, 1:8] = False
    cells[1:6, 7] = False
    cells[5, 1:8] = False
    grid = OccupancyGrid(cells)
    for cc in (False, True):
        res = make_planner(name, seed=0, corner_cutting=cc, **params).plan(
            grid, centre(grid, 1, 1), centre(grid, 5, 1)
        )
        assert res.found and res.corner_cutting is cc
        assert grid.polyline_free(res.path, cc)
        # Cutting a corridor corner turns twice by 45 degrees instead of once by 90.
        assert res.turns == 2 if not cc else res.turns in (2, 3, 4)
        assert res.length <= 16 + 1e-9


def test_key_node_fitness_matches_the_returned_path_off_cell_centres():
    grid = maze()
    s, g = np.array(centre(grid, 0, 0)) + (0.3, -0.2), np.array(centre(grid, 11, 11)) + (-0.25, 0.3)
    res = make_planner("iaco", seed=2, fitness="key_nodes", **FAST).plan(grid, s, g)
    assert res.found
    assert np.allclose(res.path[0], s) and np.allclose(res.path[-1], g)
    assert res.history[-1] == pytest.approx(res.length, abs=1e-9)
