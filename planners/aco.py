"""Ant colony planners on the 8-connected grid: the traditional ACO of Xiao et al. (2022),
Eqs. (1)-(4), and their improved IACO with each improvement behind a switch.

One colony implementation, configured by :class:`ACOConfig`:

* transition: roulette on ``tau^alpha * eta^beta`` (Eq. 1), or the pseudo-random rule of Eq. (7)
  (``pseudo_random``) with the adaptive q0 of Eq. (8) (``adaptive_q0``) and the alpha/beta
  schedule of Eq. (9) (``adaptive_weights``);
* heuristic: ``"edge"`` eta = 1/d_ij (Eq. 1), ``"goal"`` eta = 1/d_je (the widely copied MATLAB
  code), ``"paper"`` eta = 1/(a d_je + b C_ij) with the direction factor (Eqs. 5-6);
* pheromone update: every ant deposits Q/L_k (Eqs. 2-4), or the dynamic grading (Eqs. 10-11)
  with differentiated deposits (Eqs. 12-14) (``graded_update``), plus the best-path reward and
  worst-path penalty (Eqs. 15-17) (``elite_update``);
* the key-node path optimisation (Section 3.2.4) (``key_nodes``), and optionally pulling the
  key-node path taut over obstacle corners (``taut``, not in the paper).

Each ant walks from the start cell with a tabu list (no cell visited twice). An ant with no
admissible neighbour backtracks one cell (the dead end stays tabu), or with
``dead_end="discard"`` drops out of the iteration; every walk is capped at ``max_steps`` moves,
so every query ends. All ants of an iteration walk in one numba call; random numbers come from a
splitmix64 stream per ant seeded from the planner's ``np.random.Generator``, so a run is
deterministic under ``seed``.

The documented choices for the article's ambiguities are in docs/PLANNERS.md.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
from numba import njit, types
from numba.typed import Dict

from iacodwa_gym.maps import NEIGHBOUR_COSTS, NEIGHBOUR_OFFSETS, OccupancyGrid
from iacodwa_gym.metrics import count_turns, path_length
from iacodwa_gym.validation import check_bool, check_number
from planners.base import PlanResult, PlanStatus, validate_query
from planners.grid_search import (
    cell_of,
    cells_to_polyline,
    corner_vertices,
    failed_result,
    found_result,
    neighbour_table,
)
from planners.key_nodes import blocked_sums, key_node_scan, taut_path
from planners.key_nodes import key_nodes as shorten_key_nodes

HEURISTICS = ("edge", "goal", "paper")
TAU_UNITS = ("reference", "absolute")
ELITE_PATHS = ("iteration", "global")
DEAD_ENDS = ("backtrack", "discard")
SELECTS = ("grid", "key_nodes", "taut")
FITNESSES = ("grid", "key_nodes")
N_TURN_CLASSES = 5  # heading change 0, 45, 90, 135, 180 degrees
GOAL_DISTANCE_FLOOR = 0.5  # cells: d_je used at the goal cell by the "goal" heuristic


# --------------------------------------------------------------------- configuration
@dataclass(frozen=True)
class ACOConfig:
    """Parameters of the ant colony planners (defaults: the paper's traditional ACO).

    Attributes:
        ants: m, ants per iteration.
        iterations: NC, number of iterations.
        alpha: pheromone weight (used unless ``adaptive_weights``).
        beta: heuristic weight (used unless ``adaptive_weights``).
        rho: evaporation rate, in (0, 1).
        Q: pheromone intensity.
        tau0: initial pheromone on every move (the article does not give it).
        heuristic: "edge" (1/d_ij, Eq. 1), "goal" (1/d_je) or "paper" (Eqs. 5-6).
        a: distance weight of Eq. (5).
        b: direction weight of Eq. (5) (the article has a + b = 1; not enforced).
        pseudo_random: use the pseudo-random transition rule of Eq. (7).
        q0: greedy probability of Eq. (7); its initial value when ``adaptive_q0``.
        adaptive_q0: adapt q0 every iteration by Eq. (8).
        adaptive_weights: schedule alpha and beta by Eq. (9).
        alpha_min, alpha_max, beta_min, beta_max: the bounds of Eq. (9).
        graded_update: dynamic grading and differentiated deposits (Eqs. 10-14).
        R: fitness threshold between second- and third-level ants (Eq. 11), in (0, 1).
        elite_update: best-path reward and worst-path penalty (Eqs. 15-17).
        tau_min, tau_max: bounds the pheromone is clipped to after every update.
        tau_unit: unit of tau0, tau_min and tau_max: "reference", multiples of Q / L_ref
            with L_ref the obstacle-free octile distance from start to goal (so one ant's
            deposit Q/L_k is comparable to tau0 from the first iteration, on every map), or
            "absolute".
        elite_path: the path Eq. (16) rewards: "iteration", the iteration's best (as printed),
            or "global", the best found so far (elitist; extension).
        key_nodes: shorten the best path with the key-node strategy (Section 3.2.4).
        taut: after key nodes, pull the path taut over nearby obstacle corners (extension).
        select: which path the run returns: "grid", the shortest grid path found (the
            article), "key_nodes", the iteration-best grid path whose key-node path is
            shortest, or "taut", the one whose returned path (after ``taut``) is shortest
            (extensions; iterations_to_best is then the iteration that found it).
        turn_tolerance: with ``select`` other than "grid", the relative length slack within
            which the candidate with fewer turns is preferred (0: shortest only).
        fitness: the length L_k the colony ranks and rewards its ants by (Eqs. 2-4, 10-17):
            "grid", the ant's grid path (the article), or "key_nodes", the length of its
            key-node path (extension: the colony then optimises the path it returns).
        dead_end: "backtrack" or "discard" an ant that has no admissible neighbour.
        max_steps: cap on the moves of one walk (backtracking included); 0 = automatic
            (2 x free cells + 2, which a backtracking walk never exceeds).
        corner_cutting: allow diagonal moves past a blocked corner cell.
        seed: seed of the planner's ``np.random.Generator`` (None: fresh entropy).
    """

    ants: int = 50
    iterations: int = 100
    alpha: float = 1.0
    beta: float = 7.0
    rho: float = 0.3
    Q: float = 1.0
    tau0: float = 1.0
    heuristic: str = "edge"
    a: float = 0.7
    b: float = 0.3
    pseudo_random: bool = False
    q0: float = 0.9
    adaptive_q0: bool = False
    adaptive_weights: bool = False
    alpha_min: float = 0.5
    alpha_max: float = 1.5
    beta_min: float = 2.5
    beta_max: float = 8.5
    graded_update: bool = False
    R: float = 0.95
    elite_update: bool = False
    tau_min: float = 1e-3
    tau_max: float = 1e3
    tau_unit: str = "reference"
    elite_path: str = "iteration"
    key_nodes: bool = False
    taut: bool = False
    select: str = "grid"
    turn_tolerance: float = 0.0
    fitness: str = "grid"
    dead_end: str = "backtrack"
    max_steps: int = 0
    corner_cutting: bool = False
    seed: int | None = 0

    def __post_init__(self) -> None:
        me = "ACOConfig"
        check_number(me, "ants", self.ants, low=1, integer=True)
        check_number(me, "iterations", self.iterations, low=1, integer=True)
        check_number(me, "max_steps", self.max_steps, low=0, integer=True)
        for name in ("alpha", "beta", "a", "b", "alpha_min", "alpha_max", "beta_min", "beta_max"):
            check_number(me, name, getattr(self, name), low=0.0)
        check_number(me, "rho", self.rho, low=0.0, high=1.0, low_open=True, high_open=True)
        check_number(me, "R", self.R, low=0.0, high=1.0, low_open=True, high_open=True)
        check_number(me, "q0", self.q0, low=0.0, high=1.0)
        check_number(me, "turn_tolerance", self.turn_tolerance, low=0.0, high=1.0)
        for name in ("Q", "tau0", "tau_min", "tau_max"):
            check_number(me, name, getattr(self, name), low=0.0, low_open=True)
        if self.tau_min > self.tau_max:
            raise ValueError(f"{me}: tau_min {self.tau_min} exceeds tau_max {self.tau_max}")
        if self.alpha_min > self.alpha_max:
            raise ValueError(f"{me}: alpha_min {self.alpha_min} exceeds alpha_max {self.alpha_max}")
        if self.beta_min > self.beta_max:
            raise ValueError(f"{me}: beta_min {self.beta_min} exceeds beta_max {self.beta_max}")
        if self.heuristic == "paper" and self.a == 0 and self.b == 0:
            raise ValueError(f"{me}: a and b cannot both be 0 with the 'paper' heuristic")
        for name in (
            "pseudo_random",
            "adaptive_q0",
            "adaptive_weights",
            "graded_update",
            "elite_update",
            "key_nodes",
            "taut",
            "corner_cutting",
        ):
            check_bool(me, name, getattr(self, name))
        if self.heuristic not in HEURISTICS:
            raise ValueError(f"{me}: heuristic must be one of {HEURISTICS}, got {self.heuristic!r}")
        if self.select not in SELECTS:
            raise ValueError(f"{me}: select must be one of {SELECTS}, got {self.select!r}")
        if self.fitness not in FITNESSES:
            raise ValueError(f"{me}: fitness must be one of {FITNESSES}, got {self.fitness!r}")
        if self.tau_unit not in TAU_UNITS:
            raise ValueError(f"{me}: tau_unit must be one of {TAU_UNITS}, got {self.tau_unit!r}")
        if self.elite_path not in ELITE_PATHS:
            raise ValueError(
                f"{me}: elite_path must be one of {ELITE_PATHS}, got {self.elite_path!r}"
            )
        if self.dead_end not in DEAD_ENDS:
            raise ValueError(f"{me}: dead_end must be one of {DEAD_ENDS}, got {self.dead_end!r}")
        if self.seed is not None:
            check_number(me, "seed", self.seed, low=0, integer=True)


# --------------------------------------------------------------------- the equations
def q0_schedule(q0: float, iterations: int) -> np.ndarray:
    """q0 for iterations N = 1..NC by Eq. (8), q0_N = NC/(N+NC) * exp(q0_{N-1} - 1).

    Eq. (8) has q0 on both sides; it is read as a recursion started from the configured q0.
    """
    out = np.empty(iterations)
    q = float(q0)
    for n in range(1, iterations + 1):
        q = iterations / (n + iterations) * math.exp(q - 1.0)
        out[n - 1] = q
    return out


def weight_schedule(
    alpha_min: float, alpha_max: float, beta_min: float, beta_max: float, iterations: int
) -> tuple[np.ndarray, np.ndarray]:
    """(alpha, beta) for iterations N = 1..NC by Eq. (9), linear in N/NC as printed."""
    frac = np.arange(1, iterations + 1) / iterations
    alpha = alpha_min + (alpha_max - alpha_min) * frac
    beta = beta_max - (beta_max - beta_min) * frac
    return alpha, beta


def direction_factor(psi_deg: Any) -> np.ndarray:
    """C_ij of Eq. (6): 360/psi, and 0.1 when psi = 180 degrees (straight on).

    psi is the angle at the current node between the lines to the previous and the next node;
    psi = 0 (going straight back) gives infinity (eta = 0).
    """
    psi = np.asarray(psi_deg, dtype=float)
    with np.errstate(divide="ignore"):
        c = np.where(np.isclose(psi, 180.0), 0.1, 360.0 / psi)
    return c


def distance_factor(candidate_xy: Any, goal_xy: Any) -> np.ndarray:
    """d_je of Eq. (5): the cube root of the squared distance from candidate j to goal e."""
    d = np.asarray(candidate_xy, dtype=float) - np.asarray(goal_xy, dtype=float)
    return np.cbrt(np.sum(d * d, axis=-1))


def paper_heuristic(d_je: Any, c_ij: Any, a: float = 0.7, b: float = 0.3) -> np.ndarray:
    """eta_ij = 1 / (a d_je + b C_ij), Eq. (5)."""
    with np.errstate(divide="ignore"):
        return 1.0 / (a * np.asarray(d_je, dtype=float) + b * np.asarray(c_ij, dtype=float))


def ant_levels(lengths: Any, R: float) -> tuple[np.ndarray, np.ndarray]:
    """Fitness (Eq. 10) and level 1, 2 or 3 (Eq. 11) of the ants that reached the goal.

    fit = L_b / L_k with L_b the iteration's best; level 1 if fit = 1, 2 if R < fit < 1, else 3.
    Ants with infinite length (no path) get fitness 0 and level 3.
    """
    L = np.asarray(lengths, dtype=float)
    ok = np.isfinite(L)
    fit = np.zeros_like(L)
    if ok.any():
        fit[ok] = L[ok].min() / L[ok]
    level = np.where(fit >= 1.0 - 1e-12, 1, np.where(fit > R, 2, 3))
    level[~ok] = 3
    return fit, level


def graded_deposits(lengths: Any, R: float, Q: float) -> np.ndarray:
    """Pheromone each ant lays on each of its moves by Eq. (14) (third level: 0).

    First level: Q fit/L_b + Q fit/L_a - Q fit/L_w; second: 2 Q fit/L_k - Q fit/L_w, with L_a the
    mean and L_w the worst length of the iteration. Both are >= 0 since L_b <= L_k <= L_w.
    """
    L = np.asarray(lengths, dtype=float)
    ok = np.isfinite(L)
    out = np.zeros_like(L)
    if not ok.any():
        return out
    fit, level = ant_levels(L, R)
    lb, lw, la = L[ok].min(), L[ok].max(), L[ok].mean()
    one = level == 1
    two = level == 2
    out[one] = Q * fit[one] / lb + Q * fit[one] / la - Q * fit[one] / lw
    out[two] = 2.0 * Q * fit[two] / L[two] - Q * fit[two] / lw
    return out


def turn_classes() -> np.ndarray:
    """``cls[kp, k]``: heading change class (0: 0, 1: 45, 2: 90, 3: 135, 4: 180 degrees) from
    previous move ``kp`` to move ``k``; row 8 (no previous move) is class 0 (straight)."""
    out = np.zeros((9, 8), dtype=np.int64)
    v = NEIGHBOUR_OFFSETS.astype(float)
    for kp in range(8):
        for k in range(8):
            cosang = v[kp] @ v[k] / (np.linalg.norm(v[kp]) * np.linalg.norm(v[k]))
            change = math.degrees(math.acos(max(-1.0, min(1.0, cosang))))
            out[kp, k] = int(round(change / 45.0))
    return out


TURN_CLASSES = turn_classes()
# psi = 180 deg - heading change.
PSI_OF_CLASS = np.array([180.0, 135.0, 90.0, 45.0, 0.0])


# --------------------------------------------------------------------- compiled kernels
@njit(cache=True)
def _next_uniform(state: np.uint64) -> tuple[np.uint64, float]:
    """splitmix64: next state and a uniform number in [0, 1)."""
    state = state + np.uint64(0x9E3779B97F4A7C15)
    z = state
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    z = z ^ (z >> np.uint64(31))
    return state, float(z >> np.uint64(11)) * (1.0 / 9007199254740992.0)


@njit(cache=True)
def _walk_colony(
    nbr: np.ndarray,
    step_len: np.ndarray,
    tau: np.ndarray,
    alpha: float,
    tau_a: np.ndarray,
    eta_k: np.ndarray,
    log_base: np.ndarray,
    beta: float,
    eta_jc: np.ndarray,
    cache_mark: int,
    tau_a_mark: np.ndarray,
    eta_mark: np.ndarray,
    turn_cls: np.ndarray,
    start: int,
    goal: int,
    q0: float,
    seeds: np.ndarray,
    backtrack: bool,
    max_steps: int,
    stamp: np.ndarray,
    stamp_base: int,
    paths: np.ndarray,
    moves: np.ndarray,
    counts: np.ndarray,
    lengths: np.ndarray,
) -> None:
    """Walk every ant of one iteration.

    The attractiveness of move k from cell i to cell j after move kp is
    ``tau_a[i, k] * eta_k[k] * eta_jc[j, turn_cls[kp, k]]``, where ``tau_a = tau^alpha`` and
    ``eta_jc = exp(-beta log_base)`` are filled lazily, for the cells the ants reach, when
    their ``*_mark`` differs from ``cache_mark``. With probability q0 the ant takes
    the most attractive move (Eq. 7; ties broken from a random rotation), otherwise it spins
    the roulette of Eq. (1). Results: ``paths[a, :counts[a]]`` (flat cells), ``moves`` (the move
    into each cell, 8 for the start), ``lengths`` (inf for an ant that failed).
    """
    n_ants = seeds.shape[0]
    cand_k = np.empty(8, dtype=np.int64)
    cand_w = np.empty(8)
    for a in range(n_ants):
        mark = stamp_base + a + 1
        state = np.uint64(seeds[a])
        paths[a, 0] = start
        moves[a, 0] = 8
        stamp[start] = mark
        cnt = 1
        steps = 0
        reached = start == goal
        while not reached and steps < max_steps:
            cur = paths[a, cnt - 1]
            kp = moves[a, cnt - 1]
            nc = 0
            total = 0.0
            if tau_a_mark[cur] != cache_mark:
                tau_a_mark[cur] = cache_mark
                for k in range(8):
                    if nbr[cur, k] >= 0:
                        tau_a[cur, k] = tau[cur, k] if alpha == 1.0 else tau[cur, k] ** alpha
            for k in range(8):
                j = nbr[cur, k]
                if j < 0 or stamp[j] == mark:
                    continue
                if eta_mark[j] != cache_mark:
                    eta_mark[j] = cache_mark
                    for c in range(log_base.shape[1]):
                        eta_jc[j, c] = math.exp(-beta * log_base[j, c])
                w = tau_a[cur, k] * eta_k[k] * eta_jc[j, turn_cls[kp, k]]
                cand_k[nc] = k
                cand_w[nc] = w
                total += w
                nc += 1
            steps += 1
            if nc == 0:
                if not backtrack or cnt == 1:
                    break
                cnt -= 1  # back-track: the dead end stays tabu
                continue
            state, q = _next_uniform(state)
            pick = -1
            if q < q0:
                off = int(q / q0 * nc) % nc
                best = -1.0
                for i in range(nc):
                    c = (off + i) % nc
                    if cand_w[c] > best:
                        best = cand_w[c]
                        pick = c
            elif total > 0.0:
                u = (q - q0) / (1.0 - q0) if q0 > 0.0 else q
                r = u * total
                acc = 0.0
                pick = nc - 1
                for i in range(nc):
                    acc += cand_w[i]
                    if r < acc:
                        pick = i
                        break
            else:  # every weight underflowed: uniform choice
                pick = min(int(q * nc), nc - 1)
            k = cand_k[pick]
            j = nbr[cur, k]
            stamp[j] = mark
            paths[a, cnt] = j
            moves[a, cnt] = k
            cnt += 1
            reached = j == goal
        if reached:
            length = 0.0
            for i in range(1, cnt):
                length += step_len[moves[a, i]]
            counts[a] = cnt
            lengths[a] = length
        else:
            counts[a] = 0
            lengths[a] = np.inf


@njit(cache=True)
def _deposit(tau: np.ndarray, paths: np.ndarray, moves: np.ndarray, a: int, n: int, d: float):
    for i in range(1, n):
        tau[paths[a, i - 1], moves[a, i]] += d


@njit(cache=True)
def _update_pheromone(
    tau: np.ndarray,
    paths: np.ndarray,
    moves: np.ndarray,
    counts: np.ndarray,
    lengths: np.ndarray,
    rho: float,
    Q: float,
    graded: bool,
    R: float,
    elite: bool,
    tau_min: float,
    tau_max: float,
    gb_path: np.ndarray,
    gb_moves: np.ndarray,
    gb_count: int,
    gb_len: float,
) -> None:
    """One pheromone update on the directed moves ``tau[cell, move]``.

    tau <- (1 - rho) tau + sum_k dtau_k [+ rho dtau+ - dtau-], then clipped to
    [tau_min, tau_max]; dtau_k is Q/L_k (Eq. 4) or graded (Eq. 14); dtau+ = Q/L_b on the
    iteration's best path and dtau- = Q/L_w on its worst (Eqs. 15-17). If ``gb_count > 0``
    the reward of Eq. (16) goes to the path ``gb_path[0, :gb_count]`` (moves ``gb_moves``) of
    length ``gb_len`` instead of the iteration's best (``elite_path="global"``).
    """
    n_ants = lengths.shape[0]
    tau *= 1.0 - rho
    lb = np.inf
    lw = -np.inf
    tot = 0.0
    n_ok = 0
    ib = -1
    iw = -1
    for a in range(n_ants):
        L = lengths[a]
        if not np.isfinite(L):
            continue
        n_ok += 1
        tot += L
        if L < lb:
            lb = L
            ib = a
        if L > lw:
            lw = L
            iw = a
    if n_ok > 0:
        la = tot / n_ok
        for a in range(n_ants):
            L = lengths[a]
            if not np.isfinite(L) or L <= 0.0:
                continue
            if graded:
                fit = lb / L
                if fit >= 1.0 - 1e-12:
                    d = Q * fit / lb + Q * fit / la - Q * fit / lw
                elif fit > R:
                    d = 2.0 * Q * fit / L - Q * fit / lw
                else:
                    d = 0.0
            else:
                d = Q / L
            if d != 0.0:
                _deposit(tau, paths, moves, a, counts[a], d)
        if elite and lb > 0.0:
            if gb_count > 0 and gb_len > 0.0:
                _deposit(tau, gb_path, gb_moves, 0, gb_count, rho * Q / gb_len)
            else:
                _deposit(tau, paths, moves, ib, counts[ib], rho * Q / lb)
            _deposit(tau, paths, moves, iw, counts[iw], -Q / lw)
    h, m = tau.shape
    for i in range(h):
        for k in range(m):
            v = tau[i, k]
            if v < tau_min:
                tau[i, k] = tau_min
            elif v > tau_max:
                tau[i, k] = tau_max


@njit(cache=True)
def _path_hash(paths: np.ndarray, a: int, n: int) -> int:
    """64-bit FNV-1a hash of ant ``a``'s first ``n`` cells and of ``n`` (wrapping)."""
    h = np.uint64(14695981039346656037) ^ np.uint64(n)
    for i in range(n):
        h = (h ^ np.uint64(paths[a, i])) * np.uint64(1099511628211)
    return np.int64(h)


@njit(cache=True)
def _key_node_lengths(
    cells: np.ndarray,
    sums: np.ndarray,
    paths: np.ndarray,
    counts: np.ndarray,
    lengths: np.ndarray,
    ends_uw: np.ndarray,
    resolution: float,
    corner_cutting: bool,
    cache: dict,
) -> None:
    """Replace each arrived ant's grid length by the length of its key-node path (metres),
    the path ``AntColonyPlanner.plan`` would shorten: cell centres and the exact ends.
    ``cache`` maps a path's hash (its cells) to that length across the iterations of a run;
    two different paths of one run share a 64-bit hash with a probability of about 1e-12."""
    width = cells.shape[1]
    for a in range(lengths.shape[0]):
        n = counts[a]
        if n == 0 or not np.isfinite(lengths[a]):
            continue
        key = _path_hash(paths, a, n)
        if key in cache:
            lengths[a] = cache[key]
            continue
        # Cell centres, with the exact start and goal before and after them where they differ
        # from their cells' centres (as grid_search.cells_to_polyline).
        uw = np.empty((n + 2, 2))
        m = 0
        for i in range(n):
            cu, cw = paths[a, i] % width + 0.5, paths[a, i] // width + 0.5
            if i == 0 and max(abs(ends_uw[0, 0] - cu), abs(ends_uw[0, 1] - cw)) > 1e-12:
                uw[m] = ends_uw[0]
                m += 1
            uw[m, 0], uw[m, 1] = cu, cw
            m += 1
        if max(abs(ends_uw[1, 0] - uw[m - 1, 0]), abs(ends_uw[1, 1] - uw[m - 1, 1])) > 1e-12:
            uw[m] = ends_uw[1]
            m += 1
        uw = uw[:m]
        keep = key_node_scan(cells, sums, uw, corner_cutting)
        total = 0.0
        for i in range(1, keep.shape[0]):
            p, q = uw[keep[i - 1]], uw[keep[i]]
            total += math.hypot(q[0] - p[0], q[1] - p[1])
        lengths[a] = total * resolution
        cache[key] = lengths[a]


@njit(cache=True)
def _colony(
    nbr: np.ndarray,
    step_len: np.ndarray,
    tau: np.ndarray,
    log_base: np.ndarray,
    edge_heuristic: bool,
    turn_cls: np.ndarray,
    start: int,
    goal: int,
    alpha_s: np.ndarray,
    beta_s: np.ndarray,
    q0_s: np.ndarray,
    seeds: np.ndarray,
    backtrack: bool,
    max_steps: int,
    rho: float,
    Q: float,
    graded: bool,
    R: float,
    elite: bool,
    tau_min: float,
    tau_max: float,
    elite_global: bool,
    history: np.ndarray,
    best_path: np.ndarray,
    iter_paths: np.ndarray,
    iter_counts: np.ndarray,
    fit_cells: np.ndarray,
    fit_sums: np.ndarray,
    ends_uw: np.ndarray,
    resolution: float,
    corner_cutting: bool,
) -> tuple[int, int]:
    """Run every iteration; return (cells in the best path, iteration it was first found).

    If ``fit_cells`` (the map's blocked cells) has rows, the ants are ranked and rewarded by
    their key-node path length instead of their grid length (``ACOConfig.fitness``).

    ``history[N-1]`` receives the best length after iteration N; ``best_path`` the best path's
    flat cells (its length is the first value returned, 0 if no ant ever reached the goal).
    If ``iter_paths`` has rows, row N-1 receives iteration N's best path (``iter_counts``
    cells; 0 if no ant of that iteration reached the goal).
    """
    n, m = tau.shape
    n_iter, n_ants = seeds.shape
    tau_a = np.empty_like(tau)
    eta_jc = np.ones_like(log_base)
    eta_k = np.ones(8)
    tau_a_mark = np.zeros(n, dtype=np.int64)
    eta_mark = np.zeros(n, dtype=np.int64)
    paths = np.empty((n_ants, n), dtype=np.int64)
    moves = np.empty((n_ants, n), dtype=np.int64)
    counts = np.zeros(n_ants, dtype=np.int64)
    lengths = np.empty(n_ants)
    stamp = np.zeros(n, dtype=np.int64)
    gb_path = np.zeros((1, n), dtype=np.int64)
    gb_moves = np.zeros((1, n), dtype=np.int64)
    best_len = np.inf
    best_cnt = 0
    it_best = 0
    kn_cache = Dict.empty(key_type=types.int64, value_type=types.float64)
    for it in range(n_iter):
        alpha = alpha_s[it]
        beta = beta_s[it]
        if edge_heuristic:
            for k in range(8):
                eta_k[k] = step_len[k] ** (-beta)
        _walk_colony(
            nbr,
            step_len,
            tau,
            alpha,
            tau_a,
            eta_k,
            log_base,
            beta,
            eta_jc,
            it + 1,
            tau_a_mark,
            eta_mark,
            turn_cls,
            start,
            goal,
            q0_s[it],
            seeds[it],
            backtrack,
            max_steps,
            stamp,
            it * n_ants,
            paths,
            moves,
            counts,
            lengths,
        )
        if fit_cells.shape[0] > 0:
            _key_node_lengths(
                fit_cells,
                fit_sums,
                paths,
                counts,
                lengths,
                ends_uw,
                resolution,
                corner_cutting,
                kn_cache,
            )
        a_best = 0
        for a in range(1, n_ants):
            if lengths[a] < lengths[a_best]:
                a_best = a
        if lengths[a_best] < best_len - 1e-9:
            best_len = lengths[a_best]
            best_cnt = counts[a_best]
            best_path[:best_cnt] = paths[a_best, :best_cnt]
            gb_path[0, :best_cnt] = paths[a_best, :best_cnt]
            gb_moves[0, :best_cnt] = moves[a_best, :best_cnt]
            it_best = it + 1
        _update_pheromone(
            tau, paths, moves, counts, lengths, rho, Q, graded, R, elite, tau_min, tau_max,
            gb_path, gb_moves, best_cnt if elite_global else 0, best_len,
        )  # fmt: skip
        history[it] = best_len
        if iter_paths.shape[0] > 0:  # keep every iteration's best ant
            iter_counts[it] = counts[a_best]
            iter_paths[it, : counts[a_best]] = paths[a_best, : counts[a_best]]
    return best_cnt, it_best


# --------------------------------------------------------------------- the planner
class AntColonyPlanner:
    """ACO / IACO global planner; ``plan(grid, start, goal)`` returns a PlanResult.

    Args:
        config: the colony's parameters (default: the paper's traditional ACO).
    """

    def __init__(self, config: ACOConfig | None = None) -> None:
        self.config = ACOConfig() if config is None else config
        if not isinstance(self.config, ACOConfig):
            raise TypeError(f"config must be an ACOConfig, got {type(config).__name__}")

    def __repr__(self) -> str:
        return f"AntColonyPlanner({self.config})"

    def schedules(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(alpha, beta, q0) used at iterations 1..NC (q0 = 0: roulette only)."""
        c = self.config
        n = c.iterations
        if c.adaptive_weights:
            alpha, beta = weight_schedule(c.alpha_min, c.alpha_max, c.beta_min, c.beta_max, n)
        else:
            alpha, beta = np.full(n, float(c.alpha)), np.full(n, float(c.beta))
        if not c.pseudo_random:
            q0 = np.zeros(n)
        elif c.adaptive_q0:
            q0 = q0_schedule(c.q0, n)
        else:
            q0 = np.full(n, float(c.q0))
        return alpha, beta, q0

    def plan(self, grid: OccupancyGrid, start: Any, goal: Any) -> PlanResult:
        """Plan from ``start`` to ``goal`` (metres) on ``grid``."""
        t0 = time.perf_counter()
        c = self.config
        cc = c.corner_cutting
        pts, failed = validate_query(grid, start, goal, corner_cutting=cc)
        if failed is not None:
            return failed_result(failed, t0)
        s_pt, g_pt = pts
        h, w = grid.shape
        sr, sc = cell_of(grid, s_pt)
        gr, gc = cell_of(grid, g_pt)
        s, t = sr * w + sc, gr * w + gc
        if s == t:
            path = cells_to_polyline(grid, np.array([[sr, sc]]), s_pt, g_pt)
            return found_result(path, t0, cc, grid_path=np.array([[sr, sc]]), key_nodes=path.copy())
        best_cells, history, it_best, candidates = self._run_colony(grid, s, t, gr, gc, s_pt, g_pt)
        if best_cells is None:
            return failed_result(
                PlanResult(
                    PlanStatus.NO_PATH,
                    history=history,
                    message=f"no ant reached the goal in {c.iterations} iterations",
                    corner_cutting=cc,
                ),
                t0,
            )

        def shorten(cells: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            """(grid cells (row, col), key nodes) of a flat-cell grid path."""
            crc = np.stack([cells // w, cells % w], axis=1)
            cpoly = cells_to_polyline(grid, crc, s_pt, g_pt)
            return crc, shorten_key_nodes(grid, cpoly, corner_cutting=cc)

        corners = corner_vertices(grid.cells, cc) if c.taut else None

        def finish(crc: np.ndarray, ckeys: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            """(key nodes, returned path) of a grid path and its key nodes."""
            if c.key_nodes:
                if c.taut:
                    ckeys = taut_path(grid, ckeys, corner_cutting=cc, corners=corners)
                return ckeys, ckeys
            cpoly = cells_to_polyline(grid, crc, s_pt, g_pt)
            if c.taut:
                return ckeys, taut_path(grid, cpoly, corner_cutting=cc, corners=corners)
            return ckeys, cpoly

        if c.select == "grid":
            rc, keys = shorten(best_cells)
            keys, path = finish(rc, keys)
        else:
            # Every iteration's best grid path is finished; the returned one is the shortest
            # by key-node path ("key_nodes") or returned path ("taut"), earliest on ties. With
            # turn_tolerance > 0, the fewest turns wins among those within that relative slack
            # of the shortest. iterations_to_best is the chosen path's iteration.
            done: dict[bytes, tuple[np.ndarray, np.ndarray, float, int]] = {}
            scored = []
            for it, cells in candidates:
                crc, ckeys = shorten(cells)
                tag = ckeys.tobytes()
                if tag not in done:  # the finishing step depends on the key nodes only
                    ck, cp = finish(crc, ckeys)
                    length = path_length(ck if c.select == "key_nodes" else cp)
                    turns = count_turns(cp) if c.turn_tolerance > 0 else 0
                    done[tag] = (ck, cp, length, turns)
                ck, cp, length, turns = done[tag]
                scored.append((length, turns, it, crc, ck, cp))
            shortest = min(x[0] for x in scored)
            slack = shortest * c.turn_tolerance + 1e-9
            pick = min(
                (x for x in scored if x[0] <= shortest + slack),
                key=lambda x: (x[1], x[0], x[2]) if c.turn_tolerance > 0 else (x[0], x[2]),
            )
            _, _, it_best, rc, keys, path = pick
        return found_result(
            path,
            t0,
            cc,
            grid_path=rc,
            key_nodes=keys,
            history=history,
            iterations_to_best=it_best,
        )

    def _run_colony(
        self,
        grid: OccupancyGrid,
        s: int,
        t: int,
        gr: int,
        gc: int,
        start_xy: np.ndarray,
        goal_xy: np.ndarray,
    ) -> tuple[np.ndarray | None, np.ndarray, int, list[tuple[int, np.ndarray]]]:
        c = self.config
        h, w = grid.shape
        n = h * w
        nbr = neighbour_table(grid.cells, c.corner_cutting)
        step_len = NEIGHBOUR_COSTS * grid.resolution
        n_free = int((~grid.cells).sum())
        max_steps = c.max_steps if c.max_steps > 0 else 2 * n_free + 2
        rng = np.random.default_rng(c.seed)
        alpha_s, beta_s, q0_s = self.schedules()

        # Distances from every cell to the goal cell, metres.
        rr, cc_ = np.divmod(np.arange(n), w)
        d2 = ((rr - gr) ** 2 + (cc_ - gc) ** 2) * grid.resolution**2
        if c.heuristic == "paper":
            c_cls = direction_factor(PSI_OF_CLASS)  # inf for going straight back
            base = c.a * np.cbrt(d2)[:, None] + c.b * c_cls[None, :]
        elif c.heuristic == "goal":
            d = np.maximum(np.sqrt(d2), GOAL_DISTANCE_FLOOR * grid.resolution)
            base = np.repeat(d[:, None], N_TURN_CLASSES, axis=1)
        else:
            base = np.ones((n, N_TURN_CLASSES))
        # eta = 1/base, so eta^beta = exp(-beta log base); going straight back (base inf) gets 0.
        log_base = np.ascontiguousarray(np.minimum(np.log(base), 700.0))
        seeds = rng.integers(0, 2**63 - 1, size=(c.iterations, c.ants), dtype=np.int64)
        # The article gives no tau0 nor bounds; by default they are in units of Q / L_ref,
        # L_ref = obstacle-free octile distance start -> goal (a lower bound on every path).
        unit = 1.0
        if c.tau_unit == "reference":
            sr_, sc_ = divmod(s, w)
            dr, dc = abs(sr_ - gr), abs(sc_ - gc)
            l_ref = (max(dr, dc) + (math.sqrt(2.0) - 1.0) * min(dr, dc)) * grid.resolution
            unit = c.Q / l_ref
        tau_lo, tau_hi = float(c.tau_min) * unit, float(c.tau_max) * unit
        tau = np.full((n, 8), float(c.tau0) * unit)
        history = np.full(c.iterations, math.inf)
        best_path = np.empty(n, dtype=np.int64)
        keep = c.select != "grid"
        iter_paths = np.zeros((c.iterations, n) if keep else (0, 0), dtype=np.int64)
        iter_counts = np.zeros(c.iterations if keep else 0, dtype=np.int64)
        by_key_nodes = c.fitness == "key_nodes"
        fit_cells = np.ascontiguousarray(grid.cells if by_key_nodes else np.zeros((0, 0), bool))
        fit_sums = blocked_sums(fit_cells)
        ends_uw = np.ascontiguousarray(grid.grid_coords(np.array([start_xy, goal_xy])), dtype=float)
        best_cnt, it_best = _colony(
            nbr,
            step_len,
            tau,
            log_base,
            c.heuristic == "edge",
            TURN_CLASSES,
            s,
            t,
            np.ascontiguousarray(alpha_s, dtype=float),
            np.ascontiguousarray(beta_s, dtype=float),
            np.ascontiguousarray(q0_s, dtype=float),
            seeds.astype(np.uint64),
            c.dead_end == "backtrack",
            max_steps,
            float(c.rho),
            float(c.Q),
            c.graded_update,
            float(c.R),
            c.elite_update,
            tau_lo,
            tau_hi,
            c.elite_path == "global",
            history,
            best_path,
            iter_paths,
            iter_counts,
            fit_cells,
            fit_sums,
            ends_uw,
            float(grid.resolution),
            c.corner_cutting,
        )
        best_cells = best_path[:best_cnt].copy() if best_cnt > 0 else None
        candidates: list[tuple[int, np.ndarray]] = []
        seen: set[bytes] = set()
        for it in range(len(iter_counts)):
            cells = iter_paths[it, : iter_counts[it]]
            if iter_counts[it] > 0 and cells.tobytes() not in seen:
                seen.add(cells.tobytes())
                candidates.append((it + 1, cells.copy()))
        return best_cells, history, it_best, candidates
