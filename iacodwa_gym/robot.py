"""Robot presets (differential drive, circular base), their velocity limits, and the pymunk body.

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
import pymunk

from iacodwa_gym.validation import check_number

GRAVITY = 9.81  # m/s^2, for the traction limit of the drive joints

_get_angle = pymunk.Body.angle.fget
_set_angle = pymunk.Body.angle.fset
_set_velocity = pymunk.Body.velocity.fset
_set_angular_velocity = pymunk.Body.angular_velocity.fset


class RobotConfigError(ValueError):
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
        a0 = min(max(a0, -1.0), 1.0)
        a1 = min(max(a1, -1.0), 1.0)
        return self.v_min + 0.5 * (a0 + 1.0) * (self.v_max - self.v_min), a1 * self.omega_max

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


def rate_limit(current: float, target: float, max_up: float, max_down: float, dt: float) -> float:
    """Move ``current`` towards ``target``: at most ``max_up * dt`` up, ``max_down * dt`` down."""
    if target > current:
        return min(target, current + max_up * dt)
    return max(target, current - max_down * dt)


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
    v_new = rate_limit(float(v), v_cmd, robot.lin_acc, robot.lin_dec, dt)
    w_new = rate_limit(float(omega), omega_cmd, robot.ang_acc, robot.ang_dec, dt)
    return robot.clip_command(v_new, w_new)


def velocity_window(
    robot: RobotPreset, v: float, omega: float, dt: float
) -> tuple[float, float, float, float]:
    """The dynamic window V_m ∩ V_d of Eqs. (19)-(20): ``(v_lo, v_hi, omega_lo, omega_hi)``.

    The safety set V_a of Eq. (21) depends on the obstacles and is the planner's business.
    When the current velocity lies outside V_m (it cannot in the env) the window is clamped
    to V_m and may collapse to one point.
    """
    v_lo = min(max(v - robot.lin_dec * dt, robot.v_min), robot.v_max)
    v_hi = max(min(v + robot.lin_acc * dt, robot.v_max), robot.v_min)
    w_lo = min(max(omega - robot.ang_dec * dt, -robot.omega_max), robot.omega_max)
    w_hi = max(min(omega + robot.ang_acc * dt, robot.omega_max), -robot.omega_max)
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
        if spec not in PRESETS:
            raise RobotConfigError(
                f"unknown robot preset {spec!r}; valid presets: {', '.join(PRESETS)}"
            )
        return PRESETS[spec]
    if isinstance(spec, Mapping):
        overrides = dict(spec)
        base = get_preset(overrides.pop("preset", "qbot2e"))
        unknown = sorted(set(overrides) - set(PRESET_FIELDS))
        if unknown:
            raise RobotConfigError(
                f"unknown robot field(s) {unknown}; valid fields: preset, "
                f"{', '.join(PRESET_FIELDS)}"
            )
        if "name" not in overrides and overrides:
            overrides["name"] = f"{base.name}*"
        return replace(base, **overrides)
    raise RobotConfigError(
        f"robot must be a preset name ({', '.join(PRESETS)}), a RobotPreset or a mapping, "
        f"got {type(spec).__name__}"
    )


# --------------------------------------------------------------------- pymunk body
class DiffDriveBody:
    """The robot in a pymunk space: a dynamic disc dragged by a kinematic control body.

    The pymunk "tank" pattern: a pivot joint (no position correction, ``max_bias = 0``) makes
    the disc's velocity follow the control body's, and a gear joint its angular velocity,
    each with a force limit (traction). Each physics sub-step sets the control body to the
    commanded unicycle velocity along the disc's current heading, so the disc moves as
    Eq. (18) integrated by sub-step, and contacts with walls are resolved by pymunk.

    Args:
        space: the pymunk space to add the bodies, shapes and joints to.
        robot: the preset.
        pose: initial (x, y, theta), metres and radians.
        collision_type: pymunk collision type of the disc.
        friction: contact friction of the disc against walls.
    """

    def __init__(
        self,
        space: pymunk.Space,
        robot: RobotPreset,
        pose: tuple[float, float, float],
        collision_type: int = 1,
        friction: float = 0.2,
    ) -> None:
        x, y, theta = (float(p) for p in pose)
        self.robot = robot
        moment = pymunk.moment_for_circle(robot.mass, 0.0, robot.radius)
        self.body = pymunk.Body(robot.mass, moment)
        self.body.position = (x, y)
        self.body.angle = theta
        self.shape = pymunk.Circle(self.body, robot.radius)
        self.shape.friction = friction
        self.shape.elasticity = 0.0
        self.shape.collision_type = collision_type
        self.control = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
        self.control.position = (x, y)
        self.control.angle = theta
        force = robot.traction * robot.mass * GRAVITY
        self.pivot = pymunk.PivotJoint(self.control, self.body, (0.0, 0.0), (0.0, 0.0))
        self.pivot.max_bias = 0.0
        self.pivot.max_force = force
        self.gear = pymunk.GearJoint(self.control, self.body, 0.0, 1.0)
        self.gear.error_bias = 0.0
        self.gear.max_bias = robot.omega_max
        self.gear.max_force = force * robot.radius
        space.add(self.body, self.shape, self.control, self.pivot, self.gear)

    def drive(self, v: float, omega: float) -> None:
        """Set the control body for the next sub-step: speed ``v`` along the heading, ``omega``."""
        control = self.control
        theta = _get_angle(self.body)
        # The property setters, called directly (pymunk's attribute wrapper costs more
        # than the physics step itself on this hot path).
        _set_angle(control, theta)
        _set_velocity(control, (v * math.cos(theta), v * math.sin(theta)))
        _set_angular_velocity(control, omega)

    @property
    def pose(self) -> tuple[float, float, float]:
        """(x, y, theta) of the disc, metres and radians (theta not wrapped)."""
        p = self.body.position
        return (p.x, p.y, self.body.angle)

    @property
    def measured_velocity(self) -> tuple[float, float]:
        """(v, omega) of the disc: its velocity along its heading and its angular velocity."""
        vel = self.body.velocity
        theta = self.body.angle
        return (vel.x * math.cos(theta) + vel.y * math.sin(theta), self.body.angular_velocity)
