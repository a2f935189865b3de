"""The policy interface: planners played as policies in IndoorAGV-v0.

A policy follows the stable-baselines3 calling convention, so one evaluation loop serves
scripted and learned policies::

    policy.reset(obs, info)            # at every env.reset: info carries the map, start, goal
    action, state = policy.predict(obs, state=None, episode_start=None, deterministic=True)
    policy.observe(info)               # after every env.step: localisation (pose, velocity)

A policy learns the map only from ``info``, never from the env's internals. Scripted
controllers need the robot's pose each step; ``PolicyFeed`` wraps an env so that reset and
step feed it to the policy, which makes SB3's ``evaluate_policy`` work on scripted policies.
The registry of policy names is :mod:`planners.policies`.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np


class Policy:
    """Base class: a policy that ignores the map. Subclasses override ``act``.

    A policy that drives from the robot's pose (``needs_info``) must see the env's reset
    info first: :meth:`predict` before :meth:`reset` raises a ``RuntimeError`` saying so.
    """

    #: Whether ``act`` reads the pose from the reset / step info (scripted controllers).
    needs_info = True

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
        """SB3-style: one observation, or a batch of one (as from a VecEnv).

        Raises:
            RuntimeError: a policy with ``needs_info`` has not been reset yet.
        """
        if self.needs_info and "pose" not in self.info:
            raise RuntimeError(
                f"{type(self).__name__}.predict called before reset: call"
                " policy.reset(obs, info) after every env.reset and policy.observe(info)"
                " after every env.step, or wrap the env in planners.policy.PolicyFeed"
                " (PolicyFeed(env, policy)), which does both"
            )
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

    needs_info = False

    def act(self, obs: np.ndarray) -> np.ndarray:
        return self.rng.uniform(-1.0, 1.0, size=2).astype(np.float32)


class PolicyFeed(gym.Wrapper):
    """Feeds ``reset`` and ``step`` info to a policy, for loops that only pass observations.

    With ``overlay`` (the default), the policy's global path and key nodes also go to the
    env's public ``set_overlay`` (found through any wrapper with ``get_wrapper_attr``) after
    every reset and step, so frames recorded outside this wrapper (gymnasium's
    ``RecordVideo``) show them.
    """

    def __init__(self, env: gym.Env, policy: Policy, overlay: bool = True) -> None:
        super().__init__(env)
        self.policy = policy
        self.overlay = overlay

    def reset(self, **kwargs: Any):
        obs, info = self.env.reset(**kwargs)
        self.policy.reset(obs, info)
        self._share_overlay()
        return obs, info

    def step(self, action: Any):
        obs, reward, terminated, truncated, info = self.env.step(action)
        self.policy.observe(info)
        self._share_overlay()
        return obs, reward, terminated, truncated, info

    def _share_overlay(self) -> None:
        if not self.overlay or not len(self.policy.global_path):
            return
        try:
            setter = self.env.get_wrapper_attr("set_overlay")
        except AttributeError:
            return
        setter(path=self.policy.global_path, key_nodes=self.policy.key_nodes)
