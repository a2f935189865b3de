"""The paper's fusion (Section 5): a global planner's key nodes tracked by a DWA, as a policy.

Steps 1-7 of Section 5: plan a global path with key nodes (Step 2); take the key nodes one by
one as local sub-goals (Step 3); run the (improved) DWA towards the current one (Steps 4-5);
move on to the next key node once within ``switch_radius`` of it (Step 6); stop at the goal
(Step 7, the env ends the episode).

Two things the paper does not say, chosen here (see docs/DWA.md, "Fusion"):

* Global planning runs on the map inflated by the robot's radius, so the path leaves room for
  the body; if the inflated map disconnects start and goal, the raw map is used.
* Stuck recovery: if the remaining route length has not dropped by ``progress_epsilon`` for
  ``stuck_time`` seconds, or the DWA finds no admissible velocity for ``stuck_steps`` steps in
  a row, the global path is re-planned from the robot's current cell (at most
  ``max_replans`` times). Pure DWA (no global planner) never re-plans: its failure modes are
  what the paper's Section 6.2 shows.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from iacodwa_gym.maps import OccupancyGrid
from planners.dwa import DWAConfig, DWAPlanner
from planners.policies import Policy


@dataclass(frozen=True)
class FusionConfig:
    """How a fusion policy is put together.

    Attributes:
        planner: global planner registry name, or None to drive straight at the goal.
        planner_params: keyword parameters of the global planner.
        improved_dwa: Eq. (26) (True) or Eq. (23) (False).
        dwa_params: overrides of ``DWAConfig`` fields (limits come from the robot preset).
        route: "key_nodes" (the planner's key nodes), "corners" (every direction change of
            the planner's polyline, for planners without key nodes).
        switch_radius: metres: the next key node becomes the sub-goal within this distance.
        stuck_time: seconds without progress before re-planning.
        progress_epsilon: metres of route that count as progress.
        stuck_steps: consecutive steps without an admissible velocity before re-planning.
        max_replans: re-plans allowed per episode.
        obstacles: "map" (the map's distance field, the paper's setting) or "scan" (the lidar
            hit points: ``info["scan_points"]`` where ``info["scan_hit"]``).
    """

    planner: str | None = "iaco"
    planner_params: dict[str, Any] = dataclasses.field(default_factory=dict)
    improved_dwa: bool = True
    dwa_params: dict[str, Any] = dataclasses.field(default_factory=dict)
    route: str = "key_nodes"
    switch_radius: float = 0.5
    stuck_time: float = 8.0
    progress_epsilon: float = 0.1
    stuck_steps: int = 10
    max_replans: int = 5
    obstacles: str = "map"

    def __post_init__(self) -> None:
        if self.route not in ("key_nodes", "corners"):
            raise ValueError(
                f"FusionConfig.route must be 'key_nodes' or 'corners', got {self.route!r}"
            )
        if self.obstacles not in ("map", "scan"):
            raise ValueError(
                f"FusionConfig.obstacles must be 'map' or 'scan', got {self.obstacles!r}"
            )
        for name in ("switch_radius", "stuck_time", "progress_epsilon"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ValueError(f"FusionConfig.{name} must be a positive number, got {value!r}")
        for name in ("stuck_steps", "max_replans"):
            value = getattr(self, name)
            if not isinstance(value, int) or value < 0:
                raise ValueError(f"FusionConfig.{name} must be an integer >= 0, got {value!r}")


PRESETS: dict[str, FusionConfig] = {
    "dwa": FusionConfig(planner=None, improved_dwa=False),
    "idwa": FusionConfig(planner=None, improved_dwa=True),
    # R = 0.5: the paper's fusion experiments (Section 6.3.1).
    "iacodwa": FusionConfig(planner="iaco", planner_params={"R": 0.5}, improved_dwa=True),
    "acodwa": FusionConfig(planner="aco", improved_dwa=False, route="corners"),
    "astar-dwa": FusionConfig(planner="astar-key", improved_dwa=True),
    "theta-dwa": FusionConfig(planner="theta", improved_dwa=True, route="corners"),
}


def make_fusion_policy(name: str, seed: int | None = None, **overrides: Any) -> FusionPolicy:
    """A fusion preset by name, with ``FusionConfig`` field overrides."""
    try:
        config = PRESETS[name]
    except KeyError:
        raise ValueError(f"unknown fusion preset {name!r}; valid: {', '.join(PRESETS)}") from None
    valid = [f.name for f in dataclasses.fields(FusionConfig)]
    unknown = sorted(set(overrides) - set(valid))
    if unknown:
        raise ValueError(f"{name}: unknown option(s) {unknown}; valid options: {valid}")
    return FusionPolicy(dataclasses.replace(config, **overrides), seed=seed)


def polyline_corners(path: np.ndarray) -> np.ndarray:
    """The vertices of a polyline where its direction changes (ends included)."""
    p = np.asarray(path, dtype=float)
    if len(p) <= 2:
        return p.copy()
    d = np.diff(p, axis=0)
    keep = np.ones(len(p), dtype=bool)
    cross = d[:-1, 0] * d[1:, 1] - d[:-1, 1] * d[1:, 0]
    dot = np.sum(d[:-1] * d[1:], axis=1)
    keep[1:-1] = (np.abs(cross) > 1e-9) | (dot <= 0)
    return p[keep]


class FusionPolicy(Policy):
    """A global planner + DWA tracker played as a policy (see the module docstring)."""

    def __init__(self, config: FusionConfig, seed: int | None = None) -> None:
        super().__init__(seed)
        self.config = config
        self.plan_result: Any = None

    # ------------------------------------------------------------------ episode set-up
    def reset(self, obs: Any, info: dict[str, Any]) -> None:
        super().reset(obs, info)
        self.grid: OccupancyGrid = info["grid"]
        self.robot = info["robot"]
        self.goal = np.asarray(info["goal"], dtype=float)
        dwa_params = {"dt": float(info.get("dt", self.robot.dt)), **self.config.dwa_params}
        dwa_config = DWAConfig.from_robot(
            self.robot, improved=self.config.improved_dwa, **dwa_params
        )
        self.dwa = DWAPlanner(dwa_config, grid=self.grid)
        self.dt = dwa_config.dt
        self.replans = 0
        self._stalled_steps = 0
        self._plan(np.asarray(info["start"], dtype=float))

    def _plan(self, origin: np.ndarray) -> None:
        """Global path and route from ``origin`` to the goal (or just the goal)."""
        self.index = 0
        self._best_remaining = math.inf
        self._last_progress_time = 0.0
        self._time = 0.0
        if self.config.planner is None:
            self.route = np.array([origin, self.goal])
            return
        from planners.registry import make_planner

        seed = None if self.seed is None else int(self.seed) + 7919 * self.replans
        planner = make_planner(self.config.planner, seed=seed, **self.config.planner_params)
        result = None
        for grid in (self.grid.inflate(self.robot.radius), self.grid):
            result = planner.plan(grid, origin, self.goal)
            if result.found:
                break
        self.plan_result = result
        if result is None or not result.found:
            # No global path: head for the goal and let the DWA do what it can.
            self.route = np.array([origin, self.goal])
            return
        path = np.asarray(result.path, dtype=float)
        if self.config.route == "key_nodes" and len(result.key_nodes) >= 2:
            route = np.asarray(result.key_nodes, dtype=float)
        else:
            route = polyline_corners(path)
        self.global_path = path
        self.key_nodes = route
        self.route = route

    # ------------------------------------------------------------------ control
    def act(self, obs: Any) -> np.ndarray:
        pose = np.asarray(self.info["pose"], dtype=float)
        velocity = np.asarray(self.info["velocity"], dtype=float)
        targets = self.route[1:]
        while self.index < len(targets) - 1 and (
            np.hypot(*(pose[:2] - targets[self.index])) <= self.config.switch_radius
        ):
            self.index += 1
        goal = targets[self.index]
        next_goal = targets[self.index + 1] if self.index + 1 < len(targets) else None
        scan = None
        if self.config.obstacles == "scan":
            scan = np.asarray(self.info["scan_points"])[np.asarray(self.info["scan_hit"])]
        decision = self.dwa.step(
            pose, velocity, goal, scan_points=scan, next_goal=next_goal, route=self.route
        )
        self._time += self.dt
        if self._stuck(pose, decision.ok):
            self.replans += 1
            self._stalled_steps = 0
            self._plan(pose[:2])
        return self.robot.command_to_action(decision.v, decision.omega)

    def _stuck(self, pose: np.ndarray, admissible: bool) -> bool:
        if self.config.planner is None or self.replans >= self.config.max_replans:
            return False
        self._stalled_steps = 0 if admissible else self._stalled_steps + 1
        remaining = float(np.hypot(*(pose[:2] - self.route[self.index + 1])))
        remaining += float(np.sum(np.hypot(*np.diff(self.route[self.index + 1 :], axis=0).T)))
        if remaining < self._best_remaining - self.config.progress_epsilon:
            self._best_remaining = remaining
            self._last_progress_time = self._time
        no_progress = self._time - self._last_progress_time >= self.config.stuck_time
        return no_progress or self._stalled_steps >= self.config.stuck_steps
