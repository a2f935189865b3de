"""Every shipped map x every generator family x both observation types: the env checker,
determinism, and pickle / deepcopy round trips that continue identically."""

from __future__ import annotations

import copy
import pickle

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import iacodwa_gym  # noqa: F401
from iacodwa_gym.maps import list_maps
from iacodwa_gym.maps.generators import GENERATOR_FAMILIES
from iacodwa_gym.observations import OBSERVATION_TYPES
from iacodwa_gym.registration import ENV_ID

MAPS = [*list_maps(), *GENERATOR_FAMILIES]
ACTIONS = np.random.default_rng(0).uniform(-1, 1, (4, 2)).astype(np.float32)


def _flat(obs):
    if isinstance(obs, dict):
        return np.concatenate([obs[k] for k in sorted(obs)])
    return obs


def _run(env, seed):
    obs, _ = env.reset(seed=seed)
    out = [_flat(obs)]
    for a in ACTIONS:
        obs, r, *_ = env.step(a)
        out.append(np.append(_flat(obs), r))
    return out


@pytest.mark.slow
@pytest.mark.parametrize("observation", OBSERVATION_TYPES)
@pytest.mark.parametrize("map_name", MAPS)
def test_env_matrix(map_name, observation):
    kw = {"map": map_name, "observation": observation}
    check_env(gym.make(ENV_ID, **kw).unwrapped, skip_render_check=True)
    a, b = _run(gym.make(ENV_ID, **kw), 1), _run(gym.make(ENV_ID, **kw), 1)
    assert all(np.array_equal(x, y) for x, y in zip(a, b))
    for clone in (lambda e: pickle.loads(pickle.dumps(e)), copy.deepcopy):
        env = gym.make(ENV_ID, **kw).unwrapped
        env.reset(seed=2)
        env.step(ACTIONS[0])
        twin = clone(env)
        for act in ACTIONS[1:]:
            o1, r1, *_ = env.step(act)
            o2, r2, *_ = twin.step(act)
            assert np.array_equal(_flat(o1), _flat(o2)) and r1 == r2
