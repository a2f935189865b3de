"""The DWA in closed loop without physics (iacodwa_bench.closed_loop): reaching goals,
going around obstacles, following key nodes, and the article's Figures 3, 4, 8 and 9 on its
environment 2."""

from __future__ import annotations

import math

import numpy as np
import pytest

from iacodwa_bench.closed_loop import ClosedLoopResult, simulate
from iacodwa_gym.maps import OccupancyGrid, load_map
from planners.dwa import DWAConfig, DWAPlanner, clearance_from_grid

DEG = math.pi / 180.0


def open_grid(n: int = 20) -> OccupancyGrid:
    return OccupancyGrid(np.zeros((n, n), dtype=bool))


def grid_with(blocks: list[tuple[int, int, int, int]], n: int = 20) -> OccupancyGrid:
    """Blocks (x0, x1, y0, y1) in metres on a 1 m grid of n x n cells."""
    cells = np.zeros((n, n), dtype=bool)
    for x0, x1, y0, y1 in blocks:
        cells[n - y1 : n - y0, x0:x1] = True
    return OccupancyGrid(cells)


# --------------------------------------------------------------------------- closed loop
@pytest.mark.parametrize("improved", [False, True])
def test_closed_loop_reaches_goal_in_open_space(improved):
    planner = DWAPlanner(DWAConfig(improved=improved), open_grid())
    r = simulate(planner, (2.5, 2.5, 0.0), (15.5, 12.5), max_time=60.0)
    assert isinstance(r, ClosedLoopResult)
    assert r.reached and not r.collided
    assert r.fallback_steps == 0
    assert np.hypot(*(r.poses[-1, :2] - (15.5, 12.5))) < 0.15
    straight_line = math.hypot(13.0, 10.0)
    assert straight_line <= r.path_length < 1.1 * straight_line
    assert r.time_s < 40.0
    v = r.velocities[:, 0]
    assert v.max() <= 1.0 + 1e-12 and np.abs(np.diff(v)).max() <= 0.02 + 1e-9


@pytest.mark.parametrize("improved", [False, True])
def test_closed_loop_goes_around_one_obstacle(improved):
    grid = grid_with([(8, 12, 7, 11)])  # 4 x 4 m block between start and goal
    planner = DWAPlanner(DWAConfig(improved=improved), grid)
    start, goal = (3.5, 8.2, 0.0), (16.5, 9.5)
    r = simulate(planner, start, goal, max_time=60.0)
    assert r.reached and not r.collided
    c = clearance_from_grid(grid, r.poses[:, :2])
    assert c.min() > 0.0
    # It went around: some pose is beside the block, not through it.
    beside = (r.poses[:, 0] > 8.0) & (r.poses[:, 0] < 12.0)
    assert beside.any() and ((r.poses[beside, 1] < 7.0) | (r.poses[beside, 1] > 11.0)).all()


def test_closed_loop_is_deterministic():
    grid = grid_with([(8, 12, 7, 11)])
    runs = [
        simulate(
            DWAPlanner(DWAConfig.improved(), grid), (3.5, 8.2, 0.0), (16.5, 9.5), max_time=20.0
        )
        for _ in range(2)
    ]
    assert np.array_equal(runs[0].poses, runs[1].poses)


def test_simulate_follows_key_nodes_through_a_doorway():
    # A wall with a 2 m door: the key nodes lead through it; the IDWA passes without stopping.
    grid = grid_with([(10, 11, 0, 8), (10, 11, 10, 20)])
    planner = DWAPlanner(DWAConfig.improved(), grid)
    nodes = np.array([(3.0, 15.0), (9.0, 9.0), (12.0, 9.0), (17.0, 3.0)])
    r = simulate(planner, (3.0, 15.0, -math.pi / 4), nodes[-1], key_nodes=nodes, max_time=60.0)
    assert r.reached and not r.collided
    assert r.key_node_index == 3
    crossing = np.flatnonzero(np.diff(np.sign(r.poses[:, 0] - 10.5)))
    assert crossing.size == 1 and 8.0 < r.poses[crossing[0], 1] < 10.0
    near_door = (r.poses[1:, 0] > 8.0) & (r.poses[1:, 0] < 13.0)
    assert r.velocities[near_door, 0].min() > 0.5  # sweeps through the key nodes


def test_simulate_reports_not_reached_within_budget():
    planner = DWAPlanner(DWAConfig(), open_grid())
    r = simulate(planner, (2.5, 2.5, 0.0), (15.5, 12.5), max_time=3.0)
    assert not r.reached and not r.collided
    assert r.time_s == pytest.approx(3.0)
    with pytest.raises(ValueError, match="last key node"):
        simulate(planner, (2.5, 2.5, 0.0), (15.5, 12.5), key_nodes=[(2.5, 2.5), (5.0, 5.0)])


# --------------------------------------------------------------------------- the article's map
# paper_env2_20x20 (maps/, a stand-in for the article's environment 2). Start (2.5, 0.5), 60 s.
# Key nodes: those of A* with key-node shortening on this map (planners/grid_search.py),
# written out so that these tests do not depend on the global planners.
KEY_NODES = {
    "detour": [(2.5, 0.5), (8.5, 3.5), (9.5, 6.5), (14.5, 6.5), (17.5, 11.5)],
    "goal_near_obstacle": [(2.5, 0.5), (3.5, 6.5), (7.5, 12.5), (9.5, 12.5)],
}
HEADING_OFFSETS = (0.0, 2.0, -2.0)  # degrees: the outcomes hold for slightly other starts


@pytest.fixture(scope="module")
def env2() -> OccupancyGrid:
    return load_map("paper_env2_20x20")


def _run(grid, config, task, offset_deg, key_nodes=None, max_time=60.0):
    start, goal = grid.meta.tasks[task]
    aim = goal if key_nodes is None else key_nodes[1]
    # The initial heading points at the goal, or at the first key node (Section 4.2).
    theta = math.atan2(aim[1] - start[1], aim[0] - start[0]) + offset_deg * DEG
    planner = DWAPlanner(config, grid)
    return simulate(planner, (*start, theta), goal, key_nodes=key_nodes, max_time=max_time)


def test_env2_tasks_are_as_in_the_article(env2):
    assert env2.meta.tasks["detour"] == ((2.5, 0.5), (17.5, 11.5))
    assert env2.meta.tasks["goal_near_obstacle"] == ((2.5, 0.5), (9.5, 12.5))
    for nodes in KEY_NODES.values():  # the hand-copied key nodes see each other
        for a, b in zip(nodes[:-1], nodes[1:]):
            assert env2.line_of_sight(a, b)


@pytest.mark.parametrize("offset", HEADING_OFFSETS)
def test_env2_detour_traditional_fails_improved_reaches(env2, offset):
    # Figure 3: the uncapped obstacle term keeps traditional DWA away from the blocks, along
    # the bottom edge, into the pocket beside the wall: the goal is not reached.
    goal = np.array(env2.meta.tasks["detour"][1])
    trad = _run(env2, DWAConfig.traditional(), "detour", offset)
    assert not trad.reached and not trad.collided
    assert np.hypot(*(trad.poses[:, :2] - goal).T).min() > 8.0
    assert trad.poses[:, 1].max() < 3.0  # it never left the bottom strip
    # Figure 8: with Eq. (24) it goes through the free space among the blocks.
    imp = _run(env2, DWAConfig.improved(), "detour", offset)
    assert imp.reached and not imp.collided
    assert imp.time_s < 45.0
    first_past_wall = imp.poses[np.argmax(imp.poses[:, 0] > 10.5)]
    assert 4.0 < first_past_wall[1] < 12.0  # between the blocks, not along the bottom


@pytest.mark.parametrize("offset", HEADING_OFFSETS)
def test_env2_goal_near_obstacle_traditional_wanders_idwa_reaches(env2, offset):
    # Figure 4: traditional DWA comes near the goal below the block, then circles it.
    goal = np.array(env2.meta.tasks["goal_near_obstacle"][1])
    trad = _run(env2, DWAConfig.traditional(), "goal_near_obstacle", offset)
    assert not trad.reached and not trad.collided
    d = np.hypot(*(trad.poses[:, :2] - goal).T)
    assert d.min() < 1.0
    assert trad.path_length > 2.5 * math.hypot(7.0, 12.0)
    # Figure 9: IDWA tracking the key nodes reaches it, on a path near the key-node path.
    nodes = KEY_NODES["goal_near_obstacle"]
    idwa = _run(env2, DWAConfig.improved(), "goal_near_obstacle", offset, key_nodes=nodes)
    assert idwa.reached and not idwa.collided
    route = float(np.hypot(*np.diff(np.array(nodes), axis=0).T).sum())
    assert idwa.path_length < 1.05 * route
    assert idwa.time_s < 35.0


@pytest.mark.parametrize("offset", HEADING_OFFSETS)
def test_env2_key_node_term_speeds_up_tracking(env2, offset):
    # Same key nodes, Eq. (26) with and without its sgdist term (epsilon = 0.2 vs 0).
    nodes = KEY_NODES["goal_near_obstacle"]
    with_sg = _run(env2, DWAConfig.improved(), "goal_near_obstacle", offset, key_nodes=nodes)
    without = _run(
        env2, DWAConfig.improved(epsilon=0.0), "goal_near_obstacle", offset, key_nodes=nodes
    )
    assert with_sg.reached and without.reached
    assert with_sg.time_s < 0.7 * without.time_s
    assert with_sg.path_length < 0.8 * without.path_length
