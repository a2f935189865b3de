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


@pytest.mark.parametrize("name", ["iacodwa", "dwa"])
def test_predict_before_reset_names_reset_observe_and_policy_feed(name):
    from planners.policies import make_policy

    policy = make_policy(name, seed=0)
    with pytest.raises(RuntimeError) as err:
        policy.predict(np.zeros(10, dtype=np.float32))
    text = str(err.value)
    assert "reset" in text and "observe" in text and "PolicyFeed" in text


def test_policy_feed_hands_the_global_path_to_set_overlay():
    class WithOverlay(_Counter):
        overlay = None

        def set_overlay(self, path=None, key_nodes=None):
            self.overlay = (path, key_nodes)

    class WithPath(RandomPolicy):
        def reset(self, obs, info):
            super().reset(obs, info)
            self.global_path = np.array([[0.0, 0.0], [1.0, 1.0]])

    inner = WithOverlay()
    env = PolicyFeed(gym.wrappers.TimeLimit(inner, 10), WithPath(seed=0))
    env.reset(seed=0)
    assert inner.overlay is not None and inner.overlay[0].shape == (2, 2)
    quiet = WithOverlay()
    PolicyFeed(quiet, WithPath(seed=0), overlay=False).reset(seed=0)
    assert quiet.overlay is None


def test_the_readme_policy_loop_runs():
    import re
    from pathlib import Path

    readme = (Path(__file__).resolve().parents[1] / "README.md").read_text()
    section = readme[readme.index("## Policies and evaluation") :]
    code = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    assert "policy.reset(obs, info)" in code and "policy.observe(info)" in code
    assert len(code.strip().splitlines()) <= 16
    namespace: dict = {}
    exec(compile(code, "README.md", "exec"), namespace)
    assert namespace["info"]["reason"] in ("goal", "collision", "timeout")
