"""Dynamic window approach: the traditional DWA (Section 4.1) and the improved IDWA (Section 4.2).

Equation numbers refer to Xiao et al., "Multiobjective path optimization of an indoor AGV based
on an improved ACO-DWA", MBE 19(12), 2022. Choices where the article is open are marked
"choice:" here and listed with their reasons in ``docs/DWA.md``.

The algorithm is a handful of pure functions that read like the equations:

* :func:`motion` -- the unicycle model of Eq. (18);
* :func:`dynamic_window` and :func:`sample_window` -- Vm and Vd of Eqs. (19)-(20), sampled at
  the configured resolutions;
* :func:`rollout` -- every (v, omega) pair simulated over the forecast period at once;
* :func:`clearance_from_grid`, :func:`clearance_from_scan` -- distance from the robot's body to
  the nearest obstacle, from a map's signed distance field or from lidar hit points;
* :func:`admissible` -- Va of Eq. (21), and so the window Vz of Eq. (22);
* :func:`heading_term`, :func:`velocity_term`, :func:`obstacle_term`,
  :func:`improved_obstacle_term`, :func:`key_node_term` -- the terms of Eqs. (23)-(26);
* :func:`normalise`, :func:`evaluate` -- the normalisation delta and the weighted sum.

:class:`DWAPlanner` chains them into one control step; :func:`simulate` closes the loop with
the same motion model (no physics engine), for tests and quick experiments.

Units: metres, radians, seconds. A pose is (x, y, theta) in the world frame of ``maps.py``;
a velocity is (v, omega).
"""

from __future__ import annotations

import dataclasses
import enum
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numba import njit
from scipy.spatial import cKDTree

from iacodwa_gym.maps import OccupancyGrid
from iacodwa_gym.validation import check_bool, check_number

__all__ = [
    "ClosedLoopResult",
    "DWAConfig",
    "DWADecision",
    "DWAPlanner",
    "DWAStatus",
    "admissible",
    "clearance_from_grid",
    "clearance_from_scan",
    "dynamic_window",
    "evaluate",
    "heading_term",
    "improved_obstacle_term",
    "key_node_term",
    "motion",
    "normalise",
    "obstacle_term",
    "rollout",
    "sample_window",
    "scan_to_world",
    "simulate",
    "velocity_term",
]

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
        check_bool(me, "improved", self.improved)
        object.__setattr__(self, "improved", bool(self.improved))
        for name, valid in (
            ("admissibility", _ADMISSIBILITY),
            ("safety_reference", _SAFETY_REFERENCES),
        ):
            if getattr(self, name) not in valid:
                raise ValueError(
                    f"{me}: {name} must be one of {valid}, got {getattr(self, name)!r}"
                )
        for f in dataclasses.fields(self):
            if f.name in ("improved", "admissibility", "safety_reference"):
                continue
            value = getattr(self, f.name)
            if f.name in _POSITIVE:
                check_number(me, f.name, value, low=0.0, low_open=True)
            elif f.name in _NON_NEGATIVE:
                check_number(me, f.name, value, low=0.0)
            else:
                check_number(me, f.name, value)
            object.__setattr__(self, f.name, float(value))
        if self.v_min >= self.v_max:
            raise ValueError(f"{me}: v_min ({self.v_min}) must be below v_max ({self.v_max})")
        if self.predict_time < self.dt:
            raise ValueError(
                f"{me}: predict_time ({self.predict_time} s) must be >= dt ({self.dt} s)"
            )
        if self.sigma + self.tau + self.gamma + (self.epsilon if self.improved else 0.0) <= 0:
            raise ValueError("DWAConfig: at least one evaluation weight must be > 0")
        n_v = (self.a_v + self.dec_v) * self.dt / self.v_res + 2.0
        n_w = (self.a_w + self.dec_w) * self.dt / self.omega_res + 2.0
        if n_v * n_w > _MAX_ROLLOUTS:
            raise ValueError(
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
            ValueError: for an unknown key (the message lists the valid ones) or a bad value.
        """
        valid = [f.name for f in dataclasses.fields(cls)]
        unknown = sorted(set(values) - set(valid))
        if unknown:
            raise ValueError(f"DWAConfig: unknown key(s) {unknown}; valid keys are {valid}")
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
            raise ValueError(f"DWAConfig.from_robot: robot lacks attribute(s) {missing}")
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


# --------------------------------------------------------------------------- motion, window
def motion(pose: Any, v: Any, omega: Any, dt: float) -> np.ndarray:
    """One step of the AGV motion model, Eq. (18) (straight line over ``dt``, then turn).

    Args:
        pose: (..., 3) poses (x, y, theta).
        v: linear speeds, m/s, broadcastable to ``pose[..., 0]``.
        omega: turn rates, rad/s, broadcastable likewise.
        dt: time step, s.

    Returns:
        The poses after ``dt``, shape (..., 3); theta is not wrapped.
    """
    p = np.asarray(pose, dtype=float)
    v = np.asarray(v, dtype=float)
    omega = np.asarray(omega, dtype=float)
    x = p[..., 0] + v * dt * np.cos(p[..., 2])
    y = p[..., 1] + v * dt * np.sin(p[..., 2])
    theta = p[..., 2] + omega * dt
    return np.stack(np.broadcast_arrays(x, y, theta), axis=-1)


def dynamic_window(velocity: Any, config: DWAConfig) -> tuple[float, float, float, float]:
    """Vm intersected with Vd, Eqs. (19)-(20): ``(v_lo, v_hi, omega_lo, omega_hi)``.

    ``v_c - dec_v dt <= v <= v_c + a_v dt`` within ``[v_min, v_max]``, and likewise for omega
    within ``[-omega_max, omega_max]``. Choice: if the current velocity lies so far outside Vm
    that the intersection is empty, the window collapses onto the nearest limit (as
    ``iacodwa_gym.robot.velocity_window`` does).
    """
    vc, wc = _as_velocity(velocity)
    dt = config.dt
    v_lo = min(max(vc - config.dec_v * dt, config.v_min), config.v_max)
    v_hi = max(min(vc + config.a_v * dt, config.v_max), config.v_min)
    w_lo = min(max(wc - config.dec_w * dt, -config.omega_max), config.omega_max)
    w_hi = max(min(wc + config.a_w * dt, config.omega_max), -config.omega_max)
    return v_lo, v_hi, w_lo, w_hi


def sample_window(window: tuple[float, float, float, float], config: DWAConfig) -> np.ndarray:
    """All (v, omega) pairs of a window, shape (N, 2), v-major.

    Each axis is sampled evenly from its low to its high end, both included, at a spacing no
    coarser than the configured resolution (at the paper's resolutions: ``v_c +- 0.02 m/s`` in
    0.01 steps and ``omega_c +- 5 deg/s`` in 1 deg/s steps, 5 x 11 pairs).
    """
    v = _axis(window[0], window[1], config.v_res)
    w = _axis(window[2], window[3], config.omega_res)
    vv, ww = np.meshgrid(v, w, indexing="ij")
    return np.stack([vv.ravel(), ww.ravel()], axis=-1)


def _axis(lo: float, hi: float, res: float) -> np.ndarray:
    n = int(math.ceil((hi - lo) / res - 1e-9)) + 1
    return np.linspace(lo, hi, max(n, 1)) if hi > lo else np.array([lo])


def rollout(pose: Any, samples: np.ndarray, dt: float, n_steps: int) -> np.ndarray:
    """Simulate every (v, omega) pair at once with Eq. (18), held for ``n_steps`` steps.

    Args:
        pose: current pose (x, y, theta).
        samples: (N, 2) velocity pairs.
        dt: time step, s.
        n_steps: number of steps (forecast period / dt).

    Returns:
        (N, n_steps + 1, 3) trajectories; index 0 is the current pose.
    """
    x0, y0, th0 = (float(c) for c in np.asarray(pose, dtype=float))
    s = np.ascontiguousarray(samples, dtype=float)
    out = np.empty((s.shape[0], n_steps + 1, 3))
    _rollout_into(x0, y0, th0, s, float(dt), out)
    return out


@njit(cache=True)
def _rollout_into(
    x0: float, y0: float, th0: float, samples: np.ndarray, dt: float, out: np.ndarray
) -> None:
    # Position k+1 uses the heading after k steps (Eq. 18 moves first, then turns).
    for i in range(samples.shape[0]):
        step = samples[i, 0] * dt
        turn = samples[i, 1] * dt
        x, y = x0, y0
        out[i, 0, 0] = x
        out[i, 0, 1] = y
        out[i, 0, 2] = th0
        for k in range(1, out.shape[1]):
            th = th0 + turn * (k - 1)
            x += step * math.cos(th)
            y += step * math.sin(th)
            out[i, k, 0] = x
            out[i, k, 1] = y
            out[i, k, 2] = th0 + turn * k


# --------------------------------------------------------------------------- clearance
def clearance_from_grid(grid: OccupancyGrid, points: Any, robot_radius: float = 0.0) -> np.ndarray:
    """Distance from the robot's body to the nearest obstacle of a map, metres.

    Looks ``points`` (..., 2) up in the grid's signed distance field (bilinear) and subtracts
    the robot radius; <= 0 means the body touches or overlaps an obstacle (or the map's edge).
    """
    return grid.distance_field(points) - robot_radius


def clearance_from_scan(scan_points: Any, points: Any, robot_radius: float = 0.0) -> np.ndarray:
    """Distance from the robot's body to the nearest lidar hit point, metres.

    Args:
        scan_points: (M, 2) hit points in the world frame, metres (see :func:`scan_to_world`).
        points: (..., 2) query positions.
        robot_radius: body radius, metres.

    Returns:
        Centre distance to the nearest hit point minus the radius, shape ``points.shape[:-1]``;
        ``inf`` everywhere when the scan holds no point.
    """
    q = np.asarray(points, dtype=float)
    hits = _as_scan(scan_points)
    if hits.shape[0] == 0:
        return np.full(q.shape[:-1], np.inf)
    flat = np.ascontiguousarray(q.reshape(-1, 2))
    if hits.shape[0] > _BRUTE_FORCE_MAX:
        d, _ = cKDTree(hits).query(flat, k=1)
    else:
        d = _nearest_distance(flat, np.ascontiguousarray(hits))
    return d.reshape(q.shape[:-1]) - robot_radius


_BRUTE_FORCE_MAX = 2048  # hit points; a k-d tree beyond that


@njit(cache=True)
def _nearest_distance(q: np.ndarray, hits: np.ndarray) -> np.ndarray:
    """Distance from each query point to its nearest hit point (brute force, compiled)."""
    out = np.empty(q.shape[0])
    for i in range(q.shape[0]):
        qx = q[i, 0]
        qy = q[i, 1]
        best = np.inf
        for j in range(hits.shape[0]):
            dx = hits[j, 0] - qx
            dy = hits[j, 1] - qy
            d2 = dx * dx + dy * dy
            if d2 < best:
                best = d2
        out[i] = math.sqrt(best)
    return out


def scan_to_world(points_robot: Any, pose: Any) -> np.ndarray:
    """Hit points from the robot frame (x forward, y left) to the world frame, (M, 2)."""
    p = _as_scan(points_robot)
    x, y, th = _as_pose(pose)
    c, s = math.cos(th), math.sin(th)
    return np.stack([x + c * p[:, 0] - s * p[:, 1], y + s * p[:, 0] + c * p[:, 1]], axis=-1)


# --------------------------------------------------------------------------- Va, Eq. (21)
def admissible(
    samples: np.ndarray, trajectory_clearance: np.ndarray, config: DWAConfig
) -> np.ndarray:
    """Va of Eq. (21): which rollouts are safe; Vz (Eq. 22) = the sampled window masked by it.

    A rollout is admissible when the body stays clear of every obstacle over the whole forecast
    period and ``v <= sqrt(2 dist(v, omega) dec_v)``.

    Choice: ``dist(v, omega)`` is the free travel along the rollout (Fox, Burgard and Thrun
    1997): the arc length before the first contact. A rollout with a contact is inadmissible,
    so for the others ``dist = v * predict_time`` and the condition reads
    ``v <= 2 dec_v predict_time`` -- the robot can always stop within the stretch it checked.
    The omega part of Eq. (21) compares a turn rate with a distance and is not applied: turning
    in place cannot bring a round body closer to an obstacle.

    Clearances are sampled once per step; between two samples ``c_k``, ``c_{k+1}`` a step of
    length ``v dt`` is clear when ``c_k + c_{k+1} > v dt`` (clearance is 1-Lipschitz), so no
    obstacle corner can slip between samples.

    Args:
        samples: (N, 2) (v, omega) pairs.
        trajectory_clearance: (N, K+1) body clearance at each rollout pose, index 0 = now.
        config: limits and time step.

    Returns:
        (N,) boolean mask.
    """
    c = np.asarray(trajectory_clearance, dtype=float)
    v = np.asarray(samples, dtype=float)[:, 0]
    step_len = np.abs(v) * config.dt
    ok = (c[:, 1:] > 0.0) & ((c[:, :-1] + c[:, 1:]) > step_len[:, None])
    if config.admissibility == "whole":
        free = (c[:, 0] > 0.0) & ok.all(axis=1)
        dist = np.abs(v) * config.dt * (c.shape[1] - 1)
        return free & (v <= np.sqrt(2.0 * dist * config.dec_v) + 1e-12)
    # "braking": dist = the free arc before the first contact (all steps when none).
    # Already touching (clearance <= 0 now, e.g. inside the margin the caller added to the
    # radius): "free" means getting no closer than now, so the robot can back off or turn
    # instead of freezing.
    touching = c[:, :1] <= 0.0
    ok = np.where(touching, c[:, 1:] >= c[:, :1] - 1e-9, ok)
    steps_free = np.where(ok.all(axis=1), ok.shape[1], np.argmin(ok, axis=1))
    dist = np.abs(v) * config.dt * steps_free
    # Stopping in steps of dt: the robot covers v dt before braking starts and brakes by
    # dec_v dt a step, v^2 / (2 dec_v) + v dt / 2 in all; v is the largest speed within dist.
    h = 0.5 * config.dec_v * config.dt
    return v <= -h + np.sqrt(h * h + 2.0 * dist * config.dec_v) + 1e-12


# --------------------------------------------------------------------------- terms
def heading_term(
    trajectories: np.ndarray,
    goal: Any,
    next_goal: Any | None = None,
    pass_radius: float = 0.5,
) -> np.ndarray:
    """heading = pi - theta (Eqs. 23 and 26, "|180 deg - theta|" in radians), per rollout.

    Choice: theta is the absolute angle, wrapped to [0, pi], between the robot's heading at the
    end of the rollout and the direction from that end point to ``goal``; so heading lies in
    [0, pi] and is pi when the robot will face the goal. A rollout ending on the goal scores pi.
    With ``next_goal``, rollouts passing within ``pass_radius`` of ``goal`` aim at
    ``next_goal`` instead (see :meth:`DWAPlanner.step`).

    Args:
        trajectories: (N, K+1, 3) rollouts.
        goal: (x, y) aimed at: the goal (Eq. 23) or the next key node (Eq. 26).
        next_goal: optional key node after ``goal``.
        pass_radius: metres.
    """
    aim, _ = _aims(trajectories, _as_point(goal, "goal"), _opt_point(next_goal), pass_radius)
    end = trajectories[:, -1, :]
    dx = aim[:, 0] - end[:, 0]
    dy = aim[:, 1] - end[:, 1]
    err = np.abs(_wrap(np.arctan2(dy, dx) - end[:, 2]))
    err = np.where(np.hypot(dx, dy) < 1e-9, 0.0, err)
    return math.pi - err


def velocity_term(samples: np.ndarray) -> np.ndarray:
    """vel(v, omega) of Eq. (23): the linear speed of each pair, m/s."""
    return np.asarray(samples, dtype=float)[:, 0].copy()


def obstacle_term(end_clearance: np.ndarray) -> np.ndarray:
    """odist(v, omega) of Eq. (23): body clearance at the rollout's end point, metres, uncapped.

    Every obstacle counts however far it is, so rollouts far from all obstacles score highest
    (the detours of the article's Figure 3).
    """
    return np.asarray(end_clearance, dtype=float).copy()


def improved_obstacle_term(end_clearance: np.ndarray, safety_distance: float) -> np.ndarray:
    """Iodist(v, omega) of Eq. (24) with safety distance R, metres.

    0 when the end point's clearance is <= R, the clearance itself when R < clearance <= 2R
    (the article prints "R < dist > 2R"), and 2R beyond: obstacles further than 2R do not count.
    """
    d = np.asarray(end_clearance, dtype=float)
    r = float(safety_distance)
    return np.where(d <= r, 0.0, np.minimum(d, 2.0 * r))


def key_node_term(
    trajectories: np.ndarray,
    key_node: Any,
    n_key_nodes: int,
    next_key_node: Any | None = None,
    pass_radius: float = 0.5,
) -> np.ndarray:
    """sgdist(v, omega) of Eq. (25), metres.

    ``dist(S, E) - dist(p, kp_i)`` when the global path has n >= 3 key nodes, else
    ``dist(S, E)``.

    Choice: S is the AGV's current position ("the current starting point of the AGV",
    Section 5, Step 4) and E = ``kp_i`` the key node it is heading for (the sub-goal); p is the
    rollout's end point. The term is then the progress the rollout makes towards the key node
    (negative when it moves away). With n < 3 it is the same for every rollout and so cannot
    change the choice.

    With ``next_key_node``, distances are "to go along the key-node path": from a point that
    has not passed ``key_node`` (within ``pass_radius``) it is the distance to ``key_node``
    plus ``|key_node - next_key_node|``; from a rollout that passed it, the distance to
    ``next_key_node``.

    Args:
        trajectories: (N, K+1, 3) rollouts; index 0 is the current pose.
        key_node: (x, y) of the key node being tracked.
        n_key_nodes: number of key nodes of the global path (start and goal included).
        next_key_node: optional key node after ``key_node``.
        pass_radius: metres.
    """
    kp = _as_point(key_node, "key_node")
    nxt = _opt_point(next_key_node)
    start = trajectories[0, 0, :2]
    d_se = float(np.hypot(*(kp - start)))
    if nxt is not None:
        d_se += float(np.hypot(*(nxt - kp)))
    if n_key_nodes < 3:
        return np.full(trajectories.shape[0], d_se)
    aim, extra = _aims(trajectories, kp, nxt, pass_radius)
    end = trajectories[:, -1, :2]
    return d_se - (np.hypot(end[:, 0] - aim[:, 0], end[:, 1] - aim[:, 1]) + extra)


def normalise(term: np.ndarray, mask: np.ndarray | None = None) -> np.ndarray:
    """The normalisation delta of Eqs. (23)/(26): each term divided by its sum over the window.

    Choice: ``x_i / sum_j |x_j|`` over the admissible rollouts: each term normalised over the
    window (Fox, Burgard and Thrun 1997) in the form of the widely copied MATLAB DWA sample,
    whose parameter values are those of Table 2; ``|.|`` keeps the order
    for a term that can be negative (sgdist). A term that is zero (or not finite) on every
    admissible rollout contributes 0. Inadmissible entries are 0. Non-finite values (a scan
    with nothing in range) count as the largest finite value.
    """
    x = np.asarray(term, dtype=float)
    m = np.ones(x.shape, dtype=bool) if mask is None else np.asarray(mask, dtype=bool)
    out = np.zeros_like(x)
    if not m.any():
        return out
    sel = x[m]
    finite = np.isfinite(sel)
    if not finite.all():
        cap = sel[finite].max() if finite.any() else 1.0
        sel = np.where(finite, sel, cap)
    total = np.abs(sel).sum()
    if total > 0 and math.isfinite(total):
        out[m] = sel / total
    return out


@dataclass(frozen=True)
class Terms:
    """Raw evaluation terms of every rollout of one step, each shape (N,)."""

    heading: np.ndarray
    velocity: np.ndarray
    obstacle: np.ndarray
    key_node: np.ndarray


def evaluate(terms: Terms, mask: np.ndarray, config: DWAConfig) -> np.ndarray:
    """G of Eq. (23) (traditional) or IG of Eq. (26) (improved) for every rollout.

    Returns:
        (N,) scores; ``-inf`` where inadmissible.
    """
    score = (
        config.sigma * normalise(terms.heading, mask)
        + config.tau * normalise(terms.velocity, mask)
        + config.gamma * normalise(terms.obstacle, mask)
    )
    if config.improved and config.epsilon > 0:
        score = score + config.epsilon * normalise(terms.key_node, mask)
    return np.where(mask, score, -np.inf)


# --------------------------------------------------------------------------- planner
class DWAStatus(str, enum.Enum):
    """Outcome of one control step."""

    OK = "ok"
    NO_ADMISSIBLE = "no admissible velocity"  # fallback command; re-plan advised


@dataclass(frozen=True)
class DWADecision:
    """The command of one control step and what it was chosen from.

    Attributes:
        v: commanded linear speed, m/s.
        omega: commanded turn rate, rad/s.
        status: ``OK``, or ``NO_ADMISSIBLE`` when no rollout was safe: then the command brakes
            as hard as the window allows along the current arc and, once stopped, turns in
            place towards the goal; the caller should re-plan.
        trajectory_best: (K+1, 3) predicted trajectory of the command.
        admissible_count: number of admissible (v, omega) pairs.
        samples: (N, 2) all sampled pairs of the window.
        admissible: (N,) mask.
        scores: (N,) evaluation G or IG (``-inf`` where inadmissible).
        terms: raw terms (heading rad, velocity m/s, obstacle m, key node m), each (N,).
        best_index: index of the chosen pair in ``samples`` (-1 for the fallback).
        trajectories: (N, K+1, 3) all rollouts.
    """

    v: float
    omega: float
    status: DWAStatus
    trajectory_best: np.ndarray
    admissible_count: int
    samples: np.ndarray
    admissible: np.ndarray
    scores: np.ndarray
    terms: Terms
    best_index: int
    trajectories: np.ndarray = field(repr=False)

    @property
    def ok(self) -> bool:
        return self.status is DWAStatus.OK

    @property
    def command(self) -> tuple[float, float]:
        """(v, omega)."""
        return (self.v, self.omega)


class DWAPlanner:
    """One DWA / IDWA control step per call.

    Args:
        config: parameters (``DWAConfig.traditional()`` or ``DWAConfig.improved()``).
        grid: the map whose obstacles count (its signed distance field is built once and
            cached by the grid). May be None when every step passes ``scan_points``.

    Raises:
        TypeError: if ``config`` or ``grid`` has the wrong type.
    """

    def __init__(self, config: DWAConfig | None = None, grid: OccupancyGrid | None = None):
        if config is None:
            config = DWAConfig()
        if not isinstance(config, DWAConfig):
            raise TypeError(f"DWAPlanner: config must be a DWAConfig, got {type(config).__name__}")
        if grid is not None and not isinstance(grid, OccupancyGrid):
            raise TypeError(f"DWAPlanner: grid must be an OccupancyGrid, got {type(grid).__name__}")
        self.config = config
        self.grid = grid
        if grid is not None:
            grid.distance_field  # noqa: B018  (build the cached field now, not in the first step)

    def step(
        self,
        pose: Any,
        velocity: Any,
        goal: Any,
        scan_points: Any | None = None,
        next_goal: Any | None = None,
        route: Any | None = None,
        eval_time: float | None = None,
        v_limit: float | None = None,
    ) -> DWADecision:
        """Choose (v, omega) for the next ``dt``.

        Args:
            pose: current (x, y, theta), metres and radians.
            velocity: current (v, omega), m/s and rad/s.
            goal: the point the heading term aims at: the final goal for DWA, the key node
                being tracked for IDWA (Eq. 26: "the next key node"); also ``kp_i`` of Eq. (25).
            scan_points: (M, 2) lidar hit points in the world frame, metres. When given,
                obstacles come from the scan instead of the map.
            next_goal: the key node after ``goal`` (None when ``goal`` is the last). A rollout
                that passes within ``config.pass_radius`` of ``goal`` is scored against
                ``next_goal`` (heading, and distance to go along the key-node path), so the
                robot sweeps through intermediate key nodes instead of circling them.
            route: (K, 2) key nodes of the global path, start and goal included; only its
                length is used (n of Eq. 25). None: no global path (n = 2), so the key-node
                term is constant.
            eval_time: seconds into the rollouts at which the evaluation terms (heading,
                obstacle distance, sgdist) are read, instead of the end of the forecast period
                (None: the end). Rounded to whole steps of ``dt``, at least one, at most the
                forecast period. Admissibility (Eq. 21) still covers the whole period.
            v_limit: an upper speed limit for this step, m/s (None: none). It lowers the top
                of the window of Eq. (20) (never below what braking allows), e.g. to slow
                down before a sharp turn.

        Returns:
            The decision; ``status`` says whether any velocity was admissible.

        Raises:
            ValueError: for malformed pose, velocity, goal, scan or route, or when neither a
                grid nor scan points are available.
        """
        cfg = self.config
        pose_a = np.array(_as_pose(pose))
        vel = _as_velocity(velocity)
        g = _as_point(goal, "goal")
        ng = None if next_goal is None else _as_point(next_goal, "next_goal")
        n_kn = 2 if route is None else _as_route(route).shape[0]
        if scan_points is None and self.grid is None:
            raise ValueError(
                "DWAPlanner.step: no obstacles: give the planner a grid or pass scan_points"
            )

        n_steps = cfg.n_steps
        k_eval = n_steps
        if eval_time is not None:
            if not (math.isfinite(eval_time) and eval_time > 0):
                raise ValueError(f"eval_time must be a positive number, got {eval_time!r}")
            k_eval = min(n_steps, max(1, int(round(eval_time / cfg.dt))))
        window = dynamic_window(vel, cfg)
        if v_limit is not None:
            if not (math.isfinite(v_limit) and v_limit >= 0):
                raise ValueError(f"v_limit must be a number >= 0, got {v_limit!r}")
            window = (window[0], max(window[0], min(window[1], v_limit)), window[2], window[3])
        samples = sample_window(window, cfg)
        traj = rollout(pose_a, samples, cfg.dt, n_steps)
        if scan_points is not None:
            clear = clearance_from_scan(_as_scan(scan_points), traj[:, :, :2], cfg.robot_radius)
        else:
            clear = clearance_from_grid(self.grid, traj[:, :, :2], cfg.robot_radius)
        mask = admissible(samples, clear, cfg)

        ev = traj if k_eval == n_steps else traj[:, : k_eval + 1]
        heading = heading_term(ev, g, ng, cfg.pass_radius)
        end_c = clear[:, k_eval]
        if cfg.improved:
            if cfg.safety_reference == "centre":
                end_c = end_c + cfg.robot_radius
            obstacle = improved_obstacle_term(end_c, cfg.safety_distance)
            key = key_node_term(ev, g, n_kn, ng, cfg.pass_radius)
        else:
            obstacle = obstacle_term(end_c)
            key = np.zeros(samples.shape[0])
        terms = Terms(heading, velocity_term(samples), obstacle, key)
        scores = evaluate(terms, mask, cfg)
        count = int(mask.sum())
        if count:
            best = int(np.argmax(scores))
            return DWADecision(
                float(samples[best, 0]),
                float(samples[best, 1]),
                DWAStatus.OK,
                traj[best].copy(),
                count,
                samples,
                mask,
                scores,
                terms,
                best,
                traj,
            )
        v_cmd, w_cmd = _fallback(pose_a, vel, g, cfg)
        fb = rollout(pose_a, np.array([[v_cmd, w_cmd]]), cfg.dt, n_steps)[0]
        return DWADecision(
            v_cmd, w_cmd, DWAStatus.NO_ADMISSIBLE, fb, 0, samples, mask, scores, terms, -1, traj
        )


def _aims(
    traj: np.ndarray, goal: np.ndarray, next_goal: np.ndarray | None, radius: float
) -> tuple[np.ndarray, np.ndarray]:
    """Per-rollout target, and the route distance still to add from that target onwards.

    Without ``next_goal`` every rollout aims at ``goal``. With it, rollouts that pass within
    ``radius`` of ``goal`` aim at ``next_goal``; the others aim at ``goal`` and carry the
    extra ``|goal - next_goal|`` so that distances to go along the route stay comparable.
    """
    n = traj.shape[0]
    aim = np.broadcast_to(goal, (n, 2)).copy()
    extra = np.zeros(n)
    if next_goal is None:
        return aim, extra
    extra[:] = float(np.hypot(*(next_goal - goal)))
    d = np.hypot(traj[:, :, 0] - goal[0], traj[:, :, 1] - goal[1]).min(axis=1)
    passed = d <= radius
    aim[passed] = next_goal
    extra[passed] = 0.0
    return aim, extra


def _fallback(
    pose: np.ndarray, vel: tuple[float, float], goal: np.ndarray, cfg: DWAConfig
) -> tuple[float, float]:
    """Brake as hard as the window allows, along the current arc; once stopped, turn in place
    towards the goal.

    Keeping the curvature omega / v while braking keeps the robot on the arc that the last
    admissible step checked free for ``v * predict_time`` -- at least the braking distance
    ``v^2 / (2 dec_v)`` when ``v <= 2 dec_v predict_time`` (Eq. 21).
    """
    v_c, w_c = vel
    v_lo, _, w_lo, w_hi = dynamic_window(vel, cfg)
    if v_c > 1e-9 and v_lo > 0.0:
        w_des = w_c * v_lo / v_c
    else:
        err = float(_wrap(math.atan2(goal[1] - pose[1], goal[0] - pose[0]) - pose[2]))
        w_des = float(np.clip(err / cfg.dt, -cfg.omega_max, cfg.omega_max))
    return float(v_lo), float(np.clip(w_des, w_lo, w_hi))


# --------------------------------------------------------------------------- closed loop
@dataclass(frozen=True)
class ClosedLoopResult:
    """Outcome of :func:`simulate`.

    Attributes:
        reached: the robot's centre came within ``goal_tolerance`` of the final goal.
        collided: the body touched an obstacle (clearance <= 0 on the map).
        poses: (T+1, 3) poses, the start first.
        velocities: (T, 2) commands applied.
        time_s: simulated time, s.
        path_length: length of the driven path, metres.
        fallback_steps: steps where no velocity was admissible.
        key_node_index: index in the route of the last key node aimed at.
    """

    reached: bool
    collided: bool
    poses: np.ndarray
    velocities: np.ndarray
    time_s: float
    path_length: float
    fallback_steps: int
    key_node_index: int


def simulate(
    planner: DWAPlanner,
    start: Any,
    goal: Any,
    key_nodes: Any | None = None,
    max_time: float = 120.0,
    goal_tolerance: float = 0.05,
    switch_radius: float | None = None,
    initial_velocity: Any = (0.0, 0.0),
) -> ClosedLoopResult:
    """Drive a unicycle with the planner's own motion model (Eq. 18) until it reaches the goal.

    The velocity command of each step is applied exactly (it lies in the dynamic window); the
    map of ``planner.grid`` is the world. With ``key_nodes`` (start ... goal), the robot aims
    at one key node after the other; it moves on to the next once within ``switch_radius``
    (default: ``config.pass_radius``), and the IDWA gets n of Eq. (25).

    Args:
        planner: a planner with a grid.
        start: start pose (x, y, theta).
        goal: final goal (x, y).
        key_nodes: optional (K, 2) key nodes, start and goal included.
        max_time: time budget, s; the run stops (not reached) when it is spent.
        goal_tolerance: arrival radius around the final goal, metres (Section 6.2: 0.05).
        switch_radius: arrival radius around intermediate key nodes, metres.
        initial_velocity: (v, omega) at the start.

    Returns:
        The closed-loop result; never raises for "not reached".
    """
    if planner.grid is None:
        raise ValueError("simulate: the planner needs a grid (the simulated world)")
    cfg = planner.config
    pose = np.array(_as_pose(start))
    g = _as_point(goal, "goal")
    route = None if key_nodes is None else _as_route(key_nodes, "key_nodes")
    targets = [g] if route is None else [np.asarray(p) for p in route[1:]]
    if route is not None and np.hypot(*(targets[-1] - g)) > 1e-9:
        raise ValueError("simulate: the last key node must be the goal")
    radius = cfg.pass_radius if switch_radius is None else float(switch_radius)
    vel = _as_velocity(initial_velocity)
    poses = [pose.copy()]
    cmds: list[tuple[float, float]] = []
    idx = 0
    fallbacks = 0
    reached = collided = False
    n_max = int(math.ceil(max_time / cfg.dt))
    for _ in range(n_max):
        while idx < len(targets) - 1 and np.hypot(*(pose[:2] - targets[idx])) <= radius:
            idx += 1
        nxt = targets[idx + 1] if idx + 1 < len(targets) else None
        dec = planner.step(pose, vel, targets[idx], next_goal=nxt, route=route)
        fallbacks += not dec.ok
        vel = dec.command
        new = motion(pose, vel[0], vel[1], cfg.dt)
        new[2] = float(_wrap(new[2]))
        cmds.append(vel)
        if (
            _segment_point_distance(pose[:2], new[:2], g) <= goal_tolerance
            and idx == len(targets) - 1
        ):
            reached = True
        pose = new
        poses.append(pose.copy())
        if reached:
            break
        if clearance_from_grid(planner.grid, pose[None, :2], cfg.robot_radius)[0] <= 0:
            collided = True
            break
    p = np.array(poses)
    length = float(np.hypot(*np.diff(p[:, :2], axis=0).T).sum()) if len(p) > 1 else 0.0
    return ClosedLoopResult(
        reached,
        collided,
        p,
        np.array(cmds, dtype=float).reshape(-1, 2),
        len(cmds) * cfg.dt,
        length,
        fallbacks,
        idx + (route is not None),
    )


def _segment_point_distance(a: np.ndarray, b: np.ndarray, p: np.ndarray) -> float:
    ab = b - a
    den = float(ab @ ab)
    t = 0.0 if den == 0 else float(np.clip((p - a) @ ab / den, 0.0, 1.0))
    return float(np.hypot(*(a + t * ab - p)))


# --------------------------------------------------------------------------- input checks
def _wrap(a: Any) -> Any:
    return (np.asarray(a) + math.pi) % (2.0 * math.pi) - math.pi


def _floats(value: Any, what: str, expect: str) -> np.ndarray:
    try:
        return np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{what} must be {expect}, got {value!r}") from None


def _as_pose(pose: Any) -> tuple[float, float, float]:
    expect = "three finite numbers (x, y, theta)"
    p = _floats(pose, "pose", expect)
    if p.shape != (3,) or not np.isfinite(p).all():
        raise ValueError(f"pose must be {expect}, got {pose!r}")
    return float(p[0]), float(p[1]), float(p[2])


def _as_velocity(velocity: Any) -> tuple[float, float]:
    expect = "two finite numbers (v, omega)"
    p = _floats(velocity, "velocity", expect)
    if p.shape != (2,) or not np.isfinite(p).all():
        raise ValueError(f"velocity must be {expect}, got {velocity!r}")
    return float(p[0]), float(p[1])


def _as_point(point: Any, what: str) -> np.ndarray:
    expect = "two finite numbers (x, y)"
    p = _floats(point, what, expect)
    if p.shape != (2,) or not np.isfinite(p).all():
        raise ValueError(f"{what} must be {expect}, got {point!r}")
    return p


def _opt_point(point: Any | None) -> np.ndarray | None:
    return None if point is None else _as_point(point, "next_goal")


def _as_scan(points: Any) -> np.ndarray:
    p = _floats(points, "scan_points", "an (M, 2) array of hit points")
    if p.size == 0:
        return np.zeros((0, 2))
    if p.ndim != 2 or p.shape[1] != 2 or not np.isfinite(p).all():
        raise ValueError(
            f"scan_points must be an (M, 2) array of finite hit points, got shape {p.shape}"
        )
    return p


def _as_route(route: Any, what: str = "route") -> np.ndarray:
    p = _floats(route, what, "a (K, 2) array of key nodes")
    if p.ndim != 2 or p.shape[1] != 2 or p.shape[0] < 2 or not np.isfinite(p).all():
        raise ValueError(
            f"{what} must be a (K, 2) array of K >= 2 finite points, got shape {p.shape}"
        )
    return p
