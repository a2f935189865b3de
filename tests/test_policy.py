"""The policy interface: planners.policy."""

import gymnasium as gym
import numpy as np
import pytest

from planners.policy import Policy, PolicyFeed, RandomPolicy


def test_predict_handles_a_batch_of_one_and_rejects_more():
    policy = RandomPolicy(seed=0)
    action, state = policy.predict(np.zeros((1, 10), dtype=np.float32), state="s")
    assert action.shape == (1, 2) and state == "s"
    with pytest.raises(ValueError, match="batch of 2"):
        policy.predict(np.zeros((2, 10), dtype=np.float32))
    action, _ = policy.predict({"scan": np.zeros((1, 8)), "goal": np.zeros((1, 3))})
    assert action.shape == (1, 2)


def test_base_policy_keeps_the_latest_info():
    policy = Policy()
    policy.reset(None, {"pose": (0, 0, 0), "grid": "g"})
    policy.observe({"pose": (1, 0, 0)})
    assert policy.info["pose"] == (1, 0, 0) and policy.info["grid"] == "g"
    with pytest.raises(NotImplementedError):
        policy.act(np.zeros(3))


class _Counter(gym.Env):
    observation_space = gym.spaces.Box(-1.0, 1.0, (2,), np.float32)
    action_space = gym.spaces.Box(-1.0, 1.0, (2,), np.float32)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.t = 0
        return np.zeros(2, np.float32), {"pose": (0.0, 0.0, 0.0), "grid": "g"}

    def step(self, action):
        self.t += 1
        return np.zeros(2, np.float32), 0.0, self.t >= 3, False, {"pose": (self.t, 0.0, 0.0)}


def test_policy_feed_passes_reset_and_step_info_to_the_policy():
    policy = RandomPolicy(seed=1)
    env = PolicyFeed(_Counter(), policy)
    env.reset(seed=0)
    assert policy.info == {"pose": (0.0, 0.0, 0.0), "grid": "g"}
    env.step(np.zeros(2, np.float32))
    env.step(np.zeros(2, np.float32))
    assert policy.info["pose"] == (2, 0.0, 0.0) and policy.info["grid"] == "g"
