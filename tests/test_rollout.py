"""iacodwa_bench.rollout: the one episode loop records what the env returns."""

from __future__ import annotations

import gymnasium as gym
import numpy as np

import iacodwa_gym  # noqa: F401  (registers the env)
from iacodwa_bench.rollout import overlay_setter, rollout
from iacodwa_gym.registration import ENV_ID
from iacodwa_gym.wrappers import RecordEpisode
from planners.policies import make_policy


def test_rollout_records_what_the_env_returns():
    env = RecordEpisode(gym.make(ENV_ID, map="aco_classic_20x20", max_steps=40))
    policy = make_policy("random", seed=3)
    seen = []
    ep = rollout(
        env, policy, 3, record_trajectory=True, profile=True, on_reset=lambda o, i: seen.append(i)
    )
    assert seen and seen[0] is ep.reset_info
    assert ep.start == tuple(env.start) and ep.goal == tuple(env.goal)
    assert np.array_equal(ep.trajectory, env.trajectory)
    assert np.array_equal(ep.trajectory, env.unwrapped.trajectory)
    assert ep.steps == len(ep.trajectory) - 1 == ep.profile["steps"]
    assert "metrics" in ep.info and ep.wall_time_s > 0
    assert ep.profile["policy_act"] >= 0 and ep.profile["env_step"] > 0
    env.close()


def test_rollout_is_deterministic_and_renders_with_the_overlay():
    eps = []
    for _ in range(2):
        env = gym.make(ENV_ID, map="aco_classic_20x20", max_steps=15, render_mode="rgb_array")
        assert overlay_setter(env) is not None
        eps.append(rollout(env, make_policy("iacodwa", seed=1), 1, render=True, overlay=True))
        env.close()
    a, b = eps
    assert a.total_reward == b.total_reward and a.steps == b.steps
    assert len(a.frames) == a.steps + 1 and a.frames[0].ndim == 3
    assert np.array_equal(a.frames[-1], b.frames[-1])
