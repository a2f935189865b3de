"""Route geometry of the fusion: planners.route."""

import math

import numpy as np
import pytest

from iacodwa_gym.maps import OccupancyGrid
from planners.route import (
    _simplify,
    _subdivide,
    clear_route,
    distance_gradient,
    polyline_corners,
    segment_clearance,
)


def open_room(n=12, wall=None):
    cells = np.zeros((n, n), dtype=bool)
    if wall is not None:
        cells[wall] = True
    return OccupancyGrid(cells, 1.0)


def test_polyline_corners_keeps_only_direction_changes():
    path = np.array([[0, 0], [1, 0], [2, 0], [2, 1], [2, 2], [3, 3]], float)
    assert np.array_equal(polyline_corners(path), [[0, 0], [2, 0], [2, 2], [3, 3]])
    assert np.array_equal(polyline_corners(path[:2]), path[:2])


def test_clear_route_keeps_the_body_off_a_corner_and_a_wall():
    # A route that touches the corner of a block at (6, 3) and then runs along its face y = 3.
    grid = open_room(12, wall=(slice(0, 9), slice(6, 9)))  # block x in [6, 9], y in [3, 12]
    route = np.array([[1.5, 10.5], [6.0, 3.0], [9.0, 3.0], [10.5, 10.5]])
    radius, margin = 0.177, 0.1
    before = [segment_clearance(grid, a, b)[0] for a, b in zip(route[:-1], route[1:])]
    assert min(before) < 0.05
    out = clear_route(grid, route, radius, margin)
    assert np.allclose(out[0], route[0]) and np.allclose(out[-1], route[-1])
    after = [segment_clearance(grid, a, b)[0] for a, b in zip(out[:-1], out[1:])]
    assert min(after) >= radius + margin - 0.04 - 1e-3  # within the simplification slack
    for a, b in zip(out[:-1], out[1:]):
        assert grid.line_of_sight(a, b)
    lengths = [np.hypot(*np.diff(p, axis=0).T).sum() for p in (route, out)]
    assert lengths[0] <= lengths[1] <= lengths[0] + 1.0


def test_clear_route_with_zero_margin_is_the_identity():
    grid = open_room(12, wall=(slice(0, 9), 6))
    route = np.array([[1.5, 10.5], [6.0, 3.0], [10.5, 10.5]])
    assert np.array_equal(clear_route(grid, route, 0.177, 0.0), route)


def test_segment_clearance_is_the_smallest_sample_and_where():
    grid = open_room(12, wall=(slice(0, 12), slice(6, 12)))  # blocked for x >= 6
    d, where = segment_clearance(grid, (2.5, 5.0), (5.0, 5.0))  # the map's edge is 2.5 m off
    assert d == pytest.approx(1.0, abs=1e-6) and where == pytest.approx([5.0, 5.0])
    d, _ = segment_clearance(grid, (3.0, 4.0), (3.0, 8.0))  # parallel to the wall, 3 m off
    assert d == pytest.approx(3.0, abs=0.05)  # the field is sampled on a lattice


def test_distance_gradient_points_away_from_the_nearest_obstacle():
    grid = open_room(12, wall=(slice(0, 12), slice(6, 12)))
    g = distance_gradient(grid, np.array([[4.0, 6.0], [4.5, 5.0]]))
    assert g[:, 0] == pytest.approx([-1.0, -1.0], abs=1e-6)  # away from the wall at x = 6
    assert g[:, 1] == pytest.approx([0.0, 0.0], abs=1e-6)


def test_subdivide_and_simplify():
    pts = np.array([[0.0, 0.0], [2.5, 0.0], [2.5, 1.0]])
    out = _subdivide(pts, 1.0)
    assert len(out) == 1 + 3 + 1  # 2.5 m in three pieces, 1 m in one
    assert np.allclose(out[[0, 3, 4]], pts)
    assert np.hypot(*np.diff(out, axis=0).T).max() <= 1.0 + 1e-12
    grid = open_room(12)
    line = np.array([[1.0, 1.0], [2.0, 2.0], [3.0, 3.0], [4.0, 4.0]])
    assert np.array_equal(_simplify(grid, line, 0.3), line[[0, 3]])  # all in sight: the ends
    assert math.isclose(np.hypot(*(line[3] - line[0])), 3 * math.sqrt(2))
