"""Grid plumbing shared by the grid planners: planners.grid."""

from __future__ import annotations

import numpy as np

from iacodwa_gym.maps import NEIGHBOUR_OFFSETS, OccupancyGrid
from planners.grid import (
    cell_of,
    cells_to_polyline,
    config_dict,
    corner_vertices,
    neighbour_table,
)
from planners.grid_search import GridSearchConfig


def test_cell_of_clamps_points_on_the_top_and_right_edges():
    grid = OccupancyGrid(np.zeros((3, 4), bool))
    assert cell_of(grid, (0.5, 2.5)) == (0, 0)
    assert cell_of(grid, (3.5, 0.5)) == (2, 3)
    assert cell_of(grid, (4.0, 3.0)) == (0, 3)  # the top-right corner of the map


def test_cells_to_polyline_adds_the_exact_ends_only_where_they_differ():
    grid = OccupancyGrid(np.zeros((3, 4), bool))
    cells = np.array([[2, 0], [2, 1], [1, 2]])
    centres = grid.cell_to_world(cells)
    out = cells_to_polyline(grid, cells, centres[0], centres[-1])
    assert np.array_equal(out, centres)
    s, g = np.array([0.2, 0.3]), np.array([2.7, 1.6])
    out = cells_to_polyline(grid, cells, s, g)
    assert np.array_equal(out[0], s) and np.array_equal(out[-1], g) and len(out) == 5
    one = cells_to_polyline(grid, cells[:1], centres[0], centres[0])
    assert one.shape == (1, 2)


def test_neighbour_table_without_and_with_corner_cutting():
    cells = np.zeros((3, 3), bool)
    cells[0, 1] = True  # blocked above the centre
    nbr = neighbour_table(cells, corner_cutting=False)
    centre = 1 * 3 + 1
    for k, (dr, dc) in enumerate(NEIGHBOUR_OFFSETS):
        target = (1 + dr) * 3 + (1 + dc)
        blocked = cells[1 + dr, 1 + dc]
        cuts = dr == -1 and dc != 0  # a diagonal up past the blocked cell
        assert nbr[centre, k] == (-1 if blocked or cuts else target)
    nbr_cc = neighbour_table(cells, corner_cutting=True)
    assert (nbr_cc[centre] >= 0).sum() == 7  # only the blocked cell itself is out
    assert (nbr[0] >= 0).sum() == 1  # the top-left corner cell: only down (its right is blocked)


def test_corner_vertices_are_the_convex_corners():
    cells = np.zeros((3, 3), bool)
    cells[1, 1] = True
    v = corner_vertices(cells)
    assert sorted(map(tuple, v.tolist())) == [(1.0, 1.0), (1.0, 2.0), (2.0, 1.0), (2.0, 2.0)]
    diag = np.zeros((2, 2), bool)
    diag[0, 0] = diag[1, 1] = True
    centre_vertex = (1.0, 1.0)
    assert centre_vertex not in map(tuple, corner_vertices(diag).tolist())
    assert centre_vertex in map(tuple, corner_vertices(diag, corner_cutting=True).tolist())


def test_config_dict_is_a_plain_dict_of_the_fields():
    assert config_dict(GridSearchConfig(key_nodes=True)) == {
        "corner_cutting": False,
        "key_nodes": True,
    }
