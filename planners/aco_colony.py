"""The ant colony itself: the numba kernels that walk the ants and update the pheromone, and
:class:`AntColonyPlanner`, the ACO / IACO global planner configured by
:class:`~planners.aco.ACOConfig`.

The kernels call the per-equation functions of :mod:`planners.aco` (Eqs. (1)-(17)); what is
left here is the bookkeeping around them: the tabu list, back-tracking, the random stream, the
lazily filled weight caches, the bounds on the pheromone and the key-node fitness.

Each ant walks from the start cell with a tabu list (no cell visited twice). An ant with no
admissible neighbour backtracks one cell (the dead end stays tabu), or with
``dead_end="discard"`` drops out of the iteration; every walk is capped at ``max_steps`` moves,
so every query ends. All ants of an iteration walk in one numba call; random numbers come from a
splitmix64 stream per ant seeded from the planner's ``np.random.Generator``, so a run is
deterministic under ``seed``.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np
from numba import njit, types
from numba.typed import Dict

from iacodwa_gym.maps import NEIGHBOUR_COSTS, OccupancyGrid
from iacodwa_gym.metrics import count_turns, path_length
from planners.aco import (
    GOAL_DISTANCE_FLOOR,
    HEURISTICS,
    PSI_OF_CLASS,
    TURN_CLASSES,
    ACOConfig,
    ant_deposit,
    ant_fitness,
    ant_level,
    best_reward,
    direction_factor,
    distance_factor,
    edge_heuristic_weight,
    evaporate,
    graded_deposit,
    heuristic_base,
    heuristic_weight,
    pheromone_weight,
    q0_schedule,
    transition_choice,
    transition_weight,
    weight_schedule,
    worst_penalty,
)
from planners.base import PlanResult, PlanStatus, failed_result, found_result, validate_query
from planners.grid import cell_of, cells_to_polyline, corner_vertices, neighbour_table
from planners.key_nodes import blocked_sums, key_node_scan, taut_path
from planners.key_nodes import key_nodes as shorten_key_nodes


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
def _log_bases(
    d2: np.ndarray, heuristic: int, a: float, b: float, psi: np.ndarray, floor: float
) -> np.ndarray:
    """``log(1 / eta)`` for every cell (rows) and turn class (columns, psi of ``psi``), capped
    at 700: ``heuristic`` 0 "edge" (eta of the cell: 1, the move's 1/d_ij is applied in the
    walk), 1 "goal" (1 / max(d_je, ``floor``)), 2 "paper" (Eqs. 5-6). ``d2``: squared
    distances from the cells to the goal, metres^2."""
    n = d2.shape[0]
    m = psi.shape[0]
    out = np.zeros((n, m))
    c_ij = np.empty(m)
    for c in range(m):
        c_ij[c] = direction_factor(psi[c])  # inf for going straight back
    for i in range(n):
        if heuristic == 2:
            d_je = distance_factor(d2[i])
            for c in range(m):
                out[i, c] = min(math.log(heuristic_base(d_je, c_ij[c], a, b)), 700.0)
        elif heuristic == 1:
            v = min(math.log(max(math.sqrt(d2[i]), floor)), 700.0)
            for c in range(m):
                out[i, c] = v
    return out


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
                        tau_a[cur, k] = pheromone_weight(tau[cur, k], alpha)
            for k in range(8):
                j = nbr[cur, k]
                if j < 0 or stamp[j] == mark:
                    continue
                if eta_mark[j] != cache_mark:
                    eta_mark[j] = cache_mark
                    for c in range(log_base.shape[1]):
                        eta_jc[j, c] = heuristic_weight(log_base[j, c], beta)
                w = transition_weight(tau_a[cur, k], eta_k[k], eta_jc[j, turn_cls[kp, k]])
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
            pick = transition_choice(cand_w, nc, total, q, q0)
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
    evaporate(tau, rho)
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
                fit = ant_fitness(lb, L)
                d = graded_deposit(ant_level(fit, R), fit, L, lb, la, lw, Q)
            else:
                d = ant_deposit(Q, L)
            if d != 0.0:
                _deposit(tau, paths, moves, a, counts[a], d)
        if elite and lb > 0.0:
            if gb_count > 0 and gb_len > 0.0:
                _deposit(tau, gb_path, gb_moves, 0, gb_count, best_reward(rho, Q, gb_len))
            else:
                _deposit(tau, paths, moves, ib, counts[ib], best_reward(rho, Q, lb))
            _deposit(tau, paths, moves, iw, counts[iw], worst_penalty(Q, lw))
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
        # from their cells' centres (as planners.grid.cells_to_polyline).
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
                eta_k[k] = edge_heuristic_weight(step_len[k], beta)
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
        # eta = 1/base, so eta^beta = exp(-beta log base); going straight back (base inf) gets 0.
        log_base = _log_bases(
            np.ascontiguousarray(d2, dtype=float),
            HEURISTICS.index(c.heuristic),
            float(c.a),
            float(c.b),
            PSI_OF_CLASS,
            GOAL_DISTANCE_FLOOR * grid.resolution,
        )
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
