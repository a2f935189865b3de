"""THE episode loop of the harness: a policy played in an env, once, from ``reset(seed)`` to the
end of the episode.

Everything the harness measures about an episode goes through :func:`rollout`: the evaluation
(``iacodwa_bench.evaluation.run_episode``), the figures and videos (``iacodwa_bench.figures``),
the fusion benchmarks and sweeps, and the tests. What it records comes from what the env
returns (the reset info's ``start`` / ``goal``, every info's ``pose``), never from the env's
internals; the policy's global path reaches the renderer through the env's public
``set_overlay``.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np


@dataclass
class Episode:
    """What :func:`rollout` saw of one episode.

    Attributes:
        info: the final step's info (``info["metrics"]`` holds the episode metrics).
        reset_info: the info ``reset`` returned.
        total_reward: the sum of the rewards.
        steps: env steps taken.
        wall_time_s: seconds from the policy's reset to the end of the last step.
        start: (x, y) metres, from the reset info.
        goal: (x, y) metres, from the reset info.
        trajectory: (N, 3) poses (x, y, theta) from the infos, the start included, when
            recorded (``record_trajectory``); else None.
        frames: rendered frames (``render``): one after reset, one after every step.
        profile: with ``profile``: seconds in the policy's reset (``policy_reset``), in its
            ``predict`` (``policy_act``) and in ``env.step`` + ``policy.observe``
            (``env_step``), and ``steps``.
    """

    info: dict[str, Any]
    reset_info: dict[str, Any]
    total_reward: float
    steps: int
    wall_time_s: float
    start: tuple[float, float]
    goal: tuple[float, float]
    trajectory: np.ndarray | None = None
    frames: list[Any] = field(default_factory=list)
    profile: dict[str, Any] | None = None


def overlay_setter(env: gym.Env) -> Callable[..., None] | None:
    """The env's public ``set_overlay`` through gymnasium's wrapper forwarding, or None."""
    try:
        return env.get_wrapper_attr("set_overlay")
    except AttributeError:
        return None


def share_overlay(setter: Callable[..., None] | None, policy: Any) -> None:
    """Hand the policy's global path and key nodes to the renderer (when it has a path)."""
    if setter is not None and len(policy.global_path):
        setter(path=policy.global_path, key_nodes=policy.key_nodes)


def rollout(
    env: gym.Env,
    policy: Any,
    seed: int,
    *,
    deterministic: bool = True,
    on_reset: Callable[[Any, dict[str, Any]], None] | None = None,
    record_trajectory: bool = False,
    render: bool = False,
    overlay: bool = False,
    profile: bool = False,
) -> Episode:
    """Play one episode of ``policy`` in ``env``, from ``env.reset(seed=seed)`` to its end.

    Args:
        env: the env (any wrapper of IndoorAGV-v0).
        policy: a ``planners.policy.Policy`` (``reset``, ``predict``, ``observe``).
        seed: the reset seed.
        deterministic: passed to ``policy.predict``.
        on_reset: hook ``(obs, info)`` called after the env's reset, before the clock starts
            (e.g. to plan a reference on the map the reset returned).
        record_trajectory: keep the poses of the infos (``Episode.trajectory``).
        render: keep ``env.render()`` after the reset and after every step.
        overlay: show the policy's global path in the rendering (``set_overlay``) after the
            policy's reset and after every step.
        profile: time the policy and the env separately (``Episode.profile``).

    Returns:
        The :class:`Episode`.
    """
    obs, info = env.reset(seed=seed)
    reset_info = info
    if on_reset is not None:
        on_reset(obs, info)
    poses = [info["pose"]] if record_trajectory else None
    setter = overlay_setter(env) if overlay else None
    frames: list[Any] = []
    total_reward = 0.0
    steps = 0
    t_act = t_env = 0.0
    start_wall = time.perf_counter()
    policy.reset(obs, info)
    t_reset = time.perf_counter() - start_wall if profile else 0.0
    if overlay:
        share_overlay(setter, policy)
    if render:
        frames.append(env.render())
    while True:
        if profile:
            t1 = time.perf_counter()
            action, _ = policy.predict(obs, deterministic=deterministic)
            t2 = time.perf_counter()
            obs, reward, terminated, truncated, info = env.step(action)
            policy.observe(info)
            t3 = time.perf_counter()
            t_act += t2 - t1
            t_env += t3 - t2
        else:
            action, _ = policy.predict(obs, deterministic=deterministic)
            obs, reward, terminated, truncated, info = env.step(action)
            policy.observe(info)
        total_reward += float(reward)
        steps += 1
        if poses is not None:
            poses.append(info["pose"])
        if overlay:
            share_overlay(setter, policy)
        if render:
            frames.append(env.render())
        if terminated or truncated:
            break
    wall = time.perf_counter() - start_wall
    return Episode(
        info=info,
        reset_info=reset_info,
        total_reward=total_reward,
        steps=steps,
        wall_time_s=wall,
        start=tuple(float(v) for v in reset_info["start"]),
        goal=tuple(float(v) for v in reset_info["goal"]),
        trajectory=None if poses is None else np.array(poses, dtype=float).reshape(-1, 3),
        frames=frames,
        profile=(
            {"policy_reset": t_reset, "policy_act": t_act, "env_step": t_env, "steps": steps}
            if profile
            else None
        ),
    )
