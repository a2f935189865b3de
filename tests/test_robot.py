"""Robot presets, the action mapping and the acceleration limits (:mod:`iacodwa_gym.robot`;
the pymunk drive is tested in test_physics.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from iacodwa_gym.robot import (
    PAPER,
    PRESETS,
    QBOT2E,
    RobotConfigError,
    RobotPreset,
    accelerate,
    action_to_command,
    get_preset,
    next_velocity,
    velocity_window,
)

finite = st.floats(-5.0, 5.0, allow_nan=False)
unit = st.floats(-1.0, 1.0, allow_nan=False)


def test_presets_carry_their_sources():
    assert set(PRESETS) == {"qbot2e", "paper"}
    q = QBOT2E
    assert (q.radius, q.wheel_base, q.v_max, q.v_min) == (0.177, 0.235, 0.7, 0.0)
    assert q.omega_max == pytest.approx(math.pi)
    assert 0 < q.lin_acc < 2 and 0 < q.ang_acc < 10
    p = PAPER  # Table 2 of the article
    assert (p.v_max, p.lin_acc, p.radius, p.dt) == (1.0, 0.2, 0.177, 0.1)
    assert math.degrees(p.omega_max) == pytest.approx(20.0)
    assert math.degrees(p.ang_acc) == pytest.approx(50.0)
    for preset in PRESETS.values():
        assert preset.source and preset.v_min == 0.0


@pytest.mark.parametrize("robot", [QBOT2E, PAPER])
def test_action_mapping_endpoints(robot):
    assert robot.action_to_command([-1, 0]) == (pytest.approx(robot.v_min), 0.0)
    assert robot.action_to_command([1, 1]) == (pytest.approx(robot.v_max), robot.omega_max)
    assert robot.action_to_command([0, -1])[0] == pytest.approx(0.5 * (robot.v_min + robot.v_max))
    assert robot.action_to_command([0, -1])[1] == -robot.omega_max
    # Out-of-range actions are clipped.
    assert robot.action_to_command([7, -3]) == robot.action_to_command([1, -1])


def test_action_mapping_rejects_nan_and_bad_shapes():
    with pytest.raises(ValueError, match="finite"):
        QBOT2E.action_to_command([math.nan, 0.0])
    with pytest.raises(ValueError, match="finite"):
        QBOT2E.action_to_command([0.0, math.inf])
    with pytest.raises(ValueError, match="shape"):
        QBOT2E.action_to_command([0.0, 0.0, 0.0])


@settings(max_examples=200, deadline=None)
@given(unit, unit, st.sampled_from([QBOT2E, PAPER]))
def test_command_to_action_inverts_action_to_command(a0, a1, robot):
    v, w = robot.action_to_command([a0, a1])
    back = robot.command_to_action(v, w)
    assert back.dtype == np.float32
    np.testing.assert_allclose(back, [a0, a1], atol=1e-6)


def test_command_to_action_with_reverse_allowed():
    robot = get_preset({"v_min": -0.3})
    assert robot.action_to_command([-1, 0])[0] == pytest.approx(-0.3)
    np.testing.assert_allclose(robot.command_to_action(0.0, 0.0), [2 * 0.3 / 1.0 - 1, 0], atol=1e-6)
    np.testing.assert_allclose(robot.command_to_action(5.0, -9.0), [1.0, -1.0])


@settings(max_examples=300, deadline=None)
@given(finite, finite, finite, finite, st.floats(0.01, 0.5), st.sampled_from([QBOT2E, PAPER]))
def test_next_velocity_obeys_eq_19_and_20(v, w, v_cmd, w_cmd, dt, robot):
    v, w = robot.clip_command(v, w)
    v1, w1 = next_velocity(robot, v, w, v_cmd, w_cmd, dt)
    assert robot.v_min <= v1 <= robot.v_max
    assert -robot.omega_max <= w1 <= robot.omega_max
    assert v - robot.lin_dec * dt - 1e-12 <= v1 <= v + robot.lin_acc * dt + 1e-12
    assert w - robot.ang_dec * dt - 1e-12 <= w1 <= w + robot.ang_acc * dt + 1e-12
    lo, hi, wlo, whi = velocity_window(robot, v, w, dt)
    assert lo - 1e-12 <= v1 <= hi + 1e-12 and wlo - 1e-12 <= w1 <= whi + 1e-12
    # The command is reached when it lies inside the window.
    vc, wc = robot.clip_command(v_cmd, w_cmd)
    if lo <= vc <= hi:
        assert v1 == pytest.approx(vc)
    if wlo <= wc <= whi:
        assert w1 == pytest.approx(wc)
    assert robot.next_velocity(v, w, v_cmd, w_cmd, dt) == (v1, w1)


def test_next_velocity_reaches_full_speed_in_the_expected_time():
    robot, dt = QBOT2E, 0.1
    v = w = 0.0
    steps = 0
    while v < robot.v_max:
        v, w = next_velocity(robot, v, w, 10.0, 0.0, dt)
        steps += 1
    assert steps == math.ceil(robot.v_max / (robot.lin_acc * dt) - 1e-9)
    # Rising and falling are limited by their own rates (Eq. 20's a and b).
    fast_up = get_preset({"preset": "qbot2e", "lin_acc": 2.0, "lin_dec": 0.5})
    assert accelerate(fast_up, 0.3, 0.0, 1.0, 0.0, 0.1)[0] == pytest.approx(0.5)
    assert accelerate(fast_up, 0.3, 0.0, 0.0, 0.0, 0.1)[0] == pytest.approx(0.25)


def test_velocity_window_is_eq_20_within_eq_19():
    lo, hi, wlo, whi = velocity_window(PAPER, 0.5, 0.0, 0.1)
    assert (lo, hi) == (pytest.approx(0.48), pytest.approx(0.52))
    assert (wlo, whi) == (pytest.approx(-math.radians(5)), pytest.approx(math.radians(5)))
    lo, hi, _, _ = velocity_window(PAPER, 0.0, 0.0, 0.1)
    assert lo == 0.0 and hi == pytest.approx(0.02)  # forward only


def test_get_preset_and_validation():
    assert get_preset() is QBOT2E and get_preset("paper") is PAPER
    custom = get_preset({"preset": "paper", "radius": 0.2})
    assert custom.radius == 0.2 and custom.v_max == PAPER.v_max and custom.name == "paper*"
    with pytest.raises(RobotConfigError, match="unknown preset .*valid: qbot2e, paper"):
        get_preset("turtlebot")
    with pytest.raises(RobotConfigError, match="unknown field .radiu.*valid: preset, name"):
        get_preset({"radiu": 0.2})
    with pytest.raises(RobotConfigError, match=r"radius must lie in \(0, inf\), got -1"):
        get_preset({"radius": -1.0})
    with pytest.raises(RobotConfigError, match="v_min"):
        get_preset({"v_min": 2.0})
    with pytest.raises(RobotConfigError, match="v_max must be a number"):
        RobotPreset("x", 0.1, 0.2, 0.03, 1.0, "fast", 1.0, 1.0, 1.0, 1.0, 1.0)
    with pytest.raises(RobotConfigError, match="robot must be"):
        get_preset(3)


def test_action_to_command_is_the_env_action_mapping():
    assert action_to_command(QBOT2E, 1.0, -1.0) == (QBOT2E.v_max, -QBOT2E.omega_max)
    assert action_to_command(QBOT2E, -3.0, 5.0) == (QBOT2E.v_min, QBOT2E.omega_max)
    assert QBOT2E.action_to_command([0.2, 0.4]) == action_to_command(QBOT2E, 0.2, 0.4)
    v, w = accelerate(QBOT2E, 0.0, 0.0, 0.7, -3.0, 0.1)
    assert v == min(0.7, 0.3 * 0.1) and w == max(-3.0, -3.5 * 0.1)
