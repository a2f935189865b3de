"""The DWA's configuration: planners.dwa_config (Table 2 defaults, presets, validation)."""

from __future__ import annotations

import math
from types import SimpleNamespace

import pytest

from iacodwa_gym.validation import ConfigError
from planners.dwa_config import DWAConfig

DEG = math.pi / 180.0


def test_defaults_are_table_2():
    c = DWAConfig()
    assert not c.improved
    assert (c.v_max, c.a_v, c.v_res, c.dt, c.predict_time) == (1.0, 0.2, 0.01, 0.1, 3.0)
    assert c.omega_max == pytest.approx(20 * DEG)
    assert c.a_w == pytest.approx(50 * DEG)
    assert c.omega_res == pytest.approx(1 * DEG)
    assert (c.sigma, c.tau, c.gamma, c.epsilon, c.safety_distance) == (0.2, 0.3, 0.2, 0.2, 0.35)
    assert c.dec_v == c.a_v and c.dec_w == c.a_w
    assert c.n_steps == 30


def test_presets():
    assert DWAConfig.traditional().improved is False
    imp = DWAConfig.improved()
    assert imp.improved is True
    assert imp == DWAConfig(improved=True)
    assert DWAConfig.improved(epsilon=0.0).epsilon == 0.0
    assert DWAConfig.traditional(v_max=0.7).v_max == 0.7


@pytest.mark.parametrize(
    ("kwargs", "word"),
    [
        ({"v_max": -1.0}, "v_max"),
        ({"v_min": 1.0}, "v_min"),
        ({"v_min": -0.1}, "v_min"),
        ({"dt": 0.0}, "dt"),
        ({"predict_time": 0.05}, "predict_time"),
        ({"omega_res": float("nan")}, "omega_res"),
        ({"sigma": 0, "tau": 0, "gamma": 0}, "weight"),
        ({"v_res": 1e-7}, "window"),
        ({"improved": "yes"}, "improved"),
        ({"robot_radius": "0.2"}, "robot_radius"),
    ],
)
def test_config_rejects_bad_values(kwargs, word):
    with pytest.raises(ValueError, match=word):
        DWAConfig(**kwargs)


def test_unknown_key_is_named_with_the_valid_ones():
    with pytest.raises(ValueError, match=r"vmax.*valid: .*v_max"):
        DWAConfig.from_dict({"vmax": 1.0})
    with pytest.raises(ValueError, match="omega"):
        DWAConfig().replace(omega=1.0)


def test_from_robot_reads_limits_and_radius():
    robot = SimpleNamespace(
        v_min=-0.2,
        v_max=0.7,
        omega_max=math.pi,
        lin_acc=0.3,
        lin_dec=0.5,
        ang_acc=3.5,
        ang_dec=3.0,
        dt=0.05,
        radius=0.177,
    )
    c = DWAConfig.from_robot(robot, improved=True)
    assert (c.v_min, c.v_max, c.a_v, c.dec_v, c.a_w, c.dec_w) == (0.0, 0.7, 0.3, 0.5, 3.5, 3.0)
    assert (c.dt, c.robot_radius, c.improved) == (0.05, 0.177, True)
    with pytest.raises(ValueError, match="radius"):
        DWAConfig.from_robot(SimpleNamespace(v_max=1.0))


def test_config_errors_are_config_errors():
    with pytest.raises(ConfigError, match="did you mean 'v_max'"):
        DWAConfig.from_dict({"vmax": 1.0})
    with pytest.raises(ConfigError, match="admissibility"):
        DWAConfig(admissibility="sometimes")
