"""Ant colony planners on the 8-connected grid: the traditional ACO of Xiao et al. (2022),
Eqs. (1)-(4), and their improved IACO with each improvement behind a switch.

One colony implementation, configured by :class:`ACOConfig`:

* transition: roulette on ``tau^alpha * eta^beta`` (Eq. 1), or the pseudo-random rule of Eq. (7)
  (``pseudo_random``) with the adaptive q0 of Eq. (8) (``adaptive_q0``) and the alpha/beta
  schedule of Eq. (9) (``adaptive_weights``);
* heuristic: ``"goal"`` eta = 1/d_je, candidate cell to goal (the default: the reading under
  which the article's own ACO lengths come out, and the MATLAB program its 20x20 map comes
  from), ``"edge"`` eta = 1/d_ij (Eq. 1 as printed: with beta = 7 a diagonal move weighs 0.088
  of a straight one, so its paths have no diagonal), ``"paper"`` eta = 1/(a d_je + b C_ij)
  with the direction factor (Eqs. 5-6);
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

This module holds the configuration and one small compiled function per equation (the
table below); :mod:`planners.aco_colony` holds the colony kernels that call them and the
planner, :class:`~planners.aco_colony.AntColonyPlanner`.

==========  ===============================================================================
equation    function
==========  ===============================================================================
(1)         :func:`pheromone_weight`, :func:`heuristic_weight`, :func:`edge_heuristic_weight`,
            :func:`transition_weight` (the weights), :func:`roulette` (the draw)
(2)-(4)     :func:`evaporate` (Eq. 2), the sum over ants (Eq. 3, in the colony's update),
            :func:`ant_deposit` (Eq. 4)
(5)-(6)     :func:`distance_factor`, :func:`heuristic_base`, :func:`direction_factor`
(7)         :func:`transition_choice`
(8)         :func:`adaptive_q0` (:func:`q0_schedule` over the run)
(9)         :func:`adaptive_weights` (:func:`weight_schedule` over the run)
(10)-(11)   :func:`ant_fitness`, :func:`ant_level`
(12)-(14)   :func:`evaporate`, the sum over ants, :func:`graded_deposit`
(15)-(17)   :func:`evaporate`, :func:`best_reward`, :func:`worst_penalty`
==========  ===============================================================================

The documented choices for the article's ambiguities are in docs/PLANNERS.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from iacodwa_gym.maps import NEIGHBOUR_OFFSETS
from iacodwa_gym.validation import ConfigError, check_bool, check_number, reject_unknown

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
        heuristic: "goal" (1/d_je, candidate to goal: the reading that reproduces the
            article's own ACO results, docs/PLANNERS.md), "edge" (1/d_ij, Eq. 1 as printed)
            or "paper" (Eqs. 5-6).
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
    heuristic: str = "goal"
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
        check_number(me, "ants", self.ants, low=1, integer=True, error=ConfigError)
        check_number(me, "iterations", self.iterations, low=1, integer=True, error=ConfigError)
        check_number(me, "max_steps", self.max_steps, low=0, integer=True, error=ConfigError)
        for name in ("alpha", "beta", "a", "b", "alpha_min", "alpha_max", "beta_min", "beta_max"):
            check_number(me, name, getattr(self, name), low=0.0, error=ConfigError)
        check_number(
            me, "rho", self.rho, low=0.0, high=1.0, low_open=True, high_open=True, error=ConfigError
        )
        check_number(
            me, "R", self.R, low=0.0, high=1.0, low_open=True, high_open=True, error=ConfigError
        )
        check_number(me, "q0", self.q0, low=0.0, high=1.0, error=ConfigError)
        check_number(
            me, "turn_tolerance", self.turn_tolerance, low=0.0, high=1.0, error=ConfigError
        )
        for name in ("Q", "tau0", "tau_min", "tau_max"):
            check_number(me, name, getattr(self, name), low=0.0, low_open=True, error=ConfigError)
        if self.tau_min > self.tau_max:
            raise ConfigError(f"{me}: tau_min {self.tau_min} exceeds tau_max {self.tau_max}")
        if self.alpha_min > self.alpha_max:
            raise ConfigError(
                f"{me}: alpha_min {self.alpha_min} exceeds alpha_max {self.alpha_max}"
            )
        if self.beta_min > self.beta_max:
            raise ConfigError(f"{me}: beta_min {self.beta_min} exceeds beta_max {self.beta_max}")
        if self.heuristic == "paper" and self.a == 0 and self.b == 0:
            raise ConfigError(f"{me}: a and b cannot both be 0 with the 'paper' heuristic")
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
            check_bool(me, name, getattr(self, name), error=ConfigError)
        for name, valid in (
            ("heuristic", HEURISTICS),
            ("select", SELECTS),
            ("fitness", FITNESSES),
            ("tau_unit", TAU_UNITS),
            ("elite_path", ELITE_PATHS),
            ("dead_end", DEAD_ENDS),
        ):
            reject_unknown(me, [getattr(self, name)], valid, what=name)
        if self.seed is not None:
            check_number(me, "seed", self.seed, low=0, integer=True, error=ConfigError)


# --------------------------------------------------------------------- the equations
# One small compiled function per equation of the article; the colony kernels of
# planners.aco_colony call them (and the tests test them), so what is tested is what runs.
@njit(cache=True)
def pheromone_weight(tau: float, alpha: float) -> float:
    """[tau_ij]^alpha of Eqs. (1) and (7) (alpha = 1 skips the power)."""
    return tau if alpha == 1.0 else tau**alpha


@njit(cache=True)
def heuristic_weight(log_base: float, beta: float) -> float:
    """[eta_ij]^beta of Eqs. (1) and (7) from ``log_base = log(1 / eta_ij)``:
    ``exp(-beta log_base)`` (``log_base`` = inf, as for going straight back, gives 0)."""
    return math.exp(-beta * log_base)


@njit(cache=True)
def edge_heuristic_weight(d_ij: float, beta: float) -> float:
    """[eta_ij]^beta of Eq. (1) with eta_ij = 1 / d_ij, the length of the move i -> j."""
    return d_ij ** (-beta)


@njit(cache=True)
def transition_weight(tau_a: float, eta_edge: float, eta_node: float) -> float:
    """The numerator of Eq. (1), ``[tau_ij]^alpha [eta_ij]^beta``, with [eta_ij]^beta split
    into its factor of the move (``eta_edge``, :func:`edge_heuristic_weight` or 1) and of the
    cell reached and the turn (``eta_node``, :func:`heuristic_weight`)."""
    return tau_a * eta_edge * eta_node


@njit(cache=True)
def roulette(weights: np.ndarray, n: int, total: float, u: float) -> int:
    """Draw from the transition probabilities of Eq. (1), P_j = w_j / sum(w), over the first
    ``n`` candidate weights (their sum ``total`` > 0) with a uniform number ``u`` in [0, 1):
    the first candidate whose cumulative weight exceeds ``u * total`` (the last if rounding
    leaves none)."""
    r = u * total
    acc = 0.0
    for i in range(n):
        acc += weights[i]
        if r < acc:
            return i
    return n - 1


@njit(cache=True)
def transition_choice(weights: np.ndarray, n: int, total: float, q: float, q0: float) -> int:
    """The pseudo-random transition rule of Eq. (7) over the first ``n`` candidate weights of
    Eq. (1) (their sum ``total``), with one uniform number ``q`` in [0, 1).

    If q < q0, the argmax of the weights (ties broken from a rotation by ``q / q0``, so that
    no move is favoured); otherwise the roulette of Eq. (1) with ``(q - q0) / (1 - q0)``
    (uniform in [0, 1) again); q0 = 0 is the traditional ACO's roulette. Choice: if every
    weight underflowed to 0, a uniform choice.
    """
    if q < q0:
        off = int(q / q0 * n) % n
        best = -1.0
        pick = -1
        for i in range(n):
            c = (off + i) % n
            if weights[c] > best:
                best = weights[c]
                pick = c
        return pick
    if total > 0.0:
        u = (q - q0) / (1.0 - q0) if q0 > 0.0 else q
        return roulette(weights, n, total, u)
    return min(int(q * n), n - 1)


@njit(cache=True)
def distance_factor(d2_je: float) -> float:
    """d_je of Eq. (5) from the squared distance ``d2_je`` from candidate j to the goal e: its
    cube root (the article's d_je = (distance^2)^(1/3))."""
    return np.cbrt(d2_je)


@njit(cache=True)
def direction_factor(psi_deg: float) -> float:
    """C_ij of Eq. (6): 360/psi, and 0.1 when psi = 180 degrees (straight on).

    psi is the angle at the current node between the lines to the previous and the next node;
    psi = 0 (going straight back) gives infinity (eta = 0).
    """
    if abs(psi_deg - 180.0) <= 1e-8 + 1e-5 * 180.0:  # as np.isclose(psi, 180)
        return 0.1
    if psi_deg == 0.0:
        return math.inf
    return 360.0 / psi_deg


@njit(cache=True)
def heuristic_base(d_je: float, c_ij: float, a: float, b: float) -> float:
    """1 / eta_ij of Eq. (5), ``a d_je + b C_ij`` (the colony works with log(1 / eta))."""
    return a * d_je + b * c_ij


@njit(cache=True)
def adaptive_q0(q0_prev: float, n: int, nc: int) -> float:
    """q0 at iteration N by Eq. (8), ``NC / (N + NC) * exp(q0_{N-1} - 1)``.

    Eq. (8) has q0 on both sides; it is read as a recursion started from the configured q0.
    """
    return nc / (n + nc) * math.exp(q0_prev - 1.0)


@njit(cache=True)
def q0_schedule(q0: float, iterations: int) -> np.ndarray:
    """q0 for iterations N = 1..NC by :func:`adaptive_q0` (Eq. 8), started from ``q0``."""
    out = np.empty(iterations)
    q = float(q0)
    for n in range(1, iterations + 1):
        q = adaptive_q0(q, n, iterations)
        out[n - 1] = q
    return out


@njit(cache=True)
def adaptive_weights(
    n: int, nc: int, alpha_min: float, alpha_max: float, beta_min: float, beta_max: float
) -> tuple[float, float]:
    """(alpha, beta) at iteration N of NC by Eq. (9), linear in N/NC as printed."""
    frac = n / nc
    alpha = alpha_min + (alpha_max - alpha_min) * frac
    beta = beta_max - (beta_max - beta_min) * frac
    return alpha, beta


@njit(cache=True)
def weight_schedule(
    alpha_min: float, alpha_max: float, beta_min: float, beta_max: float, iterations: int
) -> tuple[np.ndarray, np.ndarray]:
    """(alpha, beta) for iterations N = 1..NC by :func:`adaptive_weights` (Eq. 9)."""
    alpha = np.empty(iterations)
    beta = np.empty(iterations)
    for n in range(1, iterations + 1):
        alpha[n - 1], beta[n - 1] = adaptive_weights(
            n, iterations, alpha_min, alpha_max, beta_min, beta_max
        )
    return alpha, beta


@njit(cache=True)
def evaporate(tau: np.ndarray, rho: float) -> None:
    """The evaporation of Eqs. (2), (12) and (15), in place: tau <- (1 - rho) tau."""
    tau *= 1.0 - rho


@njit(cache=True)
def ant_deposit(Q: float, L_k: float) -> float:
    """Delta tau^k of Eq. (4): Q / L_k on every move of ant k."""
    return Q / L_k


@njit(cache=True)
def ant_fitness(L_b: float, L_k: float) -> float:
    """fit of Eq. (10): L_b / L_k, with L_b the iteration's best length."""
    return L_b / L_k


@njit(cache=True)
def ant_level(fit: float, R: float) -> int:
    """The rank of Eq. (11): 1 if fit = 1 (to 1e-12), 2 if R < fit < 1, else 3."""
    if fit >= 1.0 - 1e-12:
        return 1
    if fit > R:
        return 2
    return 3


@njit(cache=True)
def graded_deposit(
    level: int, fit: float, L_k: float, L_b: float, L_a: float, L_w: float, Q: float
) -> float:
    """Delta tau^k of Eq. (14) on every move of an ant of ``level`` (Eq. 11).

    First level: Q fit/L_b + Q fit/L_a - Q fit/L_w; second: 2 Q fit/L_k - Q fit/L_w, with L_a
    the mean and L_w the worst length of the iteration; third: 0. Both are >= 0 since
    L_b <= L_k <= L_w.
    """
    if level == 1:
        return Q * fit / L_b + Q * fit / L_a - Q * fit / L_w
    if level == 2:
        return 2.0 * Q * fit / L_k - Q * fit / L_w
    return 0.0


@njit(cache=True)
def best_reward(rho: float, Q: float, L_b: float) -> float:
    """rho Delta tau+ of Eqs. (15)-(16) on every move of the best path: rho Q / L_b."""
    return rho * Q / L_b


@njit(cache=True)
def worst_penalty(Q: float, L_w: float) -> float:
    """-Delta tau- of Eqs. (15) and (17) on every move of the worst path: -Q / L_w."""
    return -Q / L_w


# --------------------------------------------------------------------- turn classes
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
