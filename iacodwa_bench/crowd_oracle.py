"""An oracle for the crowd suites in CrowdNav's setting, where people do not see the robot
(``people_see_robot=False``, the default): their motion then does not depend on the robot, so
it can be known in advance, and a search in space and time over the robot's dynamic windows
finds a drivable trajectory that no person touches. What the oracle reaches bounds what any
policy of this robot can reach on the same seeds from above, up to the search's own misses
(it is a beam search, so a seed it fails on may still have a trajectory).

Not a policy anyone could deploy (it knows the future) and not a planner of ``planners``: a
measurement of the harness, used by ``python scripts/crowd_oracle.py``.

How (docs/CROWDS.md, "How much can a robot reach"):

* the people's future: a twin env with the same keywords and seed, its robot standing still
  and contacts not ending the episode, records every person's position at the end of every
  control period (they move in straight lines within a period);
* the search: :func:`planners.spacetime.search` from the robot's state against the recorded
  people, ``margin`` metres kept from them and from the walls, ``beam`` states a period, until
  a period ends within the goal tolerance;
* the play: the env plays the plan's commands; when the robot's pose drifts from the plan
  (the model integrates the unicycle, the env its pymunk bodies) by more than ``replan_drift``
  the search restarts from the pose the env reports.
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np

from iacodwa_gym.registration import ENV_ID
from planners.policy import Policy
from planners.spacetime import free_lattice, search, time_to_go

BEAM = 5000
MARGIN = 0.02  # metres between the robot's disc and a person's (or a wall) in the plan
REPLAN_DRIFT = 0.01  # metres of pose drift from the plan that restart the search


def record_people(env_kwargs: dict[str, Any], seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Every person's position at the reset and at the end of every control period of an
    episode of ``env_kwargs`` under ``seed`` ((T + 1, M, 2), metres) and their radii (M,).

    Raises:
        ValueError: when the env's people see the robot (their motion would depend on it).
    """
    kw = {**env_kwargs, "observe_movers": True, "on_collision": "continue"}
    env = gym.make(ENV_ID, **kw)
    try:
        if env.unwrapped.config.people_see_robot:
            raise ValueError("crowd oracle: the people see the robot, so their future is unknown")
        _, info = env.reset(seed=seed)
        robot = info["robot"]
        still = robot.command_to_action(0.0, 0.0)
        frames = [np.array(info["movers"]["position"], dtype=float)]
        radii = np.array(info["movers"]["radius"], dtype=float)
        for _ in range(int(info["max_steps"])):
            _, _, terminated, truncated, info = env.step(still)
            frames.append(np.array(info["movers"]["position"], dtype=float))
            if terminated or truncated:
                break
        return np.stack(frames), radii
    finally:
        env.close()


class CrowdOracle(Policy):
    """The oracle of this module as a policy of the env's episode loop.

    Args:
        env_kwargs: the env's keywords (the twin env's too).
        seed: the episode's reset seed.
        beam: states kept per step.
        margin: metres of clearance the plan keeps from people and walls.
        replan_drift: metres of drift that restart the search.
    """

    def __init__(
        self,
        env_kwargs: dict[str, Any],
        seed: int,
        beam: int = BEAM,
        margin: float = MARGIN,
        replan_drift: float = REPLAN_DRIFT,
    ) -> None:
        super().__init__(seed)
        self.env_kwargs = dict(env_kwargs)
        self.beam = int(beam)
        self.margin = float(margin)
        self.replan_drift = float(replan_drift)
        self.searches = 0
        self.found = False

    # ----------------------------------------------------------------- episode
    def reset(self, obs: Any, info: dict[str, Any]) -> None:
        super().reset(obs, info)
        self.people, self.radii = record_people(self.env_kwargs, self.seed)
        self.robot = info["robot"]
        self.dt = float(info["dt"])
        env = gym.make(ENV_ID, **self.env_kwargs)
        self.substeps = int(env.unwrapped._substeps)
        env.close()
        self.goal = np.array(info["goal"], dtype=float)
        self.tolerance = float(info["goal_tolerance"])
        self.max_steps = int(info["max_steps"])
        self.free, self.spacing = free_lattice(info["grid"], self.robot.radius + self.margin)
        self.origin = np.array(info["grid"].origin, dtype=float)
        self.step_index = 0
        self.searches = 0
        self.found = False
        self._search(info["pose"], (0.0, 0.0))

    def observe(self, info: dict[str, Any]) -> None:
        super().observe(info)
        self.step_index += 1
        k = self.step_index
        if self.plan is None or k >= len(self.plan):
            return
        x, y, th = self.plan[k, :3]
        px, py, pth = info["pose"]
        drift = math.hypot(px - x, py - y) + self.robot.radius * abs(
            math.remainder(pth - th, 2 * math.pi)
        )
        if drift > self.replan_drift:
            self._search(info["pose"], info["velocity"])

    def act(self, obs: Any) -> np.ndarray:
        k = self.step_index
        if self.plan is None or k + 1 >= len(self.plan):
            return self.robot.command_to_action(0.0, 0.0)
        v, w = self.plan[k + 1, 3:5]
        return self.robot.command_to_action(float(v), float(w))

    # ----------------------------------------------------------------- search
    def _search(self, pose: Any, velocity: Any) -> None:
        """Plan from ``pose`` and ``velocity`` at the current step: ``self.plan`` (rows k..:
        x, y, theta, v, omega at the end of each period, row ``step_index`` the start), or
        None when the search found no trajectory (the robot then stops)."""
        self.searches += 1
        k = self.step_index
        discs = self.people[k : self.max_steps + 1]
        found = search(
            np.array([*pose[:3], *velocity[:2]], dtype=float),
            discs,
            self.radii,
            self.robot,
            self.dt,
            self.substeps,
            self.free,
            self.spacing,
            self.origin,
            time_to_go(self.goal, self.robot),
            np.full(len(discs) - 1, self.margin),
            self.beam,
            self.goal,
            self.tolerance,
        )
        if not found.reached:
            self.plan = None
            return
        self.found = True
        plan = np.full((k + len(found.states), 5), np.nan)
        plan[k:] = found.states
        self.plan = plan


def play_oracle(spec: Any) -> dict[str, Any]:
    """One oracle episode of an ``EpisodeSpec`` (policy ``crowd-oracle``; ``policy_kwargs``:
    ``beam``, ``margin``): the env's episode row, plus ``searches`` and ``plan_found``."""
    from iacodwa_bench.evaluation import run_episode

    oracle = CrowdOracle(spec.env_kwargs, spec.seed, **spec.policy_kwargs)
    row = run_episode(spec, policy=oracle)
    row["searches"] = oracle.searches
    row["plan_found"] = oracle.found
    return row
