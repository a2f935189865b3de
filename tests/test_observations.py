"""Observation types (:mod:`iacodwa_gym.observations`), chosen by name: their spaces and
their values."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

from iacodwa_gym.env import IndoorAGVEnv
from iacodwa_gym.observations import (
    OBSERVATION_TYPES,
    OBSERVATIONS,
    DictObservation,
    FlatObservation,
)


def test_spaces():
    env = IndoorAGVEnv(n_beams=32)
    assert env.action_space == gym.spaces.Box(-1.0, 1.0, (2,), np.float32)
    box = env.observation_space
    assert box.shape == (37,) and box.dtype == np.float32
    assert np.isfinite(box.low).all() and np.isfinite(box.high).all()
    d = IndoorAGVEnv(observation="dict", n_beams=32).observation_space
    assert set(d.spaces) == {"scan", "goal", "velocity"}
    assert d["scan"].shape == (32,) and d["goal"].shape == (3,) and d["velocity"].shape == (2,)
    obs, _ = env.reset(seed=1)
    for _ in range(100):
        assert box.contains(obs)
        obs, _, term, trunc, _ = env.step(env.action_space.sample())
        if term or trunc:  # stepping past the end is an error (docs/RELIABILITY.md)
            obs, _ = env.reset()


def test_registry_names_both_types():
    assert OBSERVATION_TYPES == ("flat", "dict")
    assert OBSERVATIONS == {"flat": FlatObservation, "dict": DictObservation}
    assert all(OBSERVATIONS[name].name == name for name in OBSERVATION_TYPES)


@pytest.mark.parametrize("name", ["flat", "dict"])
def test_space_contains_what_observe_returns(name):
    obs_type = OBSERVATIONS[name](n_beams=8, max_range=4.0, v_scale=0.7, omega_max=math.pi)
    space = obs_type.space()
    rng = np.random.default_rng(0)
    for _ in range(50):
        ranges = rng.uniform(0.0, 4.0, 8)
        pose = (rng.uniform(0, 10), rng.uniform(0, 10), rng.uniform(-math.pi, math.pi))
        goal = (rng.uniform(0, 10), rng.uniform(0, 10))
        velocity = (rng.uniform(0.0, 0.7), rng.uniform(-math.pi, math.pi))
        obs = obs_type.observe(ranges, pose, goal, math.hypot(10, 10), velocity)
        assert space.contains(obs), obs


def test_observe_values_and_the_dict_is_the_flat_split():
    kw = {"n_beams": 4, "max_range": 2.0, "v_scale": 0.5, "omega_max": 2.0}
    ranges = np.array([0.5, 1.0, 2.0, 0.0])
    args = (ranges, (1.0, 1.0, math.pi / 2), (4.0, 5.0), 10.0, (0.25, -1.0))
    flat = FlatObservation(**kw).observe(*args)
    assert flat.dtype == np.float32 and flat.shape == (9,)
    np.testing.assert_allclose(flat[:4], [0.25, 0.5, 1.0, 0.0])
    bearing = math.atan2(4.0, 3.0) - math.pi / 2  # the goal is 3 m right, 4 m ahead
    np.testing.assert_allclose(
        flat[4:], [0.5, math.sin(bearing), math.cos(bearing), 0.5, -0.5], rtol=1e-6
    )
    d = DictObservation(**kw).observe(*args)
    assert isinstance(d, dict) and set(d) == {"scan", "goal", "velocity"}
    np.testing.assert_array_equal(np.concatenate([d["scan"], d["goal"], d["velocity"]]), flat)
    # The distance to the goal is capped at 1 of the map's diagonal.
    far = FlatObservation(**kw).observe(ranges, (0.0, 0.0, 0.0), (100.0, 0.0), 10.0, (0, 0))
    assert far[4] == 1.0


@pytest.mark.parametrize("name", ["flat", "dict"])
def test_env_observation_space_is_the_types_space(name):
    env = IndoorAGVEnv(observation=name, n_beams=16)
    want = OBSERVATIONS[name](16, env.sensor.max_range, 1.0, 1.0).space()
    assert env.observation_space == want
    obs, _ = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    assert isinstance(env.observation_space, gym.spaces.Dict if name == "dict" else gym.spaces.Box)
