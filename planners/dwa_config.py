"""The configuration of the DWA and IDWA of :mod:`planners.dwa`: :class:`DWAConfig`, with the
article's Table 2 as defaults and its two presets (Eq. 23 traditional, Eq. 26 improved).

Units: metres, radians, seconds.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from iacodwa_gym.validation import ConfigError, check_bool, check_number, reject_unknown

_MAX_ROLLOUTS = 100_000  # a window larger than this is a configuration mistake
_SAFETY_REFERENCES = ("body", "centre")
_ADMISSIBILITY = ("whole", "braking")
_POSITIVE = (
    "v_max", "omega_max", "a_v", "a_w", "dec_v", "dec_w", "v_res", "omega_res", "dt",
    "pass_radius",
)  # fmt: skip
_NON_NEGATIVE = ("v_min", "sigma", "tau", "gamma", "epsilon", "safety_distance", "robot_radius")


# --------------------------------------------------------------------------- configuration
@dataclass(frozen=True)
class DWAConfig:
    """Parameters of DWA / IDWA. Defaults are the article's Table 2 (converted to radians).

    Attributes:
        improved: False: traditional evaluation G of Eq. (23); True: IG of Eq. (26) (the
            obstacle term of Eq. (24) and the key-node term of Eq. (25)).
        v_min: minimum linear speed, m/s (>= 0: the AGV drives forward only).
        v_max: maximum linear speed, m/s (Table 2: 1).
        omega_max: maximum turn rate, rad/s; the range is [-omega_max, omega_max]
            (Table 2: 20 deg/s).
        a_v: maximum linear acceleration, m/s^2 (Table 2: 0.2).
        a_w: maximum angular acceleration, rad/s^2 (Table 2: 50 deg/s^2).
        dec_v: maximum linear deceleration (v_b of Eqs. 20-21), m/s^2; None: equal to ``a_v``
            (the article gives none).
        dec_w: maximum angular deceleration, rad/s^2; None: equal to ``a_w``.
        v_res: linear velocity resolution, m/s (Table 2: 0.01).
        omega_res: angular velocity resolution, rad/s (Table 2: 1 deg/s).
        dt: time resolution: control period and rollout step, s (Table 2: 0.1).
        predict_time: forecast period, s (Table 2: 3).
        sigma: weight of the heading term (Table 2: 0.2).
        tau: weight of the velocity term (Table 2: 0.3).
        gamma: weight of the obstacle term (Table 2: 0.2).
        epsilon: weight of the key-node term, IDWA only (Table 2: 0.2).
        safety_distance: R of Eq. (24), metres (Table 2: 0.35).
        robot_radius: radius of the robot's body, metres; clearances are measured from the
            body (centre distance minus radius). 0 treats the AGV as a point, as the article's
            grid simulations do.
        pass_radius: an intermediate key node counts as passed within this distance, metres
            (not in the article; see ``DWAPlanner.step``'s ``next_goal``).
        safety_reference: where the distance of Eq. (24) is measured from: "body" (the body's
            clearance, centre distance minus ``robot_radius``) or "centre" (the robot's centre,
            the article's point robot on a grid, for which R = sqrt(2)/4 L). Admissibility
            (Eq. 21) always uses the body.
        admissibility: Va of Eq. (21). "whole": a rollout is admissible only if the body stays
            clear over the whole forecast period (then dist = v T). "braking": Fox, Burgard
            and Thrun's reading, dist = the free arc before the first contact, admissible when
            the robot can still stop on that arc, even if holding the velocity for the whole
            period would hit something: ``v <= sqrt(2 dist dec_v)`` in continuous time, and
            ``v^2 / (2 dec_v) + v dt / 2 <= dist`` as applied (braking in steps of dt).
            A body that already touches (clearance <= 0) may take arcs that get no closer.
    """

    improved: bool = False
    v_min: float = 0.0
    v_max: float = 1.0
    omega_max: float = math.radians(20.0)
    a_v: float = 0.2
    a_w: float = math.radians(50.0)
    dec_v: float | None = None
    dec_w: float | None = None
    v_res: float = 0.01
    omega_res: float = math.radians(1.0)
    dt: float = 0.1
    predict_time: float = 3.0
    sigma: float = 0.2
    tau: float = 0.3
    gamma: float = 0.2
    epsilon: float = 0.2
    safety_distance: float = 0.35
    robot_radius: float = 0.0
    pass_radius: float = 0.5
    safety_reference: str = "body"
    admissibility: str = "whole"

    def __post_init__(self) -> None:
        if self.dec_v is None:
            object.__setattr__(self, "dec_v", self.a_v)
        if self.dec_w is None:
            object.__setattr__(self, "dec_w", self.a_w)
        me = "DWAConfig"
        check_bool(me, "improved", self.improved, error=ConfigError)
        object.__setattr__(self, "improved", bool(self.improved))
        for name, valid in (
            ("admissibility", _ADMISSIBILITY),
            ("safety_reference", _SAFETY_REFERENCES),
        ):
            reject_unknown(me, [getattr(self, name)], valid, what=name)
        for f in dataclasses.fields(self):
            if f.name in ("improved", "admissibility", "safety_reference"):
                continue
            value = getattr(self, f.name)
            if f.name in _POSITIVE:
                check_number(me, f.name, value, low=0.0, low_open=True, error=ConfigError)
            elif f.name in _NON_NEGATIVE:
                check_number(me, f.name, value, low=0.0, error=ConfigError)
            else:
                check_number(me, f.name, value, error=ConfigError)
            object.__setattr__(self, f.name, float(value))
        if self.v_min >= self.v_max:
            raise ConfigError(f"{me}: v_min ({self.v_min}) must be below v_max ({self.v_max})")
        if self.predict_time < self.dt:
            raise ConfigError(
                f"{me}: predict_time ({self.predict_time} s) must be >= dt ({self.dt} s)"
            )
        if self.sigma + self.tau + self.gamma + (self.epsilon if self.improved else 0.0) <= 0:
            raise ConfigError("DWAConfig: at least one evaluation weight must be > 0")
        n_v = (self.a_v + self.dec_v) * self.dt / self.v_res + 2.0
        n_w = (self.a_w + self.dec_w) * self.dt / self.omega_res + 2.0
        if n_v * n_w > _MAX_ROLLOUTS:
            raise ConfigError(
                f"DWAConfig: the dynamic window would hold about {int(n_v * n_w)} (v, omega)"
                f" pairs (more than {_MAX_ROLLOUTS}); raise v_res or omega_res"
            )

    @property
    def n_steps(self) -> int:
        """Number of rollout steps: forecast period / time resolution, rounded."""
        return max(1, int(round(self.predict_time / self.dt)))

    @classmethod
    def traditional(cls, **overrides: Any) -> DWAConfig:
        """Traditional DWA (Eq. 23) with Table 2 values; keyword overrides as in ``from_dict``."""
        return cls.from_dict({**overrides, "improved": False})

    @classmethod
    def improved_preset(cls, **overrides: Any) -> DWAConfig:
        """Improved DWA (Eq. 26) with Table 2 values; keyword overrides as in ``from_dict``."""
        return cls.from_dict({**overrides, "improved": True})

    @classmethod
    def from_dict(cls, values: Mapping[str, Any]) -> DWAConfig:
        """Build from a mapping (e.g. parsed YAML); an unknown key is an error naming it.

        Raises:
            ConfigError: for an unknown key (the message lists the valid ones) or a bad value.
        """
        reject_unknown("DWAConfig", values, [f.name for f in dataclasses.fields(cls)])
        return cls(**dict(values))

    @classmethod
    def from_robot(cls, robot: Any, **overrides: Any) -> DWAConfig:
        """Limits, time step and radius from a robot preset (``iacodwa_gym.robot.RobotPreset``
        or anything with its attribute names), the rest from Table 2 or ``overrides``.

        Reads ``v_max, omega_max, lin_acc, lin_dec, ang_acc, ang_dec, dt, radius`` and
        ``v_min`` (raised to 0: this DWA drives forward only, as the article's).
        """
        names = ("v_max", "omega_max", "lin_acc", "lin_dec", "ang_acc", "ang_dec", "dt", "radius")
        missing = [n for n in names if not hasattr(robot, n)]
        if missing:
            raise ConfigError(f"DWAConfig.from_robot: robot lacks attribute(s) {missing}")
        values = {
            "v_min": max(0.0, float(getattr(robot, "v_min", 0.0))),
            "v_max": robot.v_max,
            "omega_max": robot.omega_max,
            "a_v": robot.lin_acc,
            "dec_v": robot.lin_dec,
            "a_w": robot.ang_acc,
            "dec_w": robot.ang_dec,
            "dt": robot.dt,
            "robot_radius": robot.radius,
        }
        return cls.from_dict({**values, **overrides})

    def replace(self, **changes: Any) -> DWAConfig:
        """A copy with some fields changed (validated, unknown keys rejected)."""
        return self.from_dict({**dataclasses.asdict(self), **changes})


# The presets are reachable as DWAConfig.traditional() and DWAConfig.improved(); the class
# attribute ``improved`` is the dataclass field's default, so the preset is attached as a
# descriptor that works on the class and gives the field's value on instances.
class _ImprovedPreset:
    """``DWAConfig.improved()`` on the class; the ``improved`` field's value on instances."""

    def __get__(self, obj: DWAConfig | None, owner: type) -> Any:
        if obj is None:
            return owner.improved_preset
        return obj.__dict__["improved"]


# Non-data descriptor: an instance's own ``improved`` (set by __init__) takes precedence.
DWAConfig.improved = _ImprovedPreset()  # type: ignore[assignment]
