"""ACO and IACO equations: each per-equation function of planners.aco against hand values from
the article's formulas, the turn classes and the configuration."""

from __future__ import annotations

import math

import numpy as np
import pytest

from planners.aco import (
    TURN_CLASSES,
    ACOConfig,
    adaptive_q0,
    adaptive_weights,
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
    roulette,
    transition_choice,
    transition_weight,
    weight_schedule,
    worst_penalty,
)
from planners.registry import make_planner


# --------------------------------------------------------------------- Eq. (1)
def test_pheromone_and_heuristic_weights_eq1():
    assert pheromone_weight(2.0, 1.0) == 2.0
    assert pheromone_weight(4.0, 0.5) == pytest.approx(2.0)
    # [eta]^beta from log(1 / eta): eta = 1/2, beta = 3 -> 1/8.
    assert heuristic_weight(math.log(2.0), 3.0) == pytest.approx(0.125)
    assert heuristic_weight(math.inf, 3.0) == 0.0  # going straight back: eta = 0
    assert edge_heuristic_weight(math.sqrt(2.0), 2.0) == pytest.approx(0.5)  # (1/d)^beta
    assert transition_weight(2.0, 0.5, 0.25) == pytest.approx(0.25)


def test_roulette_draws_by_the_probabilities_of_eq1():
    w = np.array([1.0, 3.0, 0.0, 4.0])  # P = 1/8, 3/8, 0, 4/8
    total = 8.0
    assert roulette(w, 4, total, 0.0) == 0
    assert roulette(w, 4, total, 0.124) == 0
    assert roulette(w, 4, total, 0.126) == 1
    assert roulette(w, 4, total, 0.49) == 1
    assert roulette(w, 4, total, 0.51) == 3  # never the zero-weight move
    assert roulette(w, 4, total, 0.999) == 3
    assert roulette(w, 2, 4.0, 0.3) == 1  # only the first n candidates count
    counts = np.bincount([roulette(w, 4, total, u) for u in np.linspace(0, 1, 800, endpoint=False)])
    assert counts.tolist() == [100, 300, 0, 400]


# --------------------------------------------------------------------- Eq. (7)
def test_transition_choice_eq7():
    w = np.array([1.0, 3.0, 2.0])
    total = 6.0
    # q < q0: the argmax, whatever q.
    assert transition_choice(w, 3, total, 0.0, 0.9) == 1
    assert transition_choice(w, 3, total, 0.89, 0.9) == 1
    # q >= q0: the roulette of Eq. (1) with u = (q - q0) / (1 - q0).
    assert transition_choice(w, 3, total, 0.9, 0.9) == 0  # u = 0
    assert transition_choice(w, 3, total, 0.95, 0.9) == 1  # u = 0.5: 3 < 1 + 3
    assert transition_choice(w, 3, total, 0.99, 0.9) == 2  # u = 0.9: 5.4 >= 4
    # q0 = 0: the traditional ACO's roulette with u = q.
    assert transition_choice(w, 3, total, 0.1, 0.0) == roulette(w, 3, total, 0.1) == 0
    # Ties in the argmax are broken by a rotation from q / q0, so every tied move is chosen.
    tie = np.array([2.0, 2.0, 1.0])
    picks = {transition_choice(tie, 3, 5.0, q, 0.9) for q in np.linspace(0.0, 0.89, 30)}
    assert picks == {0, 1}
    # Every weight underflowed: a uniform choice.
    assert transition_choice(np.zeros(4), 4, 0.0, 0.5, 0.0) == 2


# --------------------------------------------------------------------- Eqs. (5)-(6)
def test_direction_factor_eq6():
    assert direction_factor(180.0) == pytest.approx(0.1)
    assert direction_factor(90.0) == pytest.approx(4.0)
    assert direction_factor(135.0) == pytest.approx(360 / 135)
    assert direction_factor(45.0) == pytest.approx(8.0)
    assert math.isinf(direction_factor(0.0))
    # Sharper corners (smaller psi) get larger factors, hence smaller eta.
    c = np.array([direction_factor(p) for p in (180.0, 135.0, 90.0, 45.0)])
    assert (np.diff(c) > 0).all()


def test_distance_factor_and_heuristic_eq5():
    assert distance_factor(3.0**2 + 4.0**2) == pytest.approx(25.0 ** (1 / 3))
    assert distance_factor(0.0) == 0.0
    assert distance_factor(8.0) == pytest.approx(2.0)
    d = [distance_factor(1.0), distance_factor(25.0)]
    eta = [1.0 / heuristic_base(x, 0.1, 0.7, 0.3) for x in d]
    assert eta[0] == pytest.approx(1 / (0.7 * 1.0 + 0.3 * 0.1))
    assert eta[0] > eta[1]  # closer to the goal: more attractive
    # Going straight beats turning at equal distance.
    assert heuristic_base(2.0, direction_factor(180.0), 0.7, 0.3) < heuristic_base(
        2.0, direction_factor(135.0), 0.7, 0.3
    )
    # The hand value: d_je = 2 (d^2 = 8), psi = 90 deg (C = 4): 0.7 * 2 + 0.3 * 4 = 2.6.
    assert heuristic_base(distance_factor(8.0), direction_factor(90.0), 0.7, 0.3) == (
        pytest.approx(2.6)
    )


def test_turn_classes_match_psi():
    # NEIGHBOUR_OFFSETS: 0 up, 1 down, 2 left, 3 right, 4 up-left, 5 up-right, ...
    assert TURN_CLASSES[0, 0] == 0  # straight on: psi = 180
    assert TURN_CLASSES[0, 5] == 1  # 45 deg turn: psi = 135
    assert TURN_CLASSES[0, 3] == 2  # 90 deg: psi = 90
    assert TURN_CLASSES[0, 7] == 3  # 135 deg: psi = 45
    assert TURN_CLASSES[0, 1] == 4  # straight back
    assert (TURN_CLASSES[8] == 0).all()  # first move: no previous node


# --------------------------------------------------------------------- Eqs. (8)-(9)
def test_q0_schedule_eq8():
    assert adaptive_q0(0.9, 1, 100) == pytest.approx(100 / 101 * math.exp(0.9 - 1))
    assert adaptive_q0(1.0, 100, 100) == pytest.approx(0.5)
    q = q0_schedule(0.9, 100)
    assert q[0] == pytest.approx(100 / 101 * math.exp(0.9 - 1))
    assert q[1] == pytest.approx(100 / 102 * math.exp(q[0] - 1))  # recursive in q0
    assert (np.diff(q) < 0).all() and (q > 0).all() and (q < 1).all()
    assert q[-1] == pytest.approx(0.5 * math.exp(q[-2] - 1))


def test_weight_schedule_eq9():
    assert adaptive_weights(25, 100, 0.5, 1.5, 2.5, 8.5) == pytest.approx((0.75, 7.0))
    assert adaptive_weights(100, 100, 0.5, 1.5, 2.5, 8.5) == pytest.approx((1.5, 2.5))
    alpha, beta = weight_schedule(0.5, 1.5, 2.5, 8.5, 100)
    assert alpha[-1] == pytest.approx(1.5) and beta[-1] == pytest.approx(2.5)
    assert alpha[0] == pytest.approx(0.5 + 1.0 / 100) and beta[0] == pytest.approx(8.5 - 6 / 100)
    assert np.allclose(np.diff(alpha), 0.01) and np.allclose(np.diff(beta), -0.06)
    planner = make_planner("iaco")
    a, b, q = planner.schedules()
    assert np.allclose(a, alpha) and np.allclose(b, beta) and np.allclose(q, q0_schedule(0.9, 100))
    a, b, q = make_planner("aco").schedules()
    assert (a == 1).all() and (b == 7).all() and (q == 0).all()  # roulette only


# --------------------------------------------------------------------- Eqs. (2)-(4), (10)-(17)
def test_evaporation_and_deposit_eqs2_4():
    tau = np.full((2, 8), 2.0)
    evaporate(tau, 0.3)
    assert np.allclose(tau, 1.4)  # (1 - rho) tau
    assert ant_deposit(1.0, 4.0) == 0.25  # Q / L_k
    assert ant_deposit(2.0, 8.0) == 0.25


def test_grading_eqs10_11():
    lengths = [30.0, 30.0, 31.0, 40.0]
    lb = min(lengths)
    fit = [ant_fitness(lb, L) for L in lengths]
    assert fit == pytest.approx([1.0, 1.0, 30 / 31, 30 / 40])
    assert [ant_level(f, 0.95) for f in fit] == [1, 1, 2, 3]
    assert [ant_level(f, 0.5) for f in fit] == [1, 1, 2, 2]
    assert ant_level(0.95, 0.95) == 3  # R < fit strictly
    assert ant_level(1.0 - 1e-13, 0.95) == 1  # fit = 1 up to rounding


def test_graded_deposits_eq14():
    lengths = [30.0, 31.0, 40.0]
    lb, lw, la = 30.0, 40.0, sum(lengths) / 3
    fit = [ant_fitness(lb, L) for L in lengths]
    d = [graded_deposit(ant_level(f, 0.95), f, L, lb, la, lw, 1.0) for f, L in zip(fit, lengths)]
    assert d[0] == pytest.approx(1 / 30 + 1 / la - 1 / 40)
    f1 = 30 / 31
    assert d[1] == pytest.approx(2 * f1 / 31 - f1 / 40)
    assert d[2] == 0.0  # third level lays nothing
    assert min(d) >= 0
    # Q scales every deposit.
    assert graded_deposit(1, 1.0, 30.0, 30.0, la, 40.0, 2.0) == pytest.approx(2 * d[0])


def test_reward_and_penalty_eqs15_17():
    assert best_reward(0.3, 1.0, 2.0) == pytest.approx(0.15)  # rho Q / L_b
    assert worst_penalty(1.0, 4.0) == -0.25  # -Q / L_w
    assert worst_penalty(2.0, 4.0) == -0.5


# --------------------------------------------------------------------- config
@pytest.mark.parametrize(
    "bad,match",
    [
        ({"rho": 1.0}, "rho"),
        ({"rho": 0.0}, "rho"),
        ({"ants": 0}, "ants"),
        ({"iterations": 2.5}, "iterations"),
        ({"heuristic": "manhattan"}, "heuristic"),
        ({"dead_end": "wait"}, "dead_end"),
        ({"tau_min": 2.0, "tau_max": 1.0}, "tau_min"),
        ({"q0": 1.5}, "q0"),
        ({"R": 1.0}, "R"),
        ({"alpha_min": 2.0}, "alpha_min"),
        ({"key_nodes": 1}, "key_nodes"),
        ({"seed": -1}, "seed"),
        ({"tau_unit": "metres"}, "tau_unit"),
        ({"elite_path": "best"}, "elite_path"),
        ({"select": "shortest"}, "select"),
        ({"turn_tolerance": -0.1}, "turn_tolerance"),
        ({"fitness": "turns"}, "fitness"),
        ({"beta": float("nan")}, "beta"),
    ],
)
def test_config_validation(bad, match):
    with pytest.raises(ValueError, match=match):
        ACOConfig(**bad)


def test_config_is_frozen():
    cfg = ACOConfig()
    with pytest.raises(AttributeError):
        cfg.ants = 3  # type: ignore[misc]
