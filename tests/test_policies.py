import numpy as np
import pytest

from planners.policies import POLICIES, Policy, RandomPolicy, make_policy


def test_unknown_policy_lists_the_valid_ones():
    with pytest.raises(ValueError, match="unknown policy 'nope'.*iacodwa"):
        make_policy("nope")


def test_registry_has_the_required_names():
    required = {
        "dwa",
        "idwa",
        "iacodwa",
        "acodwa",
        "astar-dwa",
        "theta-dwa",
        "ppo",
        "sac",
        "random",
    }
    assert required <= set(POLICIES)


def test_random_policy_is_seeded_and_valid():
    a = make_policy("random", seed=3)
    b = make_policy("random", seed=3)
    obs = np.zeros(10, dtype=np.float32)
    acts_a = [a.predict(obs)[0] for _ in range(20)]
    acts_b = [b.predict(obs)[0] for _ in range(20)]
    assert np.array_equal(np.array(acts_a), np.array(acts_b))
    assert all(act.shape == (2,) and act.dtype == np.float32 for act in acts_a)
    assert np.all(np.abs(np.array(acts_a)) <= 1.0)
    assert not np.array_equal(acts_a[0], acts_a[1])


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
