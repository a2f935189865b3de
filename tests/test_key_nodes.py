"""Key nodes (Section 3.2.4) and taut paths: planners.key_nodes."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from iacodwa_gym.maps import OccupancyGrid, segment_free_uw
from planners.grid_search import AStar, GridSearchConfig
from planners.key_nodes import (
    _box_clear,
    blocked_sums,
    key_node_indices,
    key_node_scan,
    key_nodes,
    taut_path,
)


def random_grid(rng: np.random.Generator, h: int, w: int, p: float) -> OccupancyGrid:
    cells = rng.random((h, w)) < p
    cells[0, 0] = cells[-1, -1] = False
    return OccupancyGrid(cells)


def centre(grid: OccupancyGrid, r: int, c: int) -> tuple[float, float]:
    x, y = grid.cell_to_world((r, c))
    return float(x), float(y)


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
