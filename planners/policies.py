"""Planners played as policies in IndoorAGV-v0, and the one registry of policy names.

A policy follows the stable-baselines3 calling convention, so one evaluation loop serves
scripted and learned policies::

    policy.reset(obs, info)            # at every env.reset: info carries the map, start, goal
    action, state = policy.predict(obs, state=None, episode_start=None, deterministic=True)
    policy.observe(info)               # after every env.step: localisation (pose, velocity)

A policy learns the map only from ``info``, never from the env's internals. Scripted
controllers need the robot's pose each step; ``PolicyFeed`` wraps an env so that reset and
step feed it to the policy, which makes SB3's ``evaluate_policy`` work on scripted policies.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np


class Policy:
    """Base class: a policy that ignores the map. Subclasses override ``act``."""

    #: global path (N, 2) in metres and key nodes (K, 2), for plots; empty if none.
    global_path: np.ndarray
    key_nodes: np.ndarray

    def __init__(self, seed: int | None = None) -> None:
        self.seed = seed
        self.rng = np.random.default_rng(seed)
        self.global_path = np.zeros((0, 2))
        self.key_nodes = np.zeros((0, 2))
        self.info: dict[str, Any] = {}
        self.replans = 0

    def reset(self, obs: Any, info: dict[str, Any]) -> None:
        """Start an episode from what ``env.reset`` returned."""
        self.info = dict(info)

    def observe(self, info: dict[str, Any]) -> None:
        """Take the step's ``info`` (pose, velocity)."""
        self.info.update(info)

    def act(self, obs: np.ndarray) -> np.ndarray:
        """One action in ``[-1, 1]^2`` for one observation."""
        raise NotImplementedError

    def predict(
        self,
        observation: Any,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """SB3-style: one observation, or a batch of one (as from a VecEnv)."""
        obs = observation
        batched = isinstance(obs, np.ndarray) and obs.ndim == 2
        if isinstance(obs, dict):
            batched = np.ndim(next(iter(obs.values()))) == 2
        if batched:
            n = len(next(iter(obs.values()))) if isinstance(obs, dict) else len(obs)
            if n != 1:
                raise ValueError(f"a scripted policy drives one env, got a batch of {n}")
            single = {k: v[0] for k, v in obs.items()} if isinstance(obs, dict) else obs[0]
            return self.act(single)[None, :].astype(np.float32), state
        return np.asarray(self.act(obs), dtype=np.float32), state


class RandomPolicy(Policy):
    """Uniform random actions from the policy's own generator."""

    def act(self, obs: np.ndarray) -> np.ndarray:
        return self.rng.uniform(-1.0, 1.0, size=2).astype(np.float32)


class PolicyFeed(gym.Wrapper):
    """Feeds ``reset`` and ``step`` info to a policy, for loops that only pass observations."""

    def __init__(self, env: gym.Env, policy: Policy) -> None:
        super().__init__(env)
        self.policy = policy

    def reset(self, **kwargs: Any):
        obs, info = self.env.reset(**kwargs)
        self.policy.reset(obs, info)
        return obs, info

    def step(self, action: Any):
        obs, reward, terminated, truncated, info = self.env.step(action)
        self.policy.observe(info)
        return obs, reward, terminated, truncated, info


def _fusion(name: str) -> Callable[..., Policy]:
    def make(**kwargs: Any) -> Policy:
        from planners.fusion import make_fusion_policy

        return make_fusion_policy(name, **kwargs)

    return make


def _learned(algo: str) -> Callable[..., Policy]:
    def make(**kwargs: Any) -> Policy:
        from planners.learned import LearnedPolicy

        return LearnedPolicy(algo, **kwargs)

    return make


POLICIES: dict[str, Callable[..., Policy]] = {
    "random": RandomPolicy,
    "dwa": _fusion("dwa"),
    "idwa": _fusion("idwa"),
    "iacodwa": _fusion("iacodwa"),
    "acodwa": _fusion("acodwa"),
    "astar-dwa": _fusion("astar-dwa"),
    "theta-dwa": _fusion("theta-dwa"),
    "ppo": _learned("ppo"),
    "sac": _learned("sac"),
}

DESCRIPTIONS: dict[str, str] = {
    "random": "uniform random actions",
    "dwa": "traditional DWA (Eq. 23) straight to the goal, no global path",
    "idwa": "improved DWA (Eq. 26) straight to the goal, no global path",
    "iacodwa": "the paper's IACO global path + improved DWA tracking its key nodes",
    "acodwa": "traditional ACO global path + traditional DWA tracking (existing fusion)",
    "astar-dwa": "A* + key nodes, tracked by the improved DWA",
    "theta-dwa": "Theta*, tracked by the improved DWA",
    "ppo": "a stable-baselines3 PPO model (--model, default models/ppo)",
    "sac": "a stable-baselines3 SAC model (--model, default models/sac)",
}


def make_policy(name: str, **kwargs: Any) -> Policy:
    """A policy by registry name; an unknown name lists the valid ones."""
    try:
        factory = POLICIES[name]
    except KeyError:
        raise ValueError(
            f"unknown policy {name!r}; valid policies: {', '.join(POLICIES)}"
        ) from None
    return factory(**kwargs)
