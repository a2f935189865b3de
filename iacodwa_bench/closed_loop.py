"""The DWA in closed loop without a physics engine: :func:`simulate` drives a unicycle with the
planner's own motion model (Eq. 18) until it reaches the goal, for tests and quick experiments
(the harness's measurement of :class:`~planners.dwa.DWAPlanner` on its own).

Units: metres, radians, seconds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from planners.dwa import DWAPlanner, motion
from planners.dwa_geometry import (
    as_point,
    as_pose,
    as_route,
    as_velocity,
    clearance_from_grid,
    wrap_angle,
)


@dataclass(frozen=True)
class ClosedLoopResult:
    """Outcome of :func:`simulate`.

    Attributes:
        reached: the robot's centre came within ``goal_tolerance`` of the final goal.
        collided: the body touched an obstacle (clearance <= 0 on the map).
        poses: (T+1, 3) poses, the start first.
        velocities: (T, 2) commands applied.
        time_s: simulated time, s.
        path_length: length of the driven path, metres.
        fallback_steps: steps where no velocity was admissible.
        key_node_index: index in the route of the last key node aimed at.
    """

    reached: bool
    collided: bool
    poses: np.ndarray
    velocities: np.ndarray
    time_s: float
    path_length: float
    fallback_steps: int
    key_node_index: int


def simulate(
    planner: DWAPlanner,
    start: Any,
    goal: Any,
    key_nodes: Any | None = None,
    max_time: float = 120.0,
    goal_tolerance: float = 0.05,
    switch_radius: float | None = None,
    initial_velocity: Any = (0.0, 0.0),
) -> ClosedLoopResult:
    """Drive a unicycle with the planner's own motion model (Eq. 18) until it reaches the goal.

    The velocity command of each step is applied exactly (it lies in the dynamic window); the
    map of ``planner.grid`` is the world. With ``key_nodes`` (start ... goal), the robot aims
    at one key node after the other; it moves on to the next once within ``switch_radius``
    (default: ``config.pass_radius``), and the IDWA gets n of Eq. (25).

    Args:
        planner: a planner with a grid.
        start: start pose (x, y, theta).
        goal: final goal (x, y).
        key_nodes: optional (K, 2) key nodes, start and goal included.
        max_time: time budget, s; the run stops (not reached) when it is spent.
        goal_tolerance: arrival radius around the final goal, metres (Section 6.2: 0.05).
        switch_radius: arrival radius around intermediate key nodes, metres.
        initial_velocity: (v, omega) at the start.

    Returns:
        The closed-loop result; never raises for "not reached".
    """
    if planner.grid is None:
        raise ValueError("simulate: the planner needs a grid (the simulated world)")
    cfg = planner.config
    pose = np.array(as_pose(start))
    g = as_point(goal, "goal")
    route = None if key_nodes is None else as_route(key_nodes, "key_nodes")
    targets = [g] if route is None else [np.asarray(p) for p in route[1:]]
    if route is not None and np.hypot(*(targets[-1] - g)) > 1e-9:
        raise ValueError("simulate: the last key node must be the goal")
    radius = cfg.pass_radius if switch_radius is None else float(switch_radius)
    vel = as_velocity(initial_velocity)
    poses = [pose.copy()]
    cmds: list[tuple[float, float]] = []
    idx = 0
    fallbacks = 0
    reached = collided = False
    n_max = int(math.ceil(max_time / cfg.dt))
    for _ in range(n_max):
        while idx < len(targets) - 1 and np.hypot(*(pose[:2] - targets[idx])) <= radius:
            idx += 1
        nxt = targets[idx + 1] if idx + 1 < len(targets) else None
        dec = planner.step(pose, vel, targets[idx], next_goal=nxt, route=route)
        fallbacks += not dec.ok
        vel = dec.command
        new = motion(pose, vel[0], vel[1], cfg.dt)
        new[2] = float(wrap_angle(new[2]))
        cmds.append(vel)
        if (
            _segment_point_distance(pose[:2], new[:2], g) <= goal_tolerance
            and idx == len(targets) - 1
        ):
            reached = True
        pose = new
        poses.append(pose.copy())
        if reached:
            break
        if clearance_from_grid(planner.grid, pose[None, :2], cfg.robot_radius)[0] <= 0:
            collided = True
            break
    p = np.array(poses)
    length = float(np.hypot(*np.diff(p[:, :2], axis=0).T).sum()) if len(p) > 1 else 0.0
    return ClosedLoopResult(
        reached,
        collided,
        p,
        np.array(cmds, dtype=float).reshape(-1, 2),
        len(cmds) * cfg.dt,
        length,
        fallbacks,
        idx + (route is not None),
    )


def _segment_point_distance(a: np.ndarray, b: np.ndarray, p: np.ndarray) -> float:
    ab = b - a
    den = float(ab @ ab)
    t = 0.0 if den == 0 else float(np.clip((p - a) @ ab / den, 0.0, 1.0))
    return float(np.hypot(*(a + t * ab - p)))
