"""The robot's configuration space (:mod:`iacodwa_gym.maps.geodesic`): the configuration
lattice, the geodesic field and the point clearance."""

from __future__ import annotations

import math

import numpy as np
import pytest

from iacodwa_gym.maps import OccupancyGrid
from iacodwa_gym.maps.geodesic import (
    GEODESIC_SPACING,
    clearances,
    configuration_lattice,
    geodesic_field,
    labels_at,
    point_clearance,
)
from iacodwa_gym.robot import QBOT2E


def u_trap_map() -> OccupancyGrid:
    """A U-shaped trap opening away from the goal: straight-line shaping would lead into it."""
    cells = np.zeros((15, 15), dtype=bool)
    cells[3:12, 9] = True  # the trap's back wall, between start and goal
    cells[3, 4:10] = True
    cells[11, 4:10] = True
    return OccupancyGrid(cells, 1.0)


def test_geodesic_field_goes_around_walls(open_map):
    grid = u_trap_map()
    goal = (13.5, 7.5)
    geo = geodesic_field(grid, goal, QBOT2E.radius)
    steps = 0.05 * np.array(
        [[1, 0], [-1, 0], [0, 1], [0, -1], [0.7, 0.7], [-0.7, 0.7], [0.7, -0.7], [-0.7, -0.7]]
    )
    # Starts inside the trap (off its symmetry axis, where the field has a ridge).
    for start in [(6.5, 6.2), (6.5, 8.9), (5.0, 5.0), (8.2, 10.3)]:
        # Out of the trap's mouth (x = 4) and around an arm: far longer than straight.
        assert geo.at(*start) > math.dist(start, goal) + 6.0
        # Following the field downhill leaves through the mouth and ends at the goal.
        p = np.array(start)
        for _ in range(1000):
            values = [geo.at(*(p + d)) for d in steps]
            k = int(np.argmin(values))
            if values[k] >= geo.at(*p):
                break
            p = p + steps[k]
            assert not grid.is_blocked(p)
        assert math.dist(p, goal) < 0.1
    # Free space: close to the straight distance (8-connected Dijkstra: within 8 %).
    free = geodesic_field(open_map(), (8.5, 8.5), 0.1)
    d = math.dist((1.5, 1.5), (8.5, 8.5))
    assert d - 0.05 <= free.at(1.5, 1.5) <= 1.09 * d
    assert free.at(8.5, 8.5) <= 0.1 / math.sqrt(2) + 1e-9  # bilinear between sample centres
    straight = geodesic_field(open_map(), (8.5, 5.0), 0.1)
    assert straight.at(1.5, 5.0) == pytest.approx(7.0, abs=0.03)


def test_point_clearance_is_exact(wall_map):
    grid = wall_map()
    c = point_clearance(grid.cells, 1.0, 0.0, 0.0, 9.3, 2.5, 5.0)
    assert c == pytest.approx(0.7)
    c = point_clearance(grid.cells, 1.0, 0.0, 0.0, 4.0, 0.3, 5.0)
    assert c == pytest.approx(0.3)  # the map's edge
    assert point_clearance(grid.cells, 1.0, 0.0, 0.0, 10.5, 2.5, 5.0) == 0.0
    assert point_clearance(grid.cells, 1.0, 0.0, 0.0, 4.0, 2.5, 0.5) == 0.5  # capped


def test_clearances_are_point_clearance_at_many_points(wall_map):
    grid = wall_map()
    rng = np.random.default_rng(0)
    xy = np.column_stack([rng.uniform(0, 12, 50), rng.uniform(0, 5, 50)])
    got = clearances(grid, xy, 3.0)
    assert got.shape == (50,)
    want = [point_clearance(grid.cells, 1.0, 0.0, 0.0, x, y, 3.0) for x, y in xy]
    np.testing.assert_array_equal(got, want)
    assert (got >= 0).all() and (got <= 3.0).all()


def test_configuration_lattice_refines_and_inflates_by_the_radius(wall_map):
    grid = wall_map()
    lattice = configuration_lattice(grid, 0.3)
    k = round(1.0 / GEODESIC_SPACING)
    assert lattice.shape == (5 * k, 12 * k) and lattice.resolution == pytest.approx(1.0 / k)
    assert lattice.origin == grid.origin
    # Blocked within the radius of the wall (x in [10, 11]) and of the map's edge, free beyond.
    assert lattice.is_blocked((9.75, 2.5)) and lattice.is_blocked((11.25, 2.5))
    assert not lattice.is_blocked((9.6, 2.5)) and not lattice.is_blocked((5.0, 2.5))
    assert lattice.is_blocked((5.0, 0.15)) and lattice.is_blocked((0.15, 2.5))
    assert not lattice.is_blocked((5.0, 0.45))


def test_labels_at_names_the_component_under_each_point(wall_map):
    lattice = configuration_lattice(wall_map(), 0.2)
    comp = lattice.connected_components()
    left, right = labels_at(lattice, comp, np.array([[2.0, 2.5], [11.5, 2.5]]))
    assert left > 0 and right > 0 and left != right  # the wall splits the map
    # A point on a blocked sample next to free space takes a neighbouring sample's label.
    assert lattice.is_blocked((9.86, 2.5))
    edge = labels_at(lattice, comp, np.array([[9.86, 2.5]]))
    assert edge.dtype == np.int64 and edge[0] == left
