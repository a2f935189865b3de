import math

import numpy as np
import pytest

from iacodwa_gym.maps import OccupancyGrid
from iacodwa_gym.metrics import (
    clearance,
    count_turns,
    heading_changes,
    path_length,
    path_metrics,
    resample,
    smoothness,
    trajectory_metrics,
)


def arc(radius, angle, n=400, centre=(0.0, 0.0)):
    t = np.linspace(0.0, angle, n)
    return np.c_[centre[0] + radius * np.cos(t), centre[1] + radius * np.sin(t)]


def staircase(steps):
    pts = [(0.0, 0.0)]
    for i in range(steps):
        x, y = pts[-1]
        pts.append((x + 1, y) if i % 2 == 0 else (x, y + 1))
    return np.array(pts)


def test_path_length_of_known_shapes():
    assert path_length([[0, 0], [3, 4]]) == pytest.approx(5.0)
    assert path_length([[0, 0], [1, 0], [1, 1]]) == pytest.approx(2.0)
    assert path_length(arc(2.0, math.pi / 2, n=2000)) == pytest.approx(math.pi, rel=1e-4)
    assert path_length([[1, 1]]) == 0.0


def test_turns_on_canonical_shapes():
    assert count_turns([[0, 0], [10, 0]]) == 0
    assert count_turns(np.c_[np.linspace(0, 10, 500), np.zeros(500)]) == 0
    assert count_turns([[0, 0], [5, 0], [5, 5]]) == 1
    assert count_turns(arc(2.0, math.pi / 2)) == 1
    assert count_turns(arc(0.5, math.pi / 2, n=2000)) == 1
    # A U made of two corners is two turns, a semicircle is one.
    assert count_turns([[0, 0], [5, 0], [5, 5], [0, 5]]) == 2
    assert count_turns(arc(1.0, math.pi)) == 1
    # A grid staircase turns at every direction change.
    assert count_turns(staircase(10)) == 9
    # A diagonal grid staircase of 45 degree moves.
    assert count_turns([[0, 0], [1, 1], [2, 1], [3, 2], [4, 2]]) == 3


def test_small_wiggles_and_gentle_bends_are_not_turns():
    x = np.linspace(0, 10, 200)
    y = 0.01 * np.sin(x * 3)  # 1 cm wiggle
    assert count_turns(np.c_[x, y]) == 0
    assert count_turns([[0, 0], [5, 0], [10, 0.5]]) == 0  # 5.7 degree bend


def test_s_curve_is_two_turns():
    first = np.c_[np.linspace(-3, 0, 50), np.zeros(50)]
    t = np.linspace(0, math.pi / 2, 200)
    bend1 = np.c_[np.sin(t), 1 - np.cos(t)]  # left turn from +x to +y
    bend2 = np.c_[2 - np.cos(t), 1 + np.sin(t)]  # right turn from +y back to +x
    path = np.vstack([first, bend1, bend2])
    assert count_turns(path) == 2


def test_resample_spacing_and_ends():
    r = resample([[0, 0], [1, 0], [1, 1]], ds=0.1)
    assert np.allclose(r[0], [0, 0]) and np.allclose(r[-1], [1, 1])
    steps = np.hypot(*np.diff(r, axis=0).T)
    assert steps.max() <= 0.1 + 1e-9
    with pytest.raises(ValueError, match="ds"):
        resample([[0, 0], [1, 0]], ds=0)


def test_heading_changes_sum_to_total_turn():
    # Chords of the resampled arc miss ds/2 of heading at each end.
    total = heading_changes(arc(1.0, math.pi / 2), ds=0.05).sum()
    assert total == pytest.approx(math.pi / 2 - 0.05, abs=0.005)


def test_smoothness_straight_is_zero_and_corner_is_not():
    s = smoothness([[0, 0], [4, 0]])
    assert s["total_heading_change"] == pytest.approx(0.0, abs=1e-12)
    assert s["nav2_smoothness"] == pytest.approx(0.0, abs=1e-12)
    c = smoothness([[0, 0], [2, 0], [2, 2]])
    assert c["total_heading_change"] == pytest.approx(math.pi / 2)
    assert c["max_curvature"] > 10
    a = smoothness(arc(1.0, math.pi / 2))
    assert a["max_curvature"] == pytest.approx(1.0, rel=0.05)
    assert a["nav2_smoothness"] < c["nav2_smoothness"]


def test_clearance_next_to_a_wall():
    cells = np.zeros((10, 10), dtype=bool)
    cells[:, 0] = True  # wall x in [0, 1]
    grid = OccupancyGrid(cells, resolution=1.0)
    pts = np.c_[np.full(5, 3.0), np.linspace(2, 8, 5)]
    c = clearance(pts, grid, robot_radius=0.5, safety_distance=1.6)
    assert c["min_clearance"] == pytest.approx(1.5, abs=0.02)
    assert c["mean_clearance"] == pytest.approx(1.5, abs=0.02)
    assert c["unsafe_fraction"] == 1.0
    assert clearance(pts, grid, 0.5, safety_distance=1.0)["unsafe_fraction"] == 0.0


def test_trajectory_metrics_reports_everything():
    grid = OccupancyGrid(np.zeros((5, 5), dtype=bool))
    poses = np.c_[np.linspace(0.5, 4.5, 41), np.full(41, 2.5), np.zeros(41)]
    m = trajectory_metrics(poses, grid, robot_radius=0.2, dt=0.1, reason="goal")
    assert m["success"] and not m["collision"]
    assert m["steps"] == 40 and m["time_s"] == pytest.approx(4.0)
    assert m["path_length"] == pytest.approx(4.0)
    assert m["turns"] == 0
    assert m["min_clearance"] == pytest.approx(0.3, abs=0.02)
    for key in (
        "total_heading_change",
        "max_curvature",
        "mean_curvature",
        "nav2_smoothness",
        "mean_clearance",
        "unsafe_fraction",
        "reason",
    ):
        assert key in m
    assert trajectory_metrics(poses, grid, 0.2, 0.1, "collision")["collision"]
    pm = path_metrics([[0.5, 0.5], [4.5, 0.5], [4.5, 4.5]], grid)
    assert pm["turns"] == 1 and pm["path_length"] == pytest.approx(8.0)


def test_bad_points_are_rejected():
    with pytest.raises(ValueError, match="shape"):
        path_length([1, 2, 3])
    with pytest.raises(ValueError, match="finite"):
        count_turns([[0, 0], [np.nan, 1]])
