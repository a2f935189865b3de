"""Observation types of IndoorAGV-v0, chosen by name (``observation=`` keyword).

Each type is a small class with ``space()`` (the Gymnasium space) and ``observe(...)`` (the
observation from the scan and the robot's state); :data:`OBSERVATIONS` is the registry.

Values (both types): beam ranges / max_range, distance to the goal / map diagonal, sin and
cos of the goal's bearing in the robot frame, v / max(v_max, -v_min), omega / omega_max.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from gymnasium import spaces


class FlatObservation:
    """One ``Box(float32)`` of ``n_beams + 5`` values (see the module docstring).

    Args:
        n_beams: beams of the sensor.
        max_range: the sensor's range, metres.
        v_scale: metres per second that map to 1 (``max(v_max, -v_min)``).
        omega_max: radians per second that map to 1.
    """

    name = "flat"

    def __init__(self, n_beams: int, max_range: float, v_scale: float, omega_max: float) -> None:
        self.n = int(n_beams)
        self.inv_range = 1.0 / max_range
        self.v_scale = v_scale
        self.omega_max = omega_max

    def space(self) -> spaces.Space:
        """The observation space."""
        n = self.n
        low = np.concatenate([np.zeros(n + 1), -np.ones(4)]).astype(np.float32)
        high = np.ones(n + 5, dtype=np.float32)
        return spaces.Box(low, high, dtype=np.float32)

    def observe(
        self,
        ranges: np.ndarray,
        pose: tuple[float, float, float],
        goal: tuple[float, float],
        diag: float,
        velocity: tuple[float, float],
    ) -> Any:
        """The observation.

        Args:
            ranges: (n,) beam ranges, metres.
            pose: the robot's (x, y, theta), metres and radians.
            goal: the goal (x, y), metres.
            diag: the map's diagonal, metres.
            velocity: the drive's (v, omega).
        """
        n = self.n
        x, y, theta = pose
        dx = goal[0] - x
        dy = goal[1] - y
        bearing = math.atan2(dy, dx) - theta
        obs = np.empty(n + 5, dtype=np.float32)
        obs[:n] = ranges
        obs[:n] *= self.inv_range
        obs[n] = min(math.hypot(dx, dy) / diag, 1.0)
        obs[n + 1] = math.sin(bearing)
        obs[n + 2] = math.cos(bearing)
        obs[n + 3] = velocity[0] / self.v_scale
        obs[n + 4] = velocity[1] / self.omega_max
        return obs


class DictObservation(FlatObservation):
    """``Dict(scan=Box(0, 1, (n,)), goal=Box((3,)), velocity=Box(-1, 1, (2,)))``, the flat
    values split in three (views of one array)."""

    name = "dict"

    def space(self) -> spaces.Space:
        n = self.n
        return spaces.Dict(
            {
                "scan": spaces.Box(0.0, 1.0, (n,), np.float32),
                "goal": spaces.Box(
                    np.array([0, -1, -1], np.float32), np.ones(3, np.float32), dtype=np.float32
                ),
                "velocity": spaces.Box(-1.0, 1.0, (2,), np.float32),
            }
        )

    def observe(self, ranges, pose, goal, diag, velocity) -> Any:  # noqa: D102
        obs = super().observe(ranges, pose, goal, diag, velocity)
        n = self.n
        return {"scan": obs[:n], "goal": obs[n : n + 3], "velocity": obs[n + 3 :]}


#: The observation types by name.
OBSERVATIONS: dict[str, type[FlatObservation]] = {
    FlatObservation.name: FlatObservation,
    DictObservation.name: DictObservation,
}
OBSERVATION_TYPES: tuple[str, ...] = tuple(OBSERVATIONS)
