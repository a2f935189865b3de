"""The DWA's inputs checked at its boundary (poses, velocities, points, routes, scans: a
``ValueError`` naming what is wrong) and the clearance of rollout points from the obstacles,
from the map's distance field or from lidar hit points. Metres and radians, world frame.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit
from scipy.spatial import cKDTree

from iacodwa_gym.maps import OccupancyGrid


# --------------------------------------------------------------------------- clearance
def clearance_from_grid(grid: OccupancyGrid, points: Any, robot_radius: float = 0.0) -> np.ndarray:
    """Distance from the robot's body to the nearest obstacle of a map, metres.

    Looks ``points`` (..., 2) up in the grid's signed distance field (bilinear) and subtracts
    the robot radius; <= 0 means the body touches or overlaps an obstacle (or the map's edge).
    """
    return grid.distance_field(points) - robot_radius


def clearance_from_scan(scan_points: Any, points: Any, robot_radius: float = 0.0) -> np.ndarray:
    """Distance from the robot's body to the nearest lidar hit point, metres.

    Args:
        scan_points: (M, 2) hit points in the world frame, metres (see :func:`scan_to_world`).
        points: (..., 2) query positions.
        robot_radius: body radius, metres.

    Returns:
        Centre distance to the nearest hit point minus the radius, shape ``points.shape[:-1]``;
        ``inf`` everywhere when the scan holds no point.
    """
    q = np.asarray(points, dtype=float)
    hits = as_scan(scan_points)
    if hits.shape[0] == 0:
        return np.full(q.shape[:-1], np.inf)
    flat = np.ascontiguousarray(q.reshape(-1, 2))
    if hits.shape[0] > _BRUTE_FORCE_MAX:
        d, _ = cKDTree(hits).query(flat, k=1)
    else:
        d = _nearest_distance(flat, np.ascontiguousarray(hits))
    return d.reshape(q.shape[:-1]) - robot_radius


_BRUTE_FORCE_MAX = 2048  # hit points; a k-d tree beyond that


@njit(cache=True)
def _nearest_distance(q: np.ndarray, hits: np.ndarray) -> np.ndarray:
    """Distance from each query point to its nearest hit point (brute force, compiled)."""
    out = np.empty(q.shape[0])
    for i in range(q.shape[0]):
        qx = q[i, 0]
        qy = q[i, 1]
        best = np.inf
        for j in range(hits.shape[0]):
            dx = hits[j, 0] - qx
            dy = hits[j, 1] - qy
            d2 = dx * dx + dy * dy
            if d2 < best:
                best = d2
        out[i] = math.sqrt(best)
    return out


def scan_to_world(points_robot: Any, pose: Any) -> np.ndarray:
    """Hit points from the robot frame (x forward, y left) to the world frame, (M, 2)."""
    p = as_scan(points_robot)
    x, y, th = as_pose(pose)
    c, s = math.cos(th), math.sin(th)
    return np.stack([x + c * p[:, 0] - s * p[:, 1], y + s * p[:, 0] + c * p[:, 1]], axis=-1)


# --------------------------------------------------------------------------- input checks
def wrap_angle(a: Any) -> Any:
    """Angles (radians) wrapped to [-pi, pi)."""
    return (np.asarray(a) + math.pi) % (2.0 * math.pi) - math.pi


def floats_of(value: Any, what: str, expect: str) -> np.ndarray:
    """``value`` as a float array; ValueError saying ``what`` must be ``expect``."""
    try:
        return np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{what} must be {expect}, got {value!r}") from None


def as_pose(pose: Any) -> tuple[float, float, float]:
    """A pose (x, y, theta) as three floats; ValueError naming what is wrong."""
    expect = "three finite numbers (x, y, theta)"
    p = floats_of(pose, "pose", expect)
    if p.shape != (3,) or not np.isfinite(p).all():
        raise ValueError(f"pose must be {expect}, got {pose!r}")
    return float(p[0]), float(p[1]), float(p[2])


def as_velocity(velocity: Any) -> tuple[float, float]:
    """A velocity (v, omega) as two floats; ValueError naming what is wrong."""
    expect = "two finite numbers (v, omega)"
    p = floats_of(velocity, "velocity", expect)
    if p.shape != (2,) or not np.isfinite(p).all():
        raise ValueError(f"velocity must be {expect}, got {velocity!r}")
    return float(p[0]), float(p[1])


def as_point(point: Any, what: str) -> np.ndarray:
    """A point (x, y) as a float array; ValueError naming ``what`` is wrong."""
    expect = "two finite numbers (x, y)"
    p = floats_of(point, what, expect)
    if p.shape != (2,) or not np.isfinite(p).all():
        raise ValueError(f"{what} must be {expect}, got {point!r}")
    return p


def opt_point(point: Any | None) -> np.ndarray | None:
    """``next_goal`` as a point, or None."""
    return None if point is None else as_point(point, "next_goal")


def as_scan(points: Any) -> np.ndarray:
    """Lidar hit points as an (M, 2) float array (M may be 0); ValueError if malformed."""
    p = floats_of(points, "scan_points", "an (M, 2) array of hit points")
    if p.size == 0:
        return np.zeros((0, 2))
    if p.ndim != 2 or p.shape[1] != 2 or not np.isfinite(p).all():
        raise ValueError(
            f"scan_points must be an (M, 2) array of finite hit points, got shape {p.shape}"
        )
    return p


def as_route(route: Any, what: str = "route") -> np.ndarray:
    """A route of (K >= 2, 2) key nodes as a float array; ValueError naming ``what``."""
    p = floats_of(route, what, "a (K, 2) array of key nodes")
    if p.ndim != 2 or p.shape[1] != 2 or p.shape[0] < 2 or not np.isfinite(p).all():
        raise ValueError(
            f"{what} must be a (K, 2) array of K >= 2 finite points, got shape {p.shape}"
        )
    return p
