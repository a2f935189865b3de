"""Robot presets (differential drive, circular base) and their velocity limits; no pymunk.

A preset is a frozen dataclass with the geometry and the limits of one robot. It owns the
mapping between the env's normalised action and a velocity command, and the acceleration
limits of Eq. (20) of the article (Xiao et al. 2022), shared with DWA through
:func:`next_velocity` and :func:`velocity_window`.

Units: metres, radians, seconds (degrees only in the sources quoted in the docstrings).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, fields, replace
from typing import Any

import numpy as np

from iacodwa_gym.validation import ConfigError, check_number, reject_unknown


class RobotConfigError(ConfigError):
    """A robot preset or a robot override is invalid; the message names the field."""


@dataclass(frozen=True)
class RobotPreset:
    """A circular differential-drive (unicycle) robot.

    Velocities obey ``v_min <= v <= v_max`` and ``|omega| <= omega_max`` (Eq. 19) and change by
    at most ``lin_acc * dt`` up / ``lin_dec * dt`` down per control period (Eq. 20), likewise
    ``ang_acc`` / ``ang_dec`` for omega.

    Attributes:
        name: preset name.
        radius: body radius, metres (the collision disc).
        wheel_base: distance between the two drive wheels, metres (for wheel slip).
        wheel_radius: metres (documentation only).
        mass: kg (pymunk body; with ``traction`` it bounds the drive force).
        v_min: smallest linear velocity, m/s (0 = forward only, as the article's DWA).
        v_max: largest linear velocity, m/s.
        omega_max: largest |angular velocity|, rad/s.
        lin_acc: largest linear acceleration, m/s^2 (article: v_a).
        lin_dec: largest linear deceleration, m/s^2 (article: v_b).
        ang_acc: largest angular acceleration, rad/s^2 (article: omega_a).
        ang_dec: largest angular deceleration, rad/s^2 (article: omega_b).
        dt: control period of the source, seconds (the env's default ``dt``).
        traction: tyre-floor friction coefficient; the drive joints push with at most
            ``traction * mass * g`` newtons (what lets a stalled robot lean on a wall).
        source: where the numbers come from.
    """

    name: str
    radius: float
    wheel_base: float
    wheel_radius: float
    mass: float
    v_max: float
    omega_max: float
    lin_acc: float
    lin_dec: float
    ang_acc: float
    ang_dec: float
    v_min: float = 0.0
    dt: float = 0.1
    traction: float = 0.6
    source: str = ""

    def __post_init__(self) -> None:
        positive = (
            "radius",
            "wheel_base",
            "wheel_radius",
            "mass",
            "v_max",
            "omega_max",
            "lin_acc",
            "lin_dec",
            "ang_acc",
            "ang_dec",
            "dt",
            "traction",
        )
        me = f"robot {self.name!r}"
        for name in positive:
            value = check_number(
                me, name, getattr(self, name), low=0.0, low_open=True, error=RobotConfigError
            )
            object.__setattr__(self, name, value)
        v_min = check_number(
            me,
            "v_min",
            self.v_min,
            low=-self.v_max,
            high=self.v_max,
            high_open=True,
            error=RobotConfigError,
        )
        object.__setattr__(self, "v_min", v_min)

    # ----------------------------------------------------------------- action mapping
    def action_to_command(self, action: Any) -> tuple[float, float]:
        """Map a normalised action in [-1, 1]^2 to a command (v m/s, omega rad/s).

        ``v = v_min + (a0 + 1) / 2 * (v_max - v_min)``, ``omega = a1 * omega_max``; entries
        outside [-1, 1] are clipped.

        Raises:
            ValueError: if the action is not two finite numbers.
        """
        a0, a1 = _two_finite(action, "action")
        return action_to_command(self, a0, a1)

    def command_to_action(self, v: float, omega: float) -> np.ndarray:
        """Inverse of :meth:`action_to_command` (commands outside the limits are clipped).

        Returns:
            float32 array ``[a0, a1]`` in [-1, 1].
        """
        v, omega = _two_finite((v, omega), "command")
        a0 = 2.0 * (v - self.v_min) / (self.v_max - self.v_min) - 1.0
        a1 = omega / self.omega_max
        return np.array([min(max(a0, -1.0), 1.0), min(max(a1, -1.0), 1.0)], dtype=np.float32)

    def clip_command(self, v: float, omega: float) -> tuple[float, float]:
        """Clip a command to the velocity limits of Eq. (19)."""
        return (
            min(max(float(v), self.v_min), self.v_max),
            min(max(float(omega), -self.omega_max), self.omega_max),
        )

    # ----------------------------------------------------------------- acceleration limits
    def next_velocity(
        self, v: float, omega: float, v_cmd: float, omega_cmd: float, dt: float
    ) -> tuple[float, float]:
        """See :func:`next_velocity`."""
        return next_velocity(self, v, omega, v_cmd, omega_cmd, dt)

    def velocity_window(
        self, v: float, omega: float, dt: float
    ) -> tuple[float, float, float, float]:
        """See :func:`velocity_window`."""
        return velocity_window(self, v, omega, dt)

    @property
    def omega_max_deg(self) -> float:
        """omega_max in degrees per second (for tables)."""
        return math.degrees(self.omega_max)


def _two_finite(values: Any, what: str) -> tuple[float, float]:
    try:
        a = np.asarray(values, dtype=np.float64)
    except (TypeError, ValueError) as err:
        raise ValueError(f"{what} must be two finite numbers, got {values!r}") from err
    if a.shape != (2,):
        raise ValueError(f"{what} must have shape (2,), got shape {a.shape}")
    a0 = float(a[0])
    a1 = float(a[1])
    if not (math.isfinite(a0) and math.isfinite(a1)):
        raise ValueError(f"{what} must be finite (no NaN or inf), got {values!r}")
    return a0, a1


def action_to_command(robot: RobotPreset, a0: float, a1: float) -> tuple[float, float]:
    """THE action mapping: a normalised action (a0, a1) to a command (v m/s, omega rad/s).

    Each entry is clipped to [-1, 1]; ``v = v_min + (a0 + 1) / 2 * (v_max - v_min)``,
    ``omega = a1 * omega_max``. The env's ``step`` calls it with finite floats.
    """
    a0 = -1.0 if a0 < -1.0 else (1.0 if a0 > 1.0 else a0)
    a1 = -1.0 if a1 < -1.0 else (1.0 if a1 > 1.0 else a1)
    v_cmd = robot.v_min + 0.5 * (a0 + 1.0) * (robot.v_max - robot.v_min)
    return v_cmd, a1 * robot.omega_max


def next_velocity(
    robot: RobotPreset, v: float, omega: float, v_cmd: float, omega_cmd: float, dt: float
) -> tuple[float, float]:
    """The velocity reached after ``dt`` seconds from (v, omega) under command (v_cmd, omega_cmd).

    The command is clipped to the limits of Eq. (19), then approached as fast as Eq. (20)
    allows: ``v`` rises by at most ``lin_acc * dt`` and falls by at most ``lin_dec * dt``
    (signed values, as Eq. 20 is written), likewise ``omega``. The result lies in
    ``velocity_window(robot, v, omega, dt)``.
    """
    v_cmd, omega_cmd = robot.clip_command(v_cmd, omega_cmd)
    return robot.clip_command(*accelerate(robot, v, omega, v_cmd, omega_cmd, dt))


def accelerate(
    robot: RobotPreset, v: float, omega: float, v_cmd: float, omega_cmd: float, dt: float
) -> tuple[float, float]:
    """Eq. (20) for one control period: the command clipped into the dynamic window
    :func:`velocity_window` around (v, omega), so ``v`` rises by at most ``lin_acc * dt`` and
    falls by at most ``lin_dec * dt``, likewise ``omega`` (the command is not clipped to
    Eq. 19 first: the env's commands already lie in it; :func:`next_velocity` clips)."""
    v_lo, v_hi, w_lo, w_hi = velocity_window(robot, float(v), float(omega), dt)
    return min(max(v_cmd, v_lo), v_hi), min(max(omega_cmd, w_lo), w_hi)


def velocity_window(
    robot: RobotPreset, v: float, omega: float, dt: float
) -> tuple[float, float, float, float]:
    """The dynamic window V_m ∩ V_d of Eqs. (19)-(20): ``(v_lo, v_hi, omega_lo, omega_hi)``.

    The safety set V_a of Eq. (21) depends on the obstacles and is the planner's business.
    When the current velocity lies outside V_m (it cannot in the env) the window is clamped
    to V_m and may collapse to one point.
    """
    return window_limits(
        v,
        omega,
        dt,
        robot.v_min,
        robot.v_max,
        robot.omega_max,
        robot.lin_acc,
        robot.lin_dec,
        robot.ang_acc,
        robot.ang_dec,
    )


def window_limits(
    v: float,
    omega: float,
    dt: float,
    v_min: float,
    v_max: float,
    omega_max: float,
    acc_v: float,
    dec_v: float,
    acc_w: float,
    dec_w: float,
) -> tuple[float, float, float, float]:
    """THE Eq. (20) window intersected with Eq. (19)'s limits, from plain numbers:
    ``(v_lo, v_hi, omega_lo, omega_hi)`` with ``v_c - dec_v dt <= v <= v_c + acc_v dt`` within
    ``[v_min, v_max]`` and likewise for omega within ``[-omega_max, omega_max]``.

    Both :func:`velocity_window` (a :class:`RobotPreset`'s limits) and the planners' DWA
    (``planners.dwa.dynamic_window``, a ``DWAConfig``'s limits, which may differ from the
    robot's, e.g. a capped turn rate) call it with their own parameters, so the formula exists
    once. Where the current velocity lies outside V_m the window is clamped to V_m and may
    collapse to one point. With non-negative rates and ``v_min <= v_max`` each low end is at
    most its high end, so the final ``min`` changes nothing (it guards inconsistent limits).
    """
    v_lo = min(max(v - dec_v * dt, v_min), v_max)
    v_hi = max(min(v + acc_v * dt, v_max), v_min)
    w_lo = min(max(omega - dec_w * dt, -omega_max), omega_max)
    w_hi = max(min(omega + acc_w * dt, omega_max), -omega_max)
    return (min(v_lo, v_hi), v_hi, min(w_lo, w_hi), w_hi)


# --------------------------------------------------------------------- presets
QBOT2E = RobotPreset(
    name="qbot2e",
    radius=0.177,
    wheel_base=0.235,
    wheel_radius=0.035,
    mass=3.8,
    v_max=0.7,
    omega_max=math.radians(180.0),
    lin_acc=0.3,
    lin_dec=0.3,
    ang_acc=3.5,
    ang_dec=3.5,
    source=(
        "Quanser QBot 2e on a Yujin Kobuki base: 354 mm diameter, wheel base 0.235 m "
        "(Quanser kinematics; Kobuki documents 0.230 m), wheel radius 0.035 m, 0.7 m/s and "
        "180 deg/s (Quanser/Kobuki specifications); mass 3.8 kg assumed (Kobuki base 2.35 kg "
        "plus Kinect, computer and frame). "
        "Accelerations 0.3 m/s^2 and 3.5 rad/s^2, deceleration equal: the example limits of "
        "the Kobuki velocity smoother (kobuki_velocity_smoother, 'just low enough to avoid "
        "jerking', decel_factor 1.0); the Kobuki base publishes no acceleration figure."
    ),
)

PAPER = RobotPreset(
    name="paper",
    radius=0.177,
    wheel_base=0.235,
    wheel_radius=0.035,
    mass=3.8,
    v_max=1.0,
    omega_max=math.radians(20.0),
    lin_acc=0.2,
    lin_dec=0.2,
    ang_acc=math.radians(50.0),
    ang_dec=math.radians(50.0),
    dt=0.1,
    source=(
        "Xiao et al. 2022, Table 2: v_max 1 m/s, omega_max 20 deg/s, v_a 0.2 m/s^2, omega_a "
        "50 deg/s^2, time resolution 0.1 s. The article gives no deceleration: taken equal to "
        "the acceleration. Its R = 0.35 m is DWA's safety distance, not a body size: the body "
        "(radius, wheel base, wheel radius, mass) is the QBot 2e's, the article's platform."
    ),
)

PRESETS: dict[str, RobotPreset] = {p.name: p for p in (QBOT2E, PAPER)}
PRESET_FIELDS = tuple(f.name for f in fields(RobotPreset))


def get_preset(spec: str | RobotPreset | Mapping[str, Any] | None = None) -> RobotPreset:
    """A preset by name, a preset itself, or a mapping of overrides.

    A mapping may name its base with ``"preset"`` (default ``"qbot2e"``); its other keys are
    preset fields, e.g. ``{"preset": "paper", "radius": 0.2}``.

    Raises:
        RobotConfigError: unknown preset name or field, or an invalid value.
    """
    if spec is None:
        return QBOT2E
    if isinstance(spec, RobotPreset):
        return spec
    if isinstance(spec, str):
        reject_unknown("robot", [spec], PRESETS, what="preset", error=RobotConfigError)
        return PRESETS[spec]
    if isinstance(spec, Mapping):
        overrides = dict(spec)
        base = get_preset(overrides.pop("preset", "qbot2e"))
        valid = ("preset", *PRESET_FIELDS)
        reject_unknown("robot", overrides, valid, what="field", error=RobotConfigError)
        if "name" not in overrides and overrides:
            overrides["name"] = f"{base.name}*"
        return replace(base, **overrides)
    raise RobotConfigError(
        f"robot must be a preset name ({', '.join(PRESETS)}), a RobotPreset or a mapping, "
        f"got {type(spec).__name__}"
    )
