"""The env's configuration (:mod:`iacodwa_gym.config`): EnvConfig and RewardWeights, and
their validation (every error a ConfigError naming the keyword)."""

from __future__ import annotations

import math
import warnings

import gymnasium as gym
import pytest

import iacodwa_gym  # noqa: F401  (registers IndoorAGV-v0)
from iacodwa_gym.config import EnvConfig, RewardWeights
from iacodwa_gym.validation import ConfigError


def test_unknown_keyword_names_it_and_lists_the_valid_ones():
    with pytest.raises(ConfigError) as err:
        gym.make("IndoorAGV-v0", n_beam=10)
    msg = str(err.value)
    assert "'n_beam'" in msg and "n_beams" in msg and "goal_tolerance" in msg
    assert set(EnvConfig.keywords()) >= {
        "map",
        "start",
        "goal",
        "robot",
        "sensor",
        "n_beams",
        "max_range",
        "dt",
        "goal_tolerance",
        "render_mode",
    }


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"dt": -0.1}, "dt"),
        ({"dt": 5.0}, "dt"),
        ({"goal_tolerance": 0.0}, "goal_tolerance"),
        ({"n_beams": 0}, "n_beams"),
        ({"n_beams": 2.5}, "n_beams"),
        ({"max_range": -1.0}, "max_range"),
        ({"observation": "image"}, "observation"),
        ({"on_collision": "bounce"}, "on_collision"),
        ({"robot": "roomba"}, "robot"),
        ({"robot": {"v_max": -1}}, "v_max"),
        ({"sensor": "sonar"}, "sensor"),
        ({"reward_weights": {"progres": 1.0}}, "progres"),
        ({"reward_weights": {"goal": -1.0}}, "goal"),
        ({"dropout": 1.5}, "dropout"),
        ({"map": 42}, "map"),
        ({"map": "no_such_map"}, "no_such_map"),
        ({"map_size": 2}, "map_size"),
        ({"start": (1.0, math.nan)}, "start"),
        ({"goal": (1.0, 2.0, 3.0)}, "goal"),
        ({"render_mode": "ansi"}, "render_mode"),
        ({"max_steps": 0}, "max_steps"),
    ],
)
def test_out_of_range_keywords_are_errors_naming_them(kwargs, match):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # gym.make's own warning about render_mode="ansi"
        with pytest.raises(ConfigError, match=match):
            gym.make("IndoorAGV-v0", **kwargs)


def test_from_kwargs_rejects_an_unknown_keyword_naming_it_and_listing_the_valid_ones():
    with pytest.raises(
        ConfigError,
        match=r"keyword 'goal_tolerence' \(did you mean 'goal_tolerance'\?\); valid: map, ",
    ) as err:
        EnvConfig.from_kwargs({"goal_tolerence": 0.1})
    assert "min_start_goal_distance" in str(err.value)
    config = EnvConfig.from_kwargs({"goal_tolerance": 0.1, "n_beams": 8})
    assert config.goal_tolerance == 0.1 and config.sensor.n_beams == 8


def test_env_config_defaults_and_resolved_fields():
    config = EnvConfig()
    assert config.robot.name == "qbot2e" and config.sensor.name == "lidar"
    assert config.dt == config.robot.dt and config.substeps >= 2
    assert config.reward_weights == RewardWeights()
    # The sensor keywords override the preset's values.
    noisy = EnvConfig(sensor="kinect", max_range=3.0, sensor_noise=0.05, dropout=0.1)
    assert noisy.sensor.max_range == 3.0 and noisy.sensor.min_range == 0.8
    assert (noisy.sensor.noise_std, noisy.sensor.dropout) == (0.05, 0.1)
    with pytest.raises(AttributeError):
        config.dt = 0.2  # frozen


def test_reward_weights_from_spec_and_validation():
    assert RewardWeights.from_spec(None) == RewardWeights()
    w = RewardWeights(goal=5.0)
    assert RewardWeights.from_spec(w) is w
    assert RewardWeights.from_spec({"time": 0.5}).time == 0.5
    with pytest.raises(
        ConfigError, match=r"unknown reward weight 'progres'.*valid: progress, time"
    ):
        RewardWeights.from_spec({"progres": 1.0})
    with pytest.raises(ConfigError, match=r"collision must lie in \[0, inf\), got -1"):
        RewardWeights(collision=-1.0)
    with pytest.raises(ConfigError, match=r"safety_distance must lie in \(0, inf\) m"):
        RewardWeights(safety_distance=0.0)
    with pytest.raises(ConfigError, match="reward_weights must be a mapping"):
        RewardWeights.from_spec([1.0])
