"""Wrappers: RandomMapEnv (the random-map training env) and RecordEpisode."""

from __future__ import annotations

import hashlib

import gymnasium as gym
import numpy as np

import iacodwa_gym  # noqa: F401  (registers IndoorAGV-v0)
from iacodwa_gym.registration import ENV_ID
from iacodwa_gym.wrappers import RandomMapEnv, RecordEpisode

# Recorded from the RandomMapEnv of planners/learned.py before it moved here (HEAD 6f656c0).
RANDOM_MAP_DIGEST = "30cc5dfedfd2ab8c"


def test_random_map_env_is_a_wrapper_with_the_same_episodes_as_before():
    env = RandomMapEnv(map=["caves", "rectangles"], map_size=20)
    assert isinstance(env, gym.Wrapper)
    h = hashlib.sha256()
    for ep in range(2):
        obs, info = env.reset(seed=11 + ep)
        h.update(obs.tobytes())
        h.update(repr((info["family"], info["episode_seed"], info["start"], info["goal"])).encode())
        for _ in range(5):
            obs, r, _, _, info = env.step(np.array([1.0, 0.3], np.float32))
            h.update(obs.tobytes())
            h.update(repr(r).encode())
    assert h.hexdigest()[:16] == RANDOM_MAP_DIGEST


def test_record_episode_equals_the_env_trajectory():
    env = RecordEpisode(gym.make(ENV_ID))
    _, info = env.reset(seed=3)
    assert env.start == info["start"] and env.goal == info["goal"]
    rng = np.random.default_rng(0)
    for _ in range(30):
        *_, terminated, truncated, _ = env.step(rng.uniform(-1, 1, 2).astype(np.float32))
        if terminated or truncated:
            break
    expected = env.unwrapped.trajectory
    assert env.trajectory.shape == expected.shape and env.trajectory.shape[1] == 3
    assert np.array_equal(env.trajectory, expected)
