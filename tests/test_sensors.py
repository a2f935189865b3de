"""Ray casting against brute force, sensor presets and their validation."""

from __future__ import annotations

import math

import numpy as np
import pytest

from iacodwa_gym.maps import OccupancyGrid
from iacodwa_gym.sensors import (
    KINECT,
    LIDAR,
    SensorConfig,
    SensorConfigError,
    get_sensor,
    raycast,
    scan_points,
)
from iacodwa_gym.validation import ConfigError


def brute_force_ranges(grid: OccupancyGrid, origin, angles, max_range) -> np.ndarray:
    """Min entry distance over every blocked cell (closed squares) and the map's outside."""
    px, py = origin
    xmin, ymin, xmax, ymax = grid.bounds
    res = grid.resolution
    boxes = []
    for r, c in np.argwhere(grid.cells):
        x0 = grid.origin[0] + c * res
        y0 = grid.origin[1] + (grid.height - 1 - r) * res
        boxes.append((x0, y0, x0 + res, y0 + res))
    out = []
    for a in np.asarray(angles, dtype=float):
        d = (math.cos(a), math.sin(a))
        best = max_range
        # Leaving the map: the exit parameter of the bounds' slab.
        t_exit = math.inf
        for p, dd, lo, hi in ((px, d[0], xmin, xmax), (py, d[1], ymin, ymax)):
            if dd > 0:
                t_exit = min(t_exit, (hi - p) / dd)
            elif dd < 0:
                t_exit = min(t_exit, (lo - p) / dd)
        best = min(best, max(t_exit, 0.0))
        for x0, y0, x1, y1 in boxes:
            t_in, t_out = -math.inf, math.inf
            ok = True
            for p, dd, lo, hi in ((px, d[0], x0, x1), (py, d[1], y0, y1)):
                if dd == 0.0:
                    if not lo <= p <= hi:
                        ok = False
                    continue
                t1, t2 = (lo - p) / dd, (hi - p) / dd
                t_in = max(t_in, min(t1, t2))
                t_out = min(t_out, max(t1, t2))
            if ok and t_in <= t_out + 1e-12 and t_out >= 0:
                best = min(best, max(t_in, 0.0))
        out.append(best)
    return np.array(out)


def random_grid(rng: np.random.Generator, h: int, w: int, density: float, res: float, origin):
    return OccupancyGrid(rng.random((h, w)) < density, res, origin)


@pytest.mark.parametrize("seed", range(6))
def test_raycast_matches_brute_force_random(seed):
    rng = np.random.default_rng(seed)
    res = [1.0, 0.5, 0.25, 0.1, 1.0, 0.3][seed]
    grid = random_grid(rng, 14, 17, 0.18, res, (rng.uniform(-3, 3), rng.uniform(-3, 3)))
    xmin, ymin, xmax, ymax = grid.bounds
    checked = 0
    for _ in range(25):
        p = (rng.uniform(xmin, xmax), rng.uniform(ymin, ymax))
        if grid.is_blocked(p):
            continue
        angles = rng.uniform(-math.pi, math.pi, 40)
        max_range = rng.uniform(0.5, 12.0) * res
        got = raycast(grid, p, angles, max_range)
        want = brute_force_ranges(grid, p, angles, max_range)
        np.testing.assert_allclose(got, want, atol=1e-9)
        checked += 1
    assert checked > 5


def test_raycast_corner_beams_from_cell_centres():
    """Beams at multiples of 45 deg from cell centres pass exactly through grid corners."""
    rng = np.random.default_rng(7)
    grid = random_grid(rng, 12, 12, 0.25, 1.0, (0.0, 0.0))
    angles = np.arange(8) * math.pi / 4
    for r, c in grid.free_cells()[::3]:
        p = tuple(grid.cell_to_world((r, c)))
        got = raycast(grid, p, angles, 20.0)
        want = brute_force_ranges(grid, p, angles, 20.0)
        np.testing.assert_allclose(got, want, atol=1e-9)


def test_raycast_diagonal_wall_blocks_beam():
    # Two blocked cells touching at one corner: the beam through that corner stops there.
    cells = np.zeros((4, 4), dtype=bool)
    cells[2, 2] = True  # column 2, row 1 from the bottom
    cells[1, 1] = True  # column 1, row 2 from the bottom
    grid = OccupancyGrid(cells, 1.0)
    r = raycast(grid, (1.5, 1.5), [math.pi / 4], 10.0)
    # From the centre of the free cell (column 1, row 1 from the bottom) towards (2, 2).
    assert r[0] == pytest.approx(math.sqrt(0.5), abs=1e-9)
    # One blocked cell touched only at its corner also stops the beam (closed squares).
    cells[1, 1] = False
    assert raycast(OccupancyGrid(cells, 1.0), (1.5, 1.5), [math.pi / 4], 10.0)[0] == pytest.approx(
        math.sqrt(0.5), abs=1e-9
    )


def test_raycast_simple_cases():
    grid = OccupancyGrid(np.zeros((5, 10), dtype=bool), 0.5, (1.0, 2.0))
    # Free map 5 m x 2.5 m from (1, 2): the edge is the only obstacle.
    r = raycast(grid, (2.0, 3.0), [0.0, math.pi / 2, math.pi, -math.pi / 2], 100.0)
    np.testing.assert_allclose(r, [4.0, 1.5, 1.0, 1.0], atol=1e-12)
    # max_range caps.
    assert raycast(grid, (2.0, 3.0), [0.0], 2.5)[0] == 2.5
    # Starting in a blocked cell or outside gives 0.
    blocked = OccupancyGrid(np.ones((2, 2), dtype=bool))
    assert raycast(blocked, (0.5, 0.5), [0.3], 5.0)[0] == 0.0
    assert raycast(grid, (-5.0, 0.0), [0.3], 5.0)[0] == 0.0
    with pytest.raises(ValueError, match="max_range"):
        raycast(grid, (2.0, 3.0), [0.0], -1.0)
    with pytest.raises(ValueError, match="origin"):
        raycast(grid, (math.nan, 3.0), [0.0], 1.0)


def test_raycast_agrees_with_pymunk_geometry():
    """The lidar sees the same walls as the physics: pymunk segment queries agree."""
    pymunk = pytest.importorskip("pymunk")
    from iacodwa_gym.physics import build_static_geometry

    rng = np.random.default_rng(3)
    grid = random_grid(rng, 10, 13, 0.2, 0.5, (0.0, 0.0))
    space = pymunk.Space()
    build_static_geometry(space, grid, collision_type=2)
    sf = pymunk.ShapeFilter()
    xmin, ymin, xmax, ymax = grid.bounds
    n = 0
    while n < 10:
        p = (rng.uniform(xmin, xmax), rng.uniform(ymin, ymax))
        if grid.is_blocked(p):
            continue
        n += 1
        angles = rng.uniform(-math.pi, math.pi, 20)
        ours = raycast(grid, p, angles, 8.0)
        for a, r in zip(angles, ours):
            end = (p[0] + 8.0 * math.cos(a), p[1] + 8.0 * math.sin(a))
            q = space.segment_query_first(p, end, 0.0, sf)
            theirs = 8.0 if q is None else q.alpha * 8.0
            assert r == pytest.approx(theirs, abs=1e-6)


def test_presets_and_angles():
    assert LIDAR.n_beams == 64 and LIDAR.max_range == 5.0 and LIDAR.full_circle
    a = LIDAR.angles
    assert a[0] == pytest.approx(-math.pi) and np.all(np.diff(a) > 0)
    assert a[-1] < math.pi and 0.0 in a
    assert KINECT.min_range == 0.8 and KINECT.max_range == 4.0
    assert math.degrees(KINECT.fov) == pytest.approx(57.0)
    k = KINECT.angles
    assert k[0] == pytest.approx(-KINECT.fov / 2) and k[-1] == pytest.approx(KINECT.fov / 2)
    with pytest.raises(ValueError):
        a[0] = 1.0


def test_scan_returns_points_on_obstacles():
    cells = np.zeros((6, 6), dtype=bool)
    cells[:, 4] = True
    grid = OccupancyGrid(cells, 1.0)
    sensor = get_sensor("lidar", n_beams=16)
    ranges, points = sensor.scan(grid, (1.5, 3.0, 0.0))
    assert ranges.shape == (16,) and points.shape == (16, 2)
    front = int(np.argmin(np.abs(sensor.angles)))
    assert ranges[front] == pytest.approx(2.5)
    np.testing.assert_allclose(points[front], [4.0, 3.0], atol=1e-12)
    np.testing.assert_allclose(points, scan_points((1.5, 3.0, 0.0), sensor.angles, ranges))
    # Every hit point short of max_range lies on the boundary of a blocked cell or the map.
    hit = ranges < sensor.max_range
    inside = points[hit] - 1e-6 * np.stack(
        [np.cos(sensor.angles[hit]), np.sin(sensor.angles[hit])], 1
    )
    beyond = points[hit] + 1e-6 * np.stack(
        [np.cos(sensor.angles[hit]), np.sin(sensor.angles[hit])], 1
    )
    assert not grid.is_blocked(inside).any()
    assert grid.is_blocked(beyond).all()


def test_kinect_blind_zone_reports_min_range():
    cells = np.zeros((5, 5), dtype=bool)
    cells[2, 3] = True
    grid = OccupancyGrid(cells, 1.0)
    ranges, _ = KINECT.scan(grid, (2.5, 2.5, 0.0))
    centre = int(np.argmin(np.abs(KINECT.angles)))
    assert ranges[centre] == pytest.approx(KINECT.min_range)  # the true distance is 0.5 m
    assert ranges.min() >= KINECT.min_range and ranges.max() <= KINECT.max_range


def test_noise_and_dropout_are_seeded():
    sensor = get_sensor("lidar", noise_std=0.05, dropout=0.2)
    base = np.full(64, 2.0)
    a = sensor.corrupt(base.copy(), np.random.default_rng(1))
    b = sensor.corrupt(base.copy(), np.random.default_rng(1))
    c = sensor.corrupt(base.copy(), np.random.default_rng(2))
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    assert (a == sensor.max_range).sum() > 3  # dropouts
    kept = a[a < sensor.max_range]
    assert 0.0 < np.std(kept) < 0.2
    # Disabled effects draw nothing.
    rng = np.random.default_rng(5)
    LIDAR.corrupt(base.copy(), rng)
    assert rng.random() == np.random.default_rng(5).random()


def test_sensor_validation_names_the_field():
    with pytest.raises(SensorConfigError, match="n_beams"):
        SensorConfig(n_beams=0)
    with pytest.raises(SensorConfigError, match="max_range"):
        get_sensor("lidar", max_range=-2.0)
    with pytest.raises(SensorConfigError, match="min_range"):
        SensorConfig(max_range=1.0, min_range=2.0)
    with pytest.raises(SensorConfigError, match="dropout"):
        SensorConfig(dropout=1.5)
    with pytest.raises(SensorConfigError, match="unknown sensor 'sonar'.*valid: lidar, kinect"):
        get_sensor("sonar")
    with pytest.raises(
        SensorConfigError, match="unknown sensor field 'beams'.*valid: preset, name, n_beams,"
    ):
        get_sensor({"preset": "kinect", "beams": 3})
    with pytest.raises(SensorConfigError, match="field 'beams'.*valid: name, n_beams,"):
        get_sensor("kinect", beams=3)
    with pytest.raises(SensorConfigError, match="unknown sensor field 'preset'"):
        get_sensor("kinect", preset="lidar")  # a keyword override is a field, never a base
    assert issubclass(SensorConfigError, ConfigError)
    assert get_sensor({"preset": "kinect", "n_beams": 9}).n_beams == 9
    assert get_sensor("kinect", n_beams=None) is KINECT
