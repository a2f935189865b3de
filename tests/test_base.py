"""Results and query checks shared by the global planners: planners.base."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest

from iacodwa_gym.maps import OccupancyGrid
from planners.base import PlanResult, PlanStatus, failed_result, found_result, validate_query


def test_found_result_measures_length_and_turns():
    path = np.array([[0.0, 0.0], [3.0, 0.0], [3.0, 4.0]])
    r = found_result(path, time.perf_counter(), False, iterations_to_best=3)
    assert r.found and r.length == 7.0 and r.turns == 1 and r.iterations_to_best == 3
    assert r.message == "corner_cutting=False" and r.time_s >= 0.0
    assert found_result(path[:1], time.perf_counter(), True).length == 0.0


def test_failed_result_and_validate_query():
    cells = np.zeros((3, 5), bool)
    cells[:, 2] = True
    grid = OccupancyGrid(cells)
    pts, failed = validate_query(grid, (0.5, 0.5), (1.5, 2.5))
    assert failed is None and np.allclose(pts[1], (1.5, 2.5))
    _, failed = validate_query(grid, (0.5, 0.5), (4.5, 0.5))
    assert failed.status is PlanStatus.NO_PATH
    _, failed = validate_query(grid, (2.5, 0.5), (0.5, 0.5))
    assert failed.status is PlanStatus.INVALID_QUERY
    r = failed_result(PlanResult(PlanStatus.NO_PATH), time.perf_counter() - 1.0)
    assert r.time_s >= 1.0 and math.isinf(r.length)


@pytest.mark.parametrize("name", ["astar", "theta", "visibility", "iaco", "aco", "iaco-fusion"])
@pytest.mark.parametrize("start", ["ab", {"x": 1}, [1.0], None])
def test_malformed_query_is_an_invalid_query_status_not_an_exception(name, start):
    from iacodwa_gym.maps import load_map
    from planners.registry import make_planner

    grid = load_map("aco_classic_20x20")
    result = make_planner(name).plan(grid, start, grid.meta.goal)
    assert result.status == PlanStatus.INVALID_QUERY and not result.found
    assert "start must be two finite numbers" in result.message
