"""A search in space and time for a differential-drive robot among moving discs: sequences of
commands, each within Eq. (20)'s window of the one before, that keep the robot's disc clear
of every disc at every physics sub-step and of the static map, ranked by the estimated time
they leave to the goal. Not in the article (its DWA scores single constant-(v, omega) arcs;
docs/DWA.md, "Moving obstacles: the space-time search").

* :func:`search` -- the beam search, given the discs' positions at the end of each control
  period (predicted, or known in advance as for the crowd oracle of ``iacodwa_bench``);
* :func:`free_lattice` -- where the robot's centre may be on a map, on a fine lattice.

Each step tries 3 speeds (down, hold, up) x 7 turn rates across the window, integrates them
over ``substeps`` sub-steps as the env's bodies move (x += v cos(theta) dt_s, then theta +=
omega dt_s), drops the colliding ones (optionally also those that could not stop short of a
disc ahead), merges states in the same cell of (x, y, heading, speed) and keeps the ``beam``
cheapest. Units: metres, radians, seconds.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy import ndimage

TURN_RATES = 7  # turn rates tried per step, across the window
CELL = (0.05, 0.05, math.radians(10.0))  # merge cell: x, y (m), heading (rad)
MAX_LATTICE = 4_000_000  # points of the free lattice at most


@dataclass(frozen=True)
class SearchResult:
    """The best sequence found.

    Attributes:
        states: (n + 1, 5) x, y, theta, v, omega at the end of each period, row 0 the start;
            row k's (v, omega) is the command of period k - 1.
        reached: whether the last state is within the goal tolerance.
        survived: periods the best sequence stays clear (n, or the horizon).
    """

    states: np.ndarray
    reached: bool
    survived: int

    @property
    def first_command(self) -> tuple[float, float] | None:
        """(v, omega) of the first period, or None when the sequence is empty."""
        if self.states.shape[0] < 2:
            return None
        return float(self.states[1, 3]), float(self.states[1, 4])


def free_lattice(grid: Any, clearance: float) -> tuple[np.ndarray, float]:
    """(H, W) bool, row 0 at the bottom: lattice points more than ``clearance`` metres from
    every blocked cell and from the map's edge (spacing about 0.02 m, coarser on maps that
    would need more than ``MAX_LATTICE`` points), and the spacing."""
    k = max(1, int(round(grid.resolution / 0.02)))
    while k > 1 and grid.cells.size * k * k > MAX_LATTICE:
        k -= 1
    cells = np.kron(grid.cells[::-1], np.ones((k, k), dtype=bool))
    spacing = grid.resolution / k
    padded = np.pad(cells, 1, constant_values=True)
    dist = ndimage.distance_transform_edt(~padded)[1:-1, 1:-1] * spacing
    return dist > clearance + 0.5 * spacing * math.sqrt(2.0), spacing


def search(
    state: np.ndarray,
    discs: np.ndarray,
    radii: np.ndarray,
    robot: Any,
    dt: float,
    substeps: int,
    free: np.ndarray,
    spacing: float,
    origin: Any,
    cost_to_go: Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray],
    margins: np.ndarray,
    beam: int,
    goal: Any = None,
    tolerance: float = 0.0,
    comfort: float = 0.0,
    comfort_weight: float = 0.0,
    braking: bool = False,
) -> SearchResult:
    """The beam search from ``state`` (x, y, theta, v, omega) over ``len(discs) - 1`` periods.

    Args:
        discs: (n + 1, M, 2) the discs' centres at the start and the end of each period
            (straight lines within a period).
        radii: (M,) their radii.
        robot: a ``RobotPreset`` (radius, speed and turn-rate limits and accelerations).
        dt, substeps: the control period and its physics sub-steps.
        free, spacing, origin: :func:`free_lattice`'s lattice and the map's origin.
        cost_to_go: seconds still to go from end states (x, y, theta arrays).
        margins: (n,) metres the robot keeps from the discs in each period.
        beam: states kept per period.
        goal, tolerance: stop at the first period that ends within ``tolerance`` of
            ``goal`` (None: search the whole horizon).
        comfort, comfort_weight: a sequence also pays ``comfort_weight`` seconds per metre
            and second it spends nearer than ``comfort`` metres (beyond the margin) to a disc.
        braking: at the end of every period the robot must be able to stop short of every
            disc ahead of it (:func:`_can_stop_short`), in case it stops or turns back.

    Returns:
        The sequence that reaches the goal, else the cheapest one that stays clear over the
        horizon, else the cheapest of those that stay clear longest.
    """
    origin = np.asarray(origin, dtype=float)
    layers: list[tuple[np.ndarray, np.ndarray]] = [(state[None, :].astype(float), np.array([-1]))]
    dts = dt / substeps
    dv = np.array([-robot.lin_dec * dt, 0.0, robot.lin_acc * dt])
    dw = np.linspace(-robot.ang_dec * dt, robot.ang_acc * dt, TURN_RATES)
    h, w = free.shape
    costs = np.zeros(1)
    paid = np.zeros(1)  # the comfort cost of each kept state's sequence so far
    for k in range(discs.shape[0] - 1):
        s = layers[-1][0]
        n = s.shape[0]
        v = np.clip(s[:, 3:4] + dv[None, :], robot.v_min, robot.v_max)
        om = np.clip(s[:, 4:5] + dw[None, :], -robot.omega_max, robot.omega_max)
        v = np.repeat(v, TURN_RATES, axis=1).reshape(-1)
        om = np.tile(om, (1, 3)).reshape(-1)
        parent = np.repeat(np.arange(n), 3 * TURN_RATES)
        x, y, th = s[parent, 0].copy(), s[parent, 1].copy(), s[parent, 2].copy()
        ok = np.ones(x.shape[0], dtype=bool)
        reach = radii + robot.radius + margins[k]
        reach2 = reach**2
        near = np.full(x.shape[0], np.inf)
        p0, p1 = discs[k], discs[k + 1]
        for j in range(substeps):
            x += v * np.cos(th) * dts
            y += v * np.sin(th) * dts
            th += om * dts
            if p0.shape[0]:
                pj = p0 + (p1 - p0) * ((j + 1) / substeps)
                d2 = (x[:, None] - pj[None, :, 0]) ** 2 + (y[:, None] - pj[None, :, 1]) ** 2
                ok &= (d2 > reach2[None, :]).all(axis=1)
                if comfort_weight > 0.0:
                    near = np.minimum(near, (np.sqrt(d2) - reach[None, :]).min(axis=1))
            c = np.floor((x - origin[0]) / spacing).astype(np.int64)
            r = np.floor((y - origin[1]) / spacing).astype(np.int64)
            inside = (c >= 0) & (c < w) & (r >= 0) & (r < h)
            ok &= inside
            ok[inside] &= free[r[inside], c[inside]]
        if braking and p1.shape[0]:
            ok &= _can_stop_short(x, y, th, v, p1, reach, robot.lin_dec)
        if not ok.any():
            return _result(layers, int(np.argmin(costs)), False)
        x, y, th, v, om, parent = x[ok], y[ok], th[ok], v[ok], om[ok], parent[ok]
        pay = paid[parent] + comfort_weight * np.maximum(0.0, comfort - near[ok]) * dt
        nxt = np.stack([x, y, th, v, om], axis=1)
        if goal is not None:
            dist = np.hypot(goal[0] - x, goal[1] - y)
            done = np.flatnonzero(dist < tolerance)
            if done.size:
                layers.append((nxt, parent))
                return _result(layers, int(done[np.argmin(dist[done])]), True)
        cost = cost_to_go(x, y, th) + pay
        cell = (
            np.floor(x / CELL[0]).astype(np.int64) * 1_000_003
            + np.floor(y / CELL[1]).astype(np.int64) * 1_009
            + np.floor(np.remainder(th, 2 * np.pi) / CELL[2]).astype(np.int64) * 31
            + np.rint(v / (robot.lin_acc * dt)).astype(np.int64)
        )
        order = np.argsort(cost, kind="stable")
        _, first = np.unique(cell[order], return_index=True)
        keep = order[np.sort(first)][:beam]
        layers.append((nxt[keep], parent[keep]))
        costs = cost[keep]
        paid = pay[keep]
    return _result(layers, int(np.argmin(costs)), False)


def _can_stop_short(
    x: np.ndarray,
    y: np.ndarray,
    th: np.ndarray,
    v: np.ndarray,
    discs: np.ndarray,
    reach: np.ndarray,
    deceleration: float,
) -> np.ndarray:
    """Which states (x, y, theta, v) keep, from every disc whose centre lies ahead of them
    (in front of the line through the robot's centre across its heading), more than the
    braking distance v^2 / (2 ``deceleration``) beyond ``reach`` (the centre distance of
    contact plus the margin, per disc)."""
    dx = discs[None, :, 0] - x[:, None]
    dy = discs[None, :, 1] - y[:, None]
    ahead = dx * np.cos(th)[:, None] + dy * np.sin(th)[:, None] > 0.0
    short = np.sqrt(dx**2 + dy**2) - reach[None, :] < (v**2 / (2.0 * deceleration))[:, None]
    return ~(ahead & short).any(axis=1)


def _result(layers: list[tuple[np.ndarray, np.ndarray]], i: int, reached: bool) -> SearchResult:
    rows = []
    for states, parent in reversed(layers):
        rows.append(states[i])
        i = int(parent[i])
    states = np.stack(rows[::-1])
    return SearchResult(states, reached, states.shape[0] - 1)


def time_to_go(goal: Any, robot: Any, extra: float = 0.0) -> Callable[..., np.ndarray]:
    """A ``cost_to_go`` for :func:`search`: the straight distance to ``goal`` plus ``extra``
    metres, at the top speed, and the turn towards ``goal`` at the top turn rate."""
    gx, gy = float(goal[0]), float(goal[1])

    def cost(x: np.ndarray, y: np.ndarray, th: np.ndarray) -> np.ndarray:
        turn = np.abs(np.remainder(np.arctan2(gy - y, gx - x) - th + np.pi, 2 * np.pi) - np.pi)
        return (np.hypot(gx - x, gy - y) + extra) / robot.v_max + turn / robot.omega_max

    return cost
