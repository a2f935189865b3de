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
from numba import njit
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
            disc ahead of it (:func:`_stops_short`), in case it stops or turns back.

    Returns:
        The sequence that reaches the goal, else the cheapest one that stays clear over the
        horizon, else the cheapest of those that stay clear longest.
    """
    origin = np.asarray(origin, dtype=float)
    layers: list[tuple[np.ndarray, np.ndarray]] = [(state[None, :].astype(float), np.array([-1]))]
    dts = dt / substeps
    dv = np.array([-robot.lin_dec * dt, 0.0, robot.lin_acc * dt])
    dw = np.linspace(-robot.ang_dec * dt, robot.ang_acc * dt, TURN_RATES)
    costs = np.zeros(1)
    paid = np.zeros(1)  # the comfort cost of each kept state's sequence so far
    for k in range(discs.shape[0] - 1):
        reach = radii + robot.radius + margins[k]
        nxt, ok, near = _expand(
            layers[-1][0], dv, dw, robot.v_min, robot.v_max, robot.omega_max, dts, substeps,
            discs[k], discs[k + 1], reach, free, spacing, origin[0], origin[1],
            comfort_weight > 0.0, braking, robot.lin_dec,
        )  # fmt: skip
        if not ok.any():
            return _result(layers, int(np.argmin(costs)), False)
        kept = np.flatnonzero(ok)
        parent = kept // (dv.shape[0] * dw.shape[0])
        nxt = nxt[kept]
        x, y, th, v = nxt[:, 0], nxt[:, 1], nxt[:, 2], nxt[:, 3]
        pay = paid[parent] + comfort_weight * np.maximum(0.0, comfort - near[kept]) * dt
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
        keep = _cheapest_per_cell(cost, cell, beam)
        layers.append((nxt[keep], parent[keep]))
        costs = cost[keep]
        paid = pay[keep]
    return _result(layers, int(np.argmin(costs)), False)


@njit(cache=True)
def _expand(
    s, dv, dw, v_min, v_max, omega_max, dts, substeps, p0, p1, reach, free, spacing, ox, oy,
    track_gap, braking, deceleration,
):  # fmt: skip
    """One period of :func:`search` from the kept states ``s`` (n, 5): every child's end state
    (n * len(dv) * len(dw), 5), parent-major, then speed change, then turn-rate change;
    whether it stays clear (of the discs moving from ``p0`` to ``p1`` at every sub-step, by
    ``reach`` centre to centre, and of the lattice's blocked points; with ``braking``, also
    able to stop short of every disc ahead at the end, :func:`_stops_short`); and, with
    ``track_gap``, its least gap beyond ``reach`` to a disc over the period (else inf). The end
    state and gap of a child that does not stay clear are left unfinished (never read)."""
    n_v, n_w, m = dv.shape[0], dw.shape[0], p0.shape[0]
    h, w = free.shape
    total = s.shape[0] * n_v * n_w
    out = np.empty((total, 5))
    ok = np.ones(total, dtype=np.bool_)
    near = np.full(total, np.inf)
    # The heading at each sub-step depends on the turn rate only, not on the speed: its
    # cosines and sines are computed once for the len(dv) speeds.
    heading = np.empty(substeps + 1)
    cos_h = np.empty(substeps + 1)
    sin_h = np.empty(substeps + 1)
    for i in range(s.shape[0]):
        for b in range(n_w):
            om = min(max(s[i, 4] + dw[b], -omega_max), omega_max)
            th = s[i, 2]
            for j in range(substeps + 1):
                heading[j] = th
                cos_h[j] = math.cos(th)
                sin_h[j] = math.sin(th)
                th += om * dts
            for a in range(n_v):
                v = min(max(s[i, 3] + dv[a], v_min), v_max)
                k = (i * n_v + a) * n_w + b
                x, y = s[i, 0], s[i, 1]
                clear = True
                least = np.inf
                for j in range(substeps):
                    x += v * cos_h[j] * dts
                    y += v * sin_h[j] * dts
                    f = (j + 1) / substeps
                    c = math.floor((x - ox) / spacing)
                    r = math.floor((y - oy) / spacing)
                    if not (0 <= c < w and 0 <= r < h and free[r, c]):
                        clear = False
                        break  # a child that does not stay clear is dropped whole
                    for q in range(m):
                        dx = x - (p0[q, 0] + (p1[q, 0] - p0[q, 0]) * f)
                        dy = y - (p0[q, 1] + (p1[q, 1] - p0[q, 1]) * f)
                        d2 = dx * dx + dy * dy
                        if not d2 > reach[q] * reach[q]:
                            clear = False
                            break
                        if track_gap:
                            least = min(least, math.sqrt(d2) - reach[q])
                    if not clear:
                        break
                if clear and braking and m:
                    clear = _stops_short(
                        x, y, cos_h[substeps], sin_h[substeps], v, p1, reach, deceleration
                    )
                out[k, 0], out[k, 1], out[k, 2], out[k, 3], out[k, 4] = (
                    x, y, heading[substeps], v, om,
                )  # fmt: skip
                ok[k] = clear
                near[k] = least
    return out, ok, near


@njit(cache=True)
def _cheapest_per_cell(cost, cell, beam):
    """Indices of the ``beam`` cheapest children, one a cell (the first in a stable sort by
    ``cost``), cheapest first."""
    keep = np.empty(min(beam, cost.shape[0]), dtype=np.int64)
    seen = set()
    m = 0
    for i in np.argsort(cost, kind="mergesort"):
        if m == keep.shape[0]:
            break
        if cell[i] not in seen:
            seen.add(cell[i])
            keep[m] = i
            m += 1
    return keep[:m]


@njit(cache=True)
def _stops_short(x, y, cos_th, sin_th, v, discs, reach, deceleration):
    """Whether the state (x, y, heading theta given by its cosine and sine, v) keeps, from
    every disc whose centre lies ahead of it (in front of the line through the robot's centre
    across its heading), more than the braking distance v^2 / (2 ``deceleration``) beyond
    ``reach`` (the centre distance of contact plus the margin, per disc)."""
    stop = v * v / (2.0 * deceleration)
    for q in range(discs.shape[0]):
        dx = discs[q, 0] - x
        dy = discs[q, 1] - y
        if dx * cos_th + dy * sin_th > 0.0 and math.sqrt(dx * dx + dy * dy) - reach[q] < stop:
            return False
    return True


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
