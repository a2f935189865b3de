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
* moving obstacles (``DWAPlanner.step(..., movers=)``): rollouts scored against movers
  predicted at constant velocity (:mod:`planners.moving`; not in the article).

:class:`DWAPlanner` chains them into one control step; ``iacodwa_bench.closed_loop.simulate``
closes the loop with the same motion model (no physics engine), for tests and quick
experiments.

The parameters are :class:`~planners.dwa_config.DWAConfig`, the input checks and the
clearances are in :mod:`planners.dwa_geometry` (both importable from here too).

Units: metres, radians, seconds. A pose is (x, y, theta) in the world frame of ``maps.py``;
a velocity is (v, omega).
"""

from __future__ import annotations

import dataclasses
import enum
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numba import njit

from iacodwa_gym.maps import OccupancyGrid
from iacodwa_gym.robot import window_limits
from planners.dwa_config import DWAConfig
from planners.dwa_geometry import (
    as_point,
    as_pose,
    as_route,
    as_scan,
    as_velocity,
    clearance_from_grid,
    clearance_from_scan,
    opt_point,
    scan_to_world,
    wrap_angle,
)
from planners.moving import as_movers, mover_clearance

__all__ = [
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
    "velocity_term",
]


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
    within ``[-omega_max, omega_max]``: :func:`iacodwa_gym.robot.window_limits` (the env's
    Eq. (20)) with the config's limits. Choice: if the current velocity lies so far outside Vm
    that the intersection is empty, the window collapses onto the nearest limit.
    """
    vc, wc = as_velocity(velocity)
    c = config
    return window_limits(
        vc, wc, c.dt, c.v_min, c.v_max, c.omega_max, c.a_v, c.dec_v, c.a_w, c.dec_w
    )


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


# --------------------------------------------------------------------------- Va, Eq. (21)
def admissible(
    samples: np.ndarray,
    trajectory_clearance: np.ndarray,
    config: DWAConfig,
    mover_clearance: np.ndarray | None = None,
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

    Moving obstacles (not in the article; docs/DWA.md, "Moving obstacles"): with
    ``mover_clearance`` the body must also stay clear of the movers predicted at constant
    velocity, over every step (its exact minimum over each step, so no Lipschitz bound is
    needed); "already touching" is judged for the map and for the movers separately.

    Args:
        samples: (N, 2) (v, omega) pairs.
        trajectory_clearance: (N, K+1) body clearance at each rollout pose, index 0 = now.
        config: limits and time step.
        mover_clearance: optional (N, K+1) body clearance from the predicted movers: index 0
            now, index k the minimum over the step ending at k
            (``planners.moving.mover_clearance``'s second array). None: no movers.

    Returns:
        (N,) boolean mask.
    """
    c = np.asarray(trajectory_clearance, dtype=float)
    v = np.asarray(samples, dtype=float)[:, 0]
    step_len = np.abs(v) * config.dt
    ok = (c[:, 1:] > 0.0) & ((c[:, :-1] + c[:, 1:]) > step_len[:, None])
    m = None if mover_clearance is None else np.asarray(mover_clearance, dtype=float)
    if config.admissibility == "whole":
        free = (c[:, 0] > 0.0) & ok.all(axis=1)
        if m is not None:
            free &= (m[:, 0] > 0.0) & (m[:, 1:] > 0.0).all(axis=1)
        dist = np.abs(v) * config.dt * (c.shape[1] - 1)
        return free & (v <= np.sqrt(2.0 * dist * config.dec_v) + 1e-12)
    # "braking": dist = the free arc before the first contact (all steps when none).
    # Already touching (clearance <= 0 now, e.g. inside the margin the caller added to the
    # radius): "free" means getting no closer than now, so the robot can back off or turn
    # instead of freezing.
    touching = c[:, :1] <= 0.0
    ok = np.where(touching, c[:, 1:] >= c[:, :1] - 1e-9, ok)
    if m is not None:
        ok &= np.where(m[:, :1] <= 0.0, m[:, 1:] >= m[:, :1] - 1e-9, m[:, 1:] > 0.0)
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
    aim, _ = _aims(trajectories, as_point(goal, "goal"), opt_point(next_goal), pass_radius)
    end = trajectories[:, -1, :]
    dx = aim[:, 0] - end[:, 0]
    dy = aim[:, 1] - end[:, 1]
    err = np.abs(wrap_angle(np.arctan2(dy, dx) - end[:, 2]))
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
    kp = as_point(key_node, "key_node")
    nxt = opt_point(next_key_node)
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
        movers: Any | None = None,
        robot_radius: float | None = None,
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
            movers: moving obstacles now (``planners.moving.Movers``, the env's
                ``info["movers"]`` mapping, or ``(position (M, 2), velocity (M, 2), radius
                (M,))``), predicted at constant velocity over the rollouts: the clearance of
                rollout step k is the smaller of the static one and ``|x_k - p_i - u_i t_k| -
                r_i - robot_radius``; admissibility (Eq. 21) and the obstacle terms (Eqs. 23,
                24) use it (docs/DWA.md, "Moving obstacles"). None or no mover: the static
                DWA, exactly.
            robot_radius: this step's body radius, metres (>= 0), instead of
                ``config.robot_radius`` (None: the config's).

        Returns:
            The decision; ``status`` says whether any velocity was admissible.

        Raises:
            ValueError: for malformed pose, velocity, goal, scan or route, or when neither a
                grid nor scan points are available.
        """
        cfg = self.config
        if robot_radius is not None:  # checked as the config checks it
            cfg = dataclasses.replace(cfg, robot_radius=robot_radius)
        pose_a = np.array(as_pose(pose))
        vel = as_velocity(velocity)
        g = as_point(goal, "goal")
        ng = None if next_goal is None else as_point(next_goal, "next_goal")
        n_kn = 2 if route is None else as_route(route).shape[0]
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
            clear = clearance_from_scan(as_scan(scan_points), traj[:, :, :2], cfg.robot_radius)
        else:
            clear = clearance_from_grid(self.grid, traj[:, :, :2], cfg.robot_radius)
        mv = None if movers is None else as_movers(movers)
        if mv is None:
            mask = admissible(samples, clear, cfg)
        else:
            at, over = mover_clearance(traj, cfg.dt, mv, cfg.robot_radius)
            mask = admissible(samples, clear, cfg, over)
            clear = np.minimum(clear, at)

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
        err = float(wrap_angle(math.atan2(goal[1] - pose[1], goal[0] - pose[0]) - pose[2]))
        w_des = float(np.clip(err / cfg.dt, -cfg.omega_max, cfg.omega_max))
    return float(v_lo), float(np.clip(w_des, w_lo, w_hi))
