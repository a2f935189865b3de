"""The policy registry: planners.policies."""

import numpy as np
import pytest

from iacodwa_gym.validation import ConfigError
from planners.fusion import FusionPolicy
from planners.policies import POLICIES, make_policy
from planners.policy import Policy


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


def test_registry_builds_policies_and_names_typos():
    assert isinstance(make_policy("iacodwa", seed=0), FusionPolicy)
    assert isinstance(make_policy("random", seed=0), Policy)
    with pytest.raises(ConfigError, match="did you mean 'iacodwa'"):
        make_policy("iacodwaa")


def test_every_policy_says_whose_it_is():
    from planners.policies import DESCRIPTIONS, ORIGIN, POLICIES

    assert set(ORIGIN) == set(POLICIES) == set(DESCRIPTIONS)
    assert ORIGIN["iacodwa"] == "article" and ORIGIN["iacodwa-plus"] == "ours"
    for name, text in DESCRIPTIONS.items():
        if ORIGIN[name] == "ours":
            assert text.startswith("ours"), name
        if ORIGIN[name] == "article":
            assert text.startswith("the article's"), name
