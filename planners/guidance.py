"""Global-path guidance for learned local planners: the observation of ``ppo-guided``.

A learned local planner in a navigation stack follows a global path: here an A* path
(:class:`planners.grid_search.AStar`) planned once per episode on the map that ``reset``
returns in ``info["grid"]`` (inflated by the robot's radius; the raw map when the inflated
one has no path, as :mod:`planners.fusion` does; a straight segment from the start to the
goal when neither has one: "no path" is a status, the policy still gets waypoints). Every
step the robot's position is projected on the path, searched within ``window`` metres of
arc length around the last projection (so the projection moves along the path and never
jumps to a stretch that is near only through a wall), and the ``n_waypoints`` points
``spacing``, ``2 spacing``, ... metres further along the path (the goal past its end) are
the features, in the robot frame (x forward, y to the left), divided by ``n_waypoints *
spacing`` and clipped to [-1, 1].

One place builds them, :class:`Guidance`; the training env gets them through the
:class:`GuidedObservation` wrapper (which reads the map and the pose from ``reset``'s and
``step``'s info, as a policy does), the shipped model through
:class:`planners.learned.GuidedPolicy`; both append them to the env's flat observation with
:func:`guided_observation`, so the two see the same numbers on the same episode (tested).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass
from typing import Any

import gymnasium as gym
import numpy as np

from iacodwa_gym.validation import ConfigError, reject_unknown
from planners.grid_search import AStar

#: Arc-length step of the resampled path, metres (the projection's resolution).
PATH_STEP = 0.1


@dataclass(frozen=True)
class GuidanceConfig:
    """The waypoint features.

    Attributes:
        n_waypoints: waypoints ahead of the robot (K; 2 K features).
        spacing: arc length between consecutive waypoints, metres.
        window: how far along the path (either way), metres, the projection of the robot
            may move in one step.
    """

    n_waypoints: int = 5
    spacing: float = 0.75
    window: float = 2.0

    def __post_init__(self) -> None:
        n = self.n_waypoints
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or not 1 <= n <= 32:
            raise ConfigError(f"GuidanceConfig: n_waypoints must be an integer in 1..32, got {n!r}")
        for name in ("spacing", "window"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not 0.0 < v < math.inf:
                raise ConfigError(f"GuidanceConfig: {name} must be a positive number, got {v!r}")
        object.__setattr__(self, "n_waypoints", int(n))
        object.__setattr__(self, "spacing", float(self.spacing))
        object.__setattr__(self, "window", float(self.window))

    @classmethod
    def from_dict(cls, doc: Mapping[str, Any] | None, where: str = "guidance") -> GuidanceConfig:
        """From a config mapping (YAML, a model description); an unknown key names the valid
        ones."""
        if doc is None:
            return cls()
        if not isinstance(doc, Mapping):
            raise ConfigError(f"{where}: must be a mapping, got {doc!r:.60}")
        reject_unknown(where, sorted(doc), sorted(asdict(cls())))
        return cls(**dict(doc))

    def to_dict(self) -> dict[str, Any]:
        """The plain mapping (YAML, JSON)."""
        return asdict(self)

    @property
    def size(self) -> int:
        """Number of features (2 per waypoint)."""
        return 2 * self.n_waypoints

    @property
    def scale(self) -> float:
        """Metres that map to 1: the last waypoint's arc length."""
        return self.n_waypoints * self.spacing


def resample(path: np.ndarray, step: float = PATH_STEP) -> np.ndarray:
    """Points every ``step`` metres of arc length along a polyline (its last point kept)."""
    path = np.asarray(path, dtype=float).reshape(-1, 2)
    seg = np.hypot(*np.diff(path, axis=0).T)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    if s[-1] <= 0.0:
        return path[:1].copy()
    n = int(math.floor(s[-1] / step))
    at = np.append(np.arange(n + 1) * step, s[-1])
    if at[-1] - at[-2] < 1e-9:
        at = at[:-1]
    return np.stack([np.interp(at, s, path[:, 0]), np.interp(at, s, path[:, 1])], axis=1)


def plan_path(info: Mapping[str, Any]) -> tuple[np.ndarray, bool]:
    """The global path of an episode from ``reset``'s info (``grid``, ``start``, ``goal``,
    ``robot``): A* on the grid inflated by the robot's radius, else on the raw grid.

    Returns:
        ``(path, found)``: the (N, 2) polyline in metres, and False when neither grid has a
        path (the path is then the straight segment from the start to the goal).
    """
    grid = info["grid"]
    start = np.asarray(info["start"], dtype=float)[:2]
    goal = np.asarray(info["goal"], dtype=float)
    planner = AStar()
    for g in (grid.inflate(info["robot"].radius), grid):
        result = planner.plan(g, start, goal)
        if result.found:
            return np.asarray(result.path, dtype=float), True
    return np.stack([start, goal]), False


def waypoint_features(
    points: np.ndarray, index: int, pose: Any, config: GuidanceConfig
) -> np.ndarray:
    """The features: the K points ``spacing`` apart after ``points[index]`` (the last point
    past the end) in the frame of ``pose`` = (x, y, theta), over ``config.scale``, in [-1, 1].

    Args:
        points: the path resampled every ``PATH_STEP`` metres, (N, 2).
        index: the robot's projection on it.
        pose: the robot's pose, metres and radians.
        config: the features' settings.

    Returns:
        (2 K,) float32: x0, y0, x1, y1, ... (x forward, y left).
    """
    k = np.arange(1, config.n_waypoints + 1)
    idx = np.minimum(index + np.rint(k * config.spacing / PATH_STEP).astype(int), len(points) - 1)
    x, y, theta = (float(v) for v in pose[:3])
    d = points[idx] - (x, y)
    c, s = math.cos(theta), math.sin(theta)
    local = np.stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]], axis=1)
    return np.clip(local.ravel() / config.scale, -1.0, 1.0).astype(np.float32)


def guided_observation(obs: np.ndarray, features: np.ndarray) -> np.ndarray:
    """The guided observation: the env's flat observation followed by the features."""
    return np.concatenate([np.asarray(obs, dtype=np.float32), features]).astype(np.float32)


def guided_space(space: gym.spaces.Box, config: GuidanceConfig) -> gym.spaces.Box:
    """The guided observation's space: ``space`` (the flat one) and ``config.size`` values in
    [-1, 1]."""
    if not isinstance(space, gym.spaces.Box) or len(space.shape) != 1:
        raise ConfigError(
            f"guidance needs the flat observation (a 1-D Box), got {space}; use observation='flat'"
        )
    low = np.concatenate([space.low, -np.ones(config.size)]).astype(np.float32)
    high = np.concatenate([space.high, np.ones(config.size)]).astype(np.float32)
    return gym.spaces.Box(low, high, dtype=np.float32)


class Guidance:
    """One episode's global path and the robot's place on it.

    ``reset(info)`` plans the path (:func:`plan_path`) and returns the first features;
    ``update(pose)`` moves the projection and returns the step's features.

    Attributes:
        path: the global path (N, 2), metres (for plots).
        found: whether A* found it (else it is the start-goal segment).
        index: the projection's index in the resampled path.
    """

    def __init__(self, config: GuidanceConfig | None = None) -> None:
        self.config = GuidanceConfig() if config is None else config
        self.path = np.zeros((0, 2))
        self.found = False
        self.points = np.zeros((0, 2))
        self.index = 0
        self._reach = max(1, int(math.ceil(self.config.window / PATH_STEP)))

    def reset(self, info: Mapping[str, Any]) -> np.ndarray:
        """Plan on ``reset``'s info and return the features at ``info["pose"]``."""
        self.path, self.found = plan_path(info)
        self.points = resample(self.path)
        self.index = 0
        return self.update(info["pose"])

    def update(self, pose: Any) -> np.ndarray:
        """Project ``pose`` (x, y, theta) on the path and return its features."""
        if len(self.points) == 0:
            raise RuntimeError("Guidance.update before reset: call reset(info) first")
        lo = max(self.index - self._reach, 0)
        hi = min(self.index + self._reach + 1, len(self.points))
        d = self.points[lo:hi] - (float(pose[0]), float(pose[1]))
        self.index = lo + int(np.argmin(np.einsum("ij,ij->i", d, d)))
        return waypoint_features(self.points, self.index, pose, self.config)


class GuidedObservation(gym.Wrapper):
    """The env's flat observation plus the :class:`Guidance` features, for training.

    It reads only what ``reset`` and ``step`` return (the map, start, goal and robot of the
    reset info, the pose of every info), the same as :class:`planners.learned.GuidedPolicy`.
    """

    def __init__(self, env: gym.Env, config: GuidanceConfig | None = None) -> None:
        super().__init__(env)
        self.guidance = Guidance(config)
        self.observation_space = guided_space(env.observation_space, self.guidance.config)

    def reset(self, **kwargs: Any):
        obs, info = self.env.reset(**kwargs)
        return guided_observation(obs, self.guidance.reset(info)), info

    def step(self, action: Any):
        obs, reward, terminated, truncated, info = self.env.step(action)
        features = self.guidance.update(info["pose"])
        return guided_observation(obs, features), reward, terminated, truncated, info
